// The force loop with tangential springs (and the bonded variant of it):
// one loop over the pairs with the inline ContactLaw kernels
// (normal_response, tangential_response, rotate_spring), the force on
// particle i summed over its pairs in registers.  docs/theory.md section 11.
#include <algorithm>
#include <cmath>
#include <cstdint>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "../state.hpp"

namespace grainwave {

namespace {

// In place: r[c] <- sqrt(r[c]), inv[c] <- 1 / sqrt(r[c]) for c < n (IEEE
// correctly rounded, so identical to std::sqrt and 1.0 / x in every version).
void sqrt_and_inverse_generic(double* __restrict r, double* __restrict inv, std::size_t n) {
  std::size_t c = 0;
#if defined(__SSE2__)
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

#if defined(__x86_64__)
#pragma GCC push_options
#pragma GCC target("avx2")
void sqrt_and_inverse_avx2(double* __restrict r, double* __restrict inv, std::size_t n) {
  std::size_t c = 0;
  const __m256d one4 = _mm256_set1_pd(1.0);
  for (; c + 4 <= n; c += 4) {
    const __m256d x = _mm256_sqrt_pd(_mm256_loadu_pd(r + c));
    _mm256_storeu_pd(r + c, x);
    _mm256_storeu_pd(inv + c, _mm256_div_pd(one4, x));
  }
  sqrt_and_inverse_generic(r + c, inv + c, n - c);
}
#pragma GCC pop_options

// GCC 12 warns about the undefined upper half in its own AVX-512 intrinsics:
// a false positive (as in frictionless.cpp).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC push_options
#pragma GCC target("avx512f")
void sqrt_and_inverse_avx512(double* __restrict r, double* __restrict inv, std::size_t n) {
  std::size_t c = 0;
  const __m512d one8 = _mm512_set1_pd(1.0);
  for (; c + 8 <= n; c += 8) {
    const __m512d x = _mm512_sqrt_pd(_mm512_loadu_pd(r + c));
    _mm512_storeu_pd(r + c, x);
    _mm512_storeu_pd(inv + c, _mm512_div_pd(one8, x));
  }
  sqrt_and_inverse_generic(r + c, inv + c, n - c);
}
#pragma GCC pop_options
#pragma GCC diagnostic pop
#endif

// The version of active_isa() (util/simd.hpp), once per evaluation.
void sqrt_and_inverse(double* __restrict r, double* __restrict inv, std::size_t n) {
#if defined(__x86_64__)
  switch (active_isa()) {
    case Isa::avx512: return sqrt_and_inverse_avx512(r, inv, n);
    case Isa::avx2: return sqrt_and_inverse_avx2(r, inv, n);
    case Isa::generic: break;
  }
#endif
  sqrt_and_inverse_generic(r, inv, n);
}

}  // namespace

namespace {

// The tangential spring of pair c (i, j) with unit normal n and normal force
// f_n: rotated with the contact, advanced by the relative velocity of the
// contact point over tau, capped (Coulomb); adds its force on j to fj, the
// torque on i to ti and stores the torque on j.
template <bool Rec>
__attribute__((always_inline)) inline void tangential_pair(Dem::Impl& s, const ContactLaw& L, std::size_t c,
                                                           std::uint32_t i, std::uint32_t j, const Vec3& nrm,
                                                           double f_n, double tau, double& fjx, double& fjy,
                                                           double& fjz, double& tix, double& tiy, double& tiz,
                                                           double& e, std::int64_t& nslide) {
  const double ai = s.ai[c], aj = s.aj[c];
  Vec3 xi(s.xix[c], s.xiy[c], s.xiz[c]);
  rotate_spring(xi, nrm);
  const Vec3 wsum(ai * s.wx[i] + aj * s.wx[j], ai * s.wy[i] + aj * s.wy[j], ai * s.wz[i] + aj * s.wz[j]);
  const Vec3 v = Vec3(s.vx[j] - s.vx[i], s.vy[j] - s.vy[i], s.vz[j] - s.vz[i]) - wsum.cross(nrm);
  xi += (v - nrm * nrm.dot(v)) * tau;
  const TangentialResponse tr = L.tangential_response(xi, f_n);
  s.xix[c] = xi.x(); s.xiy[c] = xi.y(); s.xiz[c] = xi.z();
  fjx += tr.force_on_j.x();
  fjy += tr.force_on_j.y();
  fjz += tr.force_on_j.z();
  const Vec3 ti = (ai * nrm).cross(-tr.force_on_j);
  const Vec3 tj = (-aj * nrm).cross(tr.force_on_j);
  tix += ti.x(); tiy += ti.y(); tiz += ti.z();
  s.tx[j] += tj.x(); s.ty[j] += tj.y(); s.tz[j] += tj.z();
  if constexpr (Rec) {
    e += tr.energy;
    nslide += tr.sliding;
  }
}

}  // namespace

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
  sqrt_and_inverse(R, IR, pi.size());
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
      const double delta = Rs[c] - R[c];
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
      const NormalResponse nr = Bond ? L.normal_response_bonded(delta) : L.normal_response(delta);
      double fjx = nr.force * nx, fjy = nr.force * ny, fjz = nr.force * nz;
      if constexpr (Rec) {
        e += nr.energy;
        fsum += nr.force;
        ++ncont;
      }
      if constexpr (Tang)
        tangential_pair<Rec>(*this, L, c, i, j, Vec3(nx, ny, nz), nr.force, tau, fjx, fjy, fjz, tix, tiy, tiz, e,
                             nslide);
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
    layer_stress_from_virials();
    energy = e;
    normal_force_sum = fsum;
    contacts = ncont;
    sliding = nslide;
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

void Dem::Impl::evaluate_tangential(double tau, bool record) {
  using NM = NormalModel;
  const bool lin = law.normal == NormalModel::linear;
  if (bonded) record ? kernel<NM::linear, true, true, true>(tau) : kernel<NM::linear, true, false, true>(tau);
  else if (lin) record ? kernel<NM::linear, true, true, false>(tau) : kernel<NM::linear, true, false, false>(tau);
  else record ? kernel<NM::hertz, true, true, false>(tau) : kernel<NM::hertz, true, false, false>(tau);
}

}  // namespace grainwave
