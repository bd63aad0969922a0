// Tests of the spectral analyses: normalisations, completeness, the plane-wave
// weights of the crystal's chain modes, the sine fit of fit/sine.hpp on
// them, wave speed, KPM (modes/kpm.hpp) against the diagonalisation, and the
// Da = 2 delta_bar packing (printed for the docs).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/fit/gaps.hpp"
#include "grainwave/fit/sine.hpp"
#include "grainwave/modes/bloch.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"

using namespace grainwave;

namespace {

struct Sys {
  Packing p;
  ContactLaw law;
  DofMap dofs;
  SparseMatrix K;
  Eigen::VectorXd m;
  Modes modes;
};

Sys make(int nz, double da, bool relaxed, bool solve = true) {
  Sys s;
  FccSpec spec;
  spec.nx = spec.ny = 4;
  spec.nz = nz;
  s.p = make_fcc(spec);
  if (da > 0) randomise_radii(s.p, da, 1);
  ContactList cl(0.05e-3);
  cl.build(s.p);
  if (relaxed) {
    const RelaxReport r = relax(s.p, s.law, cl, RelaxOptions{});
    REQUIRE(r.converged);
    cl.build(s.p);
  }
  const Structure st = analyse_structure(s.p, s.law, cl);
  s.dofs = make_dof_map(s.p, false, st.rattler);
  s.K = assemble_stiffness(s.p, s.law, cl, s.dofs);
  s.m = mass_diagonal(s.p, s.dofs);
  if (solve) {
    ModeRequest rq;
    rq.solver = ModeSolver::banded;
    s.modes = solve_modes(s.K, s.m, rq);
  }
  return s;
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

}  // namespace

TEST_CASE("DOS normalisations and participation ratio", "[unit][spectrum]") {
  Eigen::VectorXd f(5);
  f << 1e3, 2.5e3, 2.6e3, 9e3, 70e3;
  const FrequencyBins b = make_bins(10e3, 10);
  const Eigen::VectorXd g = dos_histogram(f, b);
  CHECK(g.sum() * b.width() == Approx(4.0));  // 70 kHz is outside
  CHECK(g[2] * b.width() == Approx(2.0));
  // on bins that hold every mode the DOS integrates to the number of modes
  const FrequencyBins all = make_bins(100e3, 2000);
  CHECK(dos_histogram(f, all).sum() * all.width() == Approx(5.0).epsilon(1e-9));
  const auto gaps = fit::dos_gaps(f, b);
  REQUIRE(gaps.size() == 2);  // bins 0 and 3..8 are empty
  CHECK(gaps[0].lo_hz == Approx(0.0));
  CHECK(gaps[0].hi_hz == Approx(1e3));
  CHECK(gaps[1].lo_hz == Approx(3e3));
  CHECK(gaps[1].hi_hz == Approx(9e3));
  CHECK(fit::transmission_band_edge(gaps, b, 1e3) == Approx(3e3));
  CHECK(fit::transmission_band_edge(gaps, b, 7e3) == Approx(10e3));  // no gap that wide: f_max
  CHECK_THROWS_AS(make_bins(0.0, 3), std::invalid_argument);
  // participation ratio: uniform motion 1, one particle 1/N
  Packing p = make_fcc({4, 4, 3});
  const DofMap d = make_dof_map(p, false);
  const Eigen::VectorXd m = mass_diagonal(p, d);
  Eigen::MatrixXd v = Eigen::MatrixXd::Zero(d.size(), 2);
  for (std::size_t r = 0; r < d.size(); r += 3) v(r + 2, 0) = 1.0;
  v(4, 1) = 1.0;
  const Eigen::VectorXd pr = participation_ratio(d, m, v);
  CHECK(pr[0] == Approx(1.0));
  CHECK(pr[1] == Approx(1.0 / 48));
  const Eigen::MatrixXd la = layer_amplitude(p, d, m, v);
  CHECK(la.col(0).sum() == Approx(1.0));
  CHECK(la(0, 1) == Approx(1.0));
}

TEST_CASE("plane waves: orthonormal, complete, and the chain modes are single plane waves", "[physics][spectrum]") {
  const int nz = 20;
  Sys s = make(nz, 0.0, false);
  for (Polarisation pol : {Polarisation::P, Polarisation::S}) {
    const Eigen::MatrixXd psi = plane_waves(s.p, s.dofs, s.m, pol);
    CHECK((psi.transpose() * psi - Eigen::MatrixXd::Identity(nz, nz)).cwiseAbs().maxCoeff() < 1e-12);
    const Eigen::MatrixXd w = plane_wave_weights(s.p, s.dofs, s.m, s.modes.vectors, pol);
    // completeness: each plane wave is shared out over all modes
    for (int n = 0; n < nz; ++n) CHECK(w.row(n).sum() == Approx(1.0).epsilon(1e-10));
    const FrequencyBins bins = make_bins(60e3, 600);
    const SpectralFunction sf = spectral_function(wavenumbers(s.p), w, s.modes.frequency, bins);
    for (int n = 0; n < nz; ++n) CHECK(sf.S.row(n).sum() * bins.width() == Approx(1.0).epsilon(1e-10));
  }
  // P: the mode carrying plane wave n has w0 sin(k_n h/2); sine fit recovers w0 and h
  const Eigen::MatrixXd w = plane_wave_weights(s.p, s.dofs, s.m, s.modes.vectors, Polarisation::P);
  const Eigen::VectorXd k = wavenumbers(s.p);
  Eigen::VectorXd om(nz);
  for (int n = 0; n < nz; ++n) {
    Eigen::Index j;
    w.row(n).maxCoeff(&j);
    CHECK(w(n, j) > 1.0 - 1e-9);
    om[n] = 2 * std::numbers::pi * s.modes.frequency[j];
  }
  const ChainClosedForm P = p_wave_closed_form(FccSpec{}, s.law);
  // from the middle of [0.5, 3] mm, not from the answer
  const fit::SineDispersionFit fit = fit::fit_sine({k.data(), std::size_t(nz)}, {om.data(), std::size_t(nz)}, 1.75e-3);
  CHECK(fit.converged);
  CHECK(rel(fit.omega0, P.omega0) < 1e-9);
  CHECK(rel(fit.h, s.p.layer_spacing) < 1e-9);
  CHECK(fit.residual < 1e-10);
}

TEST_CASE("wave speed from the mean wavenumber of the crystal's spectral function", "[physics][spectrum]") {
  Sys s = make(200, 0.0, false, false);
  ModeRequest rq;
  rq.solver = ModeSolver::block;
  rq.lowest = true;
  rq.nev = 160;  // covers the P modes up to ~ 10 kHz
  rq.dof_block = dof_layers(s.p, s.dofs);
  s.modes = solve_modes(s.K, s.m, rq);
  REQUIRE(s.modes.ok());
  const Eigen::MatrixXd w = plane_wave_weights(s.p, s.dofs, s.m, s.modes.vectors, Polarisation::P);
  const FrequencyBins bins = make_bins(10e3, 40);
  const SpectralFunction sf = spectral_function(wavenumbers(s.p), w, s.modes.frequency, bins);
  const Eigen::VectorXd km = mean_wavenumber(sf, 6.0);
  const SpeedFit v = wave_speed(sf, km, 2e3, 8e3);
  const ChainClosedForm P = p_wave_closed_form(FccSpec{}, s.law);
  std::printf("monodisperse 4x4x200: V_P from the 2-8 kHz slope %.2f m/s, closed form %.2f m/s\n", v.speed, P.speed);
  // sine dispersion sampled on 0.25 kHz bins: within 1 % of V
  CHECK(std::abs(v.speed - P.speed) < 0.01 * P.speed);
}

TEST_CASE("KPM agrees with the full diagonalisation", "[physics][spectrum]") {
  Sys s = make(20, 2e-6, true);
  KpmOptions o;
  o.moments = 512;
  o.random_vectors = 256;
  const KpmResult r = kpm_moments(s.p, s.dofs, s.K, s.m, o);
  const Eigen::MatrixXd w = plane_wave_weights(s.p, s.dofs, s.m, s.modes.vectors, Polarisation::P);
  // spectral moments are deterministic: equal to the eigenpair sums to round-off
  const Eigen::MatrixXd mu = kpm_moments_from_weights(s.modes.omega2, w, r.a, r.b, o.moments);
  CHECK((mu - r.spectral_moments).cwiseAbs().maxCoeff() < 1e-9);
  const FrequencyBins bins = make_bins(60e3, 120);
  const SpectralFunction ks = kpm_spectral_function(r, wavenumbers(s.p), bins);
  for (int n = 0; n < s.p.nz; ++n) CHECK(ks.S.row(n).sum() * bins.width() == Approx(1.0).epsilon(1e-6));
  // the DOS trace is stochastic: with R vectors and ~N modes per bin the
  // expected relative error per bin is ~ sqrt(2 / (R N)) (2.5 % here); the
  // L1 distance to the exact Jackson-smoothed DOS must stay below 5 %, and
  // the mode count is exact (Rademacher vectors: r.r = ndof)
  const Eigen::VectorXd exact = kpm_binned(kpm_moments_from_eigenvalues(s.modes.omega2, r.a, r.b, o.moments), r.a, r.b, bins);
  const Eigen::VectorXd kd = kpm_dos(r, bins);
  CHECK((kd - exact).cwiseAbs().sum() / exact.sum() < 0.05);
  CHECK(kd.sum() * bins.width() == Approx(double(s.dofs.size())).epsilon(1e-6));
}

TEST_CASE("Da = 2 delta_bar: low-frequency transmission band, gaps and V_P", "[physics][spectrum][slow]") {
  Sys s = make(200, 2e-6, true);
  const Eigen::MatrixXd w = plane_wave_weights(s.p, s.dofs, s.m, s.modes.vectors, Polarisation::P);
  const FrequencyBins bins = make_bins(60e3, 240);
  const SpectralFunction sf = spectral_function(wavenumbers(s.p), w, s.modes.frequency, bins);
  const Eigen::VectorXd km = mean_wavenumber(sf, 6.0);
  const SpeedFit v = wave_speed(sf, km, 2e3, 8e3);
  const auto gaps = fit::transmission_gaps(w, s.modes.frequency, bins, 0.1);
  const double edge = fit::khz(fit::transmission_band_edge(gaps, bins));
  std::printf("Da = 2 delta_bar, 4x4x200, seed 1: transmission band edge %.2f kHz, V_P %.1f m/s (%d points)\n", edge,
              v.speed, v.points);
  std::printf("transmission gaps (max_n w_n < 0.1):");
  for (const auto& g : gaps) std::printf(" [%.2f, %.2f]", fit::khz(g.lo_hz), fit::khz(g.hi_hz));
  std::printf(" kHz\nDOS gaps:");
  for (const auto& g : fit::dos_gaps(s.modes.frequency, bins)) std::printf(" [%.2f, %.2f]", fit::khz(g.lo_hz), fit::khz(g.hi_hz));
  std::printf(" kHz\n");
  const ChainClosedForm P = p_wave_closed_form(FccSpec{}, s.law);
  CHECK(edge > 2.0);          // a transmission band at low frequency
  CHECK(edge < 20.0);         // and none across the whole spectrum
  CHECK(v.points >= 5);
  CHECK(v.speed > 0.5 * P.speed);
  CHECK(v.speed < P.speed);   // disorder softens the packing
}
