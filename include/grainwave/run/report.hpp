#pragma once
// The report of a run: DIR/report.md and DIR/report.html (figures embedded)
// with a table quantity | paper | pulse | modes | difference | verdict.
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <vector>

#include "grainwave/run/case.hpp"
#include "grainwave/run/summary.hpp"

namespace grainwave {

/// Mean and sample standard deviation of the finite values of a list
/// (mean NaN and n = 0 when there are none; sd 0 for one value).
struct Spread {
  double mean = std::numeric_limits<double>::quiet_NaN(), sd = 0.0;
  int n = 0;
};
Spread spread(const std::vector<double>& v);

/// Writes report.md and report.html from the run's summary and its
/// figures; returns the table rows (summary.json "report").
nlohmann::json write_report(const Case& c, const RunSummary& summary, const std::filesystem::path& dir,
                            const std::vector<std::filesystem::path>& figures);

/// The report of an ensemble: for each quantity the mean and sample standard
/// deviation over the realisations' summaries (pulse and modes), the value
/// measured on the ensemble averages (`summary`: coherent pulse average,
/// averaged spectral function), and the verdict on the mean.  Writes
/// report.md and report.html; returns the rows (with pulse_sd, modes_sd, ...).
nlohmann::json write_ensemble_report(const Case& c, const EnsembleSummary& summary,
                                     const std::vector<RunSummary>& realisations,
                                     const std::filesystem::path& dir,
                                     const std::vector<std::filesystem::path>& figures);

}  // namespace grainwave
