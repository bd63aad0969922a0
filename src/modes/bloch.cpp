#include "grainwave/modes/bloch.hpp"

#include <Eigen/Dense>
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
