#pragma once
// PNG figures of a run, drawn by gnuplot (pngcairo) from the result files in
// a directory: the analogues of the paper's Figs. 2-4 from pulse.h5 and
// analysis.h5, and the DOS and spectral function from modes.h5.  Each figure
// has axes with units and a title naming the case; the data behind each is
// written beside it (figures/NAME.dat) so it can be replotted.
#include <filesystem>
#include <string>
#include <vector>

namespace grainwave {

/// Writes DIR/figures/*.png for whichever of pulse.h5, analysis.h5 and
/// modes.h5 exist; returns the PNG paths.  Throws std::runtime_error when
/// gnuplot is missing (install gnuplot-nox) or fails.
std::vector<std::filesystem::path> write_figures(const std::filesystem::path& dir, const std::string& title);

}  // namespace grainwave
