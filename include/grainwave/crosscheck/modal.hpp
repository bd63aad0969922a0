#pragma once
// Modal superposition: the exact linear response of a packing to the
// paper's velocity pulse, from a complete set of its normal modes, recorded
// like the integrator records (per layer, at the same times).  The second,
// independent route to the pulse signals.
//
// With K phi_j = w_j^2 M phi_j, phi_j^T M phi_k = delta_jk and the initial
// state u(0) = 0, du/dt(0) = v0 (the source layer's velocity),
//   u(t) = sum_j phi_j (phi_j^T M v0) sin(w_j t) / w_j
// (a zero mode contributes phi_j (phi_j^T M v0) t).  The layer stress is the
// static virial of analyse_structure linearised around the relaxed state:
//   sigma_ab(l, t) = sigma_ab^0(l) + (J_ab u(t))_l,
// with, per contact, d(f^(j)_a r_b) = df_a r_b + f_a du_b, du = u_j - u_i,
//   df = -k_n (n.du) n + (f_n / r) P du   (the force on j, to first order).
// Frictionless contacts (3 DOFs per particle) only: with tangential springs
// the response needs the rotations and the spring forces in J.
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/pulse/source.hpp"
// Transitional: relative_l2_difference lived here; include it directly.

namespace grainwave {

struct ModalResponse {
  std::size_t n_samples = 0;
  int n_layers = 0;                  ///< nz + 2, as PulseResult
  std::vector<double> time;          ///< [s], [n_samples]
  std::vector<double> sigma_zz, sigma_xz;  ///< [Pa], [n_samples][n_layers], static value included
  std::vector<double> u_z, u_x;      ///< mean layer displacement [m], [n_samples][n_layers]
  int modes = 0;                     ///< modes used
  double at(const std::vector<double>& a, std::size_t s, int l) const { return a[s * n_layers + l]; }
};

/// The response to `source` (kind velocity_pulse only), sampled at
/// s * interval for s = 0..floor(duration / interval).  `modes` must hold all
/// modes of `dofs` with vectors (a full spectrum); throws
/// std::invalid_argument otherwise, or with tangential springs.
ModalResponse modal_pulse_response(const Packing& p, const ContactLaw& law, const ContactList& contacts,
                                   const DofMap& dofs, const Modes& modes, const SourceOptions& source,
                                   double duration, double interval);

}  // namespace grainwave
