// The block-sparse (BSR) form of the scaled dynamical matrix and the fused
// Chebyshev step of the kernel polynomial method (modes/bsr.hpp).  The loops
// are plain C++ on GCC's generic vectors of the native width, with the block
// size B and the panel width W fixed at compile time, so that g++ keeps the
// B x W accumulators of a block row in vector registers (the same loops on
// scalar arrays were vectorised across the block instead); they are compiled once per instruction set (baseline,
// x86-64-v3 = AVX2, x86-64-v4 = AVX-512) and picked by util/simd.hpp
// active_isa().  This file is compiled with -ffp-contract=off (CMakeLists):
// no version fuses a * b + c, so all round alike.
#include "grainwave/modes/bsr.hpp"

#include <Eigen/SparseCore>
#include <algorithm>
#include <functional>
#include <stdexcept>

#include "grainwave/util/simd.hpp"

#if defined(__GNUC__) && defined(__x86_64__)
#define GRAINWAVE_BSR_X86 1
#define GRAINWAVE_TARGET_AVX512 __attribute__((target("arch=x86-64-v4")))
#define GRAINWAVE_TARGET_AVX2 __attribute__((target("arch=x86-64-v3")))
#endif

namespace grainwave {

BsrMatrix scaled_bsr_rows(long block_rows, int B, const Eigen::VectorXd& s, double a, double b,
                          const std::function<bool(long)>& present,
                          const std::function<void(long, std::vector<long>&, std::vector<double>&)>& row) {
  if (B < 1 || s.size() != block_rows * B) throw std::invalid_argument("scaled_bsr_rows: s must have block_rows x B entries");
  BsrMatrix A;
  A.block = B;
  A.block_rows = block_rows;
  A.ptr.assign(std::size_t(block_rows) + 1, 0);
  std::vector<std::int64_t> slot(std::size_t(block_rows), -1);  // block of column J in the current row
  std::vector<std::vector<long>> cols(static_cast<std::size_t>(B));
  std::vector<std::vector<double>> vals(static_cast<std::size_t>(B));
  for (long I = 0; I < block_rows; ++I) {
    const std::size_t first = A.column.size();
    if (present(I)) {
      for (int r = 0; r < B; ++r) row(I * B + r, cols[std::size_t(r)], vals[std::size_t(r)]);
      // The block columns of the row, increasing (the rows' columns are sorted).
      std::vector<std::int32_t> bc{std::int32_t(I)};
      for (int r = 0; r < B; ++r)
        for (const long c : cols[std::size_t(r)]) bc.push_back(std::int32_t(c / B));
      std::sort(bc.begin(), bc.end());
      bc.erase(std::unique(bc.begin(), bc.end()), bc.end());
      for (std::int32_t J : bc) {
        slot[std::size_t(J)] = std::int64_t(A.column.size());
        A.column.push_back(J);
      }
      A.value.resize(A.column.size() * std::size_t(B * B), 0.0);
      double* diag = A.value.data() + std::size_t(slot[std::size_t(I)]) * std::size_t(B * B);
      for (int r = 0; r < B; ++r) {
        const long i = I * B + r;
        const std::vector<long>& ci = cols[std::size_t(r)];
        const std::vector<double>& vi = vals[std::size_t(r)];
        bool stored = false;  // K_ii stored: ((s_i K_ii) s_i - b) / a, else (0 - b) / a
        for (std::size_t k = 0; k < ci.size(); ++k) {
          const long j = ci[k];
          double v = (s[i] * vi[k]) * s[j];
          if (i == j) {
            v -= b;
            stored = true;
          }
          A.value[std::size_t(slot[std::size_t(j / B)]) * std::size_t(B * B) + std::size_t(r * B + j % B)] = v / a;
        }
        if (!stored) diag[r * B + r] = -b / a;
      }
      for (std::size_t k = first; k < A.column.size(); ++k) slot[std::size_t(A.column[k])] = -1;
    }
    A.ptr[std::size_t(I) + 1] = std::int64_t(A.column.size());
  }
  return A;
}

BsrMatrix scaled_bsr(const SparseMatrix& K, const Eigen::VectorXd& m, int B, double a, double b) {
  if (B < 1 || K.rows() != K.cols() || K.rows() != m.size() || K.rows() % B != 0)
    throw std::invalid_argument("scaled_bsr: K must be square, of the size of m, in blocks of B rows");
  // Straight from K's compressed columns, block column by block column (no
  // row-major copy of K): pass 1 counts the blocks of each block row, pass 2
  // appends block column J to the rows it reaches (J increasing, so each
  // row's block columns come out in order) and writes the entries.
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  const long nb = K.rows() / B;
  BsrMatrix A;
  A.block = B;
  A.block_rows = nb;
  A.ptr.assign(std::size_t(nb) + 1, 0);
  std::vector<long> mark(std::size_t(nb), -1);
  // the block rows of block column J: I = J (always), then those of its entries
  auto for_each_block = [&](long J, auto&& visit) {
    mark[std::size_t(J)] = J;
    visit(J);
    for (long c = J * B; c < (J + 1) * B; ++c)
      for (SparseMatrix::InnerIterator it(K, c); it; ++it) {
        const long I = long(it.row()) / B;
        if (mark[std::size_t(I)] != J) {
          mark[std::size_t(I)] = J;
          visit(I);
        }
      }
  };
  for (long J = 0; J < nb; ++J) for_each_block(J, [&](long I) { ++A.ptr[std::size_t(I) + 1]; });
  for (long I = 0; I < nb; ++I) A.ptr[std::size_t(I) + 1] += A.ptr[std::size_t(I)];
  A.column.resize(std::size_t(A.ptr.back()));
  A.value.assign(A.column.size() * std::size_t(B * B), 0.0);
  std::vector<std::int64_t> fill(A.ptr.begin(), A.ptr.end() - 1), slot(std::size_t(nb), -1);
  std::fill(mark.begin(), mark.end(), -1);
  std::vector<std::uint8_t> stored(std::size_t(K.rows()), 0);
  for (long J = 0; J < nb; ++J) {
    for_each_block(J, [&](long I) {
      slot[std::size_t(I)] = fill[std::size_t(I)]++;
      A.column[std::size_t(slot[std::size_t(I)])] = std::int32_t(J);
    });
    for (long j = J * B; j < (J + 1) * B; ++j)
      for (SparseMatrix::InnerIterator it(K, j); it; ++it) {
        const long i = long(it.row());
        double v = (s[i] * it.value()) * s[j];  // ((s_i K_ij) s_j - [i = j] b) / a
        if (i == j) {
          v -= b;
          stored[std::size_t(i)] = 1;
        }
        A.value[std::size_t(slot[std::size_t(i / B)]) * std::size_t(B * B) + std::size_t((i % B) * B + j % B)] = v / a;
      }
  }
  // K_ii not stored: (0 - b) / a on the diagonal block, found in its row
  for (long i = 0; i < K.rows(); ++i) {
    if (stored[std::size_t(i)]) continue;
    const long I = i / B;
    const auto first = A.column.begin() + A.ptr[std::size_t(I)], last = A.column.begin() + A.ptr[std::size_t(I) + 1];
    const std::size_t k = std::size_t(std::lower_bound(first, last, std::int32_t(I)) - A.column.begin());
    A.value[k * std::size_t(B * B) + std::size_t((i % B) * B + i % B)] = -b / a;
  }
  return A;
}

namespace {

/// L doubles in GCC's generic vector type, L the native width of the
/// instruction set (2 for the SSE2 baseline, 4 for AVX2, 8 for AVX-512):
/// a wider vector than the target's registers is lowered through the stack
/// (the broadcasts of A's entries stored as scalars and reloaded as vectors,
/// ~1 GFLOP/s on AVX2).  Each lane is one column of the panel, and its
/// operations are the same for every L.  Vu: the same, for loads and stores
/// at any double-aligned address.
template <int L>
struct Lanes;
template <>
struct Lanes<2> {
  typedef double V __attribute__((vector_size(16)));
  typedef double Vu __attribute__((vector_size(16), aligned(8)));
};
template <>
struct Lanes<4> {
  typedef double V __attribute__((vector_size(32)));
  typedef double Vu __attribute__((vector_size(32), aligned(8)));
};
template <>
struct Lanes<8> {
  typedef double V __attribute__((vector_size(64)));
  typedef double Vu __attribute__((vector_size(64), aligned(8)));
};
// Loads and stores as lvalues (no function takes or returns a V: -Wpsabi).
#define GRAINWAVE_V(p) (*reinterpret_cast<typename Lanes<L>::Vu*>(p))
#define GRAINWAVE_CV(p) (*reinterpret_cast<const typename Lanes<L>::Vu*>(p))

/// acc[r][q] = sum_k (A_Ik X_k)(r, L q .. L q + L - 1) for block row I, the
/// terms in increasing column order (blocks k, then the block's columns s).
template <int L, int B, int Q>
[[gnu::always_inline]] inline void block_row(const BsrMatrix& A, long I, const double* __restrict X,
                                             typename Lanes<L>::V (&acc)[B][Q]) {
  using V = typename Lanes<L>::V;
  constexpr int W = L * Q;
  for (int r = 0; r < B; ++r)
    for (int q = 0; q < Q; ++q) acc[r][q] = V{};
  const std::int32_t* __restrict col = A.column.data();
  const double* __restrict val = A.value.data();
  for (std::int64_t k = A.ptr[std::size_t(I)]; k < A.ptr[std::size_t(I) + 1]; ++k) {
    const double* __restrict a = val + k * (B * B);
    const double* __restrict x = X + long(col[k]) * (B * W);
    for (int s = 0; s < B; ++s)
      for (int q = 0; q < Q; ++q) {
        const V xv = GRAINWAVE_CV(x + s * W + L * q);
        for (int r = 0; r < B; ++r) acc[r][q] += a[r * B + s] * xv;
      }
  }
}

/// Block rows [I0, I1): Z = acc (First) or Z = 2 acc - Z, and the column sums
/// of Z X, Z Z (and X X) over the rows in increasing order.
template <int L, int B, int Q, bool First>
[[gnu::always_inline]] inline void step_loop(const BsrMatrix& A, long I0, long I1, const double* __restrict X,
                                             double* __restrict Z, double* __restrict zx, double* __restrict zz,
                                             double* __restrict xx) {
  using V = typename Lanes<L>::V;
  constexpr int W = L * Q;
  V szx[Q], szz[Q], sxx[Q];
  for (int q = 0; q < Q; ++q) szx[q] = szz[q] = sxx[q] = V{};
  for (long I = I0; I < I1; ++I) {
    V acc[B][Q];
    block_row<L, B, Q>(A, I, X, acc);
    const double* __restrict xi = X + I * (B * W);
    double* __restrict zi = Z + I * (B * W);
    for (int r = 0; r < B; ++r)
      for (int q = 0; q < Q; ++q) {
        const V z = First ? acc[r][q] : 2.0 * acc[r][q] - GRAINWAVE_CV(zi + r * W + L * q);
        const V x = GRAINWAVE_CV(xi + r * W + L * q);
        GRAINWAVE_V(zi + r * W + L * q) = z;
        szx[q] += z * x;
        szz[q] += z * z;
        if (First) sxx[q] += x * x;
      }
  }
  for (int q = 0; q < Q; ++q) {
    GRAINWAVE_V(zx + L * q) = szx[q];
    GRAINWAVE_V(zz + L * q) = szz[q];
    if (First) GRAINWAVE_V(xx + L * q) = sxx[q];
  }
}

/// Y = A X on all rows (no sums).
template <int L, int B, int Q>
[[gnu::always_inline]] inline void multiply_loop(const BsrMatrix& A, const double* __restrict X, double* __restrict Y) {
  using V = typename Lanes<L>::V;
  constexpr int W = L * Q;
  for (long I = 0; I < A.block_rows; ++I) {
    V acc[B][Q];
    block_row<L, B, Q>(A, I, X, acc);
    for (int r = 0; r < B; ++r)
      for (int q = 0; q < Q; ++q) GRAINWAVE_V(Y + I * (B * W) + r * W + L * q) = acc[r][q];
  }
}

using StepFn = void (*)(const BsrMatrix&, long, long, const double*, double*, double*, double*, double*);
using MultiplyFn = void (*)(const BsrMatrix&, const double*, double*);

/// The kernels of one instruction set, for B in {3, 6} and W in {8, 16, 32}.
struct BsrKernels {
  StepFn step[2][3][2];     ///< [B == 6][W index][first]
  MultiplyFn multiply[2][3];
};

#define GRAINWAVE_BSR_VERSION(NAME, TARGET, L)                                                          \
  template <int B, int W, bool First>                                                                   \
  TARGET void step_##NAME(const BsrMatrix& A, long I0, long I1, const double* X, double* Z, double* zx, \
                          double* zz, double* xx) {                                                     \
    step_loop<L, B, W / L, First>(A, I0, I1, X, Z, zx, zz, xx);                                         \
  }                                                                                                     \
  template <int B, int W>                                                                               \
  TARGET void multiply_##NAME(const BsrMatrix& A, const double* X, double* Y) {                         \
    multiply_loop<L, B, W / L>(A, X, Y);                                                                \
  }                                                                                                     \
  template <int B>                                                                                      \
  constexpr void fill_##NAME(BsrKernels& k, int b) {                                                    \
    k.step[b][0][0] = step_##NAME<B, 8, false>;                                                         \
    k.step[b][0][1] = step_##NAME<B, 8, true>;                                                          \
    k.step[b][1][0] = step_##NAME<B, 16, false>;                                                        \
    k.step[b][1][1] = step_##NAME<B, 16, true>;                                                         \
    k.step[b][2][0] = step_##NAME<B, 32, false>;                                                        \
    k.step[b][2][1] = step_##NAME<B, 32, true>;                                                         \
    k.multiply[b][0] = multiply_##NAME<B, 8>;                                                           \
    k.multiply[b][1] = multiply_##NAME<B, 16>;                                                          \
    k.multiply[b][2] = multiply_##NAME<B, 32>;                                                          \
  }                                                                                                     \
  constexpr BsrKernels make_##NAME() {                                                                  \
    BsrKernels k{};                                                                                     \
    fill_##NAME<3>(k, 0);                                                                               \
    fill_##NAME<6>(k, 1);                                                                               \
    return k;                                                                                           \
  }

GRAINWAVE_BSR_VERSION(generic, , 2)
constexpr BsrKernels kGeneric = make_generic();
#if GRAINWAVE_BSR_X86
GRAINWAVE_BSR_VERSION(avx2, GRAINWAVE_TARGET_AVX2, 4)
GRAINWAVE_BSR_VERSION(avx512, GRAINWAVE_TARGET_AVX512, 8)
constexpr BsrKernels kAvx2 = make_avx2();
constexpr BsrKernels kAvx512 = make_avx512();
#endif

const BsrKernels& kernels() {
#if GRAINWAVE_BSR_X86
  const Isa isa = active_isa();
  if (isa == Isa::avx512) return kAvx512;
  if (isa == Isa::avx2) return kAvx2;
#endif
  return kGeneric;
}

int width_index(int w) {
  if (w == 8) return 0;
  if (w == 16) return 1;
  if (w == 32) return 2;
  throw std::invalid_argument("bsr: panel width must be 8, 16 or 32");
}

int block_index(int B) {
  if (B == 3) return 0;
  if (B == 6) return 1;
  throw std::invalid_argument("bsr: block size must be 3 or 6");
}

}  // namespace

bool bsr_panel_supported(int w) { return w == 8 || w == 16 || w == 32; }

void bsr_multiply(const BsrMatrix& A, const double* X, double* Y, int width) {
  kernels().multiply[block_index(A.block)][width_index(width)](A, X, Y);
}

void chebyshev_step(const BsrMatrix& A, long row0, long row1, const double* X, double* Z, int width, bool first,
                    double* zx, double* zz, double* xx) {
  kernels().step[block_index(A.block)][width_index(width)][first ? 1 : 0](A, row0, row1, X, Z, zx, zz, xx);
}

}  // namespace grainwave
