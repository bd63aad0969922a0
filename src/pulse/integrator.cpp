#include "grainwave/pulse/integrator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "grainwave/util/threads.hpp"
#include "forces/blocks.hpp"
#include "state.hpp"

namespace grainwave {

namespace {

std::uint64_t pair_key(std::uint32_t i, std::uint32_t j) { return (std::uint64_t(i) << 32) | j; }

std::string num(double x) {
  std::ostringstream o;
  o.precision(6);
  o << x;
  return o.str();
}

/// The drift of the particles [b, e): v += F/m h, u += move v tau; returns
/// the largest squared displacement since the list build (ub).  Element by
/// element (and a maximum), so its bits do not depend on the vector width:
/// compiled for x86-64-v4, v3 and the baseline, picked at load time
/// (target_clones; -ffp-contract=off keeps every version's operations;
/// GRAINWAVE_SIMD, which limits the hand-written force loops, does not
/// limit it).
struct DriftArrays {
  double *vx, *vy, *vz, *ux, *uy, *uz;
  const double *fx, *fy, *fz, *inv_m, *move, *ubx, *uby, *ubz;
};
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#endif
double drift(const DriftArrays& a, long b, long e, double h, double tau) {
  double* __restrict Vx = a.vx;
  double* __restrict Vy = a.vy;
  double* __restrict Vz = a.vz;
  double* __restrict Ux = a.ux;
  double* __restrict Uy = a.uy;
  double* __restrict Uz = a.uz;
  const double* __restrict Fx = a.fx;
  const double* __restrict Fy = a.fy;
  const double* __restrict Fz = a.fz;
  const double* __restrict IM = a.inv_m;
  const double* __restrict Mv = a.move;
  const double* __restrict Bx = a.ubx;
  const double* __restrict By = a.uby;
  const double* __restrict Bz = a.ubz;
  double d2 = 0.0;
#pragma omp simd reduction(max : d2)
  for (long i = b; i < e; ++i) {
    Vx[i] += Fx[i] * IM[i] * h;
    Vy[i] += Fy[i] * IM[i] * h;
    Vz[i] += Fz[i] * IM[i] * h;
    Ux[i] += Mv[i] * Vx[i] * tau;
    Uy[i] += Mv[i] * Vy[i] * tau;
    Uz[i] += Mv[i] * Vz[i] * tau;
    const double ex = Ux[i] - Bx[i], ey = Uy[i] - By[i], ez = Uz[i] - Bz[i];
    const double e2 = ex * ex + ey * ey + ez * ez;
    d2 = e2 > d2 ? e2 : d2;
  }
  return d2;
}

}  // namespace

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#endif
void pack_rows4(const double* x, const double* y, const double* z, const double* scale, double* rows, long q0,
                long q1) {
  double* __restrict r = rows;
  if (scale) {
    for (long q = q0; q < q1; ++q) {
      const double a = scale[q];
      r[4 * q] = a * x[q]; r[4 * q + 1] = a * y[q]; r[4 * q + 2] = a * z[q]; r[4 * q + 3] = 0.0;
    }
    return;
  }
  for (long q = q0; q < q1; ++q) {
    r[4 * q] = x[q]; r[4 * q + 1] = y[q]; r[4 * q + 2] = z[q]; r[4 * q + 3] = 0.0;
  }
}

void Dem::Impl::init_particles(const SpringRates* rates) {
  n = p.size();
  n_layers = p.nz + 2;
  inv_volume = 1.0 / (p.box.lx * p.box.ly * p.layer_spacing);
  for (auto* a : {&ux, &uy, &uz, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz, &ubx, &uby, &ubz})
    a->assign(n, 0.0);
  inv_m.assign(n, 0.0);
  inv_I.assign(n, 0.0);
  move.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    ux[i] = p.u[i].x(); uy[i] = p.u[i].y(); uz[i] = p.u[i].z();
    if (!p.fixed[i]) {
      inv_m[i] = 1.0 / p.mass[i];
      inv_I[i] = 1.0 / p.inertia[i];
      move[i] = 1.0;
    }
    if (rates) {
      vx[i] = rates->velocity[i].x(); vy[i] = rates->velocity[i].y(); vz[i] = rates->velocity[i].z();
      wx[i] = rates->angular_velocity[i].x(); wy[i] = rates->angular_velocity[i].y();
      wz[i] = rates->angular_velocity[i].z();
    }
  }
  szz.assign(n_layers, 0.0);
  sxz.assign(n_layers, 0.0);
}

void Dem::Impl::load_pairs() {
  const std::size_t m = cl.pairs.size();
  pi.resize(m); pj.resize(m);
  d0x.resize(m); d0y.resize(m); d0z.resize(m);
  rsum.resize(m); ai.resize(m); aj.resize(m);
  li.resize(m); lj.resize(m);
  xix.resize(m); xiy.resize(m); xiz.resize(m);
  for (std::size_t c = 0; c < m; ++c) {
    const std::uint32_t i = cl.pairs[c].i, j = cl.pairs[c].j;
    pi[c] = i;
    pj[c] = j;
    // The same expression as Packing::separation, split into its constant part.
    const Vec3 d0 = p.box.minimum_image(p.ref[j] - p.ref[i]);
    d0x[c] = d0.x(); d0y[c] = d0.y(); d0z[c] = d0.z();
    rsum[c] = p.radius[i] + p.radius[j];
    ai[c] = p.radius[i];
    aj[c] = p.radius[j];
    li[c] = (p.layer[i] >= 0 && p.layer[i] < n_layers) ? p.layer[i] : -1;
    lj[c] = (p.layer[j] >= 0 && p.layer[j] < n_layers) ? p.layer[j] : -1;
    const Vec3 xi = c < cl.xi.size() ? cl.xi[c] : Vec3::Zero();
    xix[c] = xi.x(); xiy[c] = xi.y(); xiz[c] = xi.z();
  }
  dist.assign(m + 8, 0.0);
  inv_dist.assign(m + 8, 0.0);
  runs.clear();
  for (std::size_t c = 0; c < m; ++c) {
    if (c > 0 && pi[c] < pi[c - 1]) throw std::logic_error("DEM: contact pairs are not sorted by particle");
    if (c == 0 || pi[c] != pi[c - 1]) runs.push_back(c);
  }
  runs.push_back(m);
  for (std::size_t i = 0; i < n; ++i) {
    ubx[i] = ux[i]; uby[i] = uy[i]; ubz[i] = uz[i];
  }
  istart.assign(n + 1, 0);
  jstart.assign(n + 1, 0);
  for (std::size_t c = 0; c < m; ++c) {
    ++istart[pi[c] + 1];
    ++jstart[pj[c] + 1];
  }
  for (std::size_t i = 0; i < n; ++i) {
    istart[i + 1] += istart[i];
    jstart[i + 1] += jstart[i];
  }
  block_lag = 0;
  for (std::size_t c = 0; c < m; ++c)
    if (pj[c] > pi[c]) block_lag = std::max<std::size_t>(block_lag, pj[c] / dem_blocks::kBlock - pi[c] / dem_blocks::kBlock);
  jlist.resize(m);
  {
    std::vector<std::uint32_t> fill(jstart.begin(), jstart.end() - 1);
    for (std::size_t c = 0; c < m; ++c) jlist[fill[pj[c]]++] = std::uint32_t(c);
  }
  for (auto* a : {&now_d, &told_d}) a->assign(m, 0.0);
  pout.assign(m, PairOut{});
  setup_layers();
  told_valid = false;
  bond.assign(m, 0.0);
}

void Dem::Impl::sync_packing() {
  for (std::size_t i = 0; i < n; ++i) p.u[i] = Vec3(ux[i], uy[i], uz[i]);
  cl.xi.resize(pi.size());
  for (std::size_t c = 0; c < pi.size(); ++c) cl.xi[c] = Vec3(xix[c], xiy[c], xiz[c]);
}

void Dem::Impl::rebuild() {
  sync_packing();
  std::unordered_map<std::uint64_t, std::uint8_t> state;
  for (std::size_t c = 0; c < pi.size(); ++c)
    if (touch[c] || ever[c]) state.emplace(pair_key(pi[c], pj[c]), std::uint8_t(touch[c] | (ever[c] << 1)));
  cl.build(p);
  load_pairs();
  touch.assign(pi.size(), 0);
  ever.assign(pi.size(), 0);
  for (std::size_t c = 0; c < pi.size(); ++c) {
    auto it = state.find(pair_key(pi[c], pj[c]));
    if (it != state.end()) {
      touch[c] = it->second & 1;
      ever[c] = (it->second >> 1) & 1;
    }
  }
  ++rebuilds;
}

void Dem::Impl::setup_layers() {
  layers_sorted = n > 0;
  for (std::size_t q = 0; q < n && layers_sorted; ++q)
    layers_sorted = p.layer[q] >= 0 && p.layer[q] < n_layers && (q == 0 || p.layer[q] >= p.layer[q - 1]);
  layer_begin.assign(std::size_t(n_layers) + 1, 0);
  if (layers_sorted) {
    for (std::size_t q = 0; q < n; ++q) ++layer_begin[std::size_t(p.layer[q]) + 1];
    for (int l = 0; l < n_layers; ++l) layer_begin[l + 1] += layer_begin[l];
  }
}

bool Dem::Impl::evaluate(double tau, bool record, double kick) {
  ++evaluations;
  rec_sums_valid = false;
  if (reference) {
    reference_kernel(tau, record);
    return false;
  }
  if (law.tangential) {
    evaluate_tangential(tau, record, kick);
    return kick != 0.0;
  }
  evaluate_frictionless(record, kick);
  return kick != 0.0;
}

void Dem::Impl::update_block_flags(std::size_t b, std::size_t c0, std::size_t c1) {
  const double* __restrict N = now_d.data();
  std::uint8_t* __restrict T = touch.data();
  std::uint8_t* __restrict E = ever.data();
  std::int64_t o = 0, cl = 0;  // integer sums: exact in any order
#pragma omp simd reduction(+ : o, cl)
  for (std::size_t c = c0; c < c1; ++c) {
    const std::uint8_t now = N[c] > 0.5, before = T[c];
    o += before & (now ^ 1);
    cl += now & (before ^ 1);
    E[c] |= before ^ now;
    T[c] = now;
  }
  block_flags[2 * b] = o;
  block_flags[2 * b + 1] = cl;
}

void Dem::Impl::finish_flags() {
  for (std::size_t k = 0; k < block_flags.size(); k += 2) {
    opened += block_flags[k];
    closed += block_flags[k + 1];
  }
  std::swap(now_d, told_d);
}

double Dem::Impl::kinetic() const {
  double e = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (move[i] == 0.0) continue;
    e += 0.5 * p.mass[i] * (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]);
    e += 0.5 * p.inertia[i] * (wx[i] * wx[i] + wy[i] * wy[i] + wz[i] * wz[i]);
  }
  return e;
}

// ---------------------------------------------------------------------------

Dem::Dem(const Packing& packing, const ContactLaw& law, double dt, double skin, bool reference_forces,
         const ContactList* contacts)
    : impl_(new Impl(packing, law, ContactList(skin))), dt_(dt) {
  try {
    law.validate();
    if (!(dt > 0.0) || !std::isfinite(dt)) throw std::invalid_argument("DEM: time step dt must be > 0 s, got " + num(dt));
    if (!(skin >= 0.0)) throw std::invalid_argument("DEM: Verlet skin must be >= 0 m, got " + num(skin));
    Impl& s = *impl_;
    s.reference = reference_forces;
    s.init_particles();
    s.cl.build(s.p);
    if (contacts && law.tangential) s.cl.copy_springs_from(*contacts);
    s.load_pairs();
    // Initial touching state, so that the first evaluation counts no clapping.
    s.touch.assign(s.pi.size(), 0);
    s.ever.assign(s.pi.size(), 0);
    for (std::size_t c = 0; c < s.pi.size(); ++c)
      s.touch[c] = s.rsum[c] - s.p.separation(s.pi[c], s.pj[c]).norm() > 0.0;
    s.evaluate(0.0, true);
    s.opened = s.closed = 0;
    s.evaluations = 0;
  } catch (...) {
    delete impl_;
    throw;
  }
}

Dem::~Dem() { delete impl_; }

std::size_t Dem::size() const { return impl_->n; }

void Dem::bond_contacts() {
  Impl& s = *impl_;
  if (s.reference) throw std::invalid_argument("DEM: bonded contacts need the specialised force loop (reference_forces = false)");
  if (s.law.normal != NormalModel::linear)
    throw std::invalid_argument("DEM: bonded contacts need the linear normal law (the Hertz law has no continuation "
                                "through zero overlap)");
  for (std::size_t c = 0; c < s.pi.size(); ++c) s.bond[c] = s.touch[c] ? 1.0 : 0.0;
  s.bonded = true;
}

void Dem::set_velocity(std::size_t i, const Vec3& v) {
  impl_->rec_sums_valid = false;
  impl_->vx[i] = v.x(); impl_->vy[i] = v.y(); impl_->vz[i] = v.z();
}

void Dem::drive(std::vector<std::uint32_t> particles, std::function<Vec3(double)> displacement) {
  for (auto i : particles)
    if (!impl_->p.fixed[i]) throw std::invalid_argument("DEM: only fixed particles can be driven (particle " + std::to_string(i) + " is mobile)");
  impl_->driven = std::move(particles);
  impl_->drive_u = std::move(displacement);
}

double Dem::Impl::first_half(double tau) {
  // v += F/m tau/2, u += v tau (mobile), w += T/I tau/2; the largest squared
  // displacement since the last list build.  Element by element (chunks of
  // particles in parallel); the maximum per chunk, then over the chunks.
  const double h = 0.5 * tau;
  constexpr long grain = dem_blocks::kParticleGrain;
  std::vector<double> dmax(dem_blocks::particle_chunks(n), 0.0);
  const DriftArrays arrays{vx.data(), vy.data(), vz.data(),    ux.data(),   uy.data(),  uz.data(),  fx.data(),
                           fy.data(), fz.data(), inv_m.data(), move.data(), ubx.data(), uby.data(), ubz.data()};
  parallel_chunks(long(n), grain, [&](long b, long e) {
    const double d2 = drift(arrays, b, e, h, tau);
    dmax[std::size_t(b / grain)] = d2;
    if (law.tangential) angular_kick(b, e, h);
  });
  double d2 = 0.0;
  for (double d : dmax) d2 = std::max(d2, d);
  return d2;
}

void Dem::Impl::angular_kick(long b, long e, double h) {
  for (long i = b; i < e; ++i) {
    wx[i] += tx[i] * inv_I[i] * h;
    wy[i] += ty[i] * inv_I[i] * h;
    wz[i] += tz[i] * inv_I[i] * h;
  }
}

void Dem::advance(double tau, bool record) {
  Impl& s = *impl_;
  const double h = 0.5 * tau;
  const std::size_t n = s.n;
  s.rec_sums_valid = false;
  double dmax2 = s.first_half(tau);
  std::vector<Vec3> du;
  if (!s.driven.empty()) {
    const Vec3 target = s.drive_u(t_ + tau);
    du.resize(s.driven.size());
    for (std::size_t k = 0; k < s.driven.size(); ++k) {
      const std::uint32_t i = s.driven[k];
      du[k] = target - Vec3(s.ux[i], s.uy[i], s.uz[i]);
      s.work -= 0.5 * Vec3(s.fx[i], s.fy[i], s.fz[i]).dot(du[k]);
      s.ux[i] = target.x(); s.uy[i] = target.y(); s.uz[i] = target.z();
      s.vx[i] = du[k].x() / tau; s.vy[i] = du[k].y() / tau; s.vz[i] = du[k].z() / tau;
      const double ex = s.ux[i] - s.ubx[i], ey = s.uy[i] - s.uby[i], ez = s.uz[i] - s.ubz[i];
      dmax2 = std::max(dmax2, ex * ex + ey * ey + ez * ez);
    }
  }
  if (!s.bonded && dmax2 > 0.25 * s.cl.skin() * s.cl.skin()) s.rebuild();
  // the force loops apply the second half kick themselves (the reference loop does not)
  const bool kicked = s.evaluate(tau, record, h);
  for (std::size_t k = 0; k < s.driven.size(); ++k) {
    const std::uint32_t i = s.driven[k];
    s.work -= 0.5 * Vec3(s.fx[i], s.fy[i], s.fz[i]).dot(du[k]);
  }
  if (!kicked)
    parallel_chunks(long(n), dem_blocks::kParticleGrain, [&](long b, long e) {
      for (long i = b; i < e; ++i) {
        s.vx[i] += s.fx[i] * s.inv_m[i] * h;
        s.vy[i] += s.fy[i] * s.inv_m[i] * h;
        s.vz[i] += s.fz[i] * s.inv_m[i] * h;
      }
      if (s.law.tangential) s.angular_kick(b, e, h);
    });
  t_ += tau;
}

void Dem::run_to(double t_end) {
  while (t_ < t_end - 1e-9 * dt_) advance(std::min(dt_, t_end - t_));
}

Vec3 Dem::displacement(std::size_t i) const { return Vec3(impl_->ux[i], impl_->uy[i], impl_->uz[i]); }
Vec3 Dem::velocity(std::size_t i) const { return Vec3(impl_->vx[i], impl_->vy[i], impl_->vz[i]); }
Vec3 Dem::angular_velocity(std::size_t i) const { return Vec3(impl_->wx[i], impl_->wy[i], impl_->wz[i]); }
Vec3 Dem::force(std::size_t i) const { return Vec3(impl_->fx[i], impl_->fy[i], impl_->fz[i]); }
Vec3 Dem::torque(std::size_t i) const { return Vec3(impl_->tx[i], impl_->ty[i], impl_->tz[i]); }
double Dem::potential_energy() const { return impl_->energy; }
double Dem::kinetic_energy() const { return impl_->rec_sums_valid ? impl_->kin_rec : impl_->kinetic(); }
double Dem::source_work() const { return impl_->work; }
const std::vector<double>& Dem::sigma_zz() const { return impl_->szz; }
const std::vector<double>& Dem::sigma_xz() const { return impl_->sxz; }
std::int64_t Dem::opened() const { return impl_->opened; }
std::int64_t Dem::closed() const { return impl_->closed; }
std::int64_t Dem::clapping_contacts() const {
  std::int64_t c = 0;
  for (auto e : impl_->ever) c += e;
  return c;
}
std::int64_t Dem::touching() const {
  std::int64_t c = 0;
  for (auto e : impl_->touch) c += e;
  return c;
}
long Dem::force_evaluations() const { return impl_->evaluations; }
long Dem::rebuilds() const { return impl_->rebuilds; }

Packing Dem::packing(ContactList* contacts) const {
  impl_->sync_packing();
  if (contacts) *contacts = impl_->cl;
  return impl_->p;
}

bool Dem::take_layer_sums(LayerSums& sums) {
  Impl& s = *impl_;
  if (!(s.rec_sums_valid && s.lsums_valid)) return false;
  std::swap(sums.u_z, s.lsum.u_z);
  std::swap(sums.u_x, s.lsum.u_x);
  std::swap(sums.v_z, s.lsum.v_z);
  std::swap(sums.v_x, s.lsum.v_x);
  s.lsums_valid = false;
  return true;
}

const std::vector<int>& Dem::layers() const { return impl_->p.layer; }

void Dem::sum_layers(LayerSums& f) const {
  const Impl& s = *impl_;
  const int L = s.n_layers;
  for (auto* a : {&f.u_z, &f.u_x, &f.v_z, &f.v_x}) a->assign(L, 0.0);
  // particles are stored layer by layer: sum runs of one layer in registers
  int cur = s.n ? s.p.layer[0] : 0;
  double az = 0.0, ax = 0.0, bz = 0.0, bx = 0.0;
  auto flush = [&]() {
    if (cur >= 0 && cur < L) {
      f.u_z[cur] += az; f.u_x[cur] += ax; f.v_z[cur] += bz; f.v_x[cur] += bx;
    }
    az = ax = bz = bx = 0.0;
  };
  for (std::size_t i = 0; i < s.n; ++i) {
    const int l = s.p.layer[i];
    if (l != cur) {
      flush();
      cur = l;
    }
    az += s.uz[i]; ax += s.ux[i]; bz += s.vz[i]; bx += s.vx[i];
  }
  flush();
}

}  // namespace grainwave
