#pragma once
// One realisation of a case, every stage in order (run/realisation.cpp
// reads as the storyboard of a run), and the pieces the single-stage verbs
// of the command line share: the header, the packing, summary.json.
#include <filesystem>
#include <string>

#include "grainwave/run/case.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/run/summary.hpp"
#include "grainwave/util/timer.hpp"

namespace grainwave {

struct RunOptions {
  std::string command;  ///< the command line, recorded in summary.json and the report
  bool quiet = false;   ///< no progress lines and no case description
  bool modal = false;   ///< also the modal superposition in the cross-check
  bool describe = true; ///< print the case (print_case) first, unless quiet
  /// Non-empty when the realisation runs beside others (the parallel
  /// realisations of an ensemble): its stages print no progress lines of
  /// their own, and every finished stage is one line on stderr, "LABEL:
  /// STAGE done, T s" (unless quiet), so that the lines of realisations
  /// running side by side stay readable.
  std::string label;
};

/// Whether the stages of a run print their progress lines: not quiet and
/// not one of several realisations running side by side.
inline bool stage_progress(const RunOptions& o) { return !o.quiet && o.label.empty(); }

/// One line on stderr, written whole (a lock around one write), so that
/// lines of realisations running side by side never interleave.
void print_line(const std::string& line);

/// The case as the command line shows it, on stdout.
void print_case(const Case& c);
/// The settings of the later stages (pulse, analysis, modes), on stdout,
/// after print_case: what `grainwave check` shows besides the packing.
void print_stage_settings(const Case& c);

/// grainwave_version, command, case (absolute path), name.
RunHeader run_header(const Case& c, const std::string& command);

/// The output directory must be creatable; created only after all input checks.
void prepare_output(const std::filesystem::path& dir);

/// A single-realisation run under way: its summary so far and its packing.
struct StartedRun {
  Stopwatch clock;
  RunSummary summary;
  PreparedPacking prep;
};

/// Output directory, header and packing (made or reused) of the case's one seed.
StartedRun start_run(const Case& c, const std::filesystem::path& out, const RunOptions& o);

/// The wall time, then DIR/summary.json.
void finish_run(StartedRun& r, const std::filesystem::path& out);

/// run_pulse_stage; when the pulse fails (PulseFailed), summary.json is
/// written with the pulse's completed = false and its message, then the
/// failure goes on to the caller.
PulseSummary run_pulse_stage_or_record_failure(StartedRun& run, const Case& c, const std::filesystem::path& out,
                                               const RunOptions& o);

/// Every stage of one realisation into `out`: packing, modes, pulse,
/// cross-check, figures, report; returns its summary (also in out/summary.json).
RunSummary run_realisation(const Case& c, const std::filesystem::path& out, const RunOptions& o);

}  // namespace grainwave
