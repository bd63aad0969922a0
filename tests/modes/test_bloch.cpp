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
