#pragma once
// The packing: spheres in a box periodic in x and y, with fixed wall layers.
//
// Positions are stored as a reference position plus a displacement,
// r_i = ref_i + u_i.  Separations are computed as (ref_j - ref_i) + (u_j - u_i),
// so the tiny relaxation and wave displacements (1e-17 .. 1e-6 m) keep their
// full precision even far from the origin (z up to ~0.3 m).  Without this the
// round-off of z (~3e-17 m) would put force errors of ~3e-12 N into a
// crystal whose contact forces are 0.1 N.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "grainwave/core/geometry.hpp"

namespace grainwave {

/// Parameters of the FCC packing of square layers (docs/theory.md section 1).
struct FccSpec {
  int nx = 4, ny = 4;        ///< particles per layer along x, y (>= 3)
  int nz = 200;              ///< mobile layers (>= 1); plus one fixed layer below and above
  double radius = 1e-3;      ///< mean radius a0 [m]
  double density = 2000.0;   ///< particle density rho [kg/m^3]
  double overlap = 1e-6;     ///< contact overlap delta_bar of the crystal [m]
};

/// Spheres, their box and which are fixed.  All quantities SI.
struct Packing {
  Box box;
  std::vector<Vec3> ref;        ///< reference positions [m], shape (N)
  std::vector<Vec3> u;          ///< displacement from ref [m], shape (N)
  std::vector<double> radius;   ///< [m]
  std::vector<double> mass;     ///< [kg]
  std::vector<double> inertia;  ///< moment of inertia 2/5 m a^2 [kg m^2]
  std::vector<std::uint8_t> fixed;  ///< 1 for wall particles (never move)
  std::vector<int> layer;       ///< lattice layer index: 0 bottom wall, 1..nz mobile, nz+1 top wall
  int nz = 0;                   ///< number of mobile layers
  double layer_spacing = 0.0;   ///< h = d / sqrt(2) [m]; the layer volume is lx ly h
  double density = 0.0;         ///< [kg/m^3]

  std::size_t size() const { return radius.size(); }
  Vec3 position(std::size_t i) const { return ref[i] + u[i]; }
  /// r_j - r_i, minimum image in x and y, computed from the split positions.
  Vec3 separation(std::size_t i, std::size_t j) const {
    return box.minimum_image(ref[j] - ref[i]) + (u[j] - u[i]);
  }
  std::size_t mobile_count() const;
  /// Largest radius of all particles [m].
  double max_radius() const;
  /// Recompute mass and inertia from radius and density.
  void update_masses();
};

/// FCC of square layers: in a layer neighbours at (+-d,0,0), (0,+-d,0); layer l
/// shifted by (l%2)(d/2,d/2) and at z = l h, h = d/sqrt(2), d = 2 a0 - delta_bar.
/// Layer 0 and nz+1 are fixed.  Throws std::invalid_argument on a bad spec.
Packing make_fcc(const FccSpec& spec);

/// Reproducible uniform numbers: std::mt19937_64 (bit-exact by the C++
/// standard) with its 53 high bits mapped to [0, 1).  The same seed gives the
/// same sequence with every compiler and machine.
class Random {
 public:
  explicit Random(std::uint64_t seed);
  double uniform();                    ///< in [0, 1)
  double uniform(double lo, double hi);  ///< in [lo, hi)
  static constexpr const char* name = "mt19937_64";
 private:
  std::mt19937_64 engine_;
};

/// a_i = a0 + U(-da, +da) for every particle, fixed ones included (drawn in
/// particle order from Random(seed)); masses updated.  da in metres, 0 <= da < a0.
void randomise_radii(Packing& packing, double da, std::uint64_t seed);

}  // namespace grainwave
