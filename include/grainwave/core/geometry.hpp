#pragma once
// Basic geometry: 3-vectors and the simulation box (periodic in x and y).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace grainwave {

using Vec3 = Eigen::Vector3d;

/// Box periodic in x and y with lengths lx, ly [m]; z is bounded by walls of
/// fixed particles, so it is never wrapped.
struct Box {
  double lx = 0.0;  ///< periodic length along x [m]
  double ly = 0.0;  ///< periodic length along y [m]

  /// Minimum image of a separation vector d = r_j - r_i.  Valid when every
  /// contact is shorter than half a period (guaranteed for nx, ny >= 3).
  Vec3 minimum_image(Vec3 d) const {
    d.x() -= lx * std::nearbyint(d.x() / lx);
    d.y() -= ly * std::nearbyint(d.y() / ly);
    return d;
  }
};

}  // namespace grainwave
