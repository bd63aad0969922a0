#pragma once
// An ensemble of realisations (several [packing] seeds): every realisation
// into DIR/seed-N, then the averages -- the coherent average of the pulse
// records and the average of the spectral functions -- analysed like one
// realisation, and the report with mean and spread.
#include <filesystem>
#include <vector>

#include "grainwave/pulse/record.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/run/realisation.hpp"
#include "grainwave/run/summary.hpp"

namespace grainwave {

/// Coherent ensemble average of pulse runs: the mean of every recorded
/// signal over the realisations (same sample times and layers; throws
/// std::runtime_error otherwise).  Counts (clapping, steps) are summed.
PulseResult average_pulses(const std::vector<PulseResult>& runs);

/// Ensemble average of the modes of several realisations (their
/// DIR_i/modes.h5): DOS and S(k, f) averaged on the first one's frequency
/// grid, then the same analyses as one realisation (mean wavenumbers, wave
/// speed, band edge, gaps); writes DIR/modes.h5 and returns the figures.
ModesSummary average_modes(const Case& c, const std::vector<std::filesystem::path>& modes_files,
                           const std::filesystem::path& dir);

/// Every realisation into out/seed-N (run_realisation), then the ensemble:
/// pulse.h5 and analysis.h5 of the coherent average, modes.h5 of the
/// averaged spectral functions, figures of the averages, the report with
/// mean and spread, and out/summary.json.
EnsembleSummary run_ensemble(const Case& c, const std::filesystem::path& out, const RunOptions& o);

/// What `grainwave run` does with a case: the ensemble when it has several
/// seeds (run_ensemble), else one realisation (run_realisation).  Returns
/// the report's table (summary.json "report").
nlohmann::json run_case(const Case& c, const std::filesystem::path& out, const RunOptions& o);

}  // namespace grainwave
