// Tests of the modes route: stiffness against finite differences of the
// forces, solver agreement, closed forms of the fixed-wall chain, rattlers.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "support/fixtures.hpp"
#include "grainwave/modes/bloch.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/statics/structure.hpp"

using namespace grainwave;

namespace {

struct Sys {
  Packing p;
  ContactLaw law;
  ContactList cl{0.05e-3};
  Structure st;
  DofMap dofs;
  SparseMatrix K;
  Eigen::VectorXd m;
};

Sys make(int nxy, int nz, ContactLaw law, bool exclude_rattlers = true, double da = 0.0) {
  Sys s;
  FccSpec spec;
  spec.nx = spec.ny = nxy;
  spec.nz = nz;
  s.p = make_fcc(spec);
  if (da > 0) randomise_radii(s.p, da, 11);
  s.law = law;
  s.cl.build(s.p);
  s.st = analyse_structure(s.p, s.law, s.cl);
  s.dofs = make_dof_map(s.p, law.tangential, exclude_rattlers ? s.st.rattler : std::vector<std::uint8_t>{});
  s.K = assemble_stiffness(s.p, s.law, s.cl, s.dofs);
  s.m = mass_diagonal(s.p, s.dofs);
  return s;
}

/// Generalised force vector (forces, then torques for 6 DOF) in DOF order.
Eigen::VectorXd forces_at(const Sys& s, const Eigen::VectorXd& x, double dt) {
  Packing p = s.p;
  ContactList cl = s.cl;
  for (auto& xi : cl.xi) xi.setZero();
  std::vector<Vec3> v(p.size(), Vec3::Zero()), w(p.size(), Vec3::Zero());
  const int q = s.dofs.dofs_per_particle;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const int d = s.dofs.first_dof[i];
    if (d < 0) continue;
    const Vec3 u = x.segment<3>(d);
    p.u[i] += u;
    v[i] = u / dt;
    if (q == 6) w[i] = x.segment<3>(d + 3) / dt;
  }
  SpringRates rates{v, w, dt};
  ForceField f;
  compute_forces(p, s.law, cl, f, &rates);
  Eigen::VectorXd g(s.dofs.size());
  for (std::size_t r = 0; r < s.dofs.size(); ++r) {
    const int i = s.dofs.particle[r], c = s.dofs.component[r];
    g[r] = c < 3 ? f.force[i][c] : f.torque[i][c - 3];
  }
  return g;
}

void check_fd(const Sys& s, bool rotations_only, bool translations_only) {
  std::mt19937_64 gen(5);
  std::normal_distribution<double> N;
  Eigen::VectorXd x(s.dofs.size());
  const double a0 = 1e-3;
  for (std::size_t r = 0; r < s.dofs.size(); ++r) {
    const bool rot = s.dofs.component[r] >= 3;
    x[r] = rot ? (translations_only ? 0.0 : N(gen) * 1e-10 / a0) : (rotations_only ? 0.0 : N(gen) * 1e-10);
  }
  const double dt = 3.7e-4;  // arbitrary: the springs see v dt = u
  const Eigen::VectorXd fp = forces_at(s, x, dt), fm = forces_at(s, -x, dt);
  const Eigen::VectorXd fd = -(fp - fm) / 2.0;
  const Eigen::VectorXd Kx = s.K * x;
  INFO("|Kx| = " << Kx.norm() << ", |FD| = " << fd.norm() << ", |diff| = " << (Kx - fd).norm());
  CHECK((Kx - fd).norm() <= 1e-6 * Kx.norm());
}

using test::frictional;
using test::hertz;

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

}  // namespace

TEST_CASE("K is symmetric", "[unit][modes]") {
  for (ContactLaw law : {ContactLaw{}, frictional(), hertz()}) {
    Sys s = make(4, 6, law, true, 2e-6);
    const SparseMatrix Kt = s.K.transpose();
    CHECK((s.K - Kt).norm() <= 1e-14 * s.K.norm());
  }
}

TEST_CASE("K u equals the finite-difference change of the forces", "[physics][modes]") {
  SECTION("frictionless, linear, polydisperse (prestress varies)") { check_fd(make(4, 6, ContactLaw{}, false, 2e-6), false, false); }
  SECTION("Hertz, polydisperse") { check_fd(make(4, 6, hertz(), false, 2e-6), false, false); }
  SECTION("tangential springs sticking: translations and rotations") {
    Sys s = make(4, 6, frictional(), false, 2e-6);
    REQUIRE(s.dofs.dofs_per_particle == 6);
    check_fd(s, false, false);
    check_fd(s, true, false);
    check_fd(s, false, true);
  }
}

TEST_CASE("all solvers agree on shared modes", "[physics][modes]") {
  for (ContactLaw law : {ContactLaw{}, frictional()}) {
    Sys s = make(4, law.tangential ? 10 : 20, law, true, 1e-6);
    ModeRequest full;
    full.solver = ModeSolver::dense;
    const Modes ref = solve_modes(s.K, s.m, full);
    REQUIRE(ref.ok());
    CHECK(ref.max_residual() < 1e-9);
    // M-orthonormal
    const Eigen::MatrixXd G = ref.vectors.transpose() * s.m.asDiagonal() * ref.vectors;
    CHECK((G - Eigen::MatrixXd::Identity(G.rows(), G.cols())).cwiseAbs().maxCoeff() < 1e-10);
    full.solver = ModeSolver::banded;
    const Modes band = solve_modes(s.K, s.m, full);
    CHECK(band.max_residual() < 1e-9);
    full.vectors = false;
    const Modes bandv = solve_modes(s.K, s.m, full);
    for (long i = 0; i < ref.omega2.size(); ++i) {
      CHECK(rel(band.omega2[i], ref.omega2[i]) < 1e-8);
      CHECK(rel(bandv.omega2[i], ref.omega2[i]) < 1e-8);
    }
    for (bool lowest : {false, true}) {
      for (ModeSolver sv : {ModeSolver::spectra, ModeSolver::arpack, ModeSolver::block}) {
        for (ShiftFactor f : {ShiftFactor::layers, ShiftFactor::cholmod}) {
          if (sv != ModeSolver::block && f == ShiftFactor::layers) continue;
          ModeRequest rq;
          rq.solver = sv;
          rq.factor = f;
          rq.nev = 30;
          rq.lowest = lowest;
          rq.target_hz = 20e3;
          rq.dof_block = dof_layers(s.p, s.dofs);
          const Modes w = solve_modes(s.K, s.m, rq);
          INFO(w.solver << (lowest ? " lowest" : " near 20 kHz") << ": " << w.message);
          REQUIRE(w.ok());
          CHECK(w.max_residual() < 1e-9);
          // the dense eigenvalues nearest sigma
          std::vector<double> d(ref.omega2.data(), ref.omega2.data() + ref.omega2.size());
          std::sort(d.begin(), d.end(), [&](double a, double b) { return std::abs(a - w.sigma) < std::abs(b - w.sigma); });
          d.resize(rq.nev);
          std::sort(d.begin(), d.end());
          REQUIRE(w.omega2.size() == rq.nev);
          for (int i = 0; i < rq.nev; ++i) CHECK(rel(w.omega2[i], d[i]) < 1e-8);
        }
      }
    }
  }
}

TEST_CASE("fixed-wall chain: P and S modes of the crystal are w0 sin(n pi / (2 (nz+1)))", "[physics][modes]") {
  const int nz = 20;
  struct Case { ContactLaw law; bool s_wave; const char* name; };
  for (const Case& c : {Case{ContactLaw{}, true, "linear"}, Case{hertz(), false, "hertz"}, Case{frictional(), false, "k_t = 0.2 k"}}) {
    Sys s = make(4, nz, c.law);
    ModeRequest rq;
    rq.solver = ModeSolver::dense;
    const Modes md = solve_modes(s.K, s.m, rq);
    FccSpec spec;
    for (Polarisation pol : {Polarisation::P, Polarisation::S}) {
      if (pol == Polarisation::S && !c.s_wave) continue;
      const ChainClosedForm cf = pol == Polarisation::P ? p_wave_closed_form(spec, c.law) : s_wave_closed_form(spec, c.law);
      const Eigen::MatrixXd w = plane_wave_weights(s.p, s.dofs, s.m, md.vectors, pol);
      for (int n = 1; n <= nz; ++n) {
        const double wn = cf.omega_fixed_chain(n, nz);
        double best = 1e300, weight = 0.0;
        for (long j = 0; j < md.omega2.size(); ++j) {
          const double om = std::sqrt(std::max(md.omega2[j], 0.0));
          best = std::min(best, rel(om, wn));
          if (rel(om, wn) < 1e-9) weight += w(n - 1, j);
        }
        INFO(c.name << (pol == Polarisation::P ? " P" : " S") << " n = " << n);
        CHECK(best < 1e-9);
        CHECK(weight > 1.0 - 1e-9);  // the mode(s) at w_n carry all of plane wave n
      }
    }
  }
}

TEST_CASE("4x4x200 crystal: lowest modes are the S and P chain modes", "[physics][modes]") {
  const int nz = 200;
  Sys s = make(4, nz, ContactLaw{});
  ModeRequest rq;
  rq.solver = ModeSolver::block;
  rq.lowest = true;
  rq.nev = 12;
  rq.dof_block = dof_layers(s.p, s.dofs);
  const Modes md = solve_modes(s.K, s.m, rq);
  REQUIRE(md.ok());
  CHECK(md.max_residual() < 1e-9);
  FccSpec spec;
  const ChainClosedForm P = p_wave_closed_form(spec, s.law), S = s_wave_closed_form(spec, s.law);
  std::vector<double> expect;
  for (int n = 1; n <= 12; ++n) {
    expect.push_back(P.omega_fixed_chain(n, nz));
    expect.push_back(S.omega_fixed_chain(n, nz));  // u_x
    expect.push_back(S.omega_fixed_chain(n, nz));  // u_y
  }
  std::sort(expect.begin(), expect.end());
  for (int i = 0; i < rq.nev; ++i) CHECK(rel(std::sqrt(md.omega2[i]), expect[i]) < 1e-9);
  // V_P / V_S from the modes: without the prestress term exactly sqrt(2)
  const SparseMatrix K0 = assemble_stiffness(s.p, s.law, s.cl, s.dofs, false);
  const Modes m0 = solve_modes(K0, s.m, rq);
  REQUIRE(m0.ok());
  // lowest three: S_1 (x, y) then P_1
  CHECK(rel(std::sqrt(m0.omega2[2] / m0.omega2[0]), std::sqrt(2.0)) < 1e-9);
  CHECK(rel(std::sqrt(md.omega2[2] / md.omega2[0]), P.speed / S.speed) < 1e-9);
  const ChainClosedForm P0 = p_wave_closed_form(spec, s.law, false), S0 = s_wave_closed_form(spec, s.law, false);
  CHECK(rel(P0.speed / S0.speed, std::sqrt(2.0)) < 1e-12);
}

TEST_CASE("a rattler has exactly its zero modes, none once excluded", "[physics][modes]") {
  FccSpec spec;
  spec.nx = spec.ny = 4;
  spec.nz = 8;
  Packing p = make_fcc(spec);
  // shrink one mobile particle of layer 4 so that it loses all its contacts
  std::size_t victim = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.layer[i] == 4) { victim = i; break; }
  p.radius[victim] -= 3e-6;
  p.update_masses();
  ContactLaw law;
  ContactList cl(0.05e-3);
  cl.build(p);
  const Structure st = analyse_structure(p, law, cl);
  REQUIRE(st.rattlers == 1);
  REQUIRE(st.rattler[victim] == 1);
  const DofMap with = make_dof_map(p, false), without = make_dof_map(p, false, st.rattler);
  const SparseMatrix K1 = assemble_stiffness(p, law, cl, with), K2 = assemble_stiffness(p, law, cl, without);
  ModeRequest rq;
  rq.solver = ModeSolver::dense;
  const Modes a = solve_modes(K1, mass_diagonal(p, with), rq), b = solve_modes(K2, mass_diagonal(p, without), rq);
  auto zeros = [](const Modes& m) {
    int z = 0;
    for (long i = 0; i < m.frequency.size(); ++i) z += std::abs(m.frequency[i]) < 1.0;  // below 1 Hz
    return z;
  };
  CHECK(zeros(a) == 3);
  CHECK(zeros(b) == 0);
  CHECK(b.frequency[0] > 100.0);
  // the rest of the spectrum is unchanged
  for (long i = 0; i < b.omega2.size(); ++i) CHECK(rel(a.omega2[i + 3], b.omega2[i]) < 1e-9);
  // shift-invert just below zero finds the three zero modes first
  ModeRequest lo;
  lo.solver = ModeSolver::block;
  lo.factor = ShiftFactor::cholmod;
  lo.lowest = true;
  lo.nev = 5;
  const Modes c = solve_modes(K1, mass_diagonal(p, with), lo);
  REQUIRE(c.ok());
  CHECK(zeros(c) == 3);
  CHECK(rel(c.omega2[3], b.omega2[0]) < 1e-8);
}

TEST_CASE("invalid requests and failures explain themselves", "[unit][modes]") {
  Sys s = make(4, 6, ContactLaw{});
  ModeRequest rq;
  rq.nev = 0;
  CHECK_THROWS_AS(solve_modes(s.K, s.m, rq), std::invalid_argument);
  rq.nev = int(s.m.size());
  CHECK_THROWS_WITH(solve_modes(s.K, s.m, rq), Catch::Contains("nev < ndof"));
  rq.nev = 10;
  rq.solver = ModeSolver::spectra;
  rq.ncv = 5;
  CHECK_THROWS_WITH(solve_modes(s.K, s.m, rq), Catch::Contains("ncv"));
  rq.ncv = 0;
  rq.target_hz = -1;
  CHECK_THROWS_AS(solve_modes(s.K, s.m, rq), std::invalid_argument);
  CHECK_THROWS_AS(solve_modes(s.K, Eigen::VectorXd::Ones(3), rq), std::invalid_argument);
  // memory refusal names the alternative
  ModeRequest full;
  full.solver = ModeSolver::dense;
  full.memory_limit_bytes = 1000;
  CHECK_THROWS_WITH(solve_modes(s.K, s.m, full), Catch::Contains("window"));
  CHECK(full_spectrum_bytes(9600, 100, ModeSolver::dense, true) >= 3ull * 9600 * 9600 * 8);
  // non-convergence is a status naming the window and the knobs
  ModeRequest nc;
  nc.solver = ModeSolver::spectra;
  nc.nev = 20;
  nc.ncv = 22;
  nc.max_iterations = 1;
  nc.target_hz = 20e3;
  nc.tolerance = 1e-14;
  const Modes m = solve_modes(s.K, s.m, nc);
  CHECK(m.status == ModeStatus::not_converged);
  CHECK_THAT(m.message, Catch::Contains("20000 Hz") && Catch::Contains("ncv") && Catch::Contains("max_iterations"));
  CHECK_THROWS_AS(m.throw_if_failed(), std::runtime_error);
  nc.solver = ModeSolver::block;
  nc.ncv = 0;
  const Modes mb = solve_modes(s.K, s.m, nc);
  CHECK(mb.status == ModeStatus::not_converged);
  nc.solver = ModeSolver::arpack;
  nc.ncv = 22;
  const Modes ma = solve_modes(s.K, s.m, nc);
  CHECK(ma.status == ModeStatus::not_converged);
}

TEST_CASE("progress callbacks: nondecreasing, at most ~50 calls, ending at 1", "[unit][modes]") {
  Sys s = make(4, 10, ContactLaw{});
  auto check = [](const std::vector<double>& f) {
    REQUIRE(!f.empty());
    CHECK(f.size() <= 52);
    CHECK(f.back() == 1.0);
    for (std::size_t i = 1; i < f.size(); ++i) CHECK(f[i] >= f[i - 1]);
    for (double x : f) CHECK((x >= 0.0 && x <= 1.0));
  };
  for (ModeSolver sv : {ModeSolver::dense, ModeSolver::banded, ModeSolver::spectra, ModeSolver::arpack, ModeSolver::block}) {
    std::vector<double> f;
    ModeRequest rq;
    rq.solver = sv;
    rq.nev = 30;
    rq.target_hz = 20e3;
    rq.dof_block = dof_layers(s.p, s.dofs);
    rq.progress = [&](double x) { f.push_back(x); };
    INFO(to_string(sv));
    REQUIRE(solve_modes(s.K, s.m, rq).ok());
    check(f);
  }
  std::vector<double> f;
  KpmOptions ko;
  ko.moments = 512;
  ko.random_vectors = 2;
  ko.progress = [&](double x) { f.push_back(x); };
  kpm_moments(s.p, s.dofs, s.K, s.m, ko);
  check(f);
  CHECK(f.size() >= 10);
}

TEST_CASE("auto: the rule of the full-spectrum solver", "[unit][modes][solvers]") {
  const std::size_t n = 4800, kd = 95;
  const double gb = 1e9;
  // With vectors: dense, divide and conquer (3 n^2 doubles) when it fits ...
  FullSpectrumPlan p = plan_full_spectrum(n, kd, true, 100 * gb);
  CHECK(p.solver == ModeSolver::dense);
  CHECK(p.method == DenseMethod::divide_conquer);
  CHECK(p.bytes == double(full_spectrum_bytes(n, kd, ModeSolver::dense, true, DenseMethod::divide_conquer)));
  CHECK(p.bytes >= 3.0 * n * n * 8);
  CHECK(p.fits);
  // ... MRRR (2 n^2) when only that fits, and no fit below it.
  const double dc = p.bytes;
  const double mrrr = double(full_spectrum_bytes(n, kd, ModeSolver::dense, true, DenseMethod::mrrr));
  CHECK(mrrr < 2.01 * n * n * 8);
  CHECK(mrrr >= 2.0 * n * n * 8);
  p = plan_full_spectrum(n, kd, true, 0.5 * (dc + mrrr));
  CHECK(p.method == DenseMethod::mrrr);
  CHECK(p.fits);
  p = plan_full_spectrum(n, kd, true, 0.9 * mrrr);
  CHECK(p.solver == ModeSolver::dense);
  CHECK_FALSE(p.fits);
  // No limit: the fastest.
  CHECK(plan_full_spectrum(n, kd, true, 0.0).method == DenseMethod::divide_conquer);
  // Values only: banded while its ~n^2 kd model is cheaper than the dense ~n^3 one.
  CHECK(plan_full_spectrum(n, kd, false, 0.0).solver == ModeSolver::banded);
  CHECK(plan_full_spectrum(1200, 1100, false, 0.0).solver == ModeSolver::dense);
  CHECK(plan_full_spectrum(1200, 1100, false, 1e6).solver == ModeSolver::banded);  // dense does not fit
  // The cost model: positive, cubic in n for the dense solver, the stages summing to the total.
  const double t1 = full_spectrum_seconds(2400, kd, ModeSolver::dense, true, DenseMethod::divide_conquer);
  const double t2 = full_spectrum_seconds(4800, kd, ModeSolver::dense, true, DenseMethod::divide_conquer);
  CHECK(t1 > 0);
  CHECK(t2 / t1 == Approx(8.0).epsilon(0.02));
  const auto st = full_spectrum_stage_seconds(4800, kd, ModeSolver::dense, true, DenseMethod::divide_conquer);
  REQUIRE(st.size() == 4);
  CHECK(st[0] + st[1] + st[2] + st[3] == Approx(t2));
}

TEST_CASE("dense divide and conquer and MRRR give the banded frequencies and M-orthonormal modes",
          "[physics][modes][solvers]") {
  ContactLaw tangential;
  tangential.tangential = true;
  for (const ContactLaw& law : {ContactLaw{}, tangential}) {
    Sys s = make(4, 8, law);
    ModeRequest rq;
    rq.solver = ModeSolver::banded;
    const Modes b = solve_modes(s.K, s.m, rq);
    const double w2max = b.omega2.cwiseAbs().maxCoeff();
    for (DenseMethod method : {DenseMethod::divide_conquer, DenseMethod::mrrr}) {
      INFO(to_string(method) << ", " << s.m.size() << " DOFs");
      rq.solver = ModeSolver::dense;
      rq.dense_method = method;
      std::vector<std::string> stages;
      rq.stage_progress = [&](int stage, int count, const char* name, double f) {
        CHECK(count == 4);
        CHECK((f >= 0.0 && f <= 1.0));
        if (stages.size() == std::size_t(stage)) stages.push_back(name);
        CHECK(stages.size() == std::size_t(stage) + 1);  // in order, none skipped
      };
      const Modes d = solve_modes(s.K, s.m, rq);
      CHECK(stages == std::vector<std::string>{"reduction", "tridiagonalisation", "tridiagonal eigenproblem",
                                               "back-transformation"});
      REQUIRE(d.omega2.size() == b.omega2.size());
      for (long i = 0; i < d.omega2.size(); ++i) {
        CHECK(std::abs(d.omega2[i] - b.omega2[i]) <= 1e-12 * w2max);
        if (b.omega2[i] > 1e-4 * w2max) CHECK(std::abs(d.frequency[i] - b.frequency[i]) <= 1e-10 * b.frequency[i]);
      }
      const Eigen::MatrixXd g = d.vectors.transpose() * s.m.asDiagonal() * d.vectors;
      CHECK((g - Eigen::MatrixXd::Identity(g.rows(), g.cols())).cwiseAbs().maxCoeff() < 1e-12);
      CHECK(d.max_residual() < 1e-10);
    }
    // Values only (dsterf) agree too.
    rq.vectors = false;
    rq.stage_progress = {};
    const Modes v = solve_modes(s.K, s.m, rq);
    CHECK((v.omega2 - b.omega2).cwiseAbs().maxCoeff() <= 1e-12 * w2max);
  }
}

TEST_CASE("an oversized dense spectrum is refused before any work, with the memory it needs", "[unit][modes][solvers]") {
  Sys s = make(4, 6, ContactLaw{});
  ModeRequest rq;
  rq.solver = ModeSolver::dense;
  rq.memory_limit_bytes = 100000;
  bool called = false;
  rq.stage_progress = [&](int, int, const char*, double) { called = true; };
  try {
    solve_modes(s.K, s.m, rq);
    FAIL("not refused");
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    CHECK_THAT(m, Catch::Contains("GB") && Catch::Contains("available") && Catch::Contains("kpm") &&
                      Catch::Contains("window") && Catch::Contains(std::to_string(s.m.size()) + " DOFs"));
  }
  CHECK_FALSE(called);
}
