// Bloch dynamical matrix of the monodisperse crystal against the closed
// forms of docs/theory.md section 9 and against the modes of finite packings.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "support/fixtures.hpp"
#include "grainwave/modes/bloch.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/statics/structure.hpp"

using namespace grainwave;

namespace {
double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }
using test::frictional;
using test::hertz;
/// Is there an eigenvalue of w2 within tol (relative) of x?
bool has(const Eigen::VectorXd& w2, double x, double tol) {
  for (long i = 0; i < w2.size(); ++i)
    if (rel(w2[i], x) < tol) return true;
  return false;
}
}  // namespace

TEST_CASE("Bloch matrix is Hermitian and has three acoustic zero modes at q = 0", "[unit][bloch]") {
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> U(-3000.0, 3000.0);
  for (ContactLaw law : {ContactLaw{}, frictional(), hertz()}) {
    const BlochCrystal c(FccSpec{}, law);
    for (int t = 0; t < 10; ++t) {
      const Vec3 q(U(gen), U(gen), U(gen));
      const Eigen::MatrixXcd D = c.dynamical_matrix(q);
      CHECK((D - D.adjoint()).norm() <= 1e-13 * D.norm());
    }
    const Eigen::VectorXd w2 = c.omega2(Vec3::Zero());
    const double scale = w2.cwiseAbs().maxCoeff() + c.omega2(Vec3(0, 0, 1000)).maxCoeff();
    CHECK(w2.head(3).cwiseAbs().maxCoeff() < 1e-12 * scale);
  }
}

TEST_CASE("Bloch branches along z equal the chain closed forms", "[physics][bloch]") {
  const FccSpec spec;
  const double h = (2 * spec.radius - spec.overlap) / std::sqrt(2.0);
  for (bool prestress : {true, false}) {
    SECTION(prestress ? "with prestress" : "without prestress") {
      // frictionless: S twice (x, y) and P
      const BlochCrystal c(spec, ContactLaw{}, prestress);
      const ChainClosedForm P = p_wave_closed_form(spec, ContactLaw{}, prestress);
      const ChainClosedForm S = s_wave_closed_form(spec, ContactLaw{}, prestress);
      for (double x : {0.05, 0.3, 0.77, 1.0}) {
        const double q = x * std::numbers::pi / h;
        const Eigen::VectorXd w2 = c.omega2(Vec3(0, 0, q));
        CHECK(rel(w2[0], std::pow(S.omega(q), 2)) < 1e-9);
        CHECK(rel(w2[1], std::pow(S.omega(q), 2)) < 1e-9);
        CHECK(rel(w2[2], std::pow(P.omega(q), 2)) < 1e-9);
        if (!prestress) CHECK(rel(std::sqrt(w2[2] / w2[0]), std::sqrt(2.0)) < 1e-9);  // V_P / V_S
      }
      // Hertz P, and P with tangential springs (6 DOF: one of the branches)
      const BlochCrystal ch(spec, hertz(), prestress);
      const ChainClosedForm Ph = p_wave_closed_form(spec, hertz(), prestress);
      const BlochCrystal cf(spec, frictional(), prestress);
      const ChainClosedForm Pf = p_wave_closed_form(spec, frictional(), prestress);
      REQUIRE(cf.dofs() == 6);
      for (double x : {0.1, 0.5, 1.0}) {
        const double q = x * std::numbers::pi / h;
        CHECK(rel(ch.omega2(Vec3(0, 0, q))[2], std::pow(Ph.omega(q), 2)) < 1e-9);
        CHECK(has(cf.omega2(Vec3(0, 0, q)), std::pow(Pf.omega(q), 2), 1e-9));
      }
    }
  }
}

TEST_CASE("closed-form numbers of the crystal (docs/theory.md section 9)", "[physics][bloch]") {
  const FccSpec spec;
  const ChainClosedForm P0 = p_wave_closed_form(spec, ContactLaw{}, false), S0 = s_wave_closed_form(spec, ContactLaw{}, false);
  CHECK(P0.f0 == Approx(49.18e3).epsilon(2e-4));
  CHECK(S0.f0 == Approx(34.78e3).epsilon(2e-4));
  CHECK(P0.speed == Approx(218.4).epsilon(5e-4));
  CHECK(S0.speed == Approx(154.4).epsilon(5e-4));
  CHECK(p_wave_closed_form(spec, frictional(), false).f0 == Approx(53.9e3).epsilon(1e-3));
  CHECK(p_wave_closed_form(spec, hertz(), false).f0 == Approx(40.4e3).epsilon(1e-3));
  // the prestress lowers f0 by 2.5e-4 (P) and 7.5e-4 (S)
  CHECK(1.0 - p_wave_closed_form(spec, ContactLaw{}).f0 / P0.f0 == Approx(2.5e-4).epsilon(2e-2));
  CHECK(1.0 - s_wave_closed_form(spec, ContactLaw{}).f0 / S0.f0 == Approx(7.5e-4).epsilon(2e-2));
}

TEST_CASE("modes of the finite crystal lie on the Bloch branches at q_n = n pi / ((nz+1) h)", "[physics][bloch]") {
  const int nz = 12;
  for (ContactLaw law : {ContactLaw{}, frictional()}) {
    FccSpec spec;
    spec.nx = spec.ny = 4;
    spec.nz = nz;
    Packing p = make_fcc(spec);
    ContactList cl(0.05e-3);
    cl.build(p);
    const Structure st = analyse_structure(p, law, cl);
    const DofMap dofs = make_dof_map(p, law.tangential, st.rattler);
    const SparseMatrix K = assemble_stiffness(p, law, cl, dofs);
    ModeRequest rq;
    rq.solver = ModeSolver::dense;
    const Modes md = solve_modes(K, mass_diagonal(p, dofs), rq);
    const BlochCrystal c(spec, law);
    for (int n = 1; n <= nz; ++n) {
      const double q = n * std::numbers::pi / ((nz + 1) * p.layer_spacing);
      const Eigen::VectorXd w2 = c.omega2(Vec3(0, 0, q));
      // Without tangential springs every branch along z (S_x, S_y, P) is a
      // mode of the fixed-wall packing (the walls are nodes of sin(q z)).
      // With them only P is: u_x couples with th_y, whose standing wave has
      // no node at the walls, where rotations are held too.
      if (!law.tangential) {
        for (long b = 0; b < w2.size(); ++b) {
          INFO("frictionless, n = " << n << ", branch " << b);
          CHECK(has(md.omega2, w2[b], 1e-9));
        }
      } else {
        const double wp = std::pow(p_wave_closed_form(spec, law).omega(q), 2);
        REQUIRE(has(w2, wp, 1e-9));
        INFO("tangential, n = " << n << ", P branch");
        CHECK(has(md.omega2, wp, 1e-9));
      }
    }
  }
}

TEST_CASE("q path and branch table", "[unit][bloch]") {
  const BlochCrystal c(FccSpec{}, ContactLaw{});
  const double qz = std::numbers::pi / c.layer_spacing();
  const auto path = q_path({Vec3::Zero(), Vec3(0, 0, qz), Vec3(qz, 0, qz)}, 10);
  REQUIRE(path.size() == 21);
  const Eigen::MatrixXd f = bloch_branches(c, path);
  CHECK(f.rows() == 21);
  CHECK(f.cols() == 3);
  CHECK(f(10, 2) == Approx(p_wave_closed_form(FccSpec{}, ContactLaw{}).f0).epsilon(1e-12));
  CHECK_THROWS_AS(q_path({Vec3::Zero()}, 3), std::invalid_argument);
}

TEST_CASE("group velocity along Gamma-Z equals dw/dq = (w0 h/2) cos(q h/2) at every q", "[physics][bloch]") {
  const FccSpec spec;
  for (ContactLaw law : {ContactLaw{}, hertz(), frictional()}) {
    const BlochCrystal c(spec, law);
    const ChainClosedForm P = p_wave_closed_form(spec, law), S = s_wave_closed_form(spec, law);
    const double h = c.layer_spacing(), qz = std::numbers::pi / h;
    const Vec3 t(0, 0, 1);
    for (int i = 0; i <= 100; ++i) {
      const double q = qz * i / 100.0;
      const BlochSolution s = c.solve(Vec3(0, 0, q), t);
      INFO("law " << int(law.normal) << " tangential " << law.tangential << ", q h / pi = " << i / 100.0);
      // P: the band of the largest u_z weight; its frequency and slope
      long p = 0;
      for (long b = 0; b < s.omega.size(); ++b)
        if (branch_weights(s.vectors.col(b))[0] > branch_weights(s.vectors.col(p))[0]) p = b;
      CHECK(branch_weights(s.vectors.col(p))[0] > 1 - 1e-12);
      CHECK(std::abs(s.omega[p] - P.omega(q)) <= 1e-9 * P.omega0);
      CHECK(std::abs(s.group_velocity[p] - P.speed * std::cos(0.5 * q * h)) <= 1e-9 * P.speed);
      if (!law.tangential) {  // S twice, the lowest bands
        for (long b : {0L, 1L}) {
          CHECK(std::abs(s.omega[b] - S.omega(q)) <= 1e-9 * S.omega0);
          CHECK(std::abs(s.group_velocity[b] - S.speed * std::cos(0.5 * q * h)) <= 1e-9 * S.speed);
          CHECK(branch_kind(s.vectors.col(b)) == BranchKind::S);
        }
        CHECK(p == 2);
      }
    }
  }
}

TEST_CASE("group velocity equals a finite difference of the branches off the symmetry lines", "[physics][bloch]") {
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (ContactLaw law : {ContactLaw{}, hertz(), frictional()}) {
    const BlochCrystal c(FccSpec{}, law);
    const double qs = std::numbers::pi / c.layer_spacing();
    int checked = 0;
    for (int trial = 0; trial < 20; ++trial) {
      const Vec3 q(qs * U(gen), qs * U(gen), qs * U(gen));
      const Vec3 t = Vec3(U(gen), U(gen), U(gen)).normalized();
      const BlochSolution s = c.solve(q, t);
      const double e = 1e-4 * qs;  // central difference, error ~ e^2 w''' / 6
      const Eigen::VectorXd wp = c.omega2(q + e * t).cwiseSqrt(), wm = c.omega2(q - e * t).cwiseSqrt();
      for (long b = 0; b < s.omega.size(); ++b) {
        // bands closer than the step would swap order inside the difference
        const double gap = std::min(b > 0 ? s.omega[b] - s.omega[b - 1] : 1e300,
                                    b + 1 < s.omega.size() ? s.omega[b + 1] - s.omega[b] : 1e300);
        if (gap < 1e-2 * s.omega.maxCoeff()) continue;
        const double fd = (wp[b] - wm[b]) / (2 * e);
        INFO("trial " << trial << " band " << b << ": HF " << s.group_velocity[b] << " m/s, FD " << fd << " m/s");
        CHECK(std::abs(s.group_velocity[b] - fd) <= 1e-6 * 250.0);
        ++checked;
      }
    }
    CHECK(checked > 40);
  }
}

TEST_CASE("group velocity of degenerate bands: the derivative of the ascending bands along +t", "[physics][bloch]") {
  // On the in-plane diagonal Gamma-X the crystal has a mirror that keeps the
  // S band polarised in-plane across the path; at Gamma the three acoustic
  // bands are degenerate (w = 0): one-sided differences of the ascending
  // bands give their slopes.
  for (ContactLaw law : {ContactLaw{}, frictional()}) {
    const BlochCrystal c(FccSpec{}, law);
    for (const char* label : {"Z", "X", "K", "L"}) {
      const Vec3 t = c.corner(label)->q.normalized();
      const BlochSolution s = c.solve(Vec3::Zero(), t);
      const double e = 1e-5 * std::numbers::pi / c.layer_spacing();
      const Eigen::VectorXd w = c.omega2(e * t).cwiseSqrt();
      for (long b = 0; b < 3; ++b) {
        INFO(label << " band " << b);
        CHECK(s.omega[b] == 0.0);
        CHECK(std::abs(s.group_velocity[b] - w[b] / e) <= 1e-6 * s.group_velocity[2]);
      }
    }
    // along z with tangential springs: the S pair is degenerate at every q
    const Vec3 t(0, 0, 1);
    const BlochSolution s = c.solve(Vec3(0, 0, 3000.0), t);
    const Eigen::VectorXd wp = c.omega2(Vec3(0, 0, 3000.0 + 1e-2)).cwiseSqrt();
    const Eigen::VectorXd wm = c.omega2(Vec3(0, 0, 3000.0 - 1e-2)).cwiseSqrt();
    for (long b = 0; b < s.omega.size(); ++b) CHECK(std::abs(s.group_velocity[b] - (wp[b] - wm[b]) / 2e-2) <= 1e-5);
  }
}

TEST_CASE("Brillouin zone: reciprocal lattice, corners on the zone boundary", "[unit][bloch]") {
  const BlochCrystal c(FccSpec{}, ContactLaw{});
  const auto a = c.primitive_vectors();
  const auto b = c.reciprocal_vectors();
  const double d = c.spacing(), h = c.layer_spacing(), pi = std::numbers::pi;
  for (int i = 0; i < 3; ++i) {
    // every primitive vector is a neighbour
    bool found = false;
    for (const Vec3& R : c.neighbours()) found = found || (R - a[i]).norm() < 1e-15;
    CHECK(found);
    for (int j = 0; j < 3; ++j) CHECK(std::abs(a[i].dot(b[j]) - (i == j ? 2 * pi : 0.0)) < 1e-12);
  }
  // the reciprocal lattice vectors G nearest to 0 (BCC: 8 at |G| = sqrt(3) x 2pi/A, 6 at 2 x 2pi/A)
  std::vector<Vec3> G;
  for (int i = -2; i <= 2; ++i)
    for (int j = -2; j <= 2; ++j)
      for (int k = -2; k <= 2; ++k)
        if (i || j || k) G.push_back(i * b[0] + j * b[1] + k * b[2]);
  auto boundary_distance = [&](const Vec3& q) {  // min over G of (|G|^2/2 - q.G) / |G|: 0 on the boundary, > 0 inside
    double m = 1e300;
    for (const Vec3& g : G) m = std::min(m, (0.5 * g.squaredNorm() - q.dot(g)) / g.norm());
    return m;
  };
  const auto corners = c.zone_corners();
  REQUIRE(corners.size() == zone_corner_labels().size());
  for (const ZoneCorner& k : corners) {
    INFO(k.label);
    if (k.label == "G") CHECK(k.q.norm() == 0.0);
    else CHECK(std::abs(boundary_distance(k.q)) < 1e-9 * pi / h);
  }
  CHECK((c.corner("Z")->q - Vec3(0, 0, pi / h)).norm() < 1e-9);
  CHECK((c.corner("X")->q - Vec3(pi / d, pi / d, 0)).norm() < 1e-9);
  CHECK((c.corner("K")->q - Vec3(1.5 * pi / d, 0, 0)).norm() < 1e-9);
  CHECK((c.corner("L")->q - Vec3(pi / d, 0, 0.5 * pi / h)).norm() < 1e-9);
  CHECK(boundary_distance(0.99 * c.corner("W")->q) > 0);
  CHECK(boundary_distance(1.01 * c.corner("W")->q) < 0);
  CHECK_FALSE(c.corner("Q").has_value());
  // Z and X are equivalent points of the cubic crystal: the same bands
  const Eigen::VectorXd fz = c.frequencies(c.corner("Z")->q), fx = c.frequencies(c.corner("X")->q);
  CHECK((fz - fx).norm() < 1e-9 * fz.norm());
  // the path's distance and directions
  const std::vector<Vec3> path = q_path({Vec3::Zero(), c.corner("Z")->q, c.corner("U")->q}, 4);
  const auto dist = path_distance(path);
  CHECK(dist.back() == Approx(pi / h + 0.5 * pi / d).epsilon(1e-12));
  const auto dirs = path_directions({Vec3::Zero(), c.corner("Z")->q, c.corner("U")->q}, 4);
  CHECK(dirs.size() == path.size());
  CHECK((dirs[3] - Vec3(0, 0, 1)).norm() < 1e-15);
  CHECK((dirs[4] - Vec3(1, 0, 0)).norm() < 1e-15);
  CHECK((dirs.back() - Vec3(1, 0, 0)).norm() < 1e-15);
}
