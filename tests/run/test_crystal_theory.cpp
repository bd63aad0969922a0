// The sine fit and the velocities of the modes route beside the pulse's
// (fit::ridge, fit::fit_ridge_sine, fit::ridge_velocity on both maps) and the
// crystal's closed forms of the report's theory column (run/crystal_theory.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "grainwave/io/modes_file.hpp"
#include "grainwave/modes/bloch.hpp"
#include "grainwave/run/crystal_theory.hpp"
#include "grainwave/run/realisation.hpp"
#include "grainwave/run/stages.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace grainwave;
using Catch::Matchers::WithinRel;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("grainwave-test-crystal-theory-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

}  // namespace

TEST_CASE("crystal theory: the closed forms of the case, the secant slope and the group velocity", "[unit]") {
  const Case c = load_case(GRAINWAVE_SOURCE_DIR "/cases/paper/mono.toml");
  // docs/theory.md section 9: w0 = 2 sqrt(K_eff / m), K_eff = 2 (k - f_n/r) (P), k - 3 f_n/r (S).
  const double a = c.packing.fcc.radius, delta = c.packing.fcc.overlap, k = c.contact.k;
  const double m = 4.0 / 3.0 * std::numbers::pi * a * a * a * c.packing.fcc.density, d = 2 * a - delta;
  const double fr = k * delta / d, h = d / std::numbers::sqrt2;
  const double f0_p = 2 * std::sqrt(2 * (k - fr) / m) / (2 * std::numbers::pi);
  const double f0_s = 2 * std::sqrt((k - 3 * fr) / m) / (2 * std::numbers::pi);
  const auto p = crystal_closed_form(c, Polarisation::P), s = crystal_closed_form(c, Polarisation::S);
  REQUIRE(p);
  REQUIRE(s);
  CHECK_THAT(p->f0, WithinRel(f0_p, 1e-12));
  CHECK_THAT(s->f0, WithinRel(f0_s, 1e-12));
  CHECK_THAT(p->speed, WithinRel(2 * std::numbers::pi * f0_p * h / 2, 1e-12));
  // The secant slope over [f1, f2] of w = w0 sin(h k / 2); below V, tending to it for small f.
  const double f1 = 2e3, f2 = 8e3;
  const double secant = 2 * std::numbers::pi * (f2 - f1) / (2 / h * (std::asin(f2 / f0_p) - std::asin(f1 / f0_p)));
  CHECK_THAT(crystal_secant_speed(*p, f1, f2), WithinRel(secant, 1e-12));
  CHECK(crystal_secant_speed(*p, f1, f2) < p->speed);
  CHECK_THAT(crystal_secant_speed(*p, 1.0, 2.0), WithinRel(p->speed, 1e-9));
  CHECK(std::isnan(crystal_secant_speed(*p, f1, 2 * f0_p)));
  // v_g(f) = V cos(k h / 2) at w0 sin(k h / 2) = 2 pi f.
  const double kq = 1000.0, fq = p->omega(kq) / (2 * std::numbers::pi);
  CHECK_THAT(crystal_group_velocity(*p, fq), WithinRel(p->speed * std::cos(kq * h / 2), 1e-12));
  CHECK(std::isnan(crystal_group_velocity(*p, 1.1 * f0_p)));
  // With tangential springs the S chain has no closed form (u_x couples with th_y).
  Case f = c;
  f.contact.tangential = true;
  f.contact.k_t = 0.2 * f.contact.k;
  CHECK_FALSE(crystal_closed_form(f, Polarisation::S));
  CHECK(crystal_closed_form(f, Polarisation::P));
}

TEST_CASE("modes route: the sine fit of the crystal's S(k, f) gives the closed-form f0 of P and S", "[physics]") {
  // cases/paper/mono.toml (4 x 4 x 200, linear, a0 = 1 mm, delta_bar = 1 um,
  // rho = 2000), KPM as the case has it, no window of modes.
  Case c = load_case(GRAINWAVE_SOURCE_DIR "/cases/paper/mono.toml");
  c.modes.nev = 0;
  const fs::path dir = fresh_dir("mono");
  const PreparedPacking prep = prepare_packing(c, c.packing.seeds.front(), dir, false);
  const ModesSummary s = run_modes_stage(c, prep, dir, false);
  const int nz = c.packing.fcc.nz;
  for (const Polarisation pol : {Polarisation::P, Polarisation::S}) {
    INFO(name(pol));
    const ChainClosedForm cf = pol == Polarisation::P ? p_wave_closed_form(c.packing.fcc, c.contact, c.modes.prestress)
                                                      : s_wave_closed_form(c.packing.fcc, c.contact, c.modes.prestress);
    const SineFitSummary& fit = s.of(pol).sine_fit;
    CHECK(fit.converged);
    CHECK_THAT(fit.f0_hz, WithinRel(cf.f0, 5e-3));
    CHECK_THAT(fit.speed_m_s, WithinRel(cf.speed, 5e-3));
    CHECK(fit.residual < 5e-3);
    // Every plane wave k_n = n pi / ((nz + 1) h) is a mode of the crystal: a ridge point each.
    CHECK(fit.points == nz);
    CHECK_THAT(fit.k_min_rad_m, WithinRel(std::numbers::pi / ((nz + 1) * cf.h), 1e-9));
    // The group velocity along the ridge is the crystal's V cos(k h / 2) (below 0.8 f0,
    // where the Chebyshev kernel's broadening is small against the ridge's slope).
    const auto v = read_modes_velocity((dir / "modes.h5").string(), pol);
    REQUIRE(v);
    CHECK_THAT(v->crystal_f0_hz, WithinRel(cf.f0, 1e-12));
    int compared = 0;
    for (std::size_t i = 0; i < v->velocity.k.size(); ++i) {
      if (!(v->velocity.frequency[i] < 0.8 * cf.f0) || !std::isfinite(v->velocity.group[i])) continue;
      const double exact = cf.speed * std::cos(v->velocity.k[i] * cf.h / 2);
      CHECK(std::abs(v->velocity.group[i] - exact) < 0.02 * cf.speed);
      ++compared;
    }
    CHECK(compared > nz / 2);
  }
  fs::remove_all(dir);
}
