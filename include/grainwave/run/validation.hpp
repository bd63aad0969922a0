#pragma once
// `grainwave validate`: every case of a directory run in turn, and the page
// (docs/validation.md) that tabulates their reports against the paper.
#include <filesystem>
#include <string>

namespace grainwave {

struct ValidationResult {
  std::size_t cases = 0;
  int agree = 0, differ = 0;
};

/// Every CASES_DIR/*.toml (all checked before any work) run into OUT/NAME,
/// then DOC written atomically from their reports.  `command` is quoted on
/// the page; `quiet`: no line per case.  Throws CaseError for a missing or
/// empty directory or a bad case.
ValidationResult validate_cases(const std::filesystem::path& cases_dir, const std::filesystem::path& out,
                                const std::filesystem::path& doc, const std::string& command, bool quiet = false);

}  // namespace grainwave
