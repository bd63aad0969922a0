#pragma once
// The steps of the pulse analysis (analyse_pulse in run/stages.hpp): a pure
// analyse() of the record, the file it fills (io/analysis_file.hpp), and the
// summary of it (run/summary.hpp).
#include <vector>

#include "grainwave/io/analysis_file.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/run/summary.hpp"

namespace grainwave {

/// What the analyses of docs/theory.md section 10 find in one pulse record.
struct PulseAnalysis {
  AnalysisFile file;  ///< the maps and spectra, as analysis.h5 stores them
  double highest_frequency_hz = 0.0;
  WaveSpeedFit speed;       ///< slope of the mean wavenumbers over [speed_f_min, speed_f_max]
  SineDispersionFit sine;   ///< fit of the ridge (not run below 3 ridge points)
  std::vector<fit::Interval> gaps;  ///< runs of the mean wavenumber's NaN below cutoff_f_max
};

/// The analyses with the case's [analysis] settings; writes nothing.
/// Throws std::runtime_error for a record under 4 samples.
PulseAnalysis analyse(const AnalysisConfig& a, const PulseResult& r);

/// The analysis' part of summary.json.
PulseAnalysisSummary to_summary(const AnalysisConfig& a, const PulseAnalysis& an);

}  // namespace grainwave
