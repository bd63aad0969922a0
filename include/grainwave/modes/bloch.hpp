#pragma once
// Bloch dynamical matrix of the infinite monodisperse FCC crystal of square
// layers (docs/theory.md sections 1, 9) and the closed forms of the layer chain.
//
// The crystal has one particle per primitive cell and 12 neighbours R
// (4 in the layer, 4 above, 4 below).  The 12 x 12 stiffness of one contact
// is taken from contact/stiffness.hpp assemble_stiffness on a two-particle packing, so
// the energy expression (normal, tangential and prestress terms) is exactly
// the one of the finite packings.  With the per-DOF mass m_a (m, m, m, I, I, I)
//   D(q)_ab = sum_R [K_00^(R) + K_0R^(R) exp(i q.R)]_ab / sqrt(m_a m_b)
// is Hermitian, and its eigenvalues are w^2 of the plane waves exp(i q.r).
#include <Eigen/Core>
#include <complex>
#include <vector>

#include "grainwave/contact/law.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

class BlochCrystal {
 public:
  /// spec: radius, density, overlap of the crystal (nx, ny, nz unused);
  /// rotations: 1 on, 0 off, -1 on iff law.tangential; prestress: the
  /// -f_n/r |P du|^2 term on/off.  Throws std::invalid_argument on a bad spec.
  BlochCrystal(const FccSpec& spec, const ContactLaw& law, bool prestress = true, int rotations = -1);

  int dofs() const { return dofs_; }  ///< 3 or 6 per particle
  double spacing() const { return d_; }  ///< neighbour distance d = 2 a0 - delta_bar [m]
  double layer_spacing() const { return h_; }  ///< h = d / sqrt(2) [m]
  const std::vector<Vec3>& neighbours() const { return R_; }  ///< the 12 vectors R [m]

  /// Mass-scaled Bloch matrix at wavevector q [rad/m], [rad^2/s^2], shape (dofs, dofs), Hermitian.
  Eigen::MatrixXcd dynamical_matrix(const Vec3& q) const;
  /// Eigenvalues w^2 of dynamical_matrix(q), ascending [rad^2/s^2], shape (dofs).
  Eigen::VectorXd omega2(const Vec3& q) const;
  /// Frequencies f = sqrt(max(w^2, 0)) / (2 pi), ascending [Hz], shape (dofs).
  Eigen::VectorXd frequencies(const Vec3& q) const;

 private:
  int dofs_ = 3;
  double d_ = 0, h_ = 0;
  std::vector<Vec3> R_;
  std::vector<Eigen::MatrixXd> self_, cross_;  // K_00^(R), K_0R^(R), mass-scaled, shape (dofs, dofs)
};

/// Branches along a path: frequencies [Hz], shape (q.size(), crystal.dofs()).
Eigen::MatrixXd bloch_branches(const BlochCrystal& crystal, const std::vector<Vec3>& q);

/// Straight segments between corners [rad/m], points_per_segment >= 1 points
/// per segment (the last corner included once).
std::vector<Vec3> q_path(const std::vector<Vec3>& corners, int points_per_segment);

/// Closed form of a layer chain (docs/theory.md section 9): w(q) = w0 |sin(q h/2)|.
struct ChainClosedForm {
  double k_eff = 0;   ///< stiffness per particle between two layers [N/m]
  double mass = 0;    ///< particle mass [kg]
  double h = 0;       ///< layer spacing [m]
  double omega0 = 0;  ///< w0 = 2 sqrt(k_eff / m) [rad/s]
  double f0 = 0;      ///< w0 / (2 pi) [Hz]
  double speed = 0;   ///< V = w0 h / 2 [m/s]
  /// w(q) [rad/s] for q along z [rad/m].
  double omega(double q) const;
  /// Mode n = 1..nz of nz mobile layers between fixed walls:
  /// w_n = w0 sin(n pi / (2 (nz + 1))) [rad/s].
  double omega_fixed_chain(int n, int nz) const;
};

/// P wave (u along z): k_eff = 2 (k_n + k_t - f_n/r) (k_t = 0 without
/// tangential springs, f_n/r dropped without prestress).  Exact also with
/// rotations: a z motion exerts no net torque.
ChainClosedForm p_wave_closed_form(const FccSpec& spec, const ContactLaw& law, bool prestress = true);
/// S wave (u along x) with rotations absent or held fixed:
/// k_eff = k_n + 3 (k_t - f_n/r).  With tangential springs and free rotations
/// u_x couples with th_y: use BlochCrystal.
ChainClosedForm s_wave_closed_form(const FccSpec& spec, const ContactLaw& law, bool prestress = true);

}  // namespace grainwave
