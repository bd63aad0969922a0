#pragma once
// Small shared fixtures for the tests: named systems, the paper's runs
// cached per process (mono_p, mono_s).
#include "grainwave/contact/law.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/pulse/run_pulse.hpp"
#include "grainwave/util/simd.hpp"

#include <catch2/catch.hpp>
#include <array>
#include <cmath>
#include <numbers>

namespace grainwave::test {

/// Two spheres in a large periodic box, j displaced from i by `d`.
inline Packing pair_packing(const Vec3& d, double a_i = 1e-3, double a_j = 1e-3) {
  Packing p;
  p.box.lx = p.box.ly = 1.0;
  p.density = 2000.0;
  p.ref = {Vec3::Zero(), d};  // at the origin: separations exact to round-off of d
  p.u.assign(2, Vec3::Zero());
  p.radius = {a_i, a_j};
  p.fixed = {0, 0};
  p.layer = {1, 1};
  p.nz = 1;
  p.layer_spacing = 1.0;
  p.update_masses();
  return p;
}

/// The paper's tangential law: linear normal contacts plus k_t = 0.2 k.
inline ContactLaw frictional() {
  ContactLaw l;
  l.tangential = true;
  l.k_t = 0.2 * l.k;
  return l;
}

/// Hertz normal contacts (the default k_H).
inline ContactLaw hertz() {
  ContactLaw l;
  l.normal = NormalModel::hertz;
  return l;
}

inline constexpr double kPi = std::numbers::pi;

// Closed forms of the monodisperse crystal with the paper's parameters.
struct Crystal {
  double a = 1e-3, rho = 2000.0, delta = 1e-6, k = 1e5;
  double m() const { return 4.0 / 3.0 * kPi * a * a * a * rho; }
  double r() const { return 2 * a - delta; }
  double h() const { return r() / std::numbers::sqrt2; }
  double fr() const { return k * delta / r(); }  // f_n / r = 50.03 N/m
  double w0_p() const { return 2.0 * std::sqrt(2.0 * (k - fr()) / m()); }
  double w0_s() const { return 2.0 * std::sqrt((k - 3.0 * fr()) / m()); }
};

// Two spheres on the z axis, touching (delta = 0), approaching at relative speed v.
inline Packing two_spheres(double v_unused = 0.0) {
  (void)v_unused;
  Packing p;
  p.box.lx = p.box.ly = 0.1;
  p.density = 2000.0;
  const double a = 1e-3;
  p.ref = {Vec3(0.05, 0.05, 0.01), Vec3(0.05, 0.05, 0.01 + 2 * a)};
  p.u.assign(2, Vec3::Zero());
  p.radius = {a, a};
  p.fixed = {0, 0};
  p.layer = {1, 2};
  p.nz = 2;
  p.layer_spacing = 2 * a;
  p.update_masses();
  return p;
}

// One mobile layer between the two walls: a harmonic oscillator in z with
// K = 4 (k - f_n/r) per particle, angular frequency harmonic_layer_omega().
inline Packing harmonic_layer() {
  FccSpec spec;
  spec.nz = 1;
  return make_fcc(spec);
}
inline double harmonic_layer_omega() {
  const Crystal c;
  return std::sqrt(4.0 * (c.k - c.fr()) / c.m());
}

// Small disordered packing: radii spread, random displacements (some contacts
// open), used to compare force loops.
inline Packing disordered(std::uint64_t seed, int nz = 6) {
  FccSpec spec;
  spec.nz = nz;
  Packing p = make_fcc(spec);
  randomise_radii(p, 2e-6, seed);
  Random rng(seed + 7);
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) p.u[i] = Vec3(rng.uniform(-3e-7, 3e-7), rng.uniform(-3e-7, 3e-7), rng.uniform(-3e-7, 3e-7));
  return p;
}

/// A short pulse through a packing out of equilibrium (disordered(): contacts
/// open and close every few steps), recorded for 1e-4 s every 1e-6 s.  The
/// packing is not relaxed: neither its w_max bound nor its energy balance is
/// the point, so neither is checked.
inline PulseResult short_pulse(const Packing& p, const ContactLaw& law, bool unilateral = true) {
  PulseOptions o;
  o.duration = 1e-4;
  o.record_interval = 1e-6;
  o.unilateral = unilateral;
  o.check_stability = false;
  o.energy_tolerance = 1e9;
  return run_pulse(p, law, o);
}

/// Says which force loops a CPU without AVX-512 (or AVX2) cannot compare.
inline void warn_missing_isas() {
  const Isa best = active_isa();
  if (best != Isa::avx512)
    WARN("this CPU lacks AVX-512" << (best == Isa::generic ? " and AVX2" : "") << ": those loops are not compared");
}

/// r[int(isa)]: `run()` with the instruction set limited to generic, AVX2
/// and AVX-512 in turn (util/simd.hpp); the limit is restored after each.
template <class F>
std::array<PulseResult, 3> run_each_isa(F&& run) {
  std::array<PulseResult, 3> r;
  for (Isa simd : {Isa::generic, Isa::avx2, Isa::avx512}) {
    const Isa before = set_isa_limit(simd);
    r[int(simd)] = run();
    set_isa_limit(before);
  }
  return r;
}

/// The recorded signals that every version of the force loops (instruction
/// sets, thread counts) gives to the bit: the layer stresses, displacements
/// and velocities, the kinetic energy and the clapping counts.
inline void check_same_layer_signals(const PulseResult& a, const PulseResult& b) {
  REQUIRE(a.n_samples == b.n_samples);
  CHECK(a.sigma_zz == b.sigma_zz);
  CHECK(a.sigma_xz == b.sigma_xz);
  CHECK(a.u_z == b.u_z);
  CHECK(a.u_x == b.u_x);
  CHECK(a.v_z == b.v_z);
  CHECK(a.v_x == b.v_x);
  CHECK(a.kinetic == b.kinetic);
  CHECK(a.opened == b.opened);
  CHECK(a.closed == b.closed);
}

/// The instruction-set versions of a force loop record the same signals:
/// every array of check_same_layer_signals the same bits, and the potential
/// energy (summed per block in lanes of each width) to 1e-13.
inline void check_same_signals_across_isas(const PulseResult& a, const PulseResult& b) {
  check_same_layer_signals(a, b);
  for (std::size_t s = 0; s < a.n_samples; ++s) CHECK(a.potential[s] == Approx(b.potential[s]).epsilon(1e-13));
}

inline PulseResult paper_run(Polarisation pol, NormalModel model = NormalModel::linear) {
  Packing p = make_fcc({});
  ContactLaw law;
  law.normal = model;
  PulseOptions o;
  o.source.polarisation = pol;
  return run_pulse(p, law, o);
}

inline const PulseResult& mono_p() {
  static const PulseResult r = paper_run(Polarisation::P);
  return r;
}
inline const PulseResult& mono_s() {
  static const PulseResult r = paper_run(Polarisation::S);
  return r;
}

}  // namespace grainwave::test
