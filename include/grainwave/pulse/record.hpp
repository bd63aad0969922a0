#pragma once
// What a pulse run records (PulseResult), and the one list of its fields:
// for_each_signal, for_each_count and for_each_scalar give every recorded
// array and scalar with its name and unit.  The file writer and reader
// (io/pulse_file.hpp), the ensemble average and the benchmarks go through
// these lists, so a new field is added here once.
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "grainwave/util/memory.hpp"

namespace grainwave {

/// Recorded signals.  Row-major arrays: [n_samples][n_layers] means
/// value(s, l) = array[s * n_layers + l].
struct PulseResult {
  /// Recorded arrays: std::vector on huge pages (see util/memory.hpp), so that
  /// filling the ~15 MB of a long run does not cost a page fault per 4 KB.
  using Samples = HugeVector<double>;
  std::size_t n_samples = 0;
  int n_layers = 0;                  ///< nz + 2
  double record_interval = 0.0;      ///< [s]
  double layer_spacing = 0.0;        ///< h [m]
  Samples time;  ///< sample times s * interval [s], [n_samples]
  Samples sigma_zz;  ///< layer stress [Pa], compression > 0, [n_samples][n_layers]
  Samples sigma_xz;  ///< [Pa], [n_samples][n_layers]
  Samples u_z, u_x;  ///< mean displacement of the layer [m], [n_samples][n_layers]
  Samples v_z, v_x;  ///< mean velocity of the layer [m/s], [n_samples][n_layers]
  Samples sigma_zz_static, sigma_xz_static;  ///< stress before the source acts [Pa], [n_layers]
  Samples kinetic;  ///< translational + rotational kinetic energy of mobile particles [J], [n_samples]
  Samples potential;  ///< elastic energy of all contacts [J], [n_samples]
  Samples source_work;  ///< work done by the driven wall since t = 0 [J], [n_samples]
  std::vector<std::int64_t> opened;  ///< contacts that opened since the previous sample, [n_samples]
  std::vector<std::int64_t> closed;  ///< contacts that closed since the previous sample, [n_samples]
  std::int64_t clapping_contacts = 0;  ///< distinct pairs that opened or closed at least once
  std::int64_t contacts_initial = 0;   ///< touching pairs at t = 0
  std::int64_t contacts_final = 0;     ///< touching pairs at the end (initial + closed - opened)

  double dt = 0.0;              ///< regular time step [s]
  double tc = 0.0;              ///< contact duration used for the default dt [s]
  double dt_limit = 0.0;        ///< largest accepted dt, margin * 2 / w_max_estimate [s]
  double omega_max_estimate = 0.0;  ///< Gershgorin upper bound of the highest angular frequency [rad/s]
  double injected_energy = 0.0; ///< kinetic energy given by the pulse, or the largest |source work| [J]
  double max_energy_error = 0.0;  ///< max over samples of |E - E0 - W| / injected energy
  long steps = 0;               ///< regular steps of length dt (Sampling::interpolate: up to 3 past T for the last stencils)
  long force_evaluations = 0;   ///< including split steps at sample times (Sampling::split)
  long rebuilds = 0;            ///< Verlet-list rebuilds during the run
  std::size_t particles = 0;
  bool completed = false;       ///< false: stopped early (blow-up); `message` says why, arrays hold what was recorded
  std::string message;
  double seconds = 0.0;         ///< wall time of the integration

  double at(const Samples& a, std::size_t s, int l) const { return a[s * n_layers + l]; }
};

/// The extent of a recorded array.
enum class SignalExtent {
  samples,         ///< [n_samples]
  samples_layers,  ///< [n_samples][n_layers]
  layers,          ///< [n_layers]
};

/// Calls f(name, unit, samples&) -- or f(name, unit, samples&, extent) if f
/// takes four arguments -- for every recorded double array of `r`, in the
/// order of the file (io/pulse_file.hpp).  `R` is PulseResult or const PulseResult.
template <class R, class F>
  requires std::is_same_v<std::remove_const_t<R>, PulseResult>
void for_each_signal(R& r, F&& f) {
  using A = std::conditional_t<std::is_const_v<R>, const PulseResult::Samples, PulseResult::Samples>;
  auto call = [&f](const char* name, const char* unit, A& a, SignalExtent e) {
    if constexpr (std::is_invocable_v<F&, const char*, const char*, A&, SignalExtent>) f(name, unit, a, e);
    else f(name, unit, a);
  };
  using E = SignalExtent;
  call("time", "s", r.time, E::samples);
  call("sigma_zz", "Pa", r.sigma_zz, E::samples_layers);
  call("sigma_xz", "Pa", r.sigma_xz, E::samples_layers);
  call("u_z", "m", r.u_z, E::samples_layers);
  call("u_x", "m", r.u_x, E::samples_layers);
  call("v_z", "m/s", r.v_z, E::samples_layers);
  call("v_x", "m/s", r.v_x, E::samples_layers);
  call("sigma_zz_static", "Pa", r.sigma_zz_static, E::layers);
  call("sigma_xz_static", "Pa", r.sigma_xz_static, E::layers);
  call("kinetic", "J", r.kinetic, E::samples);
  call("potential", "J", r.potential, E::samples);
  call("source_work", "J", r.source_work, E::samples);
}

/// Calls f(name, unit, counts&) for the per-sample integer arrays ([n_samples]).
template <class R, class F>
  requires std::is_same_v<std::remove_const_t<R>, PulseResult>
void for_each_count(R& r, F&& f) {
  f("opened", "1", r.opened);
  f("closed", "1", r.closed);
}

/// Calls f(name, unit, value&) for every scalar stored in the file (value is
/// double, std::int64_t or long; the file holds them as doubles).
template <class R, class F>
  requires std::is_same_v<std::remove_const_t<R>, PulseResult>
void for_each_scalar(R& r, F&& f) {
  f("dt", "s", r.dt);
  f("tc", "s", r.tc);
  f("dt_limit", "s", r.dt_limit);
  f("omega_max_estimate", "rad/s", r.omega_max_estimate);
  f("record_interval", "s", r.record_interval);
  f("layer_spacing", "m", r.layer_spacing);
  f("injected_energy", "J", r.injected_energy);
  f("max_energy_error", "1", r.max_energy_error);
  f("clapping_contacts", "1", r.clapping_contacts);
  f("contacts_initial", "1", r.contacts_initial);
  f("contacts_final", "1", r.contacts_final);
  f("steps", "1", r.steps);
  f("force_evaluations", "1", r.force_evaluations);
}

}  // namespace grainwave
