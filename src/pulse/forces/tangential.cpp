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
};

// The selects of pass 1 compute both sides (a division or square root of
// the side not taken may be of 0 or negative and is discarded): without
// trapping math the compiler may do so, and if-converts and vectorises the
// loop.  The results of every operation are the IEEE ones either way.
#pragma GCC push_options
#pragma GCC optimize("no-trapping-math")
namespace generic {
#include "friction_pass.inc"
}  // namespace generic

#if defined(__x86_64__)
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
#include "friction_pass.inc"
}  // namespace avx2
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f")
namespace avx512 {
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
                          -law.k_t, 0.5 * law.k_t, law.mu, tau, nullptr};
  const FrictionGather g{istart.data(), jstart.data(), jlist.data(), *this, *this, kick};
  using dem_blocks::kBlock;
  dem_blocks::run(
      n,
      [&](std::size_t b) {
        FrictionPass a = base;
        a.begin = istart[b * kBlock];
        a.end = istart[std::min(n, (b + 1) * kBlock)];
        a.sums = block_sums.data() + 5 * b;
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
    for (auto* v : {&lsum.u_z, &lsum.u_x, &lsum.v_z, &lsum.v_x}) v->resize(std::size_t(n_layers));
    parallel_chunks(n_layers, 16, [&](long l0, long l1) {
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
  }
  kin_rec = kinetic();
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
