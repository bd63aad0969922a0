// The inner loops of the layer factor and its solves (layer_factor.cpp):
// sparse gathers and scatters between neighbouring layers and the dense
// products with the packed Schur inverses.  Each exists as plain loops,
// compiled once per instruction set (baseline, x86-64-v3 = AVX2 + FMA,
// x86-64-v4 = AVX-512), and for p = 8 or 16 right-hand sides as AVX-512
// code by hand; layer_kernels() picks the set for util/simd.hpp
// active_isa() (GRAINWAVE_SIMD=avx2 or generic limits it).  The versions do
// the same operations in the same order; with FMA (AVX2, AVX-512) they
// round alike.
#include "layer_solve.hpp"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define GRAINWAVE_LAYER_X86 1
#define GRAINWAVE_TARGET_AVX512 __attribute__((target("arch=x86-64-v4")))
#define GRAINWAVE_TARGET_AVX2 __attribute__((target("arch=x86-64-v3")))
#endif

#include <algorithm>

namespace grainwave::modes_internal {

std::size_t packed_size(int b) {
  std::size_t s = 0;
  for (int j0 = 0; j0 < b; j0 += 8) s += std::size_t(b - j0) * std::min(8, b - j0);
  return s;
}

void pack_lower(const double* S, int b, double* P) {
  for (int j0 = 0; j0 < b; j0 += 8) {
    const int w = std::min(8, b - j0);
    for (int i = j0; i < b; ++i) {
      const double* col = S + std::size_t(i) * b + j0;
      for (int jj = 0; jj < w; ++jj) P[jj] = col[jj];
      P += w;
    }
  }
}

namespace {

// ------------------------------------------------ plain loops (any length)
// Inlined into one function per instruction set below.

[[gnu::always_inline]] inline void gather_loop(const LocalSparse& B, const double* X, int ldx, double* Y, int ldy,
                                               int len, double alpha) {
  for (int c = 0; c < B.cols; ++c) {
    double* __restrict y = Y + std::size_t(c) * ldy;
    for (int k = B.ptr[c]; k < B.ptr[c + 1]; ++k) {
      const double v = alpha * B.val[k];
      const double* __restrict x = X + std::size_t(B.idx[k]) * ldx;
      for (int i = 0; i < len; ++i) y[i] += v * x[i];
    }
  }
}

[[gnu::always_inline]] inline void scatter_loop(const LocalSparse& B, const double* X, int ldx, double* Y, int ldy,
                                                int len, double alpha) {
  for (int c = 0; c < B.cols; ++c) {
    const double* __restrict x = X + std::size_t(c) * ldx;
    for (int k = B.ptr[c]; k < B.ptr[c + 1]; ++k) {
      const double v = alpha * B.val[k];
      double* __restrict y = Y + std::size_t(B.idx[k]) * ldy;
      for (int i = 0; i < len; ++i) y[i] += v * x[i];
    }
  }
}

/// Yt = Zt S, S packed by pack_lower: panel J of S gives Yt(:, J) +=
/// Zt(:, i) S(i, J) for every stored row i and, for the rows below the
/// diagonal block, Yt(:, i) += Zt(:, J) S(i, J)^T (the upper-triangle half).
[[gnu::always_inline]] inline void zt_times_packed_loop(const double* Zt, const double* P, int b, int p, double* Yt) {
  std::fill(Yt, Yt + std::size_t(p) * b, 0.0);
  for (int j0 = 0; j0 < b; j0 += 8) {
    const int w = std::min(8, b - j0);
    for (int i = j0; i < b; ++i, P += w) {
      const double* zi = Zt + std::size_t(i) * p;
      double* yi = Yt + std::size_t(i) * p;
      for (int jj = 0; jj < w; ++jj) {
        const double sv = P[jj];
        double* __restrict yj = Yt + std::size_t(j0 + jj) * p;
        for (int q = 0; q < p; ++q) yj[q] += zi[q] * sv;
      }
      if (i >= j0 + w)
        for (int jj = 0; jj < w; ++jj) {
          const double sv = P[jj];
          const double* __restrict zj = Zt + std::size_t(j0 + jj) * p;
          for (int q = 0; q < p; ++q) yi[q] += zj[q] * sv;
        }
    }
  }
}

// One version of the plain loops per instruction set.
#define GRAINWAVE_LAYER_LOOPS(NAME, TARGET)                                                                        \
  TARGET void gather_##NAME(const LocalSparse& B, const double* X, int ldx, double* Y, int ldy, int len,          \
                            double alpha) {                                                                       \
    gather_loop(B, X, ldx, Y, ldy, len, alpha);                                                                   \
  }                                                                                                                \
  TARGET void solve_gather_##NAME(const LocalSparse& B, const double* X, double* Y, int p, double alpha) {        \
    gather_loop(B, X, p, Y, p, p, alpha);                                                                         \
  }                                                                                                                \
  TARGET void solve_scatter_##NAME(const LocalSparse& B, const double* X, double* Y, int p, double alpha) {       \
    scatter_loop(B, X, p, Y, p, p, alpha);                                                                        \
  }                                                                                                                \
  TARGET void zt_times_s_##NAME(const double* Zt, const double* P, int b, int p, double* Yt) {                     \
    zt_times_packed_loop(Zt, P, b, p, Yt);                                                                        \
  }

GRAINWAVE_LAYER_LOOPS(generic, )

#if GRAINWAVE_LAYER_X86
GRAINWAVE_LAYER_LOOPS(avx2, GRAINWAVE_TARGET_AVX2)

// ------------------------------------------------ AVX-512 by hand, p = 8 Q

/// zt_times_packed_loop for p = 8 or 16 in AVX-512 registers, eight columns
/// of Yt at a time: faster than BLAS on such skinny products, which would
/// also need the full matrix (docs/performance.md, "Window").
template <int Q>
GRAINWAVE_TARGET_AVX512 void zt_times_s_avx512(const double* Zt, const double* P, int b, double* Yt) {
  constexpr int p = 8 * Q;
  std::fill(Yt, Yt + std::size_t(p) * b, 0.0);
  int j0 = 0;
  for (; j0 + 8 <= b; j0 += 8) {
    __m512d acc[Q][8], zj[Q][8];
    for (int jj = 0; jj < 8; ++jj)
      for (int q = 0; q < Q; ++q) {
        acc[q][jj] = _mm512_loadu_pd(Yt + std::size_t(j0 + jj) * p + 8 * q);
        zj[q][jj] = _mm512_loadu_pd(Zt + std::size_t(j0 + jj) * p + 8 * q);
      }
    for (int i = j0; i < j0 + 8; ++i, P += 8) {  // diagonal 8 x 8 block, both triangles stored
      __m512d z[Q];
      for (int q = 0; q < Q; ++q) z[q] = _mm512_loadu_pd(Zt + std::size_t(i) * p + 8 * q);
      for (int jj = 0; jj < 8; ++jj) {
        const __m512d sv = _mm512_set1_pd(P[jj]);
        for (int q = 0; q < Q; ++q) acc[q][jj] = _mm512_fmadd_pd(z[q], sv, acc[q][jj]);
      }
    }
    for (int i = j0 + 8; i < b; ++i, P += 8) {
      __m512d z[Q], y[Q];
      for (int q = 0; q < Q; ++q) {
        z[q] = _mm512_loadu_pd(Zt + std::size_t(i) * p + 8 * q);
        y[q] = _mm512_loadu_pd(Yt + std::size_t(i) * p + 8 * q);
      }
      for (int jj = 0; jj < 8; ++jj) {
        const __m512d sv = _mm512_set1_pd(P[jj]);
        for (int q = 0; q < Q; ++q) {
          acc[q][jj] = _mm512_fmadd_pd(z[q], sv, acc[q][jj]);
          y[q] = _mm512_fmadd_pd(zj[q][jj], sv, y[q]);
        }
      }
      for (int q = 0; q < Q; ++q) _mm512_storeu_pd(Yt + std::size_t(i) * p + 8 * q, y[q]);
    }
    for (int jj = 0; jj < 8; ++jj)
      for (int q = 0; q < Q; ++q) _mm512_storeu_pd(Yt + std::size_t(j0 + jj) * p + 8 * q, acc[q][jj]);
  }
  if (j0 < b) {  // last panel, w = b - j0 < 8 columns: only its w x w diagonal block
    const int w = b - j0;
    for (int i = j0; i < b; ++i, P += w) {
      __m512d z[Q];
      for (int q = 0; q < Q; ++q) z[q] = _mm512_loadu_pd(Zt + std::size_t(i) * p + 8 * q);
      for (int jj = 0; jj < w; ++jj) {
        const __m512d sv = _mm512_set1_pd(P[jj]);
        for (int q = 0; q < Q; ++q) {
          double* y = Yt + std::size_t(j0 + jj) * p + 8 * q;
          _mm512_storeu_pd(y, _mm512_fmadd_pd(z[q], sv, _mm512_loadu_pd(y)));
        }
      }
    }
  }
}

/// gather_loop and scatter_loop of the solves for p = 8 or 16 (each DOF's
/// p values one or two registers): the plain loops over a run-time length
/// of 8 are markedly slower (docs/performance.md, "Modes route").  Same
/// operations in the same order.
template <int Q>
GRAINWAVE_TARGET_AVX512 void gather_avx512(const LocalSparse& B, const double* X, double* Y, double alpha) {
  constexpr int p = 8 * Q;
  for (int c = 0; c < B.cols; ++c) {
    __m512d y[Q];
    for (int q = 0; q < Q; ++q) y[q] = _mm512_loadu_pd(Y + std::size_t(c) * p + 8 * q);
    for (int k = B.ptr[c]; k < B.ptr[c + 1]; ++k) {
      const __m512d v = _mm512_set1_pd(alpha * B.val[k]);
      const double* x = X + std::size_t(B.idx[k]) * p;
      for (int q = 0; q < Q; ++q) y[q] = _mm512_fmadd_pd(v, _mm512_loadu_pd(x + 8 * q), y[q]);
    }
    for (int q = 0; q < Q; ++q) _mm512_storeu_pd(Y + std::size_t(c) * p + 8 * q, y[q]);
  }
}

template <int Q>
GRAINWAVE_TARGET_AVX512 void scatter_avx512(const LocalSparse& B, const double* X, double* Y, double alpha) {
  constexpr int p = 8 * Q;
  for (int c = 0; c < B.cols; ++c) {
    __m512d x[Q];
    for (int q = 0; q < Q; ++q) x[q] = _mm512_loadu_pd(X + std::size_t(c) * p + 8 * q);
    for (int k = B.ptr[c]; k < B.ptr[c + 1]; ++k) {
      const __m512d v = _mm512_set1_pd(alpha * B.val[k]);
      double* y = Y + std::size_t(B.idx[k]) * p;
      for (int q = 0; q < Q; ++q) _mm512_storeu_pd(y + 8 * q, _mm512_fmadd_pd(v, x[q], _mm512_loadu_pd(y + 8 * q)));
    }
  }
}

// The AVX-512 set: the hand kernels for p = 8 or 16, the plain loops
// compiled for x86-64-v4 otherwise.
GRAINWAVE_TARGET_AVX512 void gather_avx512_any(const LocalSparse& B, const double* X, int ldx, double* Y, int ldy,
                                               int len, double alpha) {
  gather_loop(B, X, ldx, Y, ldy, len, alpha);
}
GRAINWAVE_TARGET_AVX512 void solve_gather_avx512(const LocalSparse& B, const double* X, double* Y, int p,
                                                 double alpha) {
  if (p == 8) return gather_avx512<1>(B, X, Y, alpha);
  if (p == 16) return gather_avx512<2>(B, X, Y, alpha);
  gather_loop(B, X, p, Y, p, p, alpha);
}
GRAINWAVE_TARGET_AVX512 void solve_scatter_avx512(const LocalSparse& B, const double* X, double* Y, int p,
                                                  double alpha) {
  if (p == 8) return scatter_avx512<1>(B, X, Y, alpha);
  if (p == 16) return scatter_avx512<2>(B, X, Y, alpha);
  scatter_loop(B, X, p, Y, p, p, alpha);
}
GRAINWAVE_TARGET_AVX512 void zt_times_s_avx512_any(const double* Zt, const double* P, int b, int p, double* Yt) {
  if (p == 8) return zt_times_s_avx512<1>(Zt, P, b, Yt);
  if (p == 16) return zt_times_s_avx512<2>(Zt, P, b, Yt);
  zt_times_packed_loop(Zt, P, b, p, Yt);
}
#endif

constexpr LayerKernels kGeneric{gather_generic, solve_gather_generic, solve_scatter_generic, zt_times_s_generic};
#if GRAINWAVE_LAYER_X86
constexpr LayerKernels kAvx2{gather_avx2, solve_gather_avx2, solve_scatter_avx2, zt_times_s_avx2};
constexpr LayerKernels kAvx512{gather_avx512_any, solve_gather_avx512, solve_scatter_avx512, zt_times_s_avx512_any};
#endif

}  // namespace

const LayerKernels& layer_kernels(Isa isa) {
#if GRAINWAVE_LAYER_X86
  if (isa == Isa::avx512) return kAvx512;
  if (isa == Isa::avx2) return kAvx2;
#endif
  (void)isa;
  return kGeneric;
}

}  // namespace grainwave::modes_internal
