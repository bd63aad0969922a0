// The force loop with tangential springs (and the bonded variant of it),
// docs/theory.md section 11, in two passes like the frictionless loop
// (forces/blocks.hpp gives their order over blocks of particles).  Pass 1,
// over the pairs (friction_pass.inc, generic / AVX2 / AVX-512): separation,
// overlap, normal force, the spring rotated with the contact, advanced by the
// relative velocity of the contact point and capped (Coulomb), stored in its
// pair slot; the force on j, the torques on i and on j and the virial terms
// into per pair arrays (FrictionPairs), no store to a particle.  Pass 2, over
// the particles: the force, torque and virial of q are the sum over the pairs
// with j = q (in increasing pair index) plus the sum over those with i = q,
// which are the additions of the earlier one-pass loop (f_j += f, f_i -= f in
// pair order) in the same order; with kick != 0 also the second half kick.
#include <algorithm>
#include <cmath>
#include <cstdint>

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
  double* __restrict gx;
  double* __restrict gy;
  double* __restrict gz;
  double* __restrict tix;
  double* __restrict tiy;
  double* __restrict tiz;
  double* __restrict tjx;
  double* __restrict tjy;
  double* __restrict tjz;
  double* __restrict wzz;
  double* __restrict wxz;
  double* __restrict now;
  std::size_t begin, end;  // the pairs [begin, end)
  double k, ek;            // normal law: f_n = k delta (linear, bonded), k delta^(3/2) (Hertz); U with ek
  double kt, mkt, hkt;     // k_t, -k_t, k_t / 2
  double mu, tau;
  double* sums;  // [5]: energy, flag changes, normal force sum, contacts, sliding contacts of the pairs
  const double* __restrict u4;  // rows (x, y, z, 0) per particle of u, v, w, 32-byte aligned (wide versions)
  const double* __restrict v4;
  const double* __restrict w4;
  double* __restrict rows;  // scratch [9][end - begin]: d_x, d_y, d_z, dv_x, dv_y, dv_z, s_x, s_y, s_z
};

// The scratch rows of the pairs [b, e) of the block, one pair at a time.
inline void pair_rows_scalar(const FrictionPass& a, std::size_t b, std::size_t e) {
  const std::size_t len = a.end - a.begin;
  double* __restrict r = a.rows;
  for (std::size_t c = b; c < e; ++c) {
    const std::uint32_t i = a.pi[c], j = a.pj[c];
    const std::size_t k = c - a.begin;
    r[k] = a.d0x[c] + (a.ux[j] - a.ux[i]);
    r[len + k] = a.d0y[c] + (a.uy[j] - a.uy[i]);
    r[2 * len + k] = a.d0z[c] + (a.uz[j] - a.uz[i]);
    r[3 * len + k] = a.vx[j] - a.vx[i];
    r[4 * len + k] = a.vy[j] - a.vy[i];
    r[5 * len + k] = a.vz[j] - a.vz[i];
    r[6 * len + k] = a.ai[c] * a.wx[i] + a.aj[c] * a.wx[j];
    r[7 * len + k] = a.ai[c] * a.wy[i] + a.aj[c] * a.wy[j];
    r[8 * len + k] = a.ai[c] * a.wz[i] + a.aj[c] * a.wz[j];
  }
}

// The selects of pass 1 compute both sides (a division or square root of
// the side not taken may be of 0 or negative and is discarded): without
// trapping math the compiler may do so, and if-converts and vectorises the
// loop.  The results of every operation are the IEEE ones either way.
#pragma GCC push_options
#pragma GCC optimize("no-trapping-math")
namespace generic {
inline void pair_rows(const FrictionPass& a) { pair_rows_scalar(a, a.begin, a.end); }
#include "friction_pass.inc"
}  // namespace generic

#if defined(__x86_64__)
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
// Four rows (x, y, z, 0) transposed into x, y, z of four lanes.
__attribute__((always_inline)) inline void transpose(__m256d u0, __m256d u1, __m256d u2, __m256d u3, __m256d& x,
                                                     __m256d& y, __m256d& z) {
  const __m256d t0 = _mm256_unpacklo_pd(u0, u1), t1 = _mm256_unpackhi_pd(u0, u1);  // (x0 x1 z0 z1), (y0 y1 0 0)
  const __m256d t2 = _mm256_unpacklo_pd(u2, u3), t3 = _mm256_unpackhi_pd(u2, u3);
  x = _mm256_permute2f128_pd(t0, t2, 0x20);
  y = _mm256_permute2f128_pd(t1, t3, 0x20);
  z = _mm256_permute2f128_pd(t0, t2, 0x31);
}
__attribute__((always_inline)) inline __m256d row(const double* rows, std::uint32_t p) {
  return _mm256_load_pd(rows + 4 * std::size_t(p));
}
// The scratch rows, four pairs at a time; the same operations as
// pair_rows_scalar (a difference of rows is the difference of their entries).
inline void pair_rows(const FrictionPass& a) {
  const std::size_t len = a.end - a.begin;
  double* __restrict r = a.rows;
  std::size_t c = a.begin;
  for (; c + 4 <= a.end; c += 4) {
    const std::uint32_t* I = a.pi + c;
    const std::uint32_t* J = a.pj + c;
    const std::size_t k = c - a.begin;
    __m256d x, y, z;
    transpose(_mm256_sub_pd(row(a.u4, J[0]), row(a.u4, I[0])), _mm256_sub_pd(row(a.u4, J[1]), row(a.u4, I[1])),
              _mm256_sub_pd(row(a.u4, J[2]), row(a.u4, I[2])), _mm256_sub_pd(row(a.u4, J[3]), row(a.u4, I[3])), x, y, z);
    _mm256_storeu_pd(r + k, _mm256_add_pd(_mm256_loadu_pd(a.d0x + c), x));
    _mm256_storeu_pd(r + len + k, _mm256_add_pd(_mm256_loadu_pd(a.d0y + c), y));
    _mm256_storeu_pd(r + 2 * len + k, _mm256_add_pd(_mm256_loadu_pd(a.d0z + c), z));
    transpose(_mm256_sub_pd(row(a.v4, J[0]), row(a.v4, I[0])), _mm256_sub_pd(row(a.v4, J[1]), row(a.v4, I[1])),
              _mm256_sub_pd(row(a.v4, J[2]), row(a.v4, I[2])), _mm256_sub_pd(row(a.v4, J[3]), row(a.v4, I[3])), x, y, z);
    _mm256_storeu_pd(r + 3 * len + k, x);
    _mm256_storeu_pd(r + 4 * len + k, y);
    _mm256_storeu_pd(r + 5 * len + k, z);
    __m256d xi, yi, zi, xj, yj, zj;
    transpose(row(a.w4, I[0]), row(a.w4, I[1]), row(a.w4, I[2]), row(a.w4, I[3]), xi, yi, zi);
    transpose(row(a.w4, J[0]), row(a.w4, J[1]), row(a.w4, J[2]), row(a.w4, J[3]), xj, yj, zj);
    const __m256d ai = _mm256_loadu_pd(a.ai + c), aj = _mm256_loadu_pd(a.aj + c);
    _mm256_storeu_pd(r + 6 * len + k, _mm256_add_pd(_mm256_mul_pd(ai, xi), _mm256_mul_pd(aj, xj)));
    _mm256_storeu_pd(r + 7 * len + k, _mm256_add_pd(_mm256_mul_pd(ai, yi), _mm256_mul_pd(aj, yj)));
    _mm256_storeu_pd(r + 8 * len + k, _mm256_add_pd(_mm256_mul_pd(ai, zi), _mm256_mul_pd(aj, zj)));
  }
  pair_rows_scalar(a, c, a.end);
}
#include "friction_pass.inc"
}  // namespace avx2
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f")
namespace avx512 {
inline void pair_rows(const FrictionPass& a) { avx2::pair_rows(a); }  // the AVX2 transposes
#include "friction_pass.inc"
}  // namespace avx512
#pragma GCC pop_options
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

template <bool Rec>
void friction_gather(const FrictionGather& a, std::size_t q0, std::size_t q1) {
  const std::uint32_t* __restrict IS = a.is;
  const std::uint32_t* __restrict JS = a.js;
  const std::uint32_t* __restrict JL = a.jl;
  const double* __restrict Gx = a.o.gx.data();
  const double* __restrict Gy = a.o.gy.data();
  const double* __restrict Gz = a.o.gz.data();
  const double* __restrict Tix = a.o.tix.data();
  const double* __restrict Tiy = a.o.tiy.data();
  const double* __restrict Tiz = a.o.tiz.data();
  const double* __restrict Tjx = a.o.tjx.data();
  const double* __restrict Tjy = a.o.tjy.data();
  const double* __restrict Tjz = a.o.tjz.data();
  const double* __restrict Wzz = a.o.wzz.data();
  const double* __restrict Wxz = a.o.wxz.data();
  Dem::Impl& s = a.s;
  for (std::size_t q = q0; q < q1; ++q) {
    // as j: f_j += f, t_j += t^(j) in pair order
    double jx = 0.0, jy = 0.0, jz = 0.0, ax = 0.0, ay = 0.0, az = 0.0, vzz = 0.0, vxz = 0.0;
    for (std::uint32_t k = JS[q]; k < JS[q + 1]; ++k) {
      const std::uint32_t c = JL[k];
      jx += Gx[c]; jy += Gy[c]; jz += Gz[c];
      ax += Tjx[c]; ay += Tjy[c]; az += Tjz[c];
      if constexpr (Rec) {
        vzz += Wzz[c];
        vxz += Wxz[c];
      }
    }
    // as i: the sums over the run of q, added once
    double ix = 0.0, iy = 0.0, iz = 0.0, bx = 0.0, by = 0.0, bz = 0.0, uzz = 0.0, uxz = 0.0;
    for (std::uint32_t c = IS[q]; c < IS[q + 1]; ++c) {
      ix -= Gx[c]; iy -= Gy[c]; iz -= Gz[c];
      bx += Tix[c]; by += Tiy[c]; bz += Tiz[c];
      if constexpr (Rec) {
        uzz += Wzz[c];
        uxz += Wxz[c];
      }
    }
    const double fx = jx + ix, fy = jy + iy, fz = jz + iz, tx = ax + bx, ty = ay + by, tz = az + bz;
    s.fx[q] = fx; s.fy[q] = fy; s.fz[q] = fz;
    s.tx[q] = tx; s.ty[q] = ty; s.tz[q] = tz;
    if constexpr (Rec) {
      s.virial_zz[q] = vzz + uzz;
      s.virial_xz[q] = vxz + uxz;
    }
    if (a.kick != 0.0) {  // the second half kick of the step
      s.vx[q] += fx * s.inv_m[q] * a.kick;
      s.vy[q] += fy * s.inv_m[q] * a.kick;
      s.vz[q] += fz * s.inv_m[q] * a.kick;
      s.wx[q] += tx * s.inv_I[q] * a.kick;
      s.wy[q] += ty * s.inv_I[q] * a.kick;
      s.wz[q] += tz * s.inv_I[q] * a.kick;
    }
  }
}

}  // namespace

template <NormalModel M, bool Rec, bool Bond>
void Dem::Impl::kernel_tangential(double tau, double kick) {
  const std::size_t m = pi.size();
  if (!told_valid) {
    for (std::size_t c = 0; c < m; ++c) told_d[c] = touch[c];
    told_valid = true;
  }
  if (gx.size() != m)
    for (auto* v : {&gx, &gy, &gz, &tix, &tiy, &tiz, &tjx, &tjy, &tjz, &wzz, &wxz}) v->assign(m, 0.0);
  if constexpr (Rec) {
    virial_zz.resize(n);
    virial_xz.resize(n);
  }
  const Isa simd = active_isa();  // once per evaluation
  const std::size_t nb = dem_blocks::count(n);
  block_sums.assign(5 * nb, 0.0);
  const bool lin = M == NormalModel::linear || Bond;
  const double k = lin ? law.k : law.k_hertz;
  const double ek = ContactLaw::energy_coefficient(lin ? NormalModel::linear : NormalModel::hertz) * k;
  const FrictionPass base{pi.data(), pj.data(), ux.data(), uy.data(), uz.data(), vx.data(), vy.data(), vz.data(),
                          wx.data(), wy.data(), wz.data(), d0x.data(), d0y.data(), d0z.data(), rsum.data(),
                          ai.data(), aj.data(), bond.data(), told_d.data(), xix.data(), xiy.data(), xiz.data(),
                          gx.data(), gy.data(), gz.data(), tix.data(), tiy.data(), tiz.data(), tjx.data(),
                          tjy.data(), tjz.data(), wzz.data(), wxz.data(), now_d.data(), 0, 0, k, ek, law.k_t,
                          -law.k_t, 0.5 * law.k_t, law.mu, tau, nullptr,
                          nullptr, nullptr, nullptr, nullptr};
  FrictionPass with_rows = base;
  if (simd != Isa::generic) {
    pack_rows();
    with_rows.u4 = row_u4;
    with_rows.v4 = row_v4;
    with_rows.w4 = row_w4;
  }
  const FrictionGather g{istart.data(), jstart.data(), jlist.data(), *this, *this, kick};
  using dem_blocks::kBlock;
  dem_blocks::run(
      n,
      [&](std::size_t b) {
        FrictionPass a = with_rows;
        a.begin = istart[b * kBlock];
        a.end = istart[std::min(n, (b + 1) * kBlock)];
        a.sums = block_sums.data() + 5 * b;
        thread_local std::vector<double> scratch;
        scratch.resize(9 * (a.end - a.begin) + 8);
        a.rows = scratch.data();
        friction_pass<M, Rec, Bond>(a, simd);
      },
      [&](std::size_t b) { friction_gather<Rec>(g, b * kBlock, std::min(n, (b + 1) * kBlock)); });
  double e = 0.0, changes = 0.0, fsum = 0.0, nc = 0.0, ns = 0.0;
  for (std::size_t b = 0; b < nb; ++b) {
    const double* t = block_sums.data() + 5 * b;
    e += t[0]; changes += t[1]; fsum += t[2]; nc += t[3]; ns += t[4];
  }
  if (changes > 0.0) update_flags();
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
    for (long q = q0; q < q1; ++q) {
      double* u = r + 4 * q;
      double* v = u + 4 * n;
      double* w = v + 4 * n;
      u[0] = ux[q]; u[1] = uy[q]; u[2] = uz[q]; u[3] = 0.0;
      v[0] = vx[q]; v[1] = vy[q]; v[2] = vz[q]; v[3] = 0.0;
      w[0] = wx[q]; w[1] = wy[q]; w[2] = wz[q]; w[3] = 0.0;
    }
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
    // Dem::sum_layers, one layer per task.
    // The kinetic energy (one sum over all particles) beside them.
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
