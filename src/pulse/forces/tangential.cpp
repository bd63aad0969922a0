// The force loop with tangential springs (and the bonded variant of it),
// docs/theory.md section 11, in two passes like the frictionless loop
// (forces/blocks.hpp gives their order over blocks of particles).  Pass 1,
// over the pairs (friction_pass.inc, generic / AVX2 / AVX-512): separation,
// overlap, normal force, the spring rotated with the contact, advanced by the
// relative velocity of the contact point and capped (Coulomb), stored in its
// pair slot; the force on j, the torques on i and on j and the virial terms
// into three rows per pair (FrictionPairs), no store to a particle.  Pass 2,
// over the particles (friction_gather, generic / AVX2): the force, torque and
// virial of q are the sum over the pairs with j = q (in increasing pair
// index) plus the sum over those with i = q, which are the additions of the
// earlier one-pass loop (f_j += f, f_i -= f in pair order) in the same order;
// with kick != 0 also the second half kick.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "../state.hpp"
#include "blocks.hpp"

namespace grainwave {

namespace {

struct FrictionPass {
  const std::uint32_t* __restrict pi;
  const std::uint32_t* __restrict pj;
  const double* __restrict ux;
  const double* __restrict uy;
  const double* __restrict uz;
  const double* __restrict vx;
  const double* __restrict vy;
  const double* __restrict vz;
  const double* __restrict wx;
  const double* __restrict wy;
  const double* __restrict wz;
  const double* __restrict d0x;
  const double* __restrict d0y;
  const double* __restrict d0z;
  const double* __restrict rsum;
  const double* __restrict ai;
  const double* __restrict aj;
  const double* __restrict bond;
  const double* __restrict told;  // touching flags of the last evaluation, 0.0 / 1.0
  double* __restrict xix;
  double* __restrict xiy;
  double* __restrict xiz;
  double* __restrict g;   // rows (force on j, w_zz) per pair, FrictionPairs
  double* __restrict tj;  // rows (torque on j, w_xz)
  double* __restrict ti;  // rows (torque on i, w_xz)
  double* __restrict now;
  std::size_t begin, end;  // the pairs [begin, end)
  double k, ek;            // normal law: f_n = k delta (linear, bonded), k delta^(3/2) (Hertz); U with ek
  double kt, mkt, hkt;     // k_t, -k_t, k_t / 2
  double mu, tau;
  double* sums;  // [5]: energy, flag changes, normal force sum, contacts, sliding contacts of the pairs
  const double* __restrict u4;  // rows (x, y, z, 0) per particle of u, v, 32-byte aligned (wide versions)
  const double* __restrict v4;
  const double* __restrict w4;  // rows of a w, a the particle's radius: a_i w_i is ai[c] w_i to the bit
  double* __restrict scratch;  // the block's columns (friction_pass.inc), kColumns x stride
  std::size_t stride;
};

// The selects of pass 1 compute both sides (a division or square root of
// the side not taken may be of 0 or negative and is discarded): without
// trapping math the compiler may do so, and if-converts and vectorises the
// generic loop.  The results of every operation are the IEEE ones either way.
#pragma GCC push_options
#pragma GCC optimize("no-trapping-math")
// What pass 1 reads of the particles, for pair c: the separation
// d0 + (u_j - u_i), v_j - v_i and a_i w_i + a_j w_j.
__attribute__((always_inline)) inline void pair_inputs(const FrictionPass& a, std::size_t c, double& dx, double& dy,
                                                       double& dz, double& vx, double& vy, double& vz, double& sx,
                                                       double& sy, double& sz) {
  const std::uint32_t i = a.pi[c], j = a.pj[c];
  dx = a.d0x[c] + (a.ux[j] - a.ux[i]);
  dy = a.d0y[c] + (a.uy[j] - a.uy[i]);
  dz = a.d0z[c] + (a.uz[j] - a.uz[i]);
  vx = a.vx[j] - a.vx[i];
  vy = a.vy[j] - a.vy[i];
  vz = a.vz[j] - a.vz[i];
  sx = a.ai[c] * a.wx[i] + a.aj[c] * a.wx[j];
  sy = a.ai[c] * a.wy[i] + a.aj[c] * a.wy[j];
  sz = a.ai[c] * a.wz[i] + a.aj[c] * a.wz[j];
}
inline double load(const double* p, double) { return *p; }
inline void store(double* p, double x) { *p = x; }
inline void store_rows(double* o, double x, double y, double z, double w) {
  o[0] = x;
  o[1] = y;
  o[2] = z;
  o[3] = w;
}
inline double vsqrt(double x) { return std::sqrt(x); }
inline double lane_sum(double x) { return x; }

namespace generic {
using Wide = double;
constexpr std::size_t kWide = 1;
#include "friction_pass.inc"
}  // namespace generic

#if defined(__x86_64__)
// The wide versions: the particle rows (x, y, z, 0) of the pairs' particles
// loaded and transposed in registers, the results transposed into rows, the
// arithmetic of the stages (friction_pass.inc) on GCC vectors of four or
// eight doubles.
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
#include "rows_avx2.hpp"
using grainwave::load, grainwave::store, grainwave::store_rows, grainwave::vsqrt, grainwave::lane_sum,
    grainwave::pair_inputs;  // the scalar versions, for the last pairs of a block
using Wide = double __attribute__((vector_size(32)));  // __m256d without its attributes
constexpr std::size_t kWide = 4;
inline Wide load(const double* p, Wide) { return _mm256_loadu_pd(p); }
inline void store(double* p, Wide x) { _mm256_storeu_pd(p, x); }
inline Wide vsqrt(Wide x) { return _mm256_sqrt_pd(x); }
inline double lane_sum(Wide x) { return ((x[0] + x[1]) + x[2]) + x[3]; }
__attribute__((always_inline)) inline void pair_inputs(const FrictionPass& a, std::size_t c, Wide& dx, Wide& dy,
                                                       Wide& dz, Wide& vx, Wide& vy, Wide& vz, Wide& sx, Wide& sy,
                                                       Wide& sz) {
  const std::uint32_t* I = a.pi + c;
  const std::uint32_t* J = a.pj + c;
  const auto diff = [&](const double* r4, int k) { return _mm256_sub_pd(row(r4, J[k]), row(r4, I[k])); };
  transpose3(diff(a.u4, 0), diff(a.u4, 1), diff(a.u4, 2), diff(a.u4, 3), dx, dy, dz);
  dx = load(a.d0x + c, dx) + dx;
  dy = load(a.d0y + c, dy) + dy;
  dz = load(a.d0z + c, dz) + dz;
  transpose3(diff(a.v4, 0), diff(a.v4, 1), diff(a.v4, 2), diff(a.v4, 3), vx, vy, vz);
  const auto sum = [&](int k) { return _mm256_add_pd(row(a.w4, I[k]), row(a.w4, J[k])); };  // a_i w_i + a_j w_j
  transpose3(sum(0), sum(1), sum(2), sum(3), sx, sy, sz);
}
#include "friction_pass.inc"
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
#include "rows_avx512.hpp"
using grainwave::load, grainwave::store, grainwave::store_rows, grainwave::vsqrt, grainwave::lane_sum,
    grainwave::pair_inputs;  // the scalar versions, for the last pairs of a block
using Wide = double __attribute__((vector_size(64)));  // __m512d without its attributes
constexpr std::size_t kWide = 8;
inline Wide load(const double* p, Wide) { return _mm512_loadu_pd(p); }
inline void store(double* p, Wide x) { _mm512_storeu_pd(p, x); }
inline Wide vsqrt(Wide x) { return _mm512_sqrt_pd(x); }
inline double lane_sum(Wide x) {
  double s = 0.0;
  for (int l = 0; l < 8; ++l) s += x[l];
  return s;
}
__attribute__((always_inline)) inline void pair_inputs(const FrictionPass& a, std::size_t c, Wide& dx, Wide& dy,
                                                       Wide& dz, Wide& vx, Wide& vy, Wide& vz, Wide& sx, Wide& sy,
                                                       Wide& sz) {
  const std::uint32_t* I = a.pi + c;
  const std::uint32_t* J = a.pj + c;
  gather_row_differences(a.u4, I, J, dx, dy, dz);
  dx = load(a.d0x + c, dx) + dx;
  dy = load(a.d0y + c, dy) + dy;
  dz = load(a.d0z + c, dz) + dz;
  gather_row_differences(a.v4, I, J, vx, vy, vz);
  gather_row_sums(a.w4, I, J, sx, sy, sz);  // a_i w_i + a_j w_j
}
#include "friction_pass.inc"
}  // namespace avx512
#pragma GCC pop_options
#pragma GCC diagnostic pop
#endif
#pragma GCC pop_options

template <NormalModel M, bool Rec, bool Bond>
void friction_pass(FrictionPass& a, Isa simd) {
#if defined(__x86_64__)
  switch (simd) {
    case Isa::avx512: return avx512::friction_pass<M, Rec, Bond>(a);
    case Isa::avx2: return avx2::friction_pass<M, Rec, Bond>(a);
    case Isa::generic: break;
  }
#endif
  (void)simd;
  generic::friction_pass<M, Rec, Bond>(a);
}

// Pass 2 over the particles [q0, q1).
struct FrictionGather {
  const std::uint32_t* __restrict is;  // pairs [is[q], is[q+1]) have i = q
  const std::uint32_t* __restrict js;  // pairs jl[js[q] .. js[q+1]) have j = q
  const std::uint32_t* __restrict jl;
  const FrictionPairs& o;
  Dem::Impl& s;
  double kick;
};

// The force, torque and virials of particle q from its sums as j (first
// three lanes: force, torque; fourth: the virial terms) and as i, and the
// second half kick.
template <bool Rec>
__attribute__((always_inline)) inline void finish_particle(const FrictionGather& a, std::size_t q, const double* f,
                                                           const double* t) {
  Dem::Impl& s = a.s;
  s.fx[q] = f[0]; s.fy[q] = f[1]; s.fz[q] = f[2];
  s.tx[q] = t[0]; s.ty[q] = t[1]; s.tz[q] = t[2];
  if constexpr (Rec) {
    s.virial_zz[q] = f[3];
    s.virial_xz[q] = t[3];
  }
  if (a.kick != 0.0) {  // the second half kick of the step
    s.vx[q] += f[0] * s.inv_m[q] * a.kick;
    s.vy[q] += f[1] * s.inv_m[q] * a.kick;
    s.vz[q] += f[2] * s.inv_m[q] * a.kick;
    s.wx[q] += t[0] * s.inv_I[q] * a.kick;
    s.wy[q] += t[1] * s.inv_I[q] * a.kick;
    s.wz[q] += t[2] * s.inv_I[q] * a.kick;
  }
}

namespace generic {
// As j: f_j += f, t_j += t^(j), the virial terms, in pair order; as i: f_i -=
// f, t_i += t^(i), the virial terms, over the run of q; then the two sums
// added once.
template <bool Rec>
void friction_gather(const FrictionGather& a, std::size_t q0, std::size_t q1) {
  const std::uint32_t* __restrict IS = a.is;
  const std::uint32_t* __restrict JS = a.js;
  const std::uint32_t* __restrict JL = a.jl;
  const PairRow* __restrict G = a.o.g.data();
  const PairRow* __restrict Tj = a.o.tj.data();
  const PairRow* __restrict Ti = a.o.ti.data();
  for (std::size_t q = q0; q < q1; ++q) {
    double jx = 0.0, jy = 0.0, jz = 0.0, vzz = 0.0, ax = 0.0, ay = 0.0, az = 0.0, vxz = 0.0;
    for (std::uint32_t k = JS[q]; k < JS[q + 1]; ++k) {
      const std::uint32_t c = JL[k];
      jx += G[c].x; jy += G[c].y; jz += G[c].z;
      ax += Tj[c].x; ay += Tj[c].y; az += Tj[c].z;
      if constexpr (Rec) {
        vzz += G[c].w;
        vxz += Tj[c].w;
      }
    }
    double ix = 0.0, iy = 0.0, iz = 0.0, uzz = 0.0, bx = 0.0, by = 0.0, bz = 0.0, uxz = 0.0;
    for (std::uint32_t c = IS[q]; c < IS[q + 1]; ++c) {
      ix -= G[c].x; iy -= G[c].y; iz -= G[c].z;
      bx += Ti[c].x; by += Ti[c].y; bz += Ti[c].z;
      if constexpr (Rec) {
        uzz += G[c].w;
        uxz += Ti[c].w;
      }
    }
    const double f[4] = {jx + ix, jy + iy, jz + iz, vzz + uzz}, t[4] = {ax + bx, ay + by, az + bz, vxz + uxz};
    finish_particle<Rec>(a, q, f, t);
  }
}
}  // namespace generic

#if defined(__x86_64__)
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
// generic::friction_gather with one 32-byte load per row: the same additions
// in the same order lane by lane (f_i -= f as the addition of the row with
// its first three lanes negated, which IEEE defines as the subtraction).
template <bool Rec>
void friction_gather(const FrictionGather& a, std::size_t q0, std::size_t q1) {
  const std::uint32_t* __restrict IS = a.is;
  const std::uint32_t* __restrict JS = a.js;
  const std::uint32_t* __restrict JL = a.jl;
  const double* __restrict G = &a.o.g.data()->x;
  const double* __restrict Tj = &a.o.tj.data()->x;
  const double* __restrict Ti = &a.o.ti.data()->x;
  const __m256d flip = _mm256_set_pd(0.0, -0.0, -0.0, -0.0);  // the sign bits of lanes 0, 1, 2
  for (std::size_t q = q0; q < q1; ++q) {
    __m256d JG = _mm256_setzero_pd(), JT = _mm256_setzero_pd(), IG = _mm256_setzero_pd(), IT = _mm256_setzero_pd();
    for (std::uint32_t k = JS[q]; k < JS[q + 1]; ++k) {
      const std::size_t c = 4 * std::size_t(JL[k]);
      JG = _mm256_add_pd(JG, _mm256_load_pd(G + c));
      JT = _mm256_add_pd(JT, _mm256_load_pd(Tj + c));
    }
    for (std::uint32_t k = IS[q]; k < IS[q + 1]; ++k) {
      const std::size_t c = 4 * std::size_t(k);
      IG = _mm256_add_pd(IG, _mm256_xor_pd(_mm256_load_pd(G + c), flip));
      IT = _mm256_add_pd(IT, _mm256_load_pd(Ti + c));
    }
    alignas(32) double f[4], t[4];
    _mm256_store_pd(f, _mm256_add_pd(JG, IG));
    _mm256_store_pd(t, _mm256_add_pd(JT, IT));
    finish_particle<Rec>(a, q, f, t);
  }
}
}  // namespace avx2
#pragma GCC pop_options
#endif

template <bool Rec>
void friction_gather(const FrictionGather& a, std::size_t q0, std::size_t q1, Isa simd) {
#if defined(__x86_64__)
  if (simd >= Isa::avx2) return avx2::friction_gather<Rec>(a, q0, q1);
#endif
  (void)simd;
  generic::friction_gather<Rec>(a, q0, q1);
}

}  // namespace

template <NormalModel M, bool Rec, bool Bond>
void Dem::Impl::kernel_tangential(double tau, double kick) {
  const std::size_t m = pi.size();
  if (!told_valid) {
    for (std::size_t c = 0; c < m; ++c) told_d[c] = touch[c];
    told_valid = true;
  }
  if (g.size() != m)
    for (auto* v : {&g, &tj, &ti}) v->assign(m, PairRow{});
  if constexpr (Rec) {
    virial_zz.resize(n);
    virial_xz.resize(n);
  }
  const Isa simd = active_isa();  // once per evaluation
  const std::size_t nb = dem_blocks::count(n);
  block_sums.assign(5 * nb, 0.0);
  block_flags.assign(2 * nb, 0);
  const bool lin = M == NormalModel::linear || Bond;
  const double k = lin ? law.k : law.k_hertz;
  const double ek = ContactLaw::energy_coefficient(lin ? NormalModel::linear : NormalModel::hertz) * k;
  const FrictionPass base{pi.data(), pj.data(), ux.data(), uy.data(), uz.data(), vx.data(), vy.data(), vz.data(),
                          wx.data(), wy.data(), wz.data(), d0x.data(), d0y.data(), d0z.data(), rsum.data(),
                          ai.data(), aj.data(), bond.data(), told_d.data(), xix.data(), xiy.data(), xiz.data(),
                          &g.data()->x, &tj.data()->x, &ti.data()->x, now_d.data(), 0, 0, k, ek, law.k_t,
                          -law.k_t, 0.5 * law.k_t, law.mu, tau, nullptr, nullptr, nullptr, nullptr, nullptr, 0};
  FrictionPass with_rows = base;
  if (simd != Isa::generic) {
    pack_rows();
    with_rows.u4 = row_u4;
    with_rows.v4 = row_v4;
    with_rows.w4 = row_w4;
  }
  const FrictionGather gather{istart.data(), jstart.data(), jlist.data(), *this, *this, kick};
  using dem_blocks::kBlock;
  dem_blocks::run(
      n, block_lag,
      [&](std::size_t b) {
        FrictionPass a = with_rows;
        a.begin = istart[b * kBlock];
        a.end = istart[std::min(n, (b + 1) * kBlock)];
        a.sums = block_sums.data() + 5 * b;
        thread_local std::vector<double> scratch;
        a.stride = (a.end - a.begin + 7) / 8 * 8;
        scratch.resize(generic::kColumns * a.stride);
        a.scratch = scratch.data();
        friction_pass<M, Rec, Bond>(a, simd);
        if (a.sums[1] > 0.0) update_block_flags(b, a.begin, a.end);  // some pair opened or closed
      },
      [&](std::size_t b) { friction_gather<Rec>(gather, b * kBlock, std::min(n, (b + 1) * kBlock), simd); });
  double e = 0.0, changes = 0.0, fsum = 0.0, nc = 0.0, ns = 0.0;
  for (std::size_t b = 0; b < nb; ++b) {
    const double* t = block_sums.data() + 5 * b;
    e += t[0]; changes += t[1]; fsum += t[2]; nc += t[3]; ns += t[4];
  }
  if (changes > 0.0) finish_flags();
  if constexpr (Rec) {
    record_tangential();
    energy = e;
    normal_force_sum = fsum;
    contacts = std::int64_t(nc);
    sliding = std::int64_t(ns);
  }
}

void Dem::Impl::pack_rows() {
  rows_store.resize(12 * n + 4);
  double* r = rows_store.data();
  r += (4 - (reinterpret_cast<std::uintptr_t>(r) / sizeof(double)) % 4) % 4;
  row_u4 = r;
  row_v4 = r + 4 * n;
  row_w4 = r + 8 * n;
  parallel_chunks(long(n), dem_blocks::kParticleGrain, [&](long q0, long q1) {
    pack_rows4(ux.data(), uy.data(), uz.data(), nullptr, r, q0, q1);
    pack_rows4(vx.data(), vy.data(), vz.data(), nullptr, r + 4 * n, q0, q1);
    pack_rows4(wx.data(), wy.data(), wz.data(), p.radius.data(), r + 8 * n, q0, q1);  // a w: ai[c], aj[c] are the radii
  });
}

void Dem::Impl::layer_stress_from_virials() {
  std::fill(szz.begin(), szz.end(), 0.0);
  std::fill(sxz.begin(), sxz.end(), 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const int l = p.layer[k];
    if (l < 0 || l >= n_layers) continue;
    szz[l] += virial_zz[k] * inv_volume;
    sxz[l] += virial_xz[k] * inv_volume;
  }
}

void Dem::Impl::record_tangential() {
  if (layers_sorted) {
    // Per layer, in particle order: the sums of layer_stress_from_virials and
    // Dem::sum_layers, chunks of layers on the threads that own their
    // particles (dem_blocks::beside).  The kinetic energy (one sum over all
    // particles) beside them.
    for (auto* v : {&lsum.u_z, &lsum.u_x, &lsum.v_z, &lsum.v_x}) v->resize(std::size_t(n_layers));
    dem_blocks::beside([&] { kin_rec = kinetic(); }, n_layers, dem_blocks::layer_grain(n, n_layers), [&](long l0, long l1) {
      for (long l = l0; l < l1; ++l) {
        double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0, a4 = 0.0, a5 = 0.0;
        for (std::size_t q = layer_begin[l]; q < layer_begin[l + 1]; ++q) {
          a0 += virial_zz[q] * inv_volume;
          a1 += virial_xz[q] * inv_volume;
          a2 += uz[q]; a3 += ux[q]; a4 += vz[q]; a5 += vx[q];
        }
        szz[l] = a0; sxz[l] = a1;
        lsum.u_z[l] = a2; lsum.u_x[l] = a3; lsum.v_z[l] = a4; lsum.v_x[l] = a5;
      }
    });
    lsums_valid = true;
  } else {
    layer_stress_from_virials();
    lsums_valid = false;
    kin_rec = kinetic();
  }
  rec_sums_valid = true;
}

void Dem::Impl::evaluate_tangential(double tau, bool record, double kick) {
  using NM = NormalModel;
  const bool lin = law.normal == NormalModel::linear;
  if (bonded)
    record ? kernel_tangential<NM::linear, true, true>(tau, kick) : kernel_tangential<NM::linear, false, true>(tau, kick);
  else if (lin)
    record ? kernel_tangential<NM::linear, true, false>(tau, kick) : kernel_tangential<NM::linear, false, false>(tau, kick);
  else
    record ? kernel_tangential<NM::hertz, true, false>(tau, kick) : kernel_tangential<NM::hertz, false, false>(tau, kick);
}

}  // namespace grainwave
