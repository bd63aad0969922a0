#pragma once
// The report of a run: DIR/report.md and DIR/report.html (figures embedded)
// with a table quantity | paper | pulse | modes | difference | verdict.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "grainwave/run/case.hpp"

namespace grainwave {

/// Writes report.md and report.html from the run's summary (the JSON that
/// goes to summary.json) and its figures; returns the table rows as JSON.
nlohmann::json write_report(const Case& c, const nlohmann::json& summary, const std::filesystem::path& dir,
                            const std::vector<std::filesystem::path>& figures);

/// The report of an ensemble: for each quantity the mean and sample standard
/// deviation over the realisations' summaries (pulse and modes), the value
/// measured on the ensemble averages (`summary`: coherent pulse average,
/// averaged spectral function), and the verdict on the mean.  Writes
/// report.md and report.html; returns the rows (with pulse_sd, modes_sd, ...).
nlohmann::json write_ensemble_report(const Case& c, const nlohmann::json& summary,
                                     const std::vector<nlohmann::json>& realisations,
                                     const std::filesystem::path& dir,
                                     const std::vector<std::filesystem::path>& figures);

}  // namespace grainwave
