// Residuals |K phi - w^2 M phi| / |K phi| of computed modes, and the sparse
// product K X on row-major blocks that they and the block solver's
// convergence test (block_lanczos.cpp) use.
#include <algorithm>
#include <cmath>

#include "grainwave/modes/eigensolver.hpp"
#include "solvers.hpp"

namespace grainwave {

namespace modes_internal {

// A plain loop: compiled by GCC for x86-64-v4, x86-64-v3 and the baseline and
// picked by the CPU at load time (target_clones; no hand-written
// instruction-set code, so util/simd.hpp does not limit it).  Each version
// does the same operations in the same order.
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#endif
void sparse_times_rows(const SparseMatrix& K, const double* X, double* Y, int w) {
  const int* ptr = K.outerIndexPtr();
  const int* idx = K.innerIndexPtr();
  const double* val = K.valuePtr();
  for (int c = 0; c < K.outerSize(); ++c) {
    const double* __restrict xc = X + std::size_t(c) * w;
    for (int k = ptr[c]; k < ptr[c + 1]; ++k) {
      double* __restrict y = Y + std::size_t(idx[k]) * w;
      const double v = val[k];
      for (int q = 0; q < w; ++q) y[q] += v * xc[q];
    }
  }
}

}  // namespace modes_internal

Eigen::VectorXd mode_residuals(const SparseMatrix& K, const Eigen::VectorXd& m, const Eigen::VectorXd& omega2,
                               const Eigen::MatrixXd& vectors) {
  const long k = vectors.cols();
  Eigen::VectorXd res(k);
  double knorm1 = 0.0;
  for (int c = 0; c < K.outerSize(); ++c) {
    double s = 0;
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) s += std::abs(it.value());
    knorm1 = std::max(knorm1, s);
  }
  // K V in column blocks, with the block stored row-major so that each
  // stored entry of K is one short axpy (one pass over K per block).
  const long n = vectors.rows();
  SparseMatrix compressed;
  const SparseMatrix* Kc = &K;
  if (!K.isCompressed()) {
    compressed = K;
    compressed.makeCompressed();
    Kc = &compressed;
  }
  constexpr long cb = 16;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X, KX;
  for (long j0 = 0; j0 < k; j0 += cb) {
    const long w = std::min(cb, k - j0);
    X = vectors.middleCols(j0, w);
    KX.setZero(n, w);
    modes_internal::sparse_times_rows(*Kc, X.data(), KX.data(), int(w));
    double kn2[cb] = {}, r2[cb] = {}, x2[cb] = {};
    for (long row = 0; row < n; ++row) {
      const double* kx = KX.data() + row * w;
      const double* x = X.data() + row * w;
      for (long q = 0; q < w; ++q) {
        const double d = kx[q] - omega2[j0 + q] * m[row] * x[q];
        kn2[q] += kx[q] * kx[q];
        r2[q] += d * d;
        x2[q] += x[q] * x[q];
      }
    }
    for (long q = 0; q < w; ++q) {
      const double kn = std::sqrt(kn2[q]);
      res[j0 + q] = std::sqrt(r2[q]) / (kn > 0.0 ? kn : knorm1 * std::sqrt(x2[q]));
    }
  }
  return res;
}

}  // namespace grainwave
