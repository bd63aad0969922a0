#include "grainwave/pulse/integrator.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "grainwave/util/memory.hpp"

namespace grainwave {

std::string to_string(SourceKind k) { return k == SourceKind::velocity_pulse ? "pulse" : "tone"; }
SourceKind source_kind_from_string(const std::string& s) {
  if (s == "pulse") return SourceKind::velocity_pulse;
  if (s == "tone") return SourceKind::tone_burst;
  throw std::invalid_argument("unknown source '" + s + "' (allowed: pulse, tone)");
}

namespace {

std::uint64_t pair_key(std::uint32_t i, std::uint32_t j) { return (std::uint64_t(i) << 32) | j; }

std::string num(double x) {
  std::ostringstream o;
  o.precision(6);
  o << x;
  return o.str();
}

}  // namespace

double omega_max_estimate(const Packing& p, const ContactLaw& law, const ContactList& cl) {
  const std::size_t n = p.size();
  const bool rot = law.tangential;
  const int per = rot ? 6 : 3;
  std::vector<double> rowsum(n * per, 0.0);
  // DOF order per contact: u_i (0-2), th_i (3-5), u_j (6-8), th_j (9-11).
  using Mat312 = Eigen::Matrix<double, 3, 12>;
  using Mat12 = Eigen::Matrix<double, 12, 12>;
  for (const Pair& pr : cl.pairs) {
    const std::uint32_t i = pr.i, j = pr.j;
    const Vec3 d = p.separation(i, j);
    const double r = d.norm();
    const double delta = p.radius[i] + p.radius[j] - r;
    if (delta <= 0.0) continue;
    const Vec3 nv = d / r;
    const NormalResponse nr = law.normal_response(delta);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - nv * nv.transpose();
    Eigen::Matrix3d S = nr.stiffness * nv * nv.transpose();
    if (rot) S += law.k_t * P;
    const Eigen::Matrix3d G = -(nr.force / r) * P;
    Eigen::Matrix3d N;  // [n]x: D = u_j - u_i + [n]x (a_i th_i + a_j th_j)
    N << 0, -nv.z(), nv.y(), nv.z(), 0, -nv.x(), -nv.y(), nv.x(), 0;
    Mat312 B = Mat312::Zero();
    B.block<3, 3>(0, 0) = -Eigen::Matrix3d::Identity();
    B.block<3, 3>(0, 6) = Eigen::Matrix3d::Identity();
    const Mat312 Bt = B;
    if (rot) {
      B.block<3, 3>(0, 3) = p.radius[i] * N;
      B.block<3, 3>(0, 9) = p.radius[j] * N;
    }
    const Mat12 K = B.transpose() * S * B + Bt.transpose() * G * Bt;
    const std::uint32_t who[2] = {i, j};
    auto used = [&](int a) { return !p.fixed[who[a / 6]] && (rot || (a % 6) < 3); };
    auto mass_of = [&](int a) { return (a % 6) < 3 ? p.mass[who[a / 6]] : p.inertia[who[a / 6]]; };
    for (int a = 0; a < 12; ++a) {
      if (!used(a)) continue;
      double s = 0.0;
      for (int b = 0; b < 12; ++b)
        if (used(b)) s += std::abs(K(a, b)) / std::sqrt(mass_of(a) * mass_of(b));
      rowsum[std::size_t(who[a / 6]) * per + (a % 6)] += s;
    }
  }
  double m = 0.0;
  for (double s : rowsum) m = std::max(m, s);
  return std::sqrt(m);
}

double mean_contact_duration(const Packing& p, const ContactLaw& law, const ContactList& cl) {
  double msum = 0.0;
  std::size_t nm = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) {
      msum += p.mass[i];
      ++nm;
    }
  double dsum = 0.0;
  std::size_t nc = 0;
  for (const Pair& pr : cl.pairs) {
    const double delta = p.radius[pr.i] + p.radius[pr.j] - p.separation(pr.i, pr.j).norm();
    if (delta > 0.0) {
      dsum += delta;
      ++nc;
    }
  }
  if (nm == 0 || nc == 0) throw std::invalid_argument("contact duration: the packing has no mobile particle or no contact");
  return law.contact_duration(msum / nm, dsum / nc);
}

// In place: r[c] <- sqrt(r[c]), inv[c] <- 1 / sqrt(r[c]) for c < n (IEEE
// correctly rounded, so identical to std::sqrt and 1.0 / x).
static void sqrt_and_inverse(double* __restrict r, double* __restrict inv, std::size_t n) {
  std::size_t c = 0;
#if defined(__AVX512F__)
  const __m512d one8 = _mm512_set1_pd(1.0);
  for (; c + 8 <= n; c += 8) {
    const __m512d x = _mm512_sqrt_pd(_mm512_loadu_pd(r + c));
    _mm512_storeu_pd(r + c, x);
    _mm512_storeu_pd(inv + c, _mm512_div_pd(one8, x));
  }
#elif defined(__AVX__)
  const __m256d one4 = _mm256_set1_pd(1.0);
  for (; c + 4 <= n; c += 4) {
    const __m256d x = _mm256_sqrt_pd(_mm256_loadu_pd(r + c));
    _mm256_storeu_pd(r + c, x);
    _mm256_storeu_pd(inv + c, _mm256_div_pd(one4, x));
  }
#elif defined(__SSE2__)
  const __m128d one2 = _mm_set1_pd(1.0);
  for (; c + 2 <= n; c += 2) {
    const __m128d x = _mm_sqrt_pd(_mm_loadu_pd(r + c));
    _mm_storeu_pd(r + c, x);
    _mm_storeu_pd(inv + c, _mm_div_pd(one2, x));
  }
#endif
  for (; c < n; ++c) {
    r[c] = std::sqrt(r[c]);
    inv[c] = 1.0 / r[c];
  }
}

// ---------------------------------------------------------------------------
// The integrator state, structure of arrays.

namespace {
// Result of one pair: the force on j and the z component of the separation,
// in one 32-byte record, so that the sum per particle loads a pair with two
// 16-byte loads and forms the virials 1/2 f_z r_z, 1/2 f_x r_z there.
typedef double v2d __attribute__((vector_size(16)));
typedef long long v2l __attribute__((vector_size(16)));
constexpr v2l kHigh = {1, 1};  // shuffle mask: the second lane in both
struct alignas(32) PairOut {
  v2d fxz;   // f_x, f_z [N]
  v2d fy_rz;  // f_y [N], r_z [m]
};

}  // namespace

struct Dem::Impl {
  Impl(const Packing& packing, const ContactLaw& contact_law, ContactList list)
      : p(packing), law(contact_law), cl(std::move(list)) {}
  Packing p;
  ContactLaw law;
  ContactList cl;
  bool reference = false;
  std::size_t n = 0;
  int n_layers = 0;
  double inv_volume = 0.0;

  // particles
  std::vector<double> ux, uy, uz, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
  std::vector<double> inv_m, inv_I, move;  // move = 1 mobile, 0 fixed
  std::vector<double> ubx, uby, ubz;       // displacement at the last list build
  // pairs
  std::vector<std::uint32_t> pi, pj;
  std::vector<double> d0x, d0y, d0z, rsum, ai, aj;
  std::vector<int> li, lj;
  std::vector<std::uint8_t> touch, ever;
  std::vector<double> xix, xiy, xiz;
  std::vector<double> virial_zz, virial_xz;  // per particle sum of 1/2 f_z r_z, 1/2 f_x r_z [N m]
  std::vector<double> dist, inv_dist;  // per pair: r and 1/r of the current evaluation [m], [1/m], [m + 8]
  std::vector<std::size_t> runs;  // start of the pairs of each particle i (pairs sorted by i), plus the end
  // frictionless loop: pair forces without conflicts, then a sum per particle
  std::vector<PairOut> pout;             // per pair: force on j [N], 1/2 f^(j)_z r_z [N m]
  std::vector<double> now_d, told_d;     // touching flag of this / the last evaluation as 0.0 or 1.0
  bool told_valid = false;               // told_d mirrors touch
  std::vector<std::uint32_t> istart;     // pairs [istart[p], istart[p+1]) have i = p, [n + 1]
  std::vector<std::uint32_t> jstart, jlist;  // pairs jlist[jstart[p] .. jstart[p+1]) have j = p
  // bonded contacts: 1.0 for the pairs frozen in contact, else 0.0
  bool bonded = false;
  std::vector<double> bond;
  // results of the last evaluation
  double energy = 0.0, normal_force_sum = 0.0;
  std::int64_t contacts = 0, sliding = 0;
  std::vector<double> szz, sxz;
  std::int64_t opened = 0, closed = 0;
  long evaluations = 0, rebuilds = 0;
  // driven particles
  std::vector<std::uint32_t> driven;
  std::function<Vec3(double)> drive_u;
  double work = 0.0;

  void load_pairs();
  void rebuild();
  void sync_packing();
  /// Forces at the current positions.  kick > 0: the frictionless loop also
  /// applies the half kick v += F/m kick and returns true (else the caller kicks).
  bool evaluate(double tau, bool record, double kick = 0.0);
  template <NormalModel M, bool Tang, bool Rec, bool Bond>
  void kernel(double tau);
  template <NormalModel M, bool Rec, bool Bond>
  void kernel_frictionless(double kick);
  PairOut* aligned_out() { return pout.data(); }
  std::vector<double> u4_store;
  const double* pack_u4() {  // rows (u_x, u_y, u_z, 0), 32-byte aligned
    u4_store.resize(4 * n + 4);
    double* u4 = u4_store.data();
    u4 += (4 - (reinterpret_cast<std::uintptr_t>(u4) / sizeof(double)) % 4) % 4;
    for (std::size_t q = 0; q < n; ++q) {
      u4[4 * q] = ux[q]; u4[4 * q + 1] = uy[q]; u4[4 * q + 2] = uz[q]; u4[4 * q + 3] = 0.0;
    }
    return u4;
  }
  // layer sums of u_z, u_x, v_z, v_x [n_layers] and the kinetic energy, from
  // the last recorded frictionless evaluation (valid while rec_sums_valid)
  std::vector<double> lsum_uz, lsum_ux, lsum_vz, lsum_vx;
  double kin_rec = 0.0;
  bool rec_sums_valid = false;
  bool lsums_valid = false;  // lsum_* hold the sums (false once run_pulse took them)
  std::vector<std::uint32_t> layer_begin;  // particles of layer l: [layer_begin[l], layer_begin[l+1]) when sorted
  bool layers_sorted = false;
  bool want_totals = false;  // frictionless loop: also count contacts and sum f_n (dem_forces)
  void setup_layers();
  void record_sums();  // layer stress, layer sums and kinetic energy from virial_zz/xz and the state
  void reference_kernel(double tau, bool record);
  double kinetic() const;
};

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

template <NormalModel M, bool Tang, bool Rec, bool Bond>
void Dem::Impl::kernel(double tau) {
  // A local copy with the model fixed at compile time: the ContactLaw kernels
  // are inlined and their branches on the model fold away.
  ContactLaw L = law;
  L.normal = M;
  L.tangential = Tang;
  std::fill(fx.begin(), fx.end(), 0.0);
  std::fill(fy.begin(), fy.end(), 0.0);
  std::fill(fz.begin(), fz.end(), 0.0);
  if constexpr (Tang) {
    std::fill(tx.begin(), tx.end(), 0.0);
    std::fill(ty.begin(), ty.end(), 0.0);
    std::fill(tz.begin(), tz.end(), 0.0);
  }
  double e = 0.0, fsum = 0.0;
  std::int64_t ncont = 0, nslide = 0, nopen = 0, nclose = 0;
  if constexpr (Rec) {
    std::fill(szz.begin(), szz.end(), 0.0);
    std::fill(sxz.begin(), sxz.end(), 0.0);
    virial_zz.assign(n, 0.0);
    virial_xz.assign(n, 0.0);
  }
  const double* __restrict Bd = bond.data();
  double* __restrict Vzz = virial_zz.data();
  double* __restrict Vxz = virial_xz.data();
  // Pairs are sorted by (i, j): the pairs of one particle i form a run
  // [runs[r], runs[r+1]).  The force and torque on i are summed in registers
  // over its run and stored once, so consecutive pairs do not wait on each
  // other's stores to f_i.
  const std::uint32_t* __restrict J = pj.data();
  double* __restrict Fx = fx.data();
  double* __restrict Fy = fy.data();
  double* __restrict Fz = fz.data();
  const double* __restrict Ux = ux.data();
  const double* __restrict Uy = uy.data();
  const double* __restrict Uz = uz.data();
  const double* __restrict D0x = d0x.data();
  const double* __restrict D0y = d0y.data();
  const double* __restrict D0z = d0z.data();
  const double* __restrict Rs = rsum.data();
  std::uint8_t* __restrict Touch = touch.data();
  std::uint8_t* __restrict Ever = ever.data();
  const std::size_t nruns = runs.empty() ? 0 : runs.size() - 1;
  // Pass 1: squared distances.  Pass 2: r and 1/r, vectorised (sqrt and
  // division are correctly rounded in both forms, so the values are those of
  // the scalar expressions).  Pass 3 below: the contact law and the forces.
  const std::size_t m = pi.size();
  double* __restrict R = dist.data();
  double* __restrict IR = inv_dist.data();
  for (std::size_t r = 0; r < nruns; ++r) {
    const std::uint32_t i = pi[runs[r]];
    const double uix = Ux[i], uiy = Uy[i], uiz = Uz[i];
    for (std::size_t c = runs[r]; c < runs[r + 1]; ++c) {
      const std::uint32_t j = J[c];
      const double dx = D0x[c] + (Ux[j] - uix);
      const double dy = D0y[c] + (Uy[j] - uiy);
      const double dz = D0z[c] + (Uz[j] - uiz);
      R[c] = dx * dx + dy * dy + dz * dz;
    }
  }
  sqrt_and_inverse(R, IR, m);
  for (std::size_t r = 0; r < nruns; ++r) {
    const std::size_t c0 = runs[r], c1 = runs[r + 1];
    const std::uint32_t i = pi[c0];
    const double uix = Ux[i], uiy = Uy[i], uiz = Uz[i];
    double fix = 0.0, fiy = 0.0, fiz = 0.0, tix = 0.0, tiy = 0.0, tiz = 0.0, vizz = 0.0, vixz = 0.0;
    for (std::size_t c = c0; c < c1; ++c) {
      const std::uint32_t j = J[c];
      const double dx = D0x[c] + (Ux[j] - uix);
      const double dy = D0y[c] + (Uy[j] - uiy);
      const double dz = D0z[c] + (Uz[j] - uiz);
      const double rr = R[c];
      const double delta = Rs[c] - rr;
      const std::uint8_t now = Bond ? std::uint8_t(Bd[c] != 0.0) : std::uint8_t(delta > 0.0);
      const std::uint8_t before = Touch[c];
      nopen += before & (now ^ 1);
      nclose += now & (before ^ 1);
      Ever[c] |= before ^ now;
      Touch[c] = now;
      if (!now) {
        if constexpr (Tang) xix[c] = xiy[c] = xiz[c] = 0.0;
        continue;
      }
      const double inv_r = IR[c];
      const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
      NormalResponse nr;
      if constexpr (Bond) {
        // linear law continued through zero overlap
        nr.force = L.k * delta;
        nr.stiffness = L.k;
        nr.energy = 0.5 * L.k * delta * delta;
      } else {
        nr = L.normal_response(delta);
      }
      double fjx = nr.force * nx, fjy = nr.force * ny, fjz = nr.force * nz;
      if constexpr (Rec) {
        e += nr.energy;
        fsum += nr.force;
        ++ncont;
      }
      if constexpr (Tang) {
        const Vec3 nrm(nx, ny, nz);
        Vec3 xi(xix[c], xiy[c], xiz[c]);
        rotate_spring(xi, nrm);
        const Vec3 wsum(ai[c] * wx[i] + aj[c] * wx[j], ai[c] * wy[i] + aj[c] * wy[j], ai[c] * wz[i] + aj[c] * wz[j]);
        const Vec3 v = Vec3(vx[j] - vx[i], vy[j] - vy[i], vz[j] - vz[i]) - wsum.cross(nrm);
        xi += (v - nrm * nrm.dot(v)) * tau;
        const TangentialResponse tr = L.tangential_response(xi, nr.force);
        xix[c] = xi.x(); xiy[c] = xi.y(); xiz[c] = xi.z();
        fjx += tr.force_on_j.x();
        fjy += tr.force_on_j.y();
        fjz += tr.force_on_j.z();
        const Vec3 ti = (ai[c] * nrm).cross(-tr.force_on_j);
        const Vec3 tj = (-aj[c] * nrm).cross(tr.force_on_j);
        tix += ti.x(); tiy += ti.y(); tiz += ti.z();
        tx[j] += tj.x(); ty[j] += tj.y(); tz[j] += tj.z();
        if constexpr (Rec) {
          e += tr.energy;
          nslide += tr.sliding;
        }
      }
      Fx[j] += fjx; Fy[j] += fjy; Fz[j] += fjz;
      fix -= fjx; fiy -= fjy; fiz -= fjz;
      if constexpr (Rec) {
        // 1/2 f^(j) r of the contact, for both particles (summed per layer below)
        const double wzz = 0.5 * fjz * dz, wxz = 0.5 * fjx * dz;
        Vzz[j] += wzz; Vxz[j] += wxz;
        vizz += wzz; vixz += wxz;
      }
    }
    if constexpr (Rec) {
      Vzz[i] += vizz;
      Vxz[i] += vixz;
    }
    Fx[i] += fix; Fy[i] += fiy; Fz[i] += fiz;
    if constexpr (Tang) {
      tx[i] += tix; ty[i] += tiy; tz[i] += tiz;
    }
  }
  opened += nopen;
  closed += nclose;
  if constexpr (Rec) {
    for (std::size_t k = 0; k < n; ++k) {
      const int l = p.layer[k];
      if (l < 0 || l >= n_layers) continue;
      szz[l] += Vzz[k] * inv_volume;
      sxz[l] += Vxz[k] * inv_volume;
    }
    energy = e;
    normal_force_sum = fsum;
    contacts = ncont;
    sliding = nslide;
  }
}

// The frictionless loop in two passes without write conflicts.  Pass 1, over
// the pairs: separation, overlap, the force on j and the virial of each pair
// into pair arrays (no stores to particles, so the loop vectorises; the
// touching flags as 0.0/1.0 so that every lane works on doubles).  Pass 2,
// over the particles: the force on p is the sum over the pairs with j = p (a
// list per particle) minus the sum over those with i = p (a contiguous run,
// pairs being sorted by i).
namespace {

struct PairPass {
  const std::uint32_t* __restrict pi;
  const std::uint32_t* __restrict pj;
  const double* __restrict ux;
  const double* __restrict uy;
  const double* __restrict uz;
  const double* __restrict d0x;
  const double* __restrict d0y;
  const double* __restrict d0z;
  const double* __restrict rsum;
  const double* __restrict bond;
  const double* __restrict told;
  const double* __restrict u4;      // rows (u_x, u_y, u_z, 0) per particle, 32-byte aligned [m]
  PairOut* __restrict out;
  double* __restrict now;
  std::size_t begin, end;  // the pairs [begin, end)
  double k;
  DemSimd simd;  // the version that runs (u4 is set unless generic)
  // results of the last pass
  double energy = 0.0, changes = 0.0;
};

// Pass 1 in three versions from one text (src/dem_pair_pass.inc): generic
// (x86-64 baseline, vectorised by the compiler), AVX2 (four pairs at a time)
// and AVX-512 (eight), chosen at run time.  The wide versions read the
// displacements as one 32-byte row (u_x, u_y, u_z, 0) per particle (a.u4)
// and transpose them in registers, and transpose the pair records back to
// store whole rows: the compiler's version of the generic loop moves every
// lane through scalar loads and stores.
namespace generic {
struct Lanes {
  using V = double;
  static constexpr std::size_t width = 1;
  static V set1(double x) { return x; }
  static V load(const double* p) { return *p; }
  static void store(double* p, V v) { *p = v; }
  static V sqrt(V x) { return std::sqrt(x); }
  static V positive(V delta, V& touching) {
    touching = delta > 0.0 ? 1.0 : 0.0;
    return delta > 0.0 ? delta : 0.0;
  }
  static void separation(const PairPass& a, std::size_t c, V& dx, V& dy, V& dz) {
    const std::uint32_t i = a.pi[c], j = a.pj[c];
    dx = a.d0x[c] + (a.ux[j] - a.ux[i]);
    dy = a.d0y[c] + (a.uy[j] - a.uy[i]);
    dz = a.d0z[c] + (a.uz[j] - a.uz[i]);
  }
  static void store_records(double* out, std::size_t c, V fx, V fz, V fy, V rz) {
    out[4 * c] = fx;
    out[4 * c + 1] = fz;
    out[4 * c + 2] = fy;
    out[4 * c + 3] = rz;
  }
  static double sum(V v) { return v; }
};
#include "forces/pair_pass.inc"
}  // namespace generic

#if defined(__x86_64__)
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
struct V {
  __m256d v;
};
inline V operator+(V a, V b) { return {_mm256_add_pd(a.v, b.v)}; }
inline V operator-(V a, V b) { return {_mm256_sub_pd(a.v, b.v)}; }
inline V operator*(V a, V b) { return {_mm256_mul_pd(a.v, b.v)}; }
inline V operator/(V a, V b) { return {_mm256_div_pd(a.v, b.v)}; }
struct Lanes {
  using V = avx2::V;
  static constexpr std::size_t width = 4;
  static V set1(double x) { return {_mm256_set1_pd(x)}; }
  static V load(const double* p) { return {_mm256_loadu_pd(p)}; }
  static void store(double* p, V v) { _mm256_storeu_pd(p, v.v); }
  static V sqrt(V x) { return {_mm256_sqrt_pd(x.v)}; }
  static V positive(V delta, V& touching) {
    const __m256d on = _mm256_cmp_pd(delta.v, _mm256_setzero_pd(), _CMP_GT_OQ);
    touching = {_mm256_and_pd(on, _mm256_set1_pd(1.0))};
    return {_mm256_and_pd(on, delta.v)};
  }
  static __m256d row_difference(const PairPass& a, std::size_t c) {  // (u_j - u_i, 0)
    return _mm256_sub_pd(_mm256_load_pd(a.u4 + 4 * std::size_t(a.pj[c])), _mm256_load_pd(a.u4 + 4 * std::size_t(a.pi[c])));
  }
  static void separation(const PairPass& a, std::size_t c, V& dx, V& dy, V& dz) {
    const __m256d u0 = row_difference(a, c), u1 = row_difference(a, c + 1);
    const __m256d u2 = row_difference(a, c + 2), u3 = row_difference(a, c + 3);
    const __m256d t0 = _mm256_unpacklo_pd(u0, u1), t1 = _mm256_unpackhi_pd(u0, u1);  // (x0 x1 z0 z1), (y0 y1 0 0)
    const __m256d t2 = _mm256_unpacklo_pd(u2, u3), t3 = _mm256_unpackhi_pd(u2, u3);
    dx = {_mm256_add_pd(_mm256_loadu_pd(a.d0x + c), _mm256_permute2f128_pd(t0, t2, 0x20))};
    dy = {_mm256_add_pd(_mm256_loadu_pd(a.d0y + c), _mm256_permute2f128_pd(t1, t3, 0x20))};
    dz = {_mm256_add_pd(_mm256_loadu_pd(a.d0z + c), _mm256_permute2f128_pd(t0, t2, 0x31))};
  }
  static void store_records(double* out, std::size_t c, V fx, V fz, V fy, V rz) {
    const __m256d w0 = _mm256_unpacklo_pd(fx.v, fz.v), w1 = _mm256_unpackhi_pd(fx.v, fz.v);  // (x0 z0 x2 z2), (x1 z1 x3 z3)
    const __m256d w2 = _mm256_unpacklo_pd(fy.v, rz.v), w3 = _mm256_unpackhi_pd(fy.v, rz.v);
    double* o = out + 4 * c;
    _mm256_store_pd(o, _mm256_permute2f128_pd(w0, w2, 0x20));
    _mm256_store_pd(o + 4, _mm256_permute2f128_pd(w1, w3, 0x20));
    _mm256_store_pd(o + 8, _mm256_permute2f128_pd(w0, w2, 0x31));
    _mm256_store_pd(o + 12, _mm256_permute2f128_pd(w1, w3, 0x31));
  }
  static double sum(V x) {
    alignas(32) double h[4];
    _mm256_store_pd(h, x.v);
    return (h[0] + h[1]) + (h[2] + h[3]);
  }
};
#include "forces/pair_pass.inc"
}  // namespace avx2
#pragma GCC pop_options

// GCC 12 warns about the undefined upper half in its own AVX-512 intrinsics
// (_mm512_undefined_pd in broadcast and insert): a false positive.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC push_options
#pragma GCC target("avx512f")
namespace avx512 {
struct V {
  __m512d v;
};
inline V operator+(V a, V b) { return {_mm512_add_pd(a.v, b.v)}; }
inline V operator-(V a, V b) { return {_mm512_sub_pd(a.v, b.v)}; }
inline V operator*(V a, V b) { return {_mm512_mul_pd(a.v, b.v)}; }
inline V operator/(V a, V b) { return {_mm512_div_pd(a.v, b.v)}; }
// Eight pairs: the rows of pairs (c, c+2), (c+1, c+3), (c+4, c+6), (c+5, c+7)
// share a register and are transposed there.  (On this class of CPU the
// square root and the division cost per 8 lanes what AVX2 costs per 4.)
struct Lanes {
  using V = avx512::V;
  static constexpr std::size_t width = 8;
  static V set1(double x) { return {_mm512_set1_pd(x)}; }
  static V load(const double* p) { return {_mm512_loadu_pd(p)}; }
  static void store(double* p, V v) { _mm512_storeu_pd(p, v.v); }
  static V sqrt(V x) { return {_mm512_sqrt_pd(x.v)}; }
  static V positive(V delta, V& touching) {
    const __mmask8 on = _mm512_cmp_pd_mask(delta.v, _mm512_setzero_pd(), _CMP_GT_OQ);
    touching = {_mm512_maskz_mov_pd(on, _mm512_set1_pd(1.0))};
    return {_mm512_maskz_mov_pd(on, delta.v)};
  }
  static __m512d rows(const double* u4, std::uint32_t p, std::uint32_t q) {
    return _mm512_insertf64x4(_mm512_broadcast_f64x4(_mm256_load_pd(u4 + 4 * std::size_t(p))),
                              _mm256_load_pd(u4 + 4 * std::size_t(q)), 1);
  }
  static __m512d row_differences(const PairPass& a, std::size_t p, std::size_t q) {  // (u_j - u_i, 0) of p | of q
    return _mm512_sub_pd(rows(a.u4, a.pj[p], a.pj[q]), rows(a.u4, a.pi[p], a.pi[q]));
  }
  static void separation(const PairPass& a, std::size_t c, V& dx, V& dy, V& dz) {
    const __m512d A = row_differences(a, c, c + 2), B = row_differences(a, c + 1, c + 3);
    const __m512d C = row_differences(a, c + 4, c + 6), D = row_differences(a, c + 5, c + 7);
    const __m512d t0 = _mm512_unpacklo_pd(A, B), t1 = _mm512_unpackhi_pd(A, B);  // (x0 x1 z0 z1 x2 x3 z2 z3), (y0 y1 0 0 y2 y3 0 0)
    const __m512d t2 = _mm512_unpacklo_pd(C, D), t3 = _mm512_unpackhi_pd(C, D);
    dx = {_mm512_add_pd(_mm512_loadu_pd(a.d0x + c), _mm512_shuffle_f64x2(t0, t2, 0x88))};
    dy = {_mm512_add_pd(_mm512_loadu_pd(a.d0y + c), _mm512_shuffle_f64x2(t1, t3, 0x88))};
    dz = {_mm512_add_pd(_mm512_loadu_pd(a.d0z + c), _mm512_shuffle_f64x2(t0, t2, 0xDD))};
  }
  static void store_records(double* out, std::size_t c, V fx, V fz, V fy, V rz) {
    const __m512i lo = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0);    // (a.l0, b.l0, a.l1, b.l1)
    const __m512i hi = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);  // (a.l2, b.l2, a.l3, b.l3)
    const __m512d w0 = _mm512_unpacklo_pd(fx.v, fz.v), w1 = _mm512_unpackhi_pd(fx.v, fz.v);  // (x0 z0 x2 z2 ..), (x1 z1 x3 z3 ..)
    const __m512d w2 = _mm512_unpacklo_pd(fy.v, rz.v), w3 = _mm512_unpackhi_pd(fy.v, rz.v);
    const __m512d r02 = _mm512_permutex2var_pd(w0, lo, w2), r46 = _mm512_permutex2var_pd(w0, hi, w2);
    const __m512d r13 = _mm512_permutex2var_pd(w1, lo, w3), r57 = _mm512_permutex2var_pd(w1, hi, w3);
    double* o = out + 4 * c;
    _mm256_store_pd(o, _mm512_castpd512_pd256(r02));
    _mm256_store_pd(o + 4, _mm512_castpd512_pd256(r13));
    _mm256_store_pd(o + 8, _mm512_extractf64x4_pd(r02, 1));
    _mm256_store_pd(o + 12, _mm512_extractf64x4_pd(r13, 1));
    _mm256_store_pd(o + 16, _mm512_castpd512_pd256(r46));
    _mm256_store_pd(o + 20, _mm512_castpd512_pd256(r57));
    _mm256_store_pd(o + 24, _mm512_extractf64x4_pd(r46, 1));
    _mm256_store_pd(o + 28, _mm512_extractf64x4_pd(r57, 1));
  }
  static double sum(V x) { return _mm512_reduce_add_pd(x.v); }
};
#include "forces/pair_pass.inc"
}  // namespace avx512
#pragma GCC pop_options
#pragma GCC diagnostic pop
#define GRAINWAVE_DEM_AVX2_DISPATCH 1
#endif

std::atomic<int> simd_allowed{int(DemSimd::avx512)};

DemSimd best_simd() {
#ifdef GRAINWAVE_DEM_AVX2_DISPATCH
  static const DemSimd cpu = __builtin_cpu_supports("avx512f") ? DemSimd::avx512
                             : __builtin_cpu_supports("avx2")  ? DemSimd::avx2
                                                               : DemSimd::generic;
  return DemSimd(std::min(int(cpu), simd_allowed.load(std::memory_order_relaxed)));
#else
  return DemSimd::generic;
#endif
}

bool use_avx2() { return best_simd() >= DemSimd::avx2; }

template <NormalModel M, bool Rec, bool Bond>
void pair_pass(PairPass& a) {
#ifdef GRAINWAVE_DEM_AVX2_DISPATCH
  switch (a.simd) {
    case DemSimd::avx512: return avx512::pair_pass<M, Rec, Bond>(a);
    case DemSimd::avx2: return avx2::pair_pass<M, Rec, Bond>(a);
    case DemSimd::generic: break;
  }
#endif
  generic::pair_pass<M, Rec, Bond>(a);
}

// Pass 2 over the particles [q0, q1): the force on q is the sum of the pair
// records with j = q minus those with i = q; with Rec also twice the
// virials, the sums of (f_x r_z, f_z r_z); kick != 0 applies the second half
// kick v += F/m kick.
struct ParticlePass {
  const std::uint32_t* __restrict is;  // pairs [is[q], is[q+1]) have i = q
  const std::uint32_t* __restrict js;  // pairs jl[js[q] .. js[q+1]) have j = q
  const std::uint32_t* __restrict jl;
  const PairOut* __restrict out;
  double* __restrict fx;
  double* __restrict fy;
  double* __restrict fz;
  double* __restrict vx;
  double* __restrict vy;
  double* __restrict vz;
  const double* __restrict inv_m;
  double* __restrict vir_zz;
  double* __restrict vir_xz;
  std::size_t q0, q1;
  double kick;
};

template <bool Rec>
__attribute__((always_inline)) inline void finish_particle(const ParticlePass& a, std::size_t q, double gx, double gy,
                                                           double gz, double vxz, double vzz) {
  a.fx[q] = gx; a.fy[q] = gy; a.fz[q] = gz;
  if (a.kick != 0.0) {  // the second half kick of the step
    a.vx[q] += gx * a.inv_m[q] * a.kick;
    a.vy[q] += gy * a.inv_m[q] * a.kick;
    a.vz[q] += gz * a.inv_m[q] * a.kick;
  }
  if constexpr (Rec) {
    a.vir_zz[q] = 0.5 * vzz;
    a.vir_xz[q] = 0.5 * vxz;
  }
}

template <bool Rec>
void particle_pass_generic(const ParticlePass& a) {
  const std::uint32_t* __restrict IS = a.is;
  const std::uint32_t* __restrict JS = a.js;
  const std::uint32_t* __restrict JL = a.jl;
  const PairOut* __restrict PO = a.out;
  for (std::size_t q = a.q0; q < a.q1; ++q) {
    // (f_x, f_z) and (f_y, r_z) summed over the pairs with j = q and with i = q;
    // vir = sum of (f_x r_z, f_z r_z) over both, 2 x the virials
    v2d jxz = {0.0, 0.0}, jy = {0.0, 0.0}, ixz = {0.0, 0.0}, iy = {0.0, 0.0}, vir = {0.0, 0.0};
    for (std::uint32_t k = JS[q]; k < JS[q + 1]; ++k) {
      const std::uint32_t c = JL[k];
      const v2d f = PO[c].fxz, b = PO[c].fy_rz;
      jxz += f;
      jy += b;
      if constexpr (Rec) vir += f * __builtin_shuffle(b, kHigh);
    }
    for (std::uint32_t c = IS[q]; c < IS[q + 1]; ++c) {
      const v2d f = PO[c].fxz, b = PO[c].fy_rz;
      ixz += f;
      iy += b;
      if constexpr (Rec) vir += f * __builtin_shuffle(b, kHigh);
    }
    finish_particle<Rec>(a, q, jxz[0] - ixz[0], jy[0] - iy[0], jxz[1] - ixz[1], vir[0], vir[1]);
  }
}

#if defined(__x86_64__)
// The same sums with one 32-byte record (f_x, f_z, f_y, r_z) per load; the
// same additions in the same order, so the same results to the bit.
template <bool Rec>
__attribute__((target("avx2"))) void particle_pass_avx2(const ParticlePass& a) {
  const std::uint32_t* __restrict IS = a.is;
  const std::uint32_t* __restrict JS = a.js;
  const std::uint32_t* __restrict JL = a.jl;
  const double* __restrict PO = reinterpret_cast<const double*>(a.out);
  for (std::size_t q = a.q0; q < a.q1; ++q) {
    __m256d J = _mm256_setzero_pd(), I = _mm256_setzero_pd(), V = _mm256_setzero_pd();
    for (std::uint32_t k = JS[q]; k < JS[q + 1]; ++k) {
      const __m256d r = _mm256_load_pd(PO + 4 * std::size_t(JL[k]));
      J = _mm256_add_pd(J, r);
      if constexpr (Rec) V = _mm256_add_pd(V, _mm256_mul_pd(r, _mm256_permute4x64_pd(r, 0xFF)));
    }
    for (std::uint32_t c = IS[q]; c < IS[q + 1]; ++c) {
      const __m256d r = _mm256_load_pd(PO + 4 * std::size_t(c));
      I = _mm256_add_pd(I, r);
      if constexpr (Rec) V = _mm256_add_pd(V, _mm256_mul_pd(r, _mm256_permute4x64_pd(r, 0xFF)));
    }
    alignas(32) double g[4], v[4];
    _mm256_store_pd(g, _mm256_sub_pd(J, I));
    if constexpr (Rec) _mm256_store_pd(v, V);
    finish_particle<Rec>(a, q, g[0], g[2], g[1], Rec ? v[0] : 0.0, Rec ? v[1] : 0.0);
  }
}
#endif

template <bool Rec>
void particle_pass(const ParticlePass& a) {
#ifdef GRAINWAVE_DEM_AVX2_DISPATCH
  if (use_avx2()) return particle_pass_avx2<Rec>(a);
#endif
  particle_pass_generic<Rec>(a);
}

}  // namespace

DemSimd set_dem_simd(DemSimd allowed) { return DemSimd(simd_allowed.exchange(int(allowed))); }
DemSimd dem_simd() { return best_simd(); }

template <NormalModel M, bool Rec, bool Bond>
void Dem::Impl::kernel_frictionless(double kick) {
  const std::size_t m = pi.size();
  if (!told_valid) {
    for (std::size_t c = 0; c < m; ++c) told_d[c] = touch[c];
    told_valid = true;
  }
  const DemSimd simd = best_simd();
  PairPass a{pi.data(), pj.data(), ux.data(), uy.data(), uz.data(), d0x.data(), d0y.data(), d0z.data(),
             rsum.data(), bond.data(), told_d.data(),
             simd == DemSimd::generic ? nullptr : pack_u4(),  // rows only for the wide versions
             aligned_out(), now_d.data(), 0, 0,
             M == NormalModel::linear ? law.k : law.k_hertz, simd};
  double energy_sum = 0.0, changes = 0.0;
  const std::uint32_t* __restrict IS = istart.data();
  const std::uint32_t* __restrict JS = jstart.data();
  const std::uint32_t* __restrict JL = jlist.data();
  double* __restrict Fx = fx.data();
  double* __restrict Fy = fy.data();
  double* __restrict Fz = fz.data();
  double* __restrict Vx = vx.data();
  double* __restrict Vy = vy.data();
  double* __restrict Vz = vz.data();
  const double* __restrict IM = inv_m.data();
  if constexpr (Rec) {
    virial_zz.resize(n);
    virial_xz.resize(n);
  }
  double* __restrict VirZ = virial_zz.data();
  double* __restrict VirX = virial_xz.data();
  // Blocks of particles, so that the pair results are still in cache when
  // they are summed: after pass 1 over the pairs with i < q1, every pair of a
  // particle q < q1 is done (j > i for every pair).
  constexpr std::size_t block = 64;
  for (std::size_t q0 = 0; q0 < n; q0 += block) {
    const std::size_t q1 = std::min(n, q0 + block);
    a.begin = IS[q0];
    a.end = IS[q1];
    pair_pass<M, Rec, Bond>(a);
    energy_sum += a.energy;
    changes += a.changes;
    // Pass 2: forces (and virials) per particle.
    particle_pass<Rec>(ParticlePass{IS, JS, JL, a.out, Fx, Fy, Fz, Vx, Vy, Vz, IM, VirZ, VirX, q0, q1, kick});
  }
  if constexpr (Rec) record_sums();
  if (!Bond && changes > 0.0) {
    // some pair opened or closed: the flags and counters, pair by pair
    for (std::size_t c = 0; c < m; ++c) {
      const std::uint8_t now = now_d[c] > 0.5, before = touch[c];
      opened += before & (now ^ 1);
      closed += now & (before ^ 1);
      ever[c] |= before ^ now;
      touch[c] = now;
    }
    std::swap(now_d, told_d);
  }
  if constexpr (Rec) {
    energy = energy_sum;
    sliding = 0;
    if (want_totals) {
      // totals of the contacts (dem_forces), from the pair forces: |f^(j)| = f_n (bonded: |f_n|)
      double fsum = 0.0;
      std::int64_t nc = 0;
      for (std::size_t c = 0; c < m; ++c) {
        if (!(Bond ? bond[c] != 0.0 : touch[c] != 0)) continue;
        ++nc;
        const v2d a = pout[c].fxz, b = pout[c].fy_rz;
        fsum += std::sqrt(a[0] * a[0] + b[0] * b[0] + a[1] * a[1]);
      }
      contacts = nc;
      normal_force_sum = fsum;
    }
  }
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

void Dem::Impl::record_sums() {
  for (auto* v : {&szz, &sxz, &lsum_uz, &lsum_ux, &lsum_vz, &lsum_vx}) v->assign(n_layers, 0.0);
  const double* __restrict VirZ = virial_zz.data();
  const double* __restrict VirX = virial_xz.data();
  const double* __restrict Ux = ux.data();
  const double* __restrict Uz = uz.data();
  const double* __restrict Vx = vx.data();
  const double* __restrict Vy = vy.data();
  const double* __restrict Vz = vz.data();
  const double* __restrict Wx = wx.data();
  const double* __restrict Wy = wy.data();
  const double* __restrict Wz = wz.data();
  const double* __restrict Mv = move.data();
  const double* __restrict Mass = p.mass.data();
  const double* __restrict Inert = p.inertia.data();
  if (layers_sorted) {
    for (int l = 0; l < n_layers; ++l) {
      double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0, a4 = 0.0, a5 = 0.0;
#pragma omp simd reduction(+ : a0, a1, a2, a3, a4, a5)
      for (std::size_t q = layer_begin[l]; q < layer_begin[l + 1]; ++q) {
        a0 += VirZ[q]; a1 += VirX[q]; a2 += Uz[q]; a3 += Ux[q]; a4 += Vz[q]; a5 += Vx[q];
      }
      szz[l] = a0 * inv_volume;
      sxz[l] = a1 * inv_volume;
      lsum_uz[l] = a2; lsum_ux[l] = a3; lsum_vz[l] = a4; lsum_vx[l] = a5;
    }
  } else {
    for (std::size_t q = 0; q < n; ++q) {
      const int l = p.layer[q];
      if (l < 0 || l >= n_layers) continue;
      szz[l] += VirZ[q] * inv_volume;
      sxz[l] += VirX[q] * inv_volume;
      lsum_uz[l] += Uz[q]; lsum_ux[l] += Ux[q]; lsum_vz[l] += Vz[q]; lsum_vx[l] += Vx[q];
    }
  }
  double kin = 0.0;
#pragma omp simd reduction(+ : kin)
  for (std::size_t q = 0; q < n; ++q)
    kin += Mv[q] * (0.5 * Mass[q] * (Vx[q] * Vx[q] + Vy[q] * Vy[q] + Vz[q] * Vz[q]) +
                    0.5 * Inert[q] * (Wx[q] * Wx[q] + Wy[q] * Wy[q] + Wz[q] * Wz[q]));
  kin_rec = kin;
  rec_sums_valid = true;
  lsums_valid = true;
}

void Dem::Impl::reference_kernel(double tau, bool record) {
  sync_packing();
  cl.touching.assign(pi.size(), 0);
  std::vector<Vec3> v(n), w(n);
  for (std::size_t i = 0; i < n; ++i) {
    v[i] = Vec3(vx[i], vy[i], vz[i]);
    w[i] = Vec3(wx[i], wy[i], wz[i]);
  }
  const SpringRates rates{v, w, tau};
  ForceField ff;
  compute_forces(p, law, cl, ff, &rates);
  for (std::size_t i = 0; i < n; ++i) {
    fx[i] = ff.force[i].x(); fy[i] = ff.force[i].y(); fz[i] = ff.force[i].z();
    tx[i] = ff.torque[i].x(); ty[i] = ff.torque[i].y(); tz[i] = ff.torque[i].z();
  }
  for (std::size_t c = 0; c < pi.size(); ++c) {
    const std::uint8_t now = cl.touching[c], before = touch[c];
    opened += before & (now ^ 1);
    closed += now & (before ^ 1);
    ever[c] |= before ^ now;
    touch[c] = now;
    xix[c] = cl.xi[c].x(); xiy[c] = cl.xi[c].y(); xiz[c] = cl.xi[c].z();
  }
  if (record) {
    energy = ff.energy;
    normal_force_sum = ff.normal_force_sum;
    contacts = std::int64_t(ff.contacts);
    sliding = std::int64_t(ff.sliding);
    // Layer stress exactly as analyse_structure computes it.
    std::fill(szz.begin(), szz.end(), 0.0);
    std::fill(sxz.begin(), sxz.end(), 0.0);
    for (std::size_t c = 0; c < pi.size(); ++c) {
      if (!touch[c]) continue;
      const Vec3 d = p.separation(pi[c], pj[c]);
      const double r = d.norm();
      Vec3 fj = law.normal_response(rsum[c] - r).force * (d / r);
      if (law.tangential) fj += -law.k_t * cl.xi[c];
      for (int l : {li[c], lj[c]}) {
        if (l < 0) continue;
        szz[l] += 0.5 * fj.z() * d.z() * inv_volume;
        sxz[l] += 0.5 * fj.x() * d.z() * inv_volume;
      }
    }
  }
}

bool Dem::Impl::evaluate(double tau, bool record, double kick) {
  ++evaluations;
  rec_sums_valid = false;
  if (reference) {
    reference_kernel(tau, record);
    return false;
  }
  const bool lin = law.normal == NormalModel::linear;
  using NM = NormalModel;
  if (law.tangential) {
    if (bonded) record ? kernel<NM::linear, true, true, true>(tau) : kernel<NM::linear, true, false, true>(tau);
    else if (lin) record ? kernel<NM::linear, true, true, false>(tau) : kernel<NM::linear, true, false, false>(tau);
    else record ? kernel<NM::hertz, true, true, false>(tau) : kernel<NM::hertz, true, false, false>(tau);
    told_valid = false;
    return false;
  }
  const double h = kick;
  if (bonded) record ? kernel_frictionless<NM::linear, true, true>(h) : kernel_frictionless<NM::linear, false, true>(h);
  else if (lin) record ? kernel_frictionless<NM::linear, true, false>(h) : kernel_frictionless<NM::linear, false, false>(h);
  else record ? kernel_frictionless<NM::hertz, true, false>(h) : kernel_frictionless<NM::hertz, false, false>(h);
  return kick != 0.0;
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
    s.n = packing.size();
    s.n_layers = packing.nz + 2;
    s.inv_volume = 1.0 / (packing.box.lx * packing.box.ly * packing.layer_spacing);
    const std::size_t n = s.n;
    for (auto* a : {&s.ux, &s.uy, &s.uz, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz, &s.fx, &s.fy, &s.fz, &s.tx,
                    &s.ty, &s.tz, &s.ubx, &s.uby, &s.ubz})
      a->assign(n, 0.0);
    s.inv_m.assign(n, 0.0);
    s.inv_I.assign(n, 0.0);
    s.move.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      s.ux[i] = packing.u[i].x(); s.uy[i] = packing.u[i].y(); s.uz[i] = packing.u[i].z();
      if (!packing.fixed[i]) {
        s.inv_m[i] = 1.0 / packing.mass[i];
        s.inv_I[i] = 1.0 / packing.inertia[i];
        s.move[i] = 1.0;
      }
    }
    s.szz.assign(s.n_layers, 0.0);
    s.sxz.assign(s.n_layers, 0.0);
    s.cl.build(s.p);
    if (contacts && law.tangential) {
      std::unordered_map<std::uint64_t, Vec3> hist;
      for (std::size_t c = 0; c < contacts->pairs.size() && c < contacts->xi.size(); ++c)
        hist.emplace(pair_key(contacts->pairs[c].i, contacts->pairs[c].j), contacts->xi[c]);
      for (std::size_t c = 0; c < s.cl.pairs.size(); ++c) {
        auto it = hist.find(pair_key(s.cl.pairs[c].i, s.cl.pairs[c].j));
        if (it != hist.end()) s.cl.xi[c] = it->second;
      }
    }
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
bool Dem::bonded() const { return impl_->bonded; }

void Dem::set_velocity(std::size_t i, const Vec3& v) {
  impl_->rec_sums_valid = false;
  impl_->vx[i] = v.x(); impl_->vy[i] = v.y(); impl_->vz[i] = v.z();
}
void Dem::set_angular_velocity(std::size_t i, const Vec3& w) {
  impl_->wx[i] = w.x(); impl_->wy[i] = w.y(); impl_->wz[i] = w.z();
}

void Dem::drive(std::vector<std::uint32_t> particles, std::function<Vec3(double)> displacement) {
  for (auto i : particles)
    if (!impl_->p.fixed[i]) throw std::invalid_argument("DEM: only fixed particles can be driven (particle " + std::to_string(i) + " is mobile)");
  impl_->driven = std::move(particles);
  impl_->drive_u = std::move(displacement);
}

void Dem::advance(double tau, bool record) {
  Impl& s = *impl_;
  const double h = 0.5 * tau;
  const std::size_t n = s.n;
  double dmax2 = 0.0;
  s.rec_sums_valid = false;
  {
    double* __restrict Vx = s.vx.data();
    double* __restrict Vy = s.vy.data();
    double* __restrict Vz = s.vz.data();
    double* __restrict Ux = s.ux.data();
    double* __restrict Uy = s.uy.data();
    double* __restrict Uz = s.uz.data();
    const double* __restrict Fx = s.fx.data();
    const double* __restrict Fy = s.fy.data();
    const double* __restrict Fz = s.fz.data();
    const double* __restrict IM = s.inv_m.data();
    const double* __restrict Mv = s.move.data();
    const double* __restrict Bx = s.ubx.data();
    const double* __restrict By = s.uby.data();
    const double* __restrict Bz = s.ubz.data();
#pragma omp simd reduction(max : dmax2)
    for (std::size_t i = 0; i < n; ++i) {
      Vx[i] += Fx[i] * IM[i] * h;
      Vy[i] += Fy[i] * IM[i] * h;
      Vz[i] += Fz[i] * IM[i] * h;
      Ux[i] += Mv[i] * Vx[i] * tau;
      Uy[i] += Mv[i] * Vy[i] * tau;
      Uz[i] += Mv[i] * Vz[i] * tau;
      const double ex = Ux[i] - Bx[i], ey = Uy[i] - By[i], ez = Uz[i] - Bz[i];
      const double e2 = ex * ex + ey * ey + ez * ez;
      dmax2 = e2 > dmax2 ? e2 : dmax2;
    }
  }
  if (s.law.tangential)
    for (std::size_t i = 0; i < n; ++i) {
      s.wx[i] += s.tx[i] * s.inv_I[i] * h;
      s.wy[i] += s.ty[i] * s.inv_I[i] * h;
      s.wz[i] += s.tz[i] * s.inv_I[i] * h;
    }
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
  const bool kicked = s.evaluate(tau, record, h);
  for (std::size_t k = 0; k < s.driven.size(); ++k) {
    const std::uint32_t i = s.driven[k];
    s.work -= 0.5 * Vec3(s.fx[i], s.fy[i], s.fz[i]).dot(du[k]);
  }
  if (!kicked)
    for (std::size_t i = 0; i < n; ++i) {
      s.vx[i] += s.fx[i] * s.inv_m[i] * h;
      s.vy[i] += s.fy[i] * s.inv_m[i] * h;
      s.vz[i] += s.fz[i] * s.inv_m[i] * h;
    }
  if (s.law.tangential)
    for (std::size_t i = 0; i < n; ++i) {
      s.wx[i] += s.tx[i] * s.inv_I[i] * h;
      s.wy[i] += s.ty[i] * s.inv_I[i] * h;
      s.wz[i] += s.tz[i] * s.inv_I[i] * h;
    }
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

// ---------------------------------------------------------------------------

void dem_forces(const Packing& p, const ContactLaw& law, ContactList& contacts, ForceField& out,
                const SpringRates* rates) {
  // Integrator state set up from the packing and list as given (no rebuild).
  Dem::Impl s(p, law, contacts);
  s.n = p.size();
  s.n_layers = p.nz + 2;
  s.inv_volume = 1.0 / (p.box.lx * p.box.ly * p.layer_spacing);
  const std::size_t n = s.n;
  for (auto* a : {&s.ux, &s.uy, &s.uz, &s.vx, &s.vy, &s.vz, &s.wx, &s.wy, &s.wz, &s.fx, &s.fy, &s.fz, &s.tx, &s.ty,
                  &s.tz, &s.ubx, &s.uby, &s.ubz})
    a->assign(n, 0.0);
  s.inv_m.assign(n, 0.0);
  s.inv_I.assign(n, 0.0);
  s.move.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    s.ux[i] = p.u[i].x(); s.uy[i] = p.u[i].y(); s.uz[i] = p.u[i].z();
    if (rates) {
      s.vx[i] = rates->velocity[i].x(); s.vy[i] = rates->velocity[i].y(); s.vz[i] = rates->velocity[i].z();
      s.wx[i] = rates->angular_velocity[i].x(); s.wy[i] = rates->angular_velocity[i].y();
      s.wz[i] = rates->angular_velocity[i].z();
    }
  }
  s.szz.assign(s.n_layers, 0.0);
  s.sxz.assign(s.n_layers, 0.0);
  s.load_pairs();
  s.touch.assign(s.pi.size(), 0);
  s.ever.assign(s.pi.size(), 0);
  s.want_totals = true;
  s.evaluate(rates ? rates->dt : 0.0, true);
  out.force.assign(n, Vec3::Zero());
  out.torque.assign(n, Vec3::Zero());
  for (std::size_t i = 0; i < n; ++i) {
    out.force[i] = Vec3(s.fx[i], s.fy[i], s.fz[i]);
    out.torque[i] = Vec3(s.tx[i], s.ty[i], s.tz[i]);
  }
  out.energy = s.energy;
  out.contacts = std::size_t(s.contacts);
  out.sliding = std::size_t(s.sliding);
  out.normal_force_sum = s.normal_force_sum;
  contacts.touching = s.touch;
  contacts.xi.resize(s.pi.size());
  for (std::size_t c = 0; c < s.pi.size(); ++c) contacts.xi[c] = Vec3(s.xix[c], s.xiy[c], s.xiz[c]);
}

// ---------------------------------------------------------------------------

PulseResult run_pulse(const Packing& packing, const ContactLaw& law, const PulseOptions& o,
                      const ContactList* contacts) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("pulse: " + what); };
  law.validate();
  const SourceOptions& src = o.source;
  if (!(o.duration > 0.0)) bad("duration must be > 0 s, got " + num(o.duration));
  if (o.record && !(o.record_interval > 0.0)) bad("record_interval must be > 0 s, got " + num(o.record_interval));
  if (!(o.dt >= 0.0)) bad("dt must be >= 0 s (0 = default tc/dt_divisor), got " + num(o.dt));
  if (o.dt == 0.0 && !(o.dt_divisor > 0.0)) bad("dt_divisor must be > 0, got " + num(o.dt_divisor));
  if (!(o.stability_margin > 0.0 && o.stability_margin <= 1.0)) bad("stability_margin must be in (0, 1], got " + num(o.stability_margin));
  if (!(o.energy_tolerance > 0.0)) bad("energy_tolerance must be > 0");
  if (src.kind == SourceKind::velocity_pulse) {
    if (src.layer < 1 || src.layer > packing.nz) bad("source layer must be a mobile layer 1.." + std::to_string(packing.nz) + ", got " + std::to_string(src.layer));
    if (!std::isfinite(src.velocity)) bad("source velocity must be finite");
  } else {
    if (!(src.frequency > 0.0)) bad("tone burst frequency must be > 0 Hz, got " + num(src.frequency));
    if (!(src.cycles > 0.0)) bad("tone burst cycles must be > 0, got " + num(src.cycles));
    if (!std::isfinite(src.amplitude)) bad("tone burst amplitude must be finite");
  }

  PulseResult res;
  res.n_layers = packing.nz + 2;
  res.layer_spacing = packing.layer_spacing;
  res.record_interval = o.record ? o.record_interval : 0.0;
  res.particles = packing.size();

  ContactList cl(o.skin);
  cl.build(packing);
  res.tc = mean_contact_duration(packing, law, cl);
  res.omega_max_estimate = omega_max_estimate(packing, law, cl);
  res.dt_limit = o.stability_margin * 2.0 / res.omega_max_estimate;
  res.dt = o.dt > 0.0 ? o.dt : res.tc / o.dt_divisor;
  if (o.check_stability && !(res.dt < res.dt_limit))
    bad("time step dt = " + num(res.dt) + " s is beyond the stability limit: velocity Verlet needs dt < 2/w_max, "
        "with w_max <= " + num(res.omega_max_estimate) + " rad/s (Gershgorin bound) and margin " +
        num(o.stability_margin) + " the limit is dt < " + num(res.dt_limit) + " s; use a smaller dt");

  if (!o.unilateral && law.normal != NormalModel::linear)
    bad("bonded contacts (unilateral = false) need the linear normal law: the Hertz law has no continuation "
        "through zero overlap; use normal = linear or unilateral = true");
  if (!o.unilateral && o.reference_forces) bad("bonded contacts (unilateral = false) need reference_forces = false");
  Dem dem(packing, law, res.dt, o.skin, o.reference_forces, contacts ? contacts : nullptr);
  if (!o.unilateral) dem.bond_contacts();
  Dem::Impl& s = *dem.impl_;
  res.sigma_zz_static.assign(s.szz.begin(), s.szz.end());
  res.sigma_xz_static.assign(s.sxz.begin(), s.sxz.end());
  res.contacts_initial = dem.touching();

  const Vec3 dir = src.polarisation == Polarisation::P ? Vec3(0, 0, 1) : Vec3(1, 0, 0);
  if (src.kind == SourceKind::velocity_pulse) {
    for (std::size_t i = 0; i < packing.size(); ++i)
      if (packing.layer[i] == src.layer && !packing.fixed[i]) dem.set_velocity(i, src.velocity * dir);
  } else {
    std::vector<std::uint32_t> wall;
    for (std::size_t i = 0; i < packing.size(); ++i)
      if (packing.layer[i] == 0 && packing.fixed[i]) wall.push_back(std::uint32_t(i));
    if (wall.empty()) bad("tone burst: the packing has no fixed layer 0 to drive");
    const double f = src.frequency, A = src.amplitude, tb = src.cycles / src.frequency;
    const Vec3 u0 = packing.u[wall.front()];
    dem.drive(wall, [=](double t) -> Vec3 {
      if (t <= 0.0 || t >= tb) return u0;
      const double w = std::sin(std::numbers::pi * t / tb);
      return u0 + A * w * w * std::sin(2.0 * std::numbers::pi * f * t) * dir;
    });
    // All wall particles share one displacement; keep them in their own places.
    std::vector<Vec3> base(wall.size());
    for (std::size_t k = 0; k < wall.size(); ++k) base[k] = packing.u[wall[k]];
    bool same = true;
    for (const Vec3& b : base) same = same && b == u0;
    if (!same) bad("tone burst: the wall particles must share one initial displacement");
  }

  const double E0 = dem.potential_energy() + dem.kinetic_energy();
  const double ke0 = dem.kinetic_energy();
  double wmax = 0.0;
  std::int64_t open_prev = 0, close_prev = 0;
  const int L = res.n_layers;
  std::vector<double> cnt(L, 0.0);
  for (std::size_t i = 0; i < packing.size(); ++i) cnt[packing.layer[i]] += 1.0;

  auto check = [&](double t, double ke, double pe, double w) -> bool {
    wmax = std::max(wmax, std::abs(w));
    res.injected_energy = ke0 + wmax;
    if (!std::isfinite(ke) || !std::isfinite(pe)) {
      res.message = "blow-up at t = " + num(t) + " s: energy is not finite; reduce dt (now " + num(res.dt) + " s)";
      return false;
    }
    if (res.injected_energy > 0.0) {
      // Sliding contacts dissipate: with tangential springs only an energy
      // gain signals an unstable integration; without them any drift does.
      const double balance = (ke + pe - E0 - w) / res.injected_energy;
      const double err = law.tangential ? std::max(0.0, balance) : std::abs(balance);
      res.max_energy_error = std::max(res.max_energy_error, err);
      if (err > o.energy_tolerance) {
        res.message = "blow-up at t = " + num(t) + " s: energy error " +
                      std::string(law.tangential ? "(gain) E - E0 - W" : "|E - E0 - W|") + " = " + num(err) +
                      " x injected energy exceeds the tolerance " + num(o.energy_tolerance) + "; reduce dt (now " +
                      num(res.dt) + " s)";
        return false;
      }
    }
    return true;
  };
  // One recorded state: the layer arrays, energies, source work and the
  // cumulative clapping counts, at a grid time (or, split sampling, at t_s).
  struct Frame {
    std::vector<double> szz, sxz, uz, ux, vz, vx;
    double ke = 0.0, pe = 0.0, w = 0.0;
    std::int64_t opened = 0, closed = 0;
  };
  auto capture = [&](Frame& f) {
    f.szz = s.szz;
    f.sxz = s.sxz;
    if (s.rec_sums_valid && s.lsums_valid) {  // summed by the force loop: take them
      f.uz.swap(s.lsum_uz); f.ux.swap(s.lsum_ux); f.vz.swap(s.lsum_vz); f.vx.swap(s.lsum_vx);
      s.lsums_valid = false;
    } else {
    for (auto* a : {&f.uz, &f.ux, &f.vz, &f.vx}) a->assign(L, 0.0);
    // particles are stored layer by layer: sum runs of one layer in registers
    int cur = s.n ? s.p.layer[0] : 0;
    double az = 0.0, ax = 0.0, bz = 0.0, bx = 0.0;
    auto flush = [&]() {
      if (cur >= 0 && cur < L) {
        f.uz[cur] += az; f.ux[cur] += ax; f.vz[cur] += bz; f.vx[cur] += bx;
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
    for (int l = 0; l < L; ++l)
      if (cnt[l] > 0)
        for (auto* a : {&f.uz, &f.ux, &f.vz, &f.vx}) (*a)[l] /= cnt[l];
    f.ke = dem.kinetic_energy();
    f.pe = dem.potential_energy();
    f.w = dem.source_work();
    f.opened = dem.opened();
    f.closed = dem.closed();
  };
  auto push = [&](double t, const Frame& f) -> bool {
    const bool ok = check(t, f.ke, f.pe, f.w);
    if (!std::isfinite(f.ke) || !std::isfinite(f.pe)) return false;
    res.time.push_back(t);
    for (auto [dst, src] : {std::pair{&res.sigma_zz, &f.szz}, std::pair{&res.sigma_xz, &f.sxz},
                            std::pair{&res.u_z, &f.uz}, std::pair{&res.u_x, &f.ux}, std::pair{&res.v_z, &f.vz},
                            std::pair{&res.v_x, &f.vx}})
      dst->insert(dst->end(), src->begin(), src->end());
    res.kinetic.push_back(f.ke);
    res.potential.push_back(f.pe);
    res.source_work.push_back(f.w);
    res.opened.push_back(f.opened - open_prev);
    res.closed.push_back(f.closed - close_prev);
    open_prev = f.opened;
    close_prev = f.closed;
    ++res.n_samples;
    return ok;
  };
  Frame tmp;
  auto record = [&](double t) -> bool {
    capture(tmp);
    return push(t, tmp);
  };

  if (o.record) {
    const std::size_t ns = std::size_t(std::floor(o.duration / o.record_interval + 1e-9)) + 1;
    for (auto* a : {&res.sigma_zz, &res.sigma_xz, &res.u_z, &res.u_x, &res.v_z, &res.v_x}) {
      a->reserve(ns * L);
    }
    for (auto* a : {&res.time, &res.kinetic, &res.potential, &res.source_work}) a->reserve(ns);
  }
  const auto start = std::chrono::steady_clock::now();
  const double T = o.duration, dt = res.dt;
  const long n_steps = long(std::ceil(T / dt - 1e-9));
  const long n_samples = o.record ? long(std::floor(T / o.record_interval + 1e-9)) : -1;
  const double eps = 1e-9 * dt;
  // progress: about every 2 % of the regular steps, then once at the end
  const long progress_every = std::max(1L, long(std::ceil(double(n_steps) / 50.0)));
  auto report_progress = [&](long step) {
    if (o.progress && step < n_steps && step % progress_every == 0) o.progress(std::min(dem.time(), T), T);
  };
  bool ok = true;
  if (o.record && o.sampling == Sampling::interpolate) {
    // Regular steps only; samples by 6-point Lagrange interpolation of the
    // grid frames t_k = k dt (see dem.hpp).
    constexpr int P = 6, R = 8;  // stencil points, ring of frames
    std::vector<Frame> ring(R);
    auto frame = [&](long k) -> Frame& { return ring[std::size_t(k % R)]; };
    struct Stencil {
      long k0 = 0, last = 0, floor = 0;  // first and last grid index used; grid index <= t_s
      bool on_grid = false;
      double x = 0.0;  // (t_s - t_k0) / dt
    };
    auto stencil = [&](long sidx) {
      Stencil st;
      const double g = double(sidx) * o.record_interval / dt;
      const double gr = std::round(g);
      if (std::abs(g - gr) <= 1e-9) {
        st.on_grid = true;
        st.k0 = st.last = st.floor = long(gr);
        return st;
      }
      st.floor = long(std::floor(g));
      st.k0 = std::max(0L, st.floor - (P / 2 - 1));
      st.last = st.k0 + P - 1;
      st.x = g - double(st.k0);
      return st;
    };
    Frame out = Frame{};
    for (auto* a : {&out.szz, &out.sxz, &out.uz, &out.ux, &out.vz, &out.vx}) a->assign(L, 0.0);
    auto emit = [&](long sidx, const Stencil& st) -> bool {
      const double ts = double(sidx) * o.record_interval;
      if (st.on_grid) return push(ts, frame(st.k0));
      double wgt[P];
      for (int q = 0; q < P; ++q) {
        double w = 1.0;
        for (int r = 0; r < P; ++r)
          if (r != q) w *= (st.x - r) / double(q - r);
        wgt[q] = w;
      }
      for (auto m : {&Frame::szz, &Frame::sxz, &Frame::uz, &Frame::ux, &Frame::vz, &Frame::vx}) {
        std::vector<double>& dst = out.*m;
        std::fill(dst.begin(), dst.end(), 0.0);
        for (int q = 0; q < P; ++q) {
          const std::vector<double>& src = frame(st.k0 + q).*m;
          for (int l = 0; l < L; ++l) dst[l] += wgt[q] * src[l];
        }
      }
      out.ke = out.pe = out.w = 0.0;
      for (int q = 0; q < P; ++q) {
        const Frame& f = frame(st.k0 + q);
        out.ke += wgt[q] * f.ke;
        out.pe += wgt[q] * f.pe;
        out.w += wgt[q] * f.w;
      }
      out.opened = frame(st.floor).opened;
      out.closed = frame(st.floor).closed;
      return push(ts, out);
    };
    // the grid frames some stencil uses (all of them unless the interval is long)
    std::vector<std::uint8_t> needed;
    for (long sidx = 0; sidx <= n_samples; ++sidx) {
      const Stencil q = stencil(sidx);
      if (std::size_t(q.last) >= needed.size()) needed.resize(std::size_t(q.last) + 1, 0);
      for (long k = q.k0; k <= q.last; ++k) needed[std::size_t(k)] = 1;
      needed[std::size_t(q.floor)] = 1;
    }
    capture(frame(0));
    long next = 0;
    Stencil st = stencil(0);
    auto emit_ready = [&](long k) {
      while (ok && next <= n_samples && st.last <= k) {
        ok = emit(next, st);
        if (++next <= n_samples) st = stencil(next);
      }
    };
    emit_ready(0);
    for (long step = 0; ok && (next <= n_samples || step < n_steps); ++step) {
      report_progress(step);
      const std::size_t k = std::size_t(step + 1);
      const bool need = k < needed.size() && needed[k];
      const bool chk = !need && o.check_steps > 0 && (step + 1) % o.check_steps == 0;
      dem.advance(dt, need || chk);
      ++res.steps;
      if (need) {
        capture(frame(step + 1));
        emit_ready(step + 1);
      } else if (chk) {
        ok = check(dem.time(), dem.kinetic_energy(), dem.potential_energy(), dem.source_work());
      }
    }
  } else {
    if (o.record) ok = record(0.0);
    long next = 1;  // next sample index
    for (long step = 0; ok && step < n_steps; ++step) {
      report_progress(step);
      const double t_end = std::min(double(step + 1) * dt, T);
      while (ok && next <= n_samples && double(next) * o.record_interval < t_end - eps) {
        const double ts = double(next) * o.record_interval;
        dem.advance(ts - dem.time(), true);
        ok = record(ts);
        ++next;
      }
      if (!ok) break;
      const bool rec = next <= n_samples && std::abs(double(next) * o.record_interval - t_end) <= eps;
      const bool chk = !o.record && o.check_steps > 0 && (step + 1) % o.check_steps == 0;
      dem.advance(t_end - dem.time(), rec || chk || step + 1 == n_steps);
      ++res.steps;
      if (rec) {
        ok = record(double(next) * o.record_interval);
        ++next;
      } else if (chk || step + 1 == n_steps) {
        ok = check(dem.time(), dem.kinetic_energy(), dem.potential_energy(), dem.source_work());
      }
    }
  }
  if (o.progress) o.progress(ok ? T : std::min(dem.time(), T), T);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  res.completed = ok;
  if (ok) res.message = "completed";
  res.force_evaluations = dem.force_evaluations();
  res.rebuilds = dem.rebuilds();
  res.clapping_contacts = dem.clapping_contacts();
  res.contacts_final = o.record && o.sampling == Sampling::interpolate
                           ? res.contacts_initial + (close_prev - open_prev)  // at the last sample
                           : dem.touching();
  return res;
}

}  // namespace grainwave
