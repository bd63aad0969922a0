#pragma once
// The scaled dynamical matrix of the kernel polynomial method (modes/kpm.hpp,
// docs/theory.md section 8) in block compressed sparse rows (BSR): one
// block row per particle with DOFs, B x B blocks (B = 3 translations, or 6
// with rotations; the DofMap numbers a particle's DOFs consecutively), and
// the Chebyshev step on panels of W vectors stored row-major (row r of the
// panel is W consecutive doubles), for W = 8, 16 or 32.
//
// The kernels (src/modes/kernels/bsr.cpp) exist for the instruction sets of
// util/simd.hpp (generic, AVX2, AVX-512), compiled without contraction of
// a * b + c into FMA: every version rounds alike, and each element of A X
// is the sum over its row's stored entries in increasing column order, as
// Eigen's row-major sparse x dense product forms it.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "grainwave/contact/stiffness.hpp"

namespace grainwave {

/// A~ = (M^-1/2 K M^-1/2 - b I) / a in BSR form: entry (i, j) is
/// ((s_i K_ij) s_j - [i = j] b) / a with s = m^-1/2.
struct BsrMatrix {
  int block = 3;                     ///< B: rows and columns of a block
  long block_rows = 0;               ///< particles with DOFs (rows = block_rows * B)
  std::vector<std::int64_t> ptr;     ///< first block of each block row, shape (block_rows + 1)
  std::vector<std::int32_t> column;  ///< block column of each block, increasing within a row
  std::vector<double> value;         ///< B x B row-major per block
  long rows() const { return block_rows * block; }
  std::size_t blocks() const { return column.size(); }
};

/// From K (symmetric, DOF map order) and the DOF masses m; `block` must
/// divide K.rows() (3 or 6).
BsrMatrix scaled_bsr(const SparseMatrix& K, const Eigen::VectorXd& m, int block, double a, double b);

/// The same construction from rows handed over one at a time, in the
/// matrix's own numbering of block_rows x B rows and columns: block row I
/// has blocks when present(I) (its own diagonal block always), none
/// otherwise; row(i, cols, vals) gives row i of K (columns increasing);
/// s = m^-1/2 in that numbering.  (src/mpi/kpm.cpp: a rank's rows, its
/// ghost particles' rows empty.)
BsrMatrix scaled_bsr_rows(long block_rows, int block, const Eigen::VectorXd& s, double a, double b,
                          const std::function<bool(long)>& present,
                          const std::function<void(long, std::vector<long>&, std::vector<double>&)>& row);

/// Panel widths the kernels are compiled for.
bool bsr_panel_supported(int width);

/// Y = A X for row-major panels X, Y of shape (A.rows(), width).
void bsr_multiply(const BsrMatrix& A, const double* X, double* Y, int width);

/// One Chebyshev step on the block rows [row0, row1) of a panel of `width`
/// vectors, X = T_j(A~) v (read on all rows), Z = T_(j-1)(A~) v on entry and
/// T_(j+1) v = 2 A X - Z on return (rows [row0, row1) only); with
/// `first` (j = 0) Z is only written, Z = A X.  Per column c it sets, summed
/// over the rows of the range in increasing order,
///   zx[c] = sum_r Z(r, c) X(r, c),  zz[c] = sum_r Z(r, c)^2  (the new Z),
/// and with `first` also xx[c] = sum_r X(r, c)^2 (xx may be null otherwise).
void chebyshev_step(const BsrMatrix& A, long row0, long row1, const double* X, double* Z, int width, bool first,
                    double* zx, double* zz, double* xx);

}  // namespace grainwave
