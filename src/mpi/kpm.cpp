// The kernel polynomial method on the distributed K (modes/kpm.hpp has the
// serial one and the definitions): the same start vectors (the same
// Rademacher sequence and the P and S plane waves, each rank keeping its
// rows), the same Chebyshev recursion on the whole block of vectors at once (one MatMatMult
// of the MPIAIJ A~ by an MPIDENSE block per step, so one halo exchange per
// step), and the moments' local sums added in rank order (MPI_Allgather,
// then a fixed loop): one rank count gives one result, on every rank.
#include <mpi.h>
#include <petscmat.h>

#include <chrono>
#include <random>
#include <stdexcept>

#include "grainwave/modes/spectrum.hpp"
#include "grainwave/mpi/session.hpp"
#include "grainwave/util/progress.hpp"
#include "system.hpp"

namespace grainwave::mpi::detail {

namespace {

/// The rows of a block this rank holds, column-major like PETSc's dense blocks.
using Local = Eigen::MatrixXd;

/// sum_i x_c(i) y_c(i) for every column: the local rows, then the ranks'
/// partial sums in rank order.
Eigen::VectorXd dots(const Local& x, const Local& y) {
  const int q = int(x.cols());
  const Eigen::VectorXd local = x.cwiseProduct(y).colwise().sum().transpose();
  const int ranks = mpi::size();
  Eigen::MatrixXd all(q, ranks);
  MPI_Allgather(local.data(), q, MPI_DOUBLE, all.data(), q, MPI_DOUBLE, MPI_COMM_WORLD);
  Eigen::VectorXd out = Eigen::VectorXd::Zero(q);
  for (int r = 0; r < ranks; ++r) out += all.col(r);
  return out;
}

/// The start block: the Rademacher vectors (nr columns, drawn row by row as
/// the serial kpm_moments draws them), then nz plane waves of each of
/// `pols`.  Each column's moments do not depend on the others (the product
/// and the dots work column by column), so the columns' order and the
/// block's width leave every column's bits as they are.
Local start_vectors(const System& s, std::uint64_t seed, int nr, const std::vector<Polarisation>& pols) {
  const int nk = s.p.nz, q = nr + nk * int(pols.size());
  Local X0(s.hi - s.lo, q);
  std::mt19937_64 gen(seed);
  for (PetscInt i = 0; i < s.hi; ++i) {
    const bool mine = i >= s.lo;
    for (int c = 0; c < nr; ++c) {
      const double v = (gen() & 1) ? 1.0 : -1.0;
      if (mine) X0(i - s.lo, c) = v;
    }
  }
  for (std::size_t g = 0; g < pols.size(); ++g) {
    const Eigen::MatrixXd pw = plane_waves(s.p, s.dofs, s.m, pols[g]);
    X0.middleCols(nr + long(g) * nk, nk) = pw.middleRows(s.lo, s.hi - s.lo);
  }
  return X0;
}

/// A~ = (M^-1/2 K M^-1/2 - b I) / a.
Mat scaled_matrix(const System& s, double a, double b) {
  Mat A;
  check(MatDuplicate(s.K, MAT_COPY_VALUES, &A), "MatDuplicate");
  Vec d;
  check(MatCreateVecs(s.K, &d, nullptr), "MatCreateVecs");
  for (PetscInt i = s.lo; i < s.hi; ++i) check(VecSetValue(d, i, 1.0 / std::sqrt(s.m[i]), INSERT_VALUES), "VecSetValue");
  check(VecAssemblyBegin(d), "VecAssemblyBegin");
  check(VecAssemblyEnd(d), "VecAssemblyEnd");
  check(MatDiagonalScale(A, d, d), "MatDiagonalScale");
  check(MatShift(A, -b), "MatShift");
  check(MatScale(A, 1.0 / a), "MatScale");
  VecDestroy(&d);
  return A;
}

/// Y = A~ X for local blocks: X placed into the dense input, the product
/// into the dense output P (made at the first call, refilled after).
class BlockProduct {
 public:
  BlockProduct(Mat A, PetscInt rows, PetscInt n, int q) : A_(A) {
    check(MatCreateDense(PETSC_COMM_WORLD, rows, PETSC_DECIDE, n, q, nullptr, &B_), "MatCreateDense");
  }
  ~BlockProduct() {
    if (P_) MatDestroy(&P_);
    MatDestroy(&B_);
  }
  BlockProduct(const BlockProduct&) = delete;
  BlockProduct& operator=(const BlockProduct&) = delete;
  void operator()(Local& X, Local& Y) {
    check(MatDensePlaceArray(B_, X.data()), "MatDensePlaceArray");
    check(MatMatMult(A_, B_, P_ ? MAT_REUSE_MATRIX : MAT_INITIAL_MATRIX, PETSC_DEFAULT, &P_), "MatMatMult");
    check(MatDenseResetArray(B_), "MatDenseResetArray");
    const PetscScalar* p;
    PetscInt lda;
    check(MatDenseGetLDA(P_, &lda), "MatDenseGetLDA");
    check(MatDenseGetArrayRead(P_, &p), "MatDenseGetArrayRead");
    Y = Eigen::Map<const Local, 0, Eigen::OuterStride<>>(p, X.rows(), X.cols(), Eigen::OuterStride<>(lda));
    MatDenseRestoreArrayRead(P_, &p);
  }

 private:
  Mat A_, B_ = nullptr, P_ = nullptr;
};

}  // namespace

KpmSpectrumResult run_kpm(System& s, const KpmOptions& o, double ab, const std::vector<Polarisation>& pols) {
  if (o.moments < 2) throw std::invalid_argument("kpm_moments: moments must be >= 2");
  if (o.dos && o.random_vectors < 1) throw std::invalid_argument("kpm_moments: random_vectors must be >= 1");
  const auto t0 = std::chrono::steady_clock::now();
  KpmSpectrumResult r;
  r.a = r.b = ab;
  Mat A = scaled_matrix(s, r.a, r.b);
  const int nk = s.p.nz, nr = o.dos ? o.random_vectors : 0, q = nr + nk * int(pols.size());
  const int M = o.moments;
  Local X0 = start_vectors(s, o.seed, nr, pols), X1, X2;
  {
    BlockProduct product(A, s.hi - s.lo, PetscInt(s.dofs.size()), q);
    Eigen::MatrixXd mu(q, M);
    product(X0, X1);
    const Eigen::VectorXd mu0 = dots(X0, X0), mu1 = dots(X1, X0);
    mu.col(0) = mu0;
    if (M > 1) mu.col(1) = mu1;
    const int steps = (M - 1) / 2;
    ProgressThrottle tick(rank() == 0 ? o.progress : std::function<void(double)>());
    // As the serial recursion: mu_{2j} = 2 <T_j, T_j> - mu_0, mu_{2j+1} = 2 <T_{j+1}, T_j> - mu_1.
    for (int j = 1; 2 * j < M; ++j) {
      mu.col(2 * j) = 2.0 * dots(X1, X1) - mu0;
      if (2 * j + 1 >= M) break;
      product(X1, X2);
      X2 = 2.0 * X2 - X0;
      mu.col(2 * j + 1) = 2.0 * dots(X2, X1) - mu1;
      if (j < steps) tick(double(j) / steps);
      X0.swap(X1);
      X1.swap(X2);
    }
    tick.done();
    if (nr) {  // the mean over the vectors with the memory layout of the P-then-random block it had (Eigen's
               // sums of a column start at its first aligned entry): the same bits
      Eigen::MatrixXd laid(nk + nr, M);
      laid.bottomRows(nr) = mu.topRows(nr);
      r.dos_moments = laid.bottomRows(nr).colwise().mean().transpose();
    }
    for (std::size_t g = 0; g < pols.size(); ++g)
      (pols[g] == Polarisation::P ? r.spectral_P : r.spectral_S) = mu.middleRows(nr + long(g) * nk, nk);
  }
  MatDestroy(&A);
  r.vectors = q;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace grainwave::mpi::detail
