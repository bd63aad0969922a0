// The dense full-spectrum solver in LAPACK's stages, each reported to the
// request's stage_progress (LAPACK's drivers dsyevd/dsyevr are one call with
// no callback; their stages called one by one are the same computation):
//   reduction            A = M^-1/2 K M^-1/2, dense lower triangle
//   tridiagonalisation   A = Q T Q^T by dsytrd's panels (dlatrd + dsyr2k, 32 columns)
//   tridiagonal eigen.   T = Z L Z^T: dsterf (values only), dstedc (divide and
//                        conquer, dsyevd's) or dstemr (MRRR, dsyevr's)
//   back-transformation  Y = Q Z by dormtr, 256 columns at a time
// and the vectors phi = M^-1/2 Y.  docs/theory.md section 7; the measured
// costs and the rule that picks the method in docs/performance.md.
#include "dense_spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "lapack.hpp"

namespace grainwave::modes_internal {

namespace {

constexpr int kPanel = 32;         // dsytrd's block size (ILAENV 1 and its crossover, ILAENV 3)
constexpr int kBackColumns = 256;  // columns of Z per dormtr call

void check_info(int info, const char* routine) {
  if (info != 0) throw std::runtime_error(std::string("dense eigensolver: LAPACK ") + routine + " failed, info = " +
                                          std::to_string(info));
}

/// dsytrd (uplo = 'L') written out, so that its panels can report progress.
void tridiagonalise(Eigen::MatrixXd& A, Eigen::VectorXd& d, Eigen::VectorXd& e, Eigen::VectorXd& tau,
                    const std::function<void(double)>& report) {
  const int n = int(A.rows()), lda = n, nb = kPanel;
  const double one = 1.0, minus_one = -1.0;
  std::vector<double> w(std::size_t(n) * nb);
  int i = 0;
  for (; i < n - kPanel; i += nb) {
    const int rows = n - i, trailing = n - i - nb;
    dlatrd_("L", &rows, &nb, &A(i, i), &lda, &e[i], &tau[i], w.data(), &lda, 1);
    dsyr2k_("L", "N", &trailing, &nb, &minus_one, &A(i + nb, i), &lda, w.data() + nb, &lda, &one, &A(i + nb, i + nb),
            &lda, 1, 1);
    for (int j = i; j < i + nb; ++j) {
      A(j + 1, j) = e[j];
      d[j] = A(j, j);
    }
    const double left = double(trailing) / n;
    report(1.0 - left * left * left);
  }
  const int rows = n - i;
  int info = 0;
  dsytd2_("L", &rows, &A(i, i), &lda, &d[i], &e[i], &tau[i], &info, 1);
  check_info(info, "dsytd2");
}

/// Eigenvalues (into d) and, when Z is n x n, the eigenvectors of the tridiagonal (d, e).
void tridiagonal_eigen(Eigen::VectorXd& d, Eigen::VectorXd& e, Eigen::MatrixXd& Z, DenseMethod method) {
  const int n = int(d.size());
  int info = 0;
  if (Z.size() == 0) {
    dsterf_(&n, d.data(), e.data(), &info);
    check_info(info, "dsterf");
    return;
  }
  int lwork = -1, liwork = -1, iq = 0;
  double wq = 0;
  if (method == DenseMethod::divide_conquer) {
    dstedc_("I", &n, d.data(), e.data(), Z.data(), &n, &wq, &lwork, &iq, &liwork, &info, 1);
    lwork = int(wq);
    liwork = iq;
    std::vector<double> work(static_cast<std::size_t>(std::max(lwork, 1)));
    std::vector<int> iwork(static_cast<std::size_t>(std::max(liwork, 1)));
    dstedc_("I", &n, d.data(), e.data(), Z.data(), &n, work.data(), &lwork, iwork.data(), &liwork, &info, 1);
    check_info(info, "dstedc");
    return;
  }
  const Eigen::VectorXd d0 = d, e0 = e;  // dstemr overwrites them
  Eigen::VectorXd w(n);
  std::vector<int> isuppz(std::size_t(2 * n));
  int found = 0, il = 0, iu = 0, tryrac = 1;
  const double vl = 0, vu = 0;
  dstemr_("V", "A", &n, d.data(), e.data(), &vl, &vu, &il, &iu, &found, w.data(), Z.data(), &n, &n, isuppz.data(),
          &tryrac, &wq, &lwork, &iq, &liwork, &info, 1, 1);
  lwork = int(wq);
  liwork = iq;
  {
    std::vector<double> work(static_cast<std::size_t>(std::max(lwork, 1)));
    std::vector<int> iwork(static_cast<std::size_t>(std::max(liwork, 1)));
    dstemr_("V", "A", &n, d.data(), e.data(), &vl, &vu, &il, &iu, &found, w.data(), Z.data(), &n, &n, isuppz.data(),
            &tryrac, work.data(), &lwork, iwork.data(), &liwork, &info, 1, 1);
  }
  if (info == 0 && found == n) {
    d = w;
    return;
  }
  // dstemr can fail on the clusters of a lattice's degenerate modes: then, as
  // dsyevr does, bisection (dstebz) and inverse iteration (dstein), sorted.
  const double abstol = 0.0;
  int nsplit = 0;
  const std::size_t un = static_cast<std::size_t>(n);
  std::vector<int> iblock(un), isplit(un), iwork(3 * un), ifail(un);
  std::vector<double> work(5 * un);
  dstebz_("A", "B", &n, &vl, &vu, &il, &iu, &abstol, d0.data(), e0.data(), &found, &nsplit, w.data(), iblock.data(),
          isplit.data(), work.data(), iwork.data(), &info, 1, 1);
  check_info(info, "dstebz");
  dstein_(&n, d0.data(), e0.data(), &found, w.data(), iblock.data(), isplit.data(), Z.data(), &n, work.data(),
          iwork.data(), ifail.data(), &info);
  check_info(info, "dstein");
  for (int j = 0; j + 1 < found; ++j) {  // selection sort with column swaps, in place
    int k = j;
    for (int i = j + 1; i < found; ++i)
      if (w[i] < w[k]) k = i;
    if (k != j) {
      std::swap(w[j], w[k]);
      Z.col(j).swap(Z.col(k));
    }
  }
  d = w;
}

/// Z <- Q Z with Q the reflectors of the tridiagonalisation (A, tau), by column blocks.
void back_transform(const Eigen::MatrixXd& A, const Eigen::VectorXd& tau, Eigen::MatrixXd& Z,
                    const std::function<void(double)>& report) {
  const int n = int(A.rows());
  int lwork = -1, info = 0;
  double wq = 0;
  const int width = std::min(n, kBackColumns);
  dormtr_("L", "L", "N", &n, &width, A.data(), &n, tau.data(), Z.data(), &n, &wq, &lwork, &info, 1, 1, 1);
  lwork = std::max(1, int(wq));
  std::vector<double> work(static_cast<std::size_t>(lwork));
  for (int j = 0; j < n; j += kBackColumns) {
    const int cols = std::min(kBackColumns, n - j);
    dormtr_("L", "L", "N", &n, &cols, A.data(), &n, tau.data(), &Z(0, j), &n, work.data(), &lwork, &info, 1, 1, 1);
    check_info(info, "dormtr");
    report(double(j + cols) / n);
  }
}

}  // namespace

Modes solve_dense_staged(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, DenseMethod method,
                         const StageReport& report) {
  const int n = int(K.rows());
  const bool vectors = r.vectors;
  const int stages = vectors ? 4 : 3;
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  report(0, stages, "reduction", 0.0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it)
      if (it.row() >= c) A(it.row(), c) = it.value() * s[it.row()] * s[c];
  Eigen::VectorXd d(n), e = Eigen::VectorXd::Zero(n), tau = Eigen::VectorXd::Zero(std::max(n - 1, 1));
  report(1, stages, "tridiagonalisation", 0.0);
  tridiagonalise(A, d, e, tau, [&](double f) { report(1, stages, "tridiagonalisation", f); });
  report(2, stages, "tridiagonal eigenproblem", 0.0);
  Eigen::MatrixXd Z;
  if (vectors) Z.resize(n, n);
  if (!vectors) A.resize(0, 0);
  tridiagonal_eigen(d, e, Z, method);
  Modes out;
  out.solver = "dense";
  out.omega2 = d;
  if (!vectors) return out;
  report(3, stages, "back-transformation", 0.0);
  back_transform(A, tau, Z, [&](double f) { report(3, stages, "back-transformation", f); });
  A.resize(0, 0);
  Z.array().colwise() *= s.array();  // phi = M^-1/2 y, in place
  out.vectors.swap(Z);
  return out;
}

}  // namespace grainwave::modes_internal
