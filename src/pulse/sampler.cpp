// The two sampling schemes of run_pulse (pulse/run_pulse.hpp): the run loop
// over the integrator's steps, like the Run of an ODE solver.
#include <algorithm>
#include <cmath>

#include "grainwave/pulse/snapshot.hpp"
#include "grainwave/pulse/stencil.hpp"
#include "route.hpp"

namespace grainwave::pulse_route {

namespace {

constexpr int P = SampleStencil::kPoints, R = 8;  // stencil points, ring of frames

/// The ring of the last R grid frames and the interpolated output frame.
struct Interpolator {
  int L;
  std::vector<Frame> ring = std::vector<Frame>(R);
  Frame out;
  explicit Interpolator(int layers) : L(layers) {
    for (auto* a : {&out.szz, &out.sxz, &out.uz, &out.ux, &out.vz, &out.vx}) a->assign(L, 0.0);
  }
  Frame& frame(long k) { return ring[std::size_t(k % R)]; }

  /// The frame at the sample of stencil st (pulse/stencil.hpp): a grid frame,
  /// or the Lagrange interpolant of the stencil's frames.
  const Frame& at(const SampleStencil& st) {
    if (st.on_grid) return frame(st.k0);
    for (auto m : {&Frame::szz, &Frame::sxz, &Frame::uz, &Frame::ux, &Frame::vz, &Frame::vx}) {
      std::vector<double>& dst = out.*m;
      std::fill(dst.begin(), dst.end(), 0.0);
      for (int q = 0; q < P; ++q) {
        const std::vector<double>& src = frame(st.k0 + q).*m;
        for (int l = 0; l < L; ++l) dst[l] += st.w[q] * src[l];
      }
    }
    out.ke = out.pe = out.w = 0.0;
    for (int q = 0; q < P; ++q) {
      const Frame& f = frame(st.k0 + q);
      out.ke += st.w[q] * f.ke;
      out.pe += st.w[q] * f.pe;
      out.w += st.w[q] * f.w;
    }
    out.opened = frame(st.floor).opened;
    out.closed = frame(st.floor).closed;
    return out;
  }
};

}  // namespace

SnapshotClock::SnapshotClock(const PulseOptions& o, double dt) : o_(o), dt_(dt), eps_(1e-6 * dt) {
  if (o.snapshot_interval > 0.0 && o.snapshot) last_ = long(std::floor(o.duration / o.snapshot_interval + 1e-9));
}

void SnapshotClock::take(const Dem& dem) {
  while (next_ <= last_ && double(next_) * o_.snapshot_interval <= dem.time() + eps_) {
    Snapshot s = take_snapshot(dem, next_);
    s.step = std::lround(dem.time() / dt_);
    o_.snapshot(s);
    ++next_;
  }
}

bool run_interpolated(Dem& dem, Recorder& rec, EnergyMonitor& monitor, const PulseOptions& o, PulseResult& res,
                      const ProgressReport& progress) {
  // Regular steps only; samples by 6-point Lagrange interpolation of the
  // grid frames t_k = k dt (see pulse/run_pulse.hpp).
  const double dt = res.dt;
  const long n_steps = progress.n_steps;
  const long n_samples = long(std::floor(o.duration / o.record_interval + 1e-9));
  Interpolator ip(rec.layers());
  // the grid frames some stencil uses (all of them unless the interval is long)
  std::vector<std::uint8_t> needed;
  for (long sidx = 0; sidx <= n_samples; ++sidx) {
    const SampleStencil q = sample_stencil(sidx, o.record_interval, dt);
    if (std::size_t(q.last) >= needed.size()) needed.resize(std::size_t(q.last) + 1, 0);
    for (long k = q.k0; k <= q.last; ++k) needed[std::size_t(k)] = 1;
    needed[std::size_t(q.floor)] = 1;
  }
  bool ok = true;
  SnapshotClock snap(o, dt);
  snap(dem);
  rec.capture(ip.frame(0));
  long next = 0;
  SampleStencil st = sample_stencil(0, o.record_interval, dt);
  auto emit_ready = [&](long k) {
    while (ok && next <= n_samples && st.last <= k) {
      ok = rec.push(double(next) * o.record_interval, ip.at(st));
      if (++next <= n_samples) st = sample_stencil(next, o.record_interval, dt);
    }
  };
  emit_ready(0);
  for (long step = 0; ok && (next <= n_samples || step < n_steps); ++step) {
    progress(step, dem.time());
    const std::size_t k = std::size_t(step + 1);
    const bool need = k < needed.size() && needed[k];
    const bool chk = !need && o.check_steps > 0 && (step + 1) % o.check_steps == 0;
    dem.advance(dt, need || chk);
    ++res.steps;
    if (need) {
      rec.capture(ip.frame(step + 1));
      emit_ready(step + 1);
    } else if (chk) {
      ok = monitor.check(dem);
    }
    if (ok) snap(dem);
  }
  return ok;
}

bool run_split(Dem& dem, Recorder& rec, EnergyMonitor& monitor, const PulseOptions& o, PulseResult& res,
               const ProgressReport& progress) {
  const double T = o.duration, dt = res.dt, eps = 1e-9 * dt;
  const long n_steps = progress.n_steps;
  const long n_samples = o.record ? long(std::floor(T / o.record_interval + 1e-9)) : -1;
  bool ok = true;
  SnapshotClock snap(o, dt);
  snap(dem);
  if (o.record) ok = rec.record(0.0);
  long next = 1;  // next sample index
  for (long step = 0; ok && step < n_steps; ++step) {
    progress(step, dem.time());
    const double t_end = std::min(double(step + 1) * dt, T);
    while (ok && next <= n_samples && double(next) * o.record_interval < t_end - eps) {
      const double ts = double(next) * o.record_interval;
      dem.advance(ts - dem.time(), true);
      ok = rec.record(ts);
      ++next;
      if (ok) snap(dem);
    }
    if (!ok) break;
    const bool sample = next <= n_samples && std::abs(double(next) * o.record_interval - t_end) <= eps;
    const bool chk = !o.record && o.check_steps > 0 && (step + 1) % o.check_steps == 0;
    dem.advance(t_end - dem.time(), sample || chk || step + 1 == n_steps);
    ++res.steps;
    if (sample) {
      ok = rec.record(double(next) * o.record_interval);
      ++next;
    } else if (chk || step + 1 == n_steps) {
      ok = monitor.check(dem);
    }
    if (ok) snap(dem);
  }
  return ok;
}

}  // namespace grainwave::pulse_route
