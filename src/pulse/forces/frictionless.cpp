// The frictionless force loop (docs/theory.md section 11) in two passes
// without write conflicts.  Pass 1, over the pairs: separation, overlap, the
// force on j and the virial of each pair into pair arrays (no stores to
// particles, so the loop vectorises; the touching flags as 0.0/1.0 so that
// every lane works on doubles).  Pass 2, over the particles: the force on p is
// the sum over the pairs with j = p (a list per particle) minus the sum over
// those with i = p (a contiguous run, pairs being sorted by i).
//
// Pass 1 exists in three versions from one text (pair_pass.inc): generic
// (x86-64 baseline, vectorised by the compiler), AVX2 (four pairs at a time)
// and AVX-512 (eight); pass 2 in generic and AVX2 versions.  The wide versions
// are compiled in #pragma GCC target regions and chosen once per evaluation
// by active_isa() (util/simd.hpp), the one switch.  The wide versions read the
// displacements as one 32-byte row (u_x, u_y, u_z, 0) per particle (a.u4)
// and transpose them in registers, and transpose the pair records back to
// store whole rows: the compiler's version of the generic loop moves every
// lane through scalar loads and stores.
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
  double ek;  // energy coefficient x k: U = ek delta^2 (linear), ek delta^(5/2) (Hertz)
  Isa simd;  // the version that runs (u4 is set unless generic)
  // results of the last pass
  double energy = 0.0, changes = 0.0;
};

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


namespace generic {
#include "lanes_generic.hpp"
#include "pair_pass.inc"

template <bool Rec>
void particle_pass(const ParticlePass& a) {
  const std::uint32_t* __restrict IS = a.is;
  const std::uint32_t* __restrict JS = a.js;
  const std::uint32_t* __restrict JL = a.jl;
  const PairOut* __restrict PO = a.out;
  for (std::size_t q = a.q0; q < a.q1; ++q) {
    // (f_x, f_z, f_y) summed over the pairs with j = q and with i = q;
    // vir = sum of (f_x r_z, f_z r_z) over both, 2 x the virials
    double jx = 0.0, jz = 0.0, jy = 0.0, ix = 0.0, iz = 0.0, iy = 0.0, vx = 0.0, vz = 0.0;
    for (std::uint32_t k = JS[q]; k < JS[q + 1]; ++k) {
      const PairOut& o = PO[JL[k]];
      jx += o.fx; jz += o.fz; jy += o.fy;
      if constexpr (Rec) {
        vx += o.fx * o.rz;
        vz += o.fz * o.rz;
      }
    }
    for (std::uint32_t c = IS[q]; c < IS[q + 1]; ++c) {
      const PairOut& o = PO[c];
      ix += o.fx; iz += o.fz; iy += o.fy;
      if constexpr (Rec) {
        vx += o.fx * o.rz;
        vz += o.fz * o.rz;
      }
    }
    finish_particle<Rec>(a, q, jx - ix, jy - iy, jz - iz, vx, vz);
  }
}
}  // namespace generic

#if defined(__x86_64__)
#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
#include "rows_avx2.hpp"
#include "lanes_avx2.hpp"
#include "pair_pass.inc"

// Pass 2 with one 32-byte record (f_x, f_z, f_y, r_z) per load; the same
// additions in the same order as generic::particle_pass, so the same results
// to the bit.
template <bool Rec>
void particle_pass(const ParticlePass& a) {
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
#include "lanes_avx512.hpp"
#include "pair_pass.inc"
}  // namespace avx512
#pragma GCC pop_options
#pragma GCC diagnostic pop
#define GRAINWAVE_DEM_WIDE_DISPATCH 1
#endif

// The one dispatch of both passes on the instruction set chosen for this
// evaluation.
template <NormalModel M, bool Rec, bool Bond>
void pair_pass(PairPass& a) {
#ifdef GRAINWAVE_DEM_WIDE_DISPATCH
  switch (a.simd) {
    case Isa::avx512: return avx512::pair_pass<M, Rec, Bond>(a);
    case Isa::avx2: return avx2::pair_pass<M, Rec, Bond>(a);
    case Isa::generic: break;
  }
#endif
  generic::pair_pass<M, Rec, Bond>(a);
}

template <bool Rec>
void particle_pass(const ParticlePass& a, Isa simd) {
#ifdef GRAINWAVE_DEM_WIDE_DISPATCH
  if (simd >= Isa::avx2) return avx2::particle_pass<Rec>(a);
#endif
  (void)simd;
  generic::particle_pass<Rec>(a);
}

}  // namespace

const double* Dem::Impl::pack_u4() {
  u4_store.resize(4 * n + 4);
  double* u4 = u4_store.data();
  u4 += (4 - (reinterpret_cast<std::uintptr_t>(u4) / sizeof(double)) % 4) % 4;
  parallel_chunks(long(n), dem_blocks::kParticleGrain,
                  [&](long q0, long q1) { pack_rows4(ux.data(), uy.data(), uz.data(), nullptr, u4, q0, q1); });
  return u4;
}

template <NormalModel M, bool Rec, bool Bond>
void Dem::Impl::kernel_frictionless(double kick) {
  const std::size_t m = pi.size();
  if (!told_valid) {
    for (std::size_t c = 0; c < m; ++c) told_d[c] = touch[c];
    told_valid = true;
  }
  const Isa simd = active_isa();  // once per evaluation
  const double k = M == NormalModel::linear ? law.k : law.k_hertz;
  PairPass a{pi.data(), pj.data(), ux.data(), uy.data(), uz.data(), d0x.data(), d0y.data(), d0z.data(),
             rsum.data(), bond.data(), told_d.data(),
             simd == Isa::generic ? nullptr : pack_u4(),  // rows only for the wide versions
             pout.data(), now_d.data(), 0, 0, k, ContactLaw::energy_coefficient(M) * k, simd};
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
  // Blocks of particles (forces/blocks.hpp), so that the pair results are
  // still in cache when they are summed: pass 1 and pass 2 block by block,
  // with threads over contiguous ranges of blocks.  The block's energy and
  // flag changes are kept per block and summed in block order.
  using dem_blocks::kBlock;
  const std::size_t nb = dem_blocks::count(n);
  block_sums.assign(2 * nb, 0.0);
  block_flags.assign(2 * nb, 0);
  dem_blocks::run(
      n, block_lag,
      [&](std::size_t b) {
        PairPass pass = a;
        pass.begin = IS[b * kBlock];
        pass.end = IS[std::min(n, (b + 1) * kBlock)];
        pair_pass<M, Rec, Bond>(pass);
        block_sums[2 * b] = pass.energy;
        block_sums[2 * b + 1] = pass.changes;
        if (!Bond && pass.changes > 0.0) update_block_flags(b, pass.begin, pass.end);  // some pair opened or closed
      },
      [&](std::size_t b) {
        particle_pass<Rec>(ParticlePass{IS, JS, JL, a.out, Fx, Fy, Fz, Vx, Vy, Vz, IM, VirZ, VirX, b * kBlock,
                                        std::min(n, (b + 1) * kBlock), kick},
                           simd);
      });
  for (std::size_t b = 0; b < nb; ++b) {
    energy_sum += block_sums[2 * b];
    changes += block_sums[2 * b + 1];
  }
  if constexpr (Rec) record_sums();
  if (!Bond && changes > 0.0) finish_flags();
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
        const PairOut& o = pout[c];
        fsum += std::sqrt(o.fx * o.fx + o.fy * o.fy + o.fz * o.fz);
      }
      contacts = nc;
      normal_force_sum = fsum;
    }
  }
}

void Dem::Impl::evaluate_frictionless(bool record, double h) {
  using NM = NormalModel;
  const bool lin = law.normal == NormalModel::linear;
  if (bonded) record ? kernel_frictionless<NM::linear, true, true>(h) : kernel_frictionless<NM::linear, false, true>(h);
  else if (lin) record ? kernel_frictionless<NM::linear, true, false>(h) : kernel_frictionless<NM::linear, false, false>(h);
  else record ? kernel_frictionless<NM::hertz, true, false>(h) : kernel_frictionless<NM::hertz, false, false>(h);
}

double Dem::Impl::kinetic_vectorised() const {
  const double* __restrict Vx = vx.data();
  const double* __restrict Vy = vy.data();
  const double* __restrict Vz = vz.data();
  const double* __restrict Wx = wx.data();
  const double* __restrict Wy = wy.data();
  const double* __restrict Wz = wz.data();
  const double* __restrict Mv = move.data();
  const double* __restrict Mass = p.mass.data();
  const double* __restrict Inert = p.inertia.data();
  double kin = 0.0;
#pragma omp simd reduction(+ : kin)
  for (std::size_t q = 0; q < n; ++q)
    kin += Mv[q] * (0.5 * Mass[q] * (Vx[q] * Vx[q] + Vy[q] * Vy[q] + Vz[q] * Vz[q]) +
                    0.5 * Inert[q] * (Wx[q] * Wx[q] + Wy[q] * Wy[q] + Wz[q] * Wz[q]));
  return kin;
}

void Dem::Impl::record_sums() {
  for (auto* v : {&szz, &sxz, &lsum.u_z, &lsum.u_x, &lsum.v_z, &lsum.v_x}) v->assign(n_layers, 0.0);
  const double* __restrict VirZ = virial_zz.data();
  const double* __restrict VirX = virial_xz.data();
  const double* __restrict Ux = ux.data();
  const double* __restrict Uz = uz.data();
  const double* __restrict Vx = vx.data();
  const double* __restrict Vz = vz.data();
  const auto kinetic_sum = [this] { kin_rec = kinetic_vectorised(); };
  if (layers_sorted) {
    // chunks of layers on the threads that own their particles
    // (dem_blocks::beside), each layer summed by the same vectorised loop;
    // the kinetic energy (one sum over all particles) beside them
    const long grain = dem_blocks::layer_grain(n, n_layers);
    dem_blocks::beside(kinetic_sum, n_layers, grain, [&](long l0, long l1) {
      for (long l = l0; l < l1; ++l) {
        double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0, a4 = 0.0, a5 = 0.0;
#pragma omp simd reduction(+ : a0, a1, a2, a3, a4, a5)
        for (std::size_t q = layer_begin[l]; q < layer_begin[l + 1]; ++q) {
          a0 += VirZ[q]; a1 += VirX[q]; a2 += Uz[q]; a3 += Ux[q]; a4 += Vz[q]; a5 += Vx[q];
        }
        szz[l] = a0 * inv_volume;
        sxz[l] = a1 * inv_volume;
        lsum.u_z[l] = a2; lsum.u_x[l] = a3; lsum.v_z[l] = a4; lsum.v_x[l] = a5;
      }
    });
  } else {
    for (std::size_t q = 0; q < n; ++q) {
      const int l = p.layer[q];
      if (l < 0 || l >= n_layers) continue;
      szz[l] += VirZ[q] * inv_volume;
      sxz[l] += VirX[q] * inv_volume;
      lsum.u_z[l] += Uz[q]; lsum.u_x[l] += Ux[q]; lsum.v_z[l] += Vz[q]; lsum.v_x[l] += Vx[q];
    }
    kinetic_sum();
  }
  rec_sums_valid = true;
  lsums_valid = true;
}

}  // namespace grainwave
