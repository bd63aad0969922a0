#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "route.hpp"

namespace grainwave::pulse_route {

std::string num(double x) {
  std::ostringstream o;
  o.precision(6);
  o << x;
  return o.str();
}

void bad(const std::string& what) { throw std::invalid_argument("pulse: " + what); }

bool EnergyMonitor::check(double t, double ke, double pe, double w) {
  wmax_ = std::max(wmax_, std::abs(w));
  res_.injected_energy = ke0_ + wmax_;
  if (!std::isfinite(ke) || !std::isfinite(pe)) {
    res_.message = "blow-up at t = " + num(t) + " s: energy is not finite; reduce dt (now " + num(res_.dt) + " s)";
    return false;
  }
  if (res_.injected_energy > 0.0) {
    // Sliding contacts dissipate: with tangential springs only an energy
    // gain signals an unstable integration; without them any drift does.
    const double balance = (ke + pe - e0_ - w) / res_.injected_energy;
    const double err = tangential_ ? std::max(0.0, balance) : std::abs(balance);
    res_.max_energy_error = std::max(res_.max_energy_error, err);
    if (err > o_.energy_tolerance) {
      res_.message = "blow-up at t = " + num(t) + " s: energy error " +
                     std::string(tangential_ ? "(gain) E - E0 - W" : "|E - E0 - W|") + " = " + num(err) +
                     " x injected energy exceeds the tolerance " + num(o_.energy_tolerance) + "; reduce dt (now " +
                     num(res_.dt) + " s)";
      return false;
    }
  }
  return true;
}

Recorder::Recorder(Dem& dem, const Packing& packing, PulseResult& result, EnergyMonitor& monitor)
    : dem_(dem), res_(result), monitor_(monitor), layers_(result.n_layers), cnt_(std::size_t(result.n_layers), 0.0) {
  for (std::size_t i = 0; i < packing.size(); ++i) cnt_[packing.layer[i]] += 1.0;
}

void Recorder::reserve(std::size_t ns) {
  const std::size_t L = std::size_t(layers_);
  for (auto* a : {&res_.sigma_zz, &res_.sigma_xz, &res_.u_z, &res_.u_x, &res_.v_z, &res_.v_x}) a->reserve(ns * L);
  for (auto* a : {&res_.time, &res_.kinetic, &res_.potential, &res_.source_work}) a->reserve(ns);
}

void Recorder::capture(Frame& f) {
  f.szz = dem_.sigma_zz();
  f.sxz = dem_.sigma_xz();
  // the frame's buffers go to the integrator in exchange (no allocation)
  sums_.u_z.swap(f.uz); sums_.u_x.swap(f.ux); sums_.v_z.swap(f.vz); sums_.v_x.swap(f.vx);
  if (!dem_.take_layer_sums(sums_)) dem_.sum_layers(sums_);  // summed by the force loop, or here
  f.uz.swap(sums_.u_z); f.ux.swap(sums_.u_x); f.vz.swap(sums_.v_z); f.vx.swap(sums_.v_x);
  for (int l = 0; l < layers_; ++l)
    if (cnt_[l] > 0)
      for (auto* a : {&f.uz, &f.ux, &f.vz, &f.vx}) (*a)[l] /= cnt_[l];
  f.ke = dem_.kinetic_energy();
  f.pe = dem_.potential_energy();
  f.w = dem_.source_work();
  f.opened = dem_.opened();
  f.closed = dem_.closed();
}

bool Recorder::push(double t, const Frame& f) {
  const bool ok = monitor_.check(t, f.ke, f.pe, f.w);
  if (!std::isfinite(f.ke) || !std::isfinite(f.pe)) return false;
  res_.time.push_back(t);
  for (auto [dst, src] : {std::pair{&res_.sigma_zz, &f.szz}, std::pair{&res_.sigma_xz, &f.sxz},
                          std::pair{&res_.u_z, &f.uz}, std::pair{&res_.u_x, &f.ux}, std::pair{&res_.v_z, &f.vz},
                          std::pair{&res_.v_x, &f.vx}})
    dst->insert(dst->end(), src->begin(), src->end());
  res_.kinetic.push_back(f.ke);
  res_.potential.push_back(f.pe);
  res_.source_work.push_back(f.w);
  res_.opened.push_back(f.opened - open_prev_);
  res_.closed.push_back(f.closed - close_prev_);
  open_prev_ = f.opened;
  close_prev_ = f.closed;
  ++res_.n_samples;
  return ok;
}

}  // namespace grainwave::pulse_route
