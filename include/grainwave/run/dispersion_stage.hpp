#pragma once
// The dispersion stage: the Bloch branches of the infinite crystal made of
// the case's particles (radius, density, overlap of [packing]) and contact
// law ([contact]; the prestress term as [modes] prestress says), along the
// [dispersion] q path and along Gamma-Z (docs/theory.md section 9).  Needs
// no packing: it is cheap and runs in `grainwave dispersion` and `grainwave run`.
#include <filesystem>

#include "grainwave/io/dispersion_file.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/run/summary.hpp"

namespace grainwave {

/// The branches, group velocities and polarisations of the case's crystal
/// (what dispersion.h5 holds) and, in `summary`, the P and S values of the
/// Gamma-Z branches beside their closed forms.
DispersionFile compute_dispersion(const Case& c, DispersionSummary& summary);

/// compute_dispersion, then DIR/dispersion.h5 and DIR/dispersion.csv (atomically).
DispersionSummary run_dispersion_stage(const Case& c, const std::filesystem::path& dir);

}  // namespace grainwave
