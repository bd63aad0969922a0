#include "grainwave/modes/bloch.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "grainwave/contact/list.hpp"
#include "grainwave/contact/stiffness.hpp"

namespace grainwave {

namespace {

void check_spec(const FccSpec& s) {
  if (!(s.radius > 0)) throw std::invalid_argument("BlochCrystal: radius must be > 0 m");
  if (!(s.density > 0)) throw std::invalid_argument("BlochCrystal: density must be > 0 kg/m^3");
  if (!(s.overlap > 0 && s.overlap < s.radius))
    throw std::invalid_argument("BlochCrystal: overlap must be in (0, radius) so that neighbours touch");
}

/// Two particles of the crystal at 0 and R, both mobile, images out of reach.
Packing pair_packing(const FccSpec& s, const Vec3& R) {
  Packing p;
  p.box.lx = p.box.ly = 8.0 * (2.0 * s.radius);  // no image within reach; a small cell grid
  p.ref = {Vec3::Zero(), R};
  p.u = {Vec3::Zero(), Vec3::Zero()};
  p.radius = {s.radius, s.radius};
  p.mass.resize(2);
  p.inertia.resize(2);
  p.fixed = {0, 0};
  p.layer = {1, 1};
  p.nz = 1;
  p.density = s.density;
  p.update_masses();
  return p;
}

ChainClosedForm chain(const FccSpec& s, const ContactLaw& law, double k_eff) {
  ChainClosedForm c;
  const double a = s.radius;
  c.mass = 4.0 / 3.0 * std::numbers::pi * a * a * a * s.density;
  c.h = (2.0 * a - s.overlap) / std::sqrt(2.0);
  c.k_eff = k_eff;
  c.omega0 = 2.0 * std::sqrt(k_eff / c.mass);
  c.f0 = c.omega0 / (2.0 * std::numbers::pi);
  c.speed = 0.5 * c.omega0 * c.h;
  (void)law;
  return c;
}

}  // namespace

BlochCrystal::BlochCrystal(const FccSpec& spec, const ContactLaw& law, bool prestress, int rotations) {
  check_spec(spec);
  law.validate();
  const bool rot = rotations < 0 ? law.tangential : rotations != 0;
  dofs_ = rot ? 6 : 3;
  d_ = 2.0 * spec.radius - spec.overlap;
  h_ = d_ / std::sqrt(2.0);
  for (int sx : {-1, 1}) {
    R_.push_back(Vec3(sx * d_, 0, 0));
    R_.push_back(Vec3(0, sx * d_, 0));
    for (int sy : {-1, 1})
      for (int sz : {-1, 1}) R_.push_back(Vec3(sx * 0.5 * d_, sy * 0.5 * d_, sz * h_));
  }
  for (const Vec3& R : R_) {
    Packing p = pair_packing(spec, R);
    ContactList cl(0.0);
    cl.build(p);
    if (cl.size() != 1) throw std::logic_error("BlochCrystal: neighbour pair not found");
    cl.touching.assign(1, 1);
    const DofMap dm = make_dof_map(p, rot);
    const Eigen::MatrixXd K = Eigen::MatrixXd(assemble_stiffness(p, law, cl, dm, prestress));
    const Eigen::VectorXd s = mass_diagonal(p, dm).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd Ks = s.asDiagonal() * K * s.asDiagonal();
    self_.push_back(Ks.topLeftCorner(dofs_, dofs_));
    cross_.push_back(Ks.topRightCorner(dofs_, dofs_));
    scale_ += cross_.back().norm();
  }
}

Eigen::MatrixXcd BlochCrystal::dynamical_matrix(const Vec3& q) const {
  Eigen::MatrixXcd D = Eigen::MatrixXcd::Zero(dofs_, dofs_);
  for (std::size_t c = 0; c < R_.size(); ++c) {
    const std::complex<double> ph = std::polar(1.0, q.dot(R_[c]));
    D += self_[c].cast<std::complex<double>>() + ph * cross_[c].cast<std::complex<double>>();
  }
  return D;
}

Eigen::VectorXd BlochCrystal::omega2(const Vec3& q) const {
  Eigen::MatrixXcd D = dynamical_matrix(q);
  D = 0.5 * (D + D.adjoint()).eval();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXcd> es(D, Eigen::EigenvaluesOnly);
  return es.eigenvalues();
}

Eigen::VectorXd BlochCrystal::frequencies(const Vec3& q) const {
  Eigen::VectorXd w2 = omega2(q);
  for (long i = 0; i < w2.size(); ++i) w2[i] = std::sqrt(std::max(w2[i], 0.0)) / (2.0 * std::numbers::pi);
  return w2;
}

Eigen::MatrixXcd BlochCrystal::dynamical_matrix_derivative(const Vec3& q, const Vec3& t) const {
  Eigen::MatrixXcd D = Eigen::MatrixXcd::Zero(dofs_, dofs_);
  for (std::size_t c = 0; c < R_.size(); ++c) {
    const std::complex<double> f = std::complex<double>(0.0, R_[c].dot(t)) * std::polar(1.0, q.dot(R_[c]));
    D += f * cross_[c].cast<std::complex<double>>();
  }
  return D;
}

namespace {

using Cd = std::complex<double>;
Eigen::MatrixXcd hermitian(const Eigen::MatrixXcd& A) { return 0.5 * (A + A.adjoint()); }

}  // namespace

BlochSolution BlochCrystal::solve(const Vec3& q, const Vec3& t) const {
  if (!(std::abs(t.norm() - 1.0) < 1e-12)) throw std::invalid_argument("BlochCrystal::solve: t must be a unit vector");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXcd> es(hermitian(dynamical_matrix(q)));
  const Eigen::VectorXd lam = es.eigenvalues();
  BlochSolution s;
  s.vectors = es.eigenvectors();
  s.omega = lam.cwiseMax(0.0).cwiseSqrt();
  s.group_velocity = Eigen::VectorXd::Zero(dofs_);
  const Eigen::MatrixXcd D1 = hermitian(dynamical_matrix_derivative(q, t));
  // Groups of equal w^2 (relative to the crystal's scale); a group at w^2 = 0
  // takes the long-wave limit, the others Hellmann-Feynman in the group.
  const double tol_zero = 1e-11 * scale_, tol_equal = 1e-10 * scale_;
  std::vector<int> zero, rest;
  for (int b = 0; b < dofs_; ++b) (std::abs(lam[b]) <= tol_zero ? zero : rest).push_back(b);
  for (std::size_t i = 0; i < rest.size();) {
    std::size_t j = i + 1;
    while (j < rest.size() && rest[j] == rest[j - 1] + 1 && lam[rest[j]] - lam[rest[j - 1]] <= tol_equal) ++j;
    const int b0 = rest[i], n = int(j - i);  // bands b0 .. b0 + n - 1
    const Eigen::MatrixXcd E = s.vectors.middleCols(b0, n);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXcd> g(hermitian(E.adjoint() * D1 * E));
    s.vectors.middleCols(b0, n) = E * g.eigenvectors();
    // (an unstable band, w^2 < 0, is shown at w = 0 with v = 0)
    for (int k = 0; k < n; ++k)
      s.group_velocity[b0 + k] = s.omega[b0 + k] > 0 ? g.eigenvalues()[k] / (2.0 * s.omega[b0 + k]) : 0.0;
    i = j;
  }
  if (!zero.empty()) {
    // Second-order degenerate perturbation: w^2(q + e t) = e^2 mu + O(e^3).
    Eigen::MatrixXcd D2 = Eigen::MatrixXcd::Zero(dofs_, dofs_);
    for (std::size_t c = 0; c < R_.size(); ++c)
      D2 += (-0.5 * std::pow(R_[c].dot(t), 2)) * std::polar(1.0, q.dot(R_[c])) * cross_[c].cast<Cd>();
    const int nz = int(zero.size()), b0 = zero.front();
    if (zero.back() - b0 + 1 != nz) throw std::logic_error("BlochCrystal::solve: w^2 < 0 below the zero modes");
    const Eigen::MatrixXcd P = s.vectors.middleCols(b0, nz);
    Eigen::MatrixXcd M = P.adjoint() * hermitian(D2) * P;
    for (int r : rest) {
      const Eigen::VectorXcd c = P.adjoint() * D1 * s.vectors.col(r);
      M -= c * c.adjoint() / lam[r];
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXcd> g(hermitian(M));
    s.vectors.middleCols(b0, nz) = P * g.eigenvectors();
    for (int k = 0; k < nz; ++k) s.group_velocity[b0 + k] = std::sqrt(std::max(g.eigenvalues()[k], 0.0));
  }
  return s;
}

std::array<Vec3, 3> BlochCrystal::primitive_vectors() const {
  return {Vec3(d_, 0, 0), Vec3(0, d_, 0), Vec3(0.5 * d_, 0.5 * d_, h_)};
}

std::array<Vec3, 3> BlochCrystal::reciprocal_vectors() const {
  const auto a = primitive_vectors();
  const double volume = a[0].dot(a[1].cross(a[2]));
  const double c = 2.0 * std::numbers::pi / volume;
  return {c * a[1].cross(a[2]), c * a[2].cross(a[0]), c * a[0].cross(a[1])};
}

namespace {

struct CornerDef {
  const char* label;
  double f1, f2, f3;
  const char* description;
};
// Fractional coordinates in b1, b2, b3 (docs/theory.md section 9: the FCC
// zone, z along the cube axis [001], x along a neighbour).
constexpr CornerDef kCorners[] = {
    {"G", 0, 0, 0, "zone centre Gamma"},
    {"Z", 0, 0, 0.5, "(0, 0, pi/h): centre of the square face on the stacking axis z (FCC X)"},
    {"X", 0.5, 0.5, 0.5, "(pi/d, pi/d, 0): centre of an in-plane square face, along the layer diagonal (FCC X)"},
    {"L", 0.5, 0, 0.5, "(pi/d, 0, pi/(2h)): centre of a hexagonal face"},
    {"K", 0.75, 0, 0.375, "(3 pi/(2d), 0, 0): in-plane along a neighbour x, middle of an edge of two hexagons"},
    {"W", 0.75, 0.25, 0.5, "(3 pi/(2d), pi/(2d), 0): in-plane corner of the zone"},
    {"U", 0.25, 0, 0.625, "(pi/(2d), 0, pi/h): middle of an edge of the Z square face (equivalent to K)"},
};

}  // namespace

const std::vector<std::string>& zone_corner_labels() {
  static const std::vector<std::string> labels = [] {
    std::vector<std::string> l;
    for (const CornerDef& c : kCorners) l.push_back(c.label);
    return l;
  }();
  return labels;
}

std::vector<ZoneCorner> BlochCrystal::zone_corners() const {
  const auto b = reciprocal_vectors();
  std::vector<ZoneCorner> out;
  for (const CornerDef& c : kCorners)
    out.push_back({c.label, Eigen::Vector3d(c.f1, c.f2, c.f3), c.f1 * b[0] + c.f2 * b[1] + c.f3 * b[2], c.description});
  return out;
}

std::optional<ZoneCorner> BlochCrystal::corner(std::string_view label) const {
  for (ZoneCorner& c : zone_corners())
    if (c.label == label) return c;
  return std::nullopt;
}

const char* name(BranchKind k) { return k == BranchKind::P ? "P" : k == BranchKind::S ? "S" : "R"; }

std::array<double, 3> branch_weights(const Eigen::VectorXcd& e) {
  const double n = e.squaredNorm();
  std::array<double, 3> w{std::norm(e[2]) / n, (std::norm(e[0]) + std::norm(e[1])) / n, 0.0};
  w[2] = std::max(0.0, 1.0 - w[0] - w[1]);
  return w;
}

BranchKind branch_kind(const Eigen::VectorXcd& e) {
  const auto w = branch_weights(e);
  return BranchKind(std::max_element(w.begin(), w.end()) - w.begin());
}

std::vector<double> path_distance(const std::vector<Vec3>& q) {
  std::vector<double> s(q.size(), 0.0);
  for (std::size_t i = 1; i < q.size(); ++i) s[i] = s[i - 1] + (q[i] - q[i - 1]).norm();
  return s;
}

std::vector<Vec3> path_directions(const std::vector<Vec3>& corners, int points_per_segment) {
  if (corners.size() < 2 || points_per_segment < 1) throw std::invalid_argument("path_directions: as q_path");
  std::vector<Vec3> t;
  for (std::size_t s = 0; s + 1 < corners.size(); ++s) {
    const Vec3 d = corners[s + 1] - corners[s];
    if (!(d.norm() > 0)) throw std::invalid_argument("path_directions: two equal consecutive corners");
    for (int i = 0; i < points_per_segment; ++i) t.push_back(d.normalized());
  }
  t.push_back(t.back());
  return t;
}

Eigen::MatrixXd bloch_branches(const BlochCrystal& crystal, const std::vector<Vec3>& q) {
  Eigen::MatrixXd f(q.size(), crystal.dofs());
  for (std::size_t i = 0; i < q.size(); ++i) f.row(i) = crystal.frequencies(q[i]).transpose();
  return f;
}

std::vector<Vec3> q_path(const std::vector<Vec3>& corners, int points_per_segment) {
  if (corners.size() < 2) throw std::invalid_argument("q_path: need at least 2 corners");
  if (points_per_segment < 1) throw std::invalid_argument("q_path: points_per_segment must be >= 1");
  std::vector<Vec3> out;
  for (std::size_t s = 0; s + 1 < corners.size(); ++s)
    for (int i = 0; i < points_per_segment; ++i)
      out.push_back(corners[s] + (corners[s + 1] - corners[s]) * (double(i) / points_per_segment));
  out.push_back(corners.back());
  return out;
}

double ChainClosedForm::omega(double q) const { return omega0 * std::abs(std::sin(0.5 * q * h)); }

double ChainClosedForm::omega_fixed_chain(int n, int nz) const {
  return omega0 * std::sin(n * std::numbers::pi / (2.0 * (nz + 1)));
}

ChainClosedForm p_wave_closed_form(const FccSpec& spec, const ContactLaw& law, bool prestress) {
  check_spec(spec);
  const double d = 2.0 * spec.radius - spec.overlap;
  const NormalResponse nr = law.normal_response(spec.overlap);
  const double g = prestress ? nr.force / d : 0.0;
  const double kt = law.tangential ? law.k_t : 0.0;
  return chain(spec, law, 2.0 * (nr.stiffness + kt - g));
}

ChainClosedForm s_wave_closed_form(const FccSpec& spec, const ContactLaw& law, bool prestress) {
  check_spec(spec);
  const double d = 2.0 * spec.radius - spec.overlap;
  const NormalResponse nr = law.normal_response(spec.overlap);
  const double g = prestress ? nr.force / d : 0.0;
  const double kt = law.tangential ? law.k_t : 0.0;
  return chain(spec, law, nr.stiffness + 3.0 * (kt - g));
}

}  // namespace grainwave
