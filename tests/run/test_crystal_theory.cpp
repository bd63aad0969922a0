// The sine fit and the velocities of the modes route beside the pulse's
// (fit::ridge, fit::fit_ridge_sine, fit::ridge_velocity on both maps) and the
// crystal's closed forms of the report's theory column (run/crystal_theory.hpp).
#include <catch2/catch.hpp>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <tuple>
#include <vector>

#include "grainwave/io/analysis_file.hpp"
#include "grainwave/io/modes_file.hpp"
#include "grainwave/modes/bloch.hpp"
#include "grainwave/run/crystal_theory.hpp"
#include "grainwave/run/realisation.hpp"
#include "grainwave/run/report.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/fit/velocity.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace grainwave;
using Catch::Matchers::WithinRel;

namespace {

fs::path fresh_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("grainwave-test-crystal-theory-" + name + "-" + std::to_string(::getpid()));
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
  // cases/paper/mono.toml (linear, a0 = 1 mm, delta_bar = 1 um, rho = 2000)
  // with 4 x 4 x 50 layers instead of 200 (the KPM of 200 layers takes half a
  // minute), KPM as the case has it, no window of modes.
  Case c = load_case(GRAINWAVE_SOURCE_DIR "/cases/paper/mono.toml");
  c.packing.fcc.nz = 50;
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
      INFO("f = " << v->velocity.frequency[i] << " Hz, v_g = " << v->velocity.group[i] << " +- "
                  << v->velocity.group_error[i] << " m/s, crystal " << exact << " m/s");
      CHECK(std::abs(v->velocity.group[i] - exact) < 0.02 * cf.speed);
      ++compared;
    }
    CHECK(compared > nz / 2);
  }
  fs::remove_all(dir);
}

TEST_CASE("default case: the modes' sine fit and velocities beside the pulse's, in summary.json and the report",
          "[physics]") {
  // cases/default.toml (Da = 2 delta_bar, 4 x 4 x 200, seed 1) as it is, but
  // no window of modes.  Its 1024 Chebyshev moments are needed: with 512 the
  // lowest plane waves (330 Hz for k_1) are not resolved (the kernel works
  // on w^2, so its resolution in f is poorest near f = 0) and the
  // low-frequency group velocity comes out 1.6 % higher.
  Case c = load_case(GRAINWAVE_SOURCE_DIR "/cases/default.toml");
  c.modes.nev = 0;
  const fs::path dir = fresh_dir("default");
  RunOptions o;
  o.quiet = true;
  run_realisation(c, dir, o);
  std::ifstream in(dir / "summary.json");
  const json s = json::parse(in);
  for (const char* pol : {"P", "S"}) {
    INFO(pol);
    const json& f = s["modes"][pol]["sine_fit"];
    for (const char* key : {"f0_hz", "speed_m_s", "residual", "k_min_rad_m", "k_max_rad_m", "h_m"}) {
      INFO(key);
      REQUIRE(f[key].is_number());
      CHECK(std::isfinite(f[key].get<double>()));
    }
    CHECK(f["points"].get<int>() >= 3);
    CHECK(f["k_max_rad_m"].get<double>() > f["k_min_rad_m"].get<double>());
  }
  const json& pf = s["pulse"]["analysis"]["sine_fit"];
  CHECK(std::isfinite(pf["residual"].get<double>()));
  CHECK(pf["points"].get<int>() >= 3);
  // The report's theory table: the residual of both routes side by side.
  std::ifstream md(dir / "report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  const std::size_t row = text.find("| sine fit residual rms(w - fit) / w0, P | 0 | ");
  REQUIRE(row != std::string::npos);
  {
    // | quantity | theory | modes | pulse | paper |: the modes' and the pulse's cells are numbers.
    std::string line = text.substr(row, text.find('\n', row) - row);
    std::vector<std::string> cells;
    for (std::size_t at = 1, next; (next = line.find('|', at)) != std::string::npos; at = next + 1)
      cells.push_back(line.substr(at + 1, next - at - 2));
    REQUIRE(cells.size() == 5);
    CHECK(std::isfinite(std::stod(cells[2])));
    CHECK(std::isfinite(std::stod(cells[3])));
  }
  int theory_rows = 0;
  for (const json& r : s["report"])
    if (r.value("table", "") == "theory") ++theory_rows;
  CHECK(theory_rows == 8);
  // Velocities of the P ridges: the modes' (modes.h5) and the pulse's (analysis.h5).
  const auto mv = read_modes_velocity((dir / "modes.h5").string(), Polarisation::P);
  REQUIRE(mv);
  const AnalysisFile an = read_analysis_h5((dir / "analysis.h5").string());
  // The long-wavelength speed: w / k of the modes' longest wave, k_1 = pi / ((nz + 1) h),
  // lambda = 2 (nz + 1) h = 0.57 m, some 280 grain diameters.
  const double v_long = mv->velocity.phase.front();
  auto mean_group = [](const fit::RidgeVelocity& rv, double f_lo, double f_hi) {
    double sum = 0, err2 = 0;
    int n = 0;
    for (std::size_t i = 0; i < rv.k.size(); ++i)
      if (rv.frequency[i] >= f_lo && rv.frequency[i] <= f_hi && std::isfinite(rv.group[i])) {
        sum += rv.group[i];
        err2 += rv.group_error[i] * rv.group_error[i];
        ++n;
      }
    return std::tuple{sum / n, std::sqrt(err2) / n, n};
  };
  const auto [modes_low, modes_err, modes_n] = mean_group(mv->velocity, 0.0, 2e3);
  // The pulse's ridge is resolved from two frequency steps of its T = 1.5 ms record up.
  const double df = s["pulse"]["analysis"]["df_hz"];
  const auto [pulse_low, pulse_err, pulse_n] = mean_group(an.velocity, 2 * df, 4e3);
  INFO("long-wavelength speed " << v_long << " m/s; group velocity, modes below 2 kHz " << modes_low << " +- "
                                << modes_err << " m/s (" << modes_n << " points), pulse " << 2 * df << "-4 kHz "
                                << pulse_low << " +- " << pulse_err << " m/s (" << pulse_n << ")");
  REQUIRE(modes_n >= 4);
  REQUIRE(pulse_n >= 3);
  // Tolerance 3 %: the crystal's own dispersion lowers v_g by less than 0.1 %
  // below 2 kHz (V sqrt(1 - (f / f0)^2)), and a single ridge point's group
  // velocity has a standard error of about 1 % there (group_error, 1-3 m/s
  // of 188 m/s); 3 % is three of those.
  CHECK(std::abs(modes_low - v_long) < 0.03 * v_long);
  CHECK(std::abs(pulse_low - v_long) < 0.03 * v_long);
  fs::remove_all(dir);
}

TEST_CASE("ensemble report: the modes' sine fit as mean ± sd over the realisations beside the crystal's theory",
          "[unit]") {
  const Case c = load_case(GRAINWAVE_SOURCE_DIR "/cases/default.toml");
  const fs::path dir = fresh_dir("ensemble-report");
  std::vector<RunSummary> runs(2);
  for (int i = 0; i < 2; ++i) {
    runs[i].modes = ModesSummary{};
    runs[i].modes->P.sine_fit = {1000.0 + 2000.0 * i, 1.4e-3, 200.0, 0.01, 10, true, 10.0, 100.0};
    runs[i].modes->P.wave_speed_m_s = 170.0 + 10.0 * i;
    runs[i].modes->P.wave_speed_points = 5;
  }
  EnsembleSummary s;
  s.modes.P.sine_fit = {2500.0, 1.4e-3, 200.0, 0.02, 10, true, 10.0, 100.0};
  const json table = write_ensemble_report(c, s, runs, dir, {});
  const ChainClosedForm p = p_wave_closed_form(c.packing.fcc, c.contact, c.modes.prestress);
  int found = 0;
  for (const json& r : table) {
    if (r.value("table", "") != "theory") continue;
    if (r["quantity"] == "sine fit f0, P") {
      ++found;
      CHECK_THAT(r["theory"].get<double>(), WithinRel(p.f0 / 1e3, 1e-12));
      CHECK_THAT(r["modes"].get<double>(), WithinRel(2.0, 1e-12));  // kHz: mean of 1 and 3
      CHECK_THAT(r["modes_sd"].get<double>(), WithinRel(std::sqrt(2.0), 1e-12));
      CHECK(r["modes_n"] == 2);
      CHECK_THAT(r["modes_average_spectrum"].get<double>(), WithinRel(2.5, 1e-12));
      CHECK(r["pulse_n"] == 0);
    }
    if (r["quantity"] == "V_P, slope over 2-8 kHz") {
      ++found;
      CHECK_THAT(r["modes"].get<double>(), WithinRel(175.0, 1e-12));
      CHECK_THAT(r["theory"].get<double>(), WithinRel(crystal_secant_speed(p, 2e3, 8e3), 1e-12));
      CHECK(r["paper"] == 174.0);  // cases/default.toml paper_wave_speed_m_s, beside the pulse's polarisation
    }
  }
  CHECK(found == 2);
  // The first table's sine-fit row has the modes' mean too.
  for (const json& r : table)
    if (r["quantity"] == "sine fit: f0") CHECK_THAT(r["modes"].get<double>(), WithinRel(2.0, 1e-12));
  std::ifstream md(dir / "report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  CHECK(text.find("| sine fit f0, P | 49.17 kHz | 2 ± 1.4 kHz | - | 2.5 kHz | - | - |") != std::string::npos);
  fs::remove_all(dir);
}
