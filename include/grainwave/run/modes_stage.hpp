#pragma once
// The analyses of the spectral functions that one realisation's modes stage
// (run_modes_stage, run/stages.hpp) and the ensemble average
// (average_modes, run/ensemble.hpp) share.
#include <functional>
#include <vector>

#include "grainwave/contact/list.hpp"
#include "grainwave/io/modes_file.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/slicing.hpp"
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

/// The distributed route of [modes] solver = "slepc" (src/mpi, docs/scaling.md):
/// installed by the CLI of an MPI build (grainwave::mpi share_system,
/// kpm_spectrum_moments, window, participation_by_slices); empty otherwise.  The modes stage calls it on rank 0
/// and writes every file itself.
struct DistributedModesRoute {
  std::function<void(const Packing&, const ContactLaw&, const std::vector<Pair>&, const std::vector<std::uint8_t>&,
                     bool rotations, bool prestress)>
      share;
  std::function<KpmSpectrumResult(const KpmSpectrumOptions&, double ab)> kpm;  ///< every start vector in one recursion
  std::function<Modes(const ModeRequest&, double sigma)> window;
  std::function<ParticipationBins(const SliceOptions&)> slices;  ///< [modes] participation = "slices"
};
void set_distributed_modes_route(DistributedModesRoute route);

}  // namespace grainwave
