// The shift-inverted operator of the block solver on blocks of right-hand
// sides: CHOLMOD's (shift_invert.cpp) or the dense block-tridiagonal
// factorisation of A - sigma I by layer (docs/theory.md section 7).
#include "layer_factor.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

#include "grainwave/modes/shift_invert.hpp"
#include "grainwave/util/memory.hpp"
#include "grainwave/util/timer.hpp"
#include "kernels/layer_solve.hpp"
#include "lapack.hpp"

namespace grainwave::modes_internal {

namespace {

struct CholmodBlockInverse : BlockInverse {
  CholmodShiftInvert op;
  Eigen::MatrixXd x, y;
  CholmodBlockInverse(const SparseMatrix& K, const Eigen::VectorXd& m, Ordering o, double sigma) : op(K, m, o) {
    op.set_shift(sigma);
  }
  void solve(const double* X, int ldx, int p, double* Y, int ldy) override {
    const long n = op.rows();
    x = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>(X, n, p, Eigen::OuterStride<>(ldx));
    op.solve_block(x, y);
    Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>(Y, n, p, Eigen::OuterStride<>(ldy)) = y;
  }
};

/// Dense block-tridiagonal factorisation of A - sigma I by layers: blocks
/// t = 0..T-1 of rows [start_t, start_t + size_t), diagonal blocks D_t and
/// sparse couplings B_t (rows of t, columns of t+1).  Schur complements
/// S_0 = D_0, S_{t+1} = D_{t+1} - B_t^T S_t^-1 B_t; each S_t is inverted
/// explicitly (LAPACK dgetrf + dgetri, LU with partial pivoting, BLAS-3) in
/// a full scratch block, and only the lower triangle of the (symmetrised)
/// inverse is kept, packed by pack_lower (half the memory and half the
/// first-touch page faults of full blocks).  A solve is two dense products
/// per layer plus sparse ones:
///   forward  y_t = S_t^-1 z_t,  z_{t+1} = x_{t+1} - B_t^T y_t,
///   backward x_t = S_t^-1 (z_t - B_t x_{t+1}).
/// The right-hand sides are held transposed per layer (p x size_t, each DOF's
/// p values contiguous), so the sparse products are short axpys over p and
/// the dense ones are Z^T S_t^-1 (S_t^-1 symmetric).
/// The symmetric-indefinite alternative (dsytrf + dsytri2 or dsytri_3) was
/// slower here (docs/performance.md, "Modes route"): OpenBLAS's dgetrf and
/// dgetri are its own blocked kernels while dsytrf/dsytri2 are reference
/// LAPACK.
class LayerBlockInverse : public BlockInverse {
 public:
  /// With `negative` set, also counts the negative eigenvalues of every
  /// Schur complement into *negative (Sylvester inertia of A - sigma I,
  /// count_below_shift); without `keep_inverse` the packed inverses are not
  /// stored (inertia only: solve() must not be called).
  LayerBlockInverse(const SparseMatrix& K, const Eigen::VectorXd& sc, double sigma, const std::vector<int>& blk_of_row,
                    long* negative = nullptr, bool keep_inverse = true);
  void solve(const double* X, int ldx, int p, double* Y, int ldy) override;

 private:
  std::vector<int> start, size;
  std::vector<std::size_t> offset;  // of the packed S_t^-1 in store
  std::unique_ptr<HugeBuffer<double>> store;
  std::vector<LocalSparse> B;
  std::vector<Eigen::MatrixXd> zs, ys;
  int n = 0;

  const double* Sinv(int t) const { return store->data() + offset[t]; }
  void layout(const std::vector<int>& blk_of_row, bool keep_inverse);
  void couplings(const SparseMatrix& K, const Eigen::VectorXd& sc, const std::vector<int>& blk_of_row);
  void diagonal_block(const SparseMatrix& K, const Eigen::VectorXd& sc, double sigma,
                      const std::vector<int>& blk_of_row, int t, double* D) const;
  static void invert(double* S, int b, int t, double sigma, std::vector<int>& ipiv, std::vector<double>& work);
  static long negative_eigenvalues(const double* S, int b, int t, double sigma, std::vector<double>& scratch,
                                   std::vector<int>& ipiv, std::vector<double>& work);
};

/// Blocks of rows and the offsets of the packed inverses.
void LayerBlockInverse::layout(const std::vector<int>& blk_of_row, bool keep_inverse) {
  const int T = blk_of_row.back() + 1;
  start.assign(T, 0);
  size.assign(T, 0);
  for (int i = n - 1; i >= 0; --i) start[blk_of_row[i]] = i;
  for (int i = 0; i < n; ++i) ++size[blk_of_row[i]];
  offset.assign(T + 1, 0);
  for (int t = 0; t < T; ++t) offset[t + 1] = offset[t] + packed_size(size[t]);
  if (keep_inverse) store = std::make_unique<HugeBuffer<double>>(offset[T]);
}

/// Couplings B_t from the columns of layer t+1 (rows of layer t).
void LayerBlockInverse::couplings(const SparseMatrix& K, const Eigen::VectorXd& sc,
                                  const std::vector<int>& blk_of_row) {
  const int T = int(start.size());
  B.resize(T > 1 ? T - 1 : 0);
  for (int t = 0; t + 1 < T; ++t) {
    B[t].rows = size[t];
    B[t].cols = size[t + 1];
    B[t].ptr.assign(1, 0);
  }
  for (int c = 0; c < K.outerSize(); ++c) {
    const int tc = blk_of_row[c];
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) {
      const int r = int(it.row()), tr = blk_of_row[r];
      if (tr + 1 == tc) {
        B[tr].idx.push_back(r - start[tr]);
        B[tr].val.push_back(it.value() * (sc[r] * sc[c]));
      }
    }
    if (tc > 0) B[tc - 1].ptr.push_back(int(B[tc - 1].idx.size()));
  }
}

/// D_t = diagonal block of A - sigma I (full, column-major, size_t^2),
/// A = S K S with S = diag(sc) = M^-1/2 (scaled on the fly: no copy of K).
void LayerBlockInverse::diagonal_block(const SparseMatrix& K, const Eigen::VectorXd& sc, double sigma,
                                       const std::vector<int>& blk_of_row, int t, double* D) const {
  const int b = size[t];
  std::fill(D, D + std::size_t(b) * b, 0.0);
  for (int j = 0; j < b; ++j) {
    double* d = D + std::size_t(j) * b;
    d[j] = -sigma;
    const int c = start[t] + j;
    for (SparseMatrix::InnerIterator it(K, c); it; ++it)
      if (blk_of_row[it.row()] == t) d[it.row() - start[t]] += it.value() * (sc[it.row()] * sc[c]);
  }
}

/// S <- S^-1 in place (LU with partial pivoting), symmetrised.
void LayerBlockInverse::invert(double* Sd, int b, int t, double sigma, std::vector<int>& ipiv,
                               std::vector<double>& work) {
  Eigen::Map<Eigen::MatrixXd> S(Sd, b, b);
  ipiv.resize(b);
  int info = 0;
  dgetrf_(&b, &b, S.data(), &b, ipiv.data(), &info);
  if (info == 0) {
    int lwork = -1;
    double wq = 0;
    dgetri_(&b, S.data(), &b, ipiv.data(), &wq, &lwork, &info);
    lwork = std::max(1, int(wq));
    work.resize(lwork);
    dgetri_(&b, S.data(), &b, ipiv.data(), work.data(), &lwork, &info);
  }
  if (info != 0) {
    std::ostringstream s;
    s << "block factorisation of A - sigma I failed at layer block " << t << " (sigma = " << sigma
      << " rad^2/s^2, LAPACK info " << info << "): singular Schur complement; move the target frequency"
      << " slightly or use factor = cholmod";
    throw std::runtime_error(s.str());
  }
  for (int j = 0; j < b; ++j)  // symmetrise
    for (int i = j + 1; i < b; ++i) S(i, j) = S(j, i) = 0.5 * (S(i, j) + S(j, i));
}

/// Negative eigenvalues of the symmetric b x b block S (full, column-major):
/// Bunch-Kaufman S = P L D L^T P^T (dsytrf on a copy), D of 1 x 1 and 2 x 2
/// blocks, congruent to S.  A 2 x 2 block [a c; c d] has one negative
/// eigenvalue when its determinant is negative, two when it is positive and
/// a + d < 0.
long LayerBlockInverse::negative_eigenvalues(const double* S, int b, int t, double sigma, std::vector<double>& F,
                                             std::vector<int>& ipiv, std::vector<double>& work) {
  F.assign(S, S + std::size_t(b) * b);
  ipiv.resize(b);
  const char uplo = 'L';
  int lwork = -1, info = 0;
  double wq = 0;
  dsytrf_(&uplo, &b, F.data(), &b, ipiv.data(), &wq, &lwork, &info, 1);
  lwork = std::max(1, int(wq));
  if (work.size() < std::size_t(lwork)) work.resize(lwork);
  dsytrf_(&uplo, &b, F.data(), &b, ipiv.data(), work.data(), &lwork, &info, 1);
  if (info != 0) {
    std::ostringstream s;
    s << "inertia of A - sigma I: LDL^T of the Schur complement of layer block " << t << " failed (sigma = " << sigma
      << " rad^2/s^2, LAPACK dsytrf info " << info << "): sigma is (numerically) an eigenvalue; move it slightly";
    throw std::runtime_error(s.str());
  }
  long neg = 0;
  for (int k = 0; k < b;) {
    const double a = F[std::size_t(k) * b + k];
    if (ipiv[k] > 0 || k + 1 == b) {
      neg += a < 0.0;
      k += 1;
    } else {  // 2 x 2 pivot block rows k, k+1
      const double c = F[std::size_t(k) * b + k + 1], d = F[std::size_t(k + 1) * b + k + 1];
      const double det = a * d - c * c;
      neg += det < 0.0 ? 1 : (a + d < 0.0 ? 2 : 0);
      k += 2;
    }
  }
  return neg;
}

LayerBlockInverse::LayerBlockInverse(const SparseMatrix& K, const Eigen::VectorXd& sc, double sigma,
                                     const std::vector<int>& blk_of_row, long* negative, bool keep_inverse) {
  const double ta = cpu_seconds();
  n = int(K.rows());
  layout(blk_of_row, keep_inverse);
  couplings(K, sc, blk_of_row);
  const int T = int(start.size());
  const int bmax = *std::max_element(size.begin(), size.end());
  const LayerKernels& kernels = layer_kernels();
  // Two full scratch blocks: S_t (inverted in place) and S_{t+1}.
  std::vector<double> cur(std::size_t(bmax) * bmax), next(std::size_t(bmax) * bmax);
  diagonal_block(K, sc, sigma, blk_of_row, 0, cur.data());
  const double t_assemble = cpu_seconds() - ta;
  double t_lu = 0, t_pack = 0, t_schur = 0;
  Eigen::MatrixXd Y, Yt;
  std::vector<int> ipiv;
  std::vector<double> work, scratch;
  if (negative) *negative = 0;
  for (int t = 0; t < T; ++t) {
    const int b = size[t];
    const double t0 = cpu_seconds();
    if (negative) *negative += negative_eigenvalues(cur.data(), b, t, sigma, scratch, ipiv, work);
    invert(cur.data(), b, t, sigma, ipiv, work);
    const double t1 = cpu_seconds();
    t_lu += t1 - t0;
    if (keep_inverse) pack_lower(cur.data(), b, store->data() + offset[t]);
    const double t2 = cpu_seconds();
    t_pack += t2 - t1;
    if (t + 1 < T) {
      // S_{t+1} = D_{t+1} - B^T (S_t^-1 B): Y = S_t^-1 B column by column,
      // then (B^T Y)(:, i) = sum_k B(r_k, i) Y^T(:, r_k) (B^T Y is symmetric).
      const int b1 = size[t + 1];
      diagonal_block(K, sc, sigma, blk_of_row, t + 1, next.data());
      Y.setZero(b, b1);
      kernels.gather(B[t], cur.data(), b, Y.data(), b, b, 1.0);
      Yt = Y.transpose();
      kernels.gather(B[t], Yt.data(), b1, next.data(), b1, b1, -1.0);
      cur.swap(next);
    }
    t_schur += cpu_seconds() - t2;
  }
  if (std::getenv("GRAINWAVE_DEBUG_MODES"))
    std::fprintf(stderr, "layer factor (CPU): assembly %.2f s, lu+inverse %.2f s, pack (first touch) %.2f s, schur %.2f s\n",
                 t_assemble, t_lu, t_pack, t_schur);
}

void LayerBlockInverse::solve(const double* X, int ldx, int p, double* Y, int ldy) {
  const int T = int(start.size());
  if (int(zs.size()) != T) {
    zs.resize(T);
    ys.resize(T);
  }
  using CMap = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  using MMap = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
  for (int t = 0; t < T; ++t) {
    zs[t] = CMap(X + start[t], size[t], p, Eigen::OuterStride<>(ldx)).transpose();
    ys[t].resize(p, size[t]);
  }
  const LayerKernels& k = layer_kernels();
  // Forward: y_t = S_t^-1 z_t (transposed: y^T = z^T S_t^-1), z_{t+1} -= B_t^T y_t.
  for (int t = 0; t < T; ++t) {
    k.zt_times_s(zs[t].data(), Sinv(t), size[t], p, ys[t].data());
    if (t + 1 < T) k.solve_gather(B[t], ys[t].data(), zs[t + 1].data(), p, -1.0);
  }
  // Backward: x_{T-1} = y_{T-1}; x_t = S_t^-1 (z_t - B_t x_{t+1}).
  for (int t = T - 2; t >= 0; --t) {
    k.solve_scatter(B[t], ys[t + 1].data(), zs[t].data(), p, -1.0);
    k.zt_times_s(zs[t].data(), Sinv(t), size[t], p, ys[t].data());
  }
  for (int t = 0; t < T; ++t) MMap(Y + start[t], size[t], p, Eigen::OuterStride<>(ldy)) = ys[t].transpose();
}

/// Blocks for the layer factor: the request's dof_block when it is valid
/// (nondecreasing, couplings only between neighbouring blocks), otherwise
/// consecutive blocks of kd rows.  Returns an empty vector if dof_block was
/// given but couples non-neighbouring layers.
std::vector<int> layer_blocks(const SparseMatrix& K, const std::vector<int>& given) {
  const int n = int(K.rows());
  std::vector<int> blk(n);
  if (!given.empty()) {
    if (int(given.size()) != n)
      throw std::invalid_argument("solve_modes: dof_block has " + std::to_string(given.size()) +
                                  " entries; it must have one per DOF (" + std::to_string(n) + ")");
    int cur = 0;
    for (int i = 0; i < n; ++i) {
      if (i > 0 && given[i] < given[i - 1])
        throw std::invalid_argument("solve_modes: dof_block must be nondecreasing");
      if (i > 0 && given[i] != given[i - 1]) ++cur;
      blk[i] = cur;
    }
    for (int c = 0; c < K.outerSize(); ++c)
      for (SparseMatrix::InnerIterator it(K, c); it; ++it)
        if (std::abs(blk[it.row()] - blk[c]) > 1) return {};
    return blk;
  }
  const int kd = std::max(1, half_bandwidth(K));
  for (int i = 0; i < n; ++i) blk[i] = i / kd;
  return blk;
}

/// The factor route of a request: blocks for the layer factor, or empty for CHOLMOD.
std::vector<int> route_blocks(const SparseMatrix& K, const ModeRequest& r) {
  if (r.factor == ShiftFactor::cholmod) return {};
  std::vector<int> blk = layer_blocks(K, r.dof_block);
  if (blk.empty() && r.factor == ShiftFactor::layers)
    throw std::invalid_argument("solve_modes: factor = layers needs couplings between neighbouring layers only; "
                                "dof_block couples layers further apart (use factor = cholmod)");
  return blk;
}

}  // namespace

long count_below_shift(const SparseMatrix& K, const Eigen::VectorXd& m, const Eigen::VectorXd& sc,
                       const ModeRequest& r, double sigma) {
  const std::vector<int> blk = route_blocks(K, r);
  if (blk.empty()) {
    CholmodShiftInvert op(K, m, r.ordering);
    op.set_shift(sigma);
    return op.negative_pivots();
  }
  long negative = 0;
  LayerBlockInverse(K, sc, sigma, blk, &negative, false);
  return negative;
}

std::unique_ptr<BlockInverse> make_shift_inverse(const SparseMatrix& K, const Eigen::VectorXd& m,
                                                 const Eigen::VectorXd& sc, const ModeRequest& r, double sigma,
                                                 std::string& solver) {
  ShiftFactor f = r.factor;
  std::vector<int> blk;
  if (f != ShiftFactor::cholmod) {
    blk = layer_blocks(K, r.dof_block);
    if (blk.empty()) {
      if (f == ShiftFactor::layers)
        throw std::invalid_argument("solve_modes: factor = layers needs couplings between neighbouring layers only; "
                                    "dof_block couples layers further apart (use factor = cholmod)");
      f = ShiftFactor::cholmod;
    } else {
      f = ShiftFactor::layers;
    }
  }
  if (f == ShiftFactor::layers) {
    solver = "block/layers";
    return std::make_unique<LayerBlockInverse>(K, sc, sigma, blk);
  }
  solver = "block/cholmod";
  return std::make_unique<CholmodBlockInverse>(K, m, r.ordering, sigma);
}

}  // namespace grainwave::modes_internal
