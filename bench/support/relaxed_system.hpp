// The system the modes benchmarks share: an FCC column of nx x ny x nz
// mobile layers (plus the fixed walls), radii a0 + U(-Da, +Da) (Da =
// 2 delta_bar, seed 1, by default), relaxed at fixed volume, its structure
// (rattlers), the DOF map without the rattlers, K and M.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "grainwave/contact/law.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"

namespace grainwave::bench {

struct SystemOptions {
  double radius_spread_m = 2e-6;  ///< Da [m] >= 0: radii a0 + U(-Da, +Da); 0 keeps the crystal's radii
  std::uint64_t seed = 1;         ///< seed of the radii
  bool relax = true;              ///< relax (RelaxOptions{}) at fixed volume, then rebuild the contact list
  bool analyse = true;            ///< analyse_structure, and its rattlers left out of the DOF map
  ContactLaw law;                 ///< the contact law; 6 DOF per particle when law.tangential
};

struct System {
  Packing p;
  ContactLaw law;
  ContactList contacts{0.05e-3};  ///< skin 0.05 mm
  RelaxReport relax;              ///< default (not converged, method "") without SystemOptions::relax
  Structure structure;            ///< empty without SystemOptions::analyse
  DofMap dofs;
  SparseMatrix K;                 ///< assemble_stiffness (with the prestress term)
  Eigen::VectorXd m;              ///< mass_diagonal
};

/// nx, ny particles per layer (>= 3), nz mobile layers (>= 1).
System relaxed_system(int nx, int ny, int nz, const SystemOptions& options = {});

}  // namespace grainwave::bench
