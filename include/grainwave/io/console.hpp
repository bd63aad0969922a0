#pragma once
// The command line's -q: standard output goes to /dev/null for the rest of
// the process (the verbs' summary lines, the case description, the lines of
// programs started from here), standard error stays, so errors and warnings
// still show.
namespace grainwave {

/// Flush stdout, then point file descriptor 1 at /dev/null.  Throws
/// std::runtime_error if /dev/null cannot be opened.
void discard_standard_output();

}  // namespace grainwave
