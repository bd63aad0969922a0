#pragma once
// Legacy-VTK files of one mode shape (DIR/mode-N.vtk, docs/output-files.md):
// the particles as points with radius and layer, the mode's displacement
// (and rotation, with 6 DOFs per particle) as vectors.  Written atomically
// (io/atomic_file.hpp).
#include <Eigen/Core>
#include <filesystem>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

/// `phi`: the mode over the DOFs of `dofs` (rattlers and fixed particles get 0); f_hz its frequency.
void write_vtk(const std::filesystem::path& path, const Packing& p, const DofMap& dofs, const Eigen::VectorXd& phi,
               double f_hz);

}  // namespace grainwave
