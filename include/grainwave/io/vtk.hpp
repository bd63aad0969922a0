#pragma once
// VTK files of the particles (docs/output-files.md), each written atomically
// (io/atomic_file.hpp):
// - mode-N.vtk: legacy POLYDATA of one mode shape, points with one VERTEX
//   cell each, radius, layer, displacement (and rotation) vectors;
// - mode-N.vtu: the same as VTK XML UnstructuredGrid (vertex cells), which
//   meshio and ParaView read; mode-N.pvd: a series of frames
//   mode-N/frame-KK.vtu animating the mode, points at the equilibrium
//   positions plus A phi sin(2 pi f t_k) (A scales the largest displacement
//   to kModeAmplitude of the mean radius), t_k = k / (kModeFrames f);
// - contacts.vtp: the contact network as PolyData lines between the
//   particle centres, with overlap and forces as cell data;
// - write_vtu / write_pvd: the building blocks (the pulse snapshots use them).
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "grainwave/contact/network.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

/// One array of point (or cell) data: `components` values per point, point-major.
struct VtkField {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

/// Frames of a mode's animation per period, and its amplitude relative to the mean radius.
inline constexpr int kModeFrames = 16;
inline constexpr double kModeAmplitude = 0.1;

/// `phi`: the mode over the DOFs of `dofs` (rattlers and fixed particles get 0); f_hz its frequency.
void write_vtk(const std::filesystem::path& path, const Packing& p, const DofMap& dofs, const Eigen::VectorXd& phi,
               double f_hz);

/// DIR/mode-N.vtu, DIR/mode-N.pvd and DIR/mode-N/frame-KK.vtu (see above).
void write_mode_vtu(const std::filesystem::path& dir, int index, const Packing& p, const DofMap& dofs,
                    const Eigen::VectorXd& phi, double f_hz);

/// An UnstructuredGrid of points with one vertex cell each and point data;
/// `time` [s] (if >= 0) as field data TimeValue.
void write_vtu(const std::filesystem::path& path, const std::vector<Vec3>& points, const std::vector<VtkField>& fields,
               double time = -1.0);

/// A ParaView collection: (time [s], file relative to the .pvd) per frame.
void write_pvd(const std::filesystem::path& path, const std::vector<std::pair<double, std::string>>& frames);

/// The contact network as PolyData: particle centres as points (radius,
/// layer), one line per contact (overlap [m], normal_force [N],
/// tangential_force [N] vector, branch [m] vector as cell data).  A line
/// across the periodic boundary joins i to the image of j (extra points).
void write_contacts_vtp(const std::filesystem::path& path, const Packing& p, const ContactNetwork& net);

}  // namespace grainwave
