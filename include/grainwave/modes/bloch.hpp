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
#include <array>
#include <complex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grainwave/contact/law.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

/// The eigenvalues, group velocities and eigenvectors at one wavevector
/// (BlochCrystal::solve; docs/theory.md section 9).
struct BlochSolution {
  Eigen::VectorXd omega;           ///< w = sqrt(max(w^2, 0)) ascending [rad/s], shape (dofs)
  Eigen::VectorXd group_velocity;  ///< dw/ds along the unit direction t [m/s], shape (dofs)
  /// Orthonormal eigenvectors of D(q) (mass-scaled: sqrt(m_a) x amplitude),
  /// one column per band, shape (dofs, dofs); within a degenerate group the
  /// ones that diagonalise dD/dq . t (at w = 0: the long-wave matrix).
  Eigen::MatrixXcd vectors;
};

/// Which motion dominates a band's eigenvector: z translation (P), x or y
/// translation (S), rotation (R).  The largest of the three weights wins.
enum class BranchKind { P = 0, S = 1, R = 2 };
const char* name(BranchKind k);
/// Weights |e_z|^2, |e_x|^2 + |e_y|^2, |e_rot|^2 of a unit eigenvector (sum 1).
std::array<double, 3> branch_weights(const Eigen::VectorXcd& e);
BranchKind branch_kind(const Eigen::VectorXcd& e);

/// A labelled point of the Brillouin zone: q = f1 b1 + f2 b2 + f3 b3.
struct ZoneCorner {
  std::string label;        ///< "G", "Z", "X", "L", "K", "W", "U"
  Eigen::Vector3d fractional;  ///< (f1, f2, f3) in the reciprocal basis
  Vec3 q;                   ///< [rad/m]
  std::string description;  ///< where it lies (docs/theory.md section 9)
};
/// The corner labels a path may use, in the order of zone_corners().
const std::vector<std::string>& zone_corner_labels();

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

  /// dD/dq . t = sum_R i (R.t) exp(i q.R) K_0R^(R) (mass-scaled) [rad^2 m/s^2], shape (dofs, dofs).
  Eigen::MatrixXcd dynamical_matrix_derivative(const Vec3& q, const Vec3& t) const;
  /// Bands at q with their group velocities along t (|t| = 1; throws
  /// std::invalid_argument otherwise): Hellmann-Feynman v = Re(e^H D' e) / (2 w),
  /// D' diagonalised within each degenerate group (then the group's
  /// velocities, ascending, go to its bands in ascending order: the
  /// derivative of the ascending bands in the direction +t); at w = 0 the
  /// long-wave limit v = sqrt(mu), mu the eigenvalues of
  /// P^H (D2 - D1 Q L^-1 Q^H D1) P (docs/theory.md section 9).
  BlochSolution solve(const Vec3& q, const Vec3& t) const;

  /// Primitive vectors a1 = (d, 0, 0), a2 = (0, d, 0), a3 = (d/2, d/2, h), three of the neighbours [m].
  std::array<Vec3, 3> primitive_vectors() const;
  /// Reciprocal vectors b_i, a_i . b_j = 2 pi delta_ij [rad/m].
  std::array<Vec3, 3> reciprocal_vectors() const;
  /// The labelled points of the zone (docs/theory.md section 9).
  std::vector<ZoneCorner> zone_corners() const;
  /// The corner of that label; std::nullopt for an unknown label.
  std::optional<ZoneCorner> corner(std::string_view label) const;

 private:
  int dofs_ = 3;
  double d_ = 0, h_ = 0;
  std::vector<Vec3> R_;
  double scale_ = 0;  // sum_R |K_0R| (Frobenius) [rad^2/s^2]: the tolerance scale of w^2
  std::vector<Eigen::MatrixXd> self_, cross_;  // K_00^(R), K_0R^(R), mass-scaled, shape (dofs, dofs)
};

/// Branches along a path: frequencies [Hz], shape (q.size(), crystal.dofs()).
Eigen::MatrixXd bloch_branches(const BlochCrystal& crystal, const std::vector<Vec3>& q);

/// Arc length along a path of q points, starting at 0 [rad/m], shape (q.size()).
std::vector<double> path_distance(const std::vector<Vec3>& q);

/// The unit direction of the path at each point: the direction of the
/// segment the point starts (the last point: of the segment it ends).
/// points_per_segment as given to q_path.
std::vector<Vec3> path_directions(const std::vector<Vec3>& corners, int points_per_segment);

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
