#pragma once
// The analyses of the spectral functions that one realisation's modes stage
// (run_modes_stage, run/stages.hpp) and the ensemble average
// (average_modes, run/ensemble.hpp) share.
#include "grainwave/io/modes_file.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/run/summary.hpp"

namespace grainwave {

/// Mean wavenumbers, wave speed and gaps (cut-off and plane-wave dominance)
/// of the P and S spectral functions (docs/theory.md section 8), and the
/// ridge with its sine fit and velocities (section 13); writes
/// spectral/mean_k_*, spectral/dominance_*, ridge/*, sine_fit/* and
/// velocity/* to `out`; fills s.P and s.S.
void analyse_spectral_functions(const Case& c, const SpectralFunction& sp, const SpectralFunction& ss,
                                const FrequencyBins& bins, ModesFileWriter& out, ModesSummary& s);

BinsSummary to_summary(const FrequencyBins& bins);

}  // namespace grainwave
