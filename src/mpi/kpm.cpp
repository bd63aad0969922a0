// The kernel polynomial method on the distributed K (modes/kpm.hpp has the
// serial one and the definitions): the same start vectors (plane waves and
// the same Rademacher sequence, each rank keeping its rows), the same
// Chebyshev recursion with one MatMult per vector, and the moments' local
// sums added in rank order (MPI_Allgather, then a fixed loop), so every rank
// count gives one fixed result and all ranks the same bits.
#include <mpi.h>
#include <petscvec.h>

#include <chrono>
#include <random>
#include <stdexcept>

#include "grainwave/modes/spectrum.hpp"
#include "grainwave/mpi/session.hpp"
#include "grainwave/util/progress.hpp"
#include "system.hpp"

namespace grainwave::mpi::detail {

namespace {

/// Vectors of the distributed layout of K, one per column.
struct Block {
  std::vector<Vec> v;
  Block(Mat K, int q) : v(static_cast<std::size_t>(q)) {
    for (Vec& x : v) check(MatCreateVecs(K, &x, nullptr), "MatCreateVecs");
  }
  ~Block() {
    for (Vec& x : v) VecDestroy(&x);
  }
  Block(const Block&) = delete;
  Block& operator=(const Block&) = delete;
};

/// sum_i x_c(i) y_c(i) for every column, the local rows in order, then the
/// ranks' partial sums in rank order.
Eigen::VectorXd dots(const Block& x, const Block& y) {
  const int q = int(x.v.size());
  std::vector<double> local(static_cast<std::size_t>(q), 0.0);
  for (int c = 0; c < q; ++c) {
    const PetscScalar *a, *b;
    PetscInt n;
    check(VecGetLocalSize(x.v[std::size_t(c)], &n), "VecGetLocalSize");
    check(VecGetArrayRead(x.v[std::size_t(c)], &a), "VecGetArrayRead");
    check(VecGetArrayRead(y.v[std::size_t(c)], &b), "VecGetArrayRead");
    double s = 0.0;
    for (PetscInt i = 0; i < n; ++i) s += a[i] * b[i];
    local[std::size_t(c)] = s;
    VecRestoreArrayRead(x.v[std::size_t(c)], &a);
    VecRestoreArrayRead(y.v[std::size_t(c)], &b);
  }
  const int ranks = mpi::size();
  std::vector<double> all(std::size_t(q) * std::size_t(ranks));
  MPI_Allgather(local.data(), q, MPI_DOUBLE, all.data(), q, MPI_DOUBLE, MPI_COMM_WORLD);
  Eigen::VectorXd out = Eigen::VectorXd::Zero(q);
  for (int r = 0; r < ranks; ++r)
    for (int c = 0; c < q; ++c) out[c] += all[std::size_t(r) * std::size_t(q) + std::size_t(c)];
  return out;
}

/// The start block: plane waves (nk columns) then Rademacher vectors drawn
/// row by row as the serial kpm_moments draws them.
void start_vectors(const System& s, const KpmOptions& o, int nk, Block& X0) {
  const int q = int(X0.v.size());
  Eigen::MatrixXd pw;
  if (nk) pw = plane_waves(s.p, s.dofs, s.m, o.polarisation);
  std::vector<PetscScalar*> col(static_cast<std::size_t>(q));
  for (int c = 0; c < q; ++c) check(VecGetArray(X0.v[std::size_t(c)], &col[std::size_t(c)]), "VecGetArray");
  std::mt19937_64 gen(o.seed);
  for (PetscInt i = 0; i < s.hi; ++i) {
    const bool mine = i >= s.lo;
    for (int c = 0; c < nk && mine; ++c) col[std::size_t(c)][i - s.lo] = pw(i, c);
    for (int c = nk; c < q; ++c) {
      const double v = (gen() & 1) ? 1.0 : -1.0;
      if (mine) col[std::size_t(c)][i - s.lo] = v;
    }
  }
  for (int c = 0; c < q; ++c) VecRestoreArray(X0.v[std::size_t(c)], &col[std::size_t(c)]);
}

}  // namespace

KpmResult run_kpm(System& s, const KpmOptions& o, double ab) {
  if (o.moments < 2) throw std::invalid_argument("kpm_moments: moments must be >= 2");
  if (o.dos && o.random_vectors < 1) throw std::invalid_argument("kpm_moments: random_vectors must be >= 1");
  const auto t0 = std::chrono::steady_clock::now();
  KpmResult r;
  r.a = r.b = ab;
  // A~ = (M^-1/2 K M^-1/2 - b I) / a.
  Mat A;
  check(MatDuplicate(s.K, MAT_COPY_VALUES, &A), "MatDuplicate");
  Vec d;
  check(MatCreateVecs(s.K, &d, nullptr), "MatCreateVecs");
  for (PetscInt i = s.lo; i < s.hi; ++i) check(VecSetValue(d, i, 1.0 / std::sqrt(s.m[i]), INSERT_VALUES), "VecSetValue");
  check(VecAssemblyBegin(d), "VecAssemblyBegin");
  check(VecAssemblyEnd(d), "VecAssemblyEnd");
  check(MatDiagonalScale(A, d, d), "MatDiagonalScale");
  check(MatShift(A, -r.b), "MatShift");
  check(MatScale(A, 1.0 / r.a), "MatScale");
  VecDestroy(&d);

  const int nk = o.spectral ? s.p.nz : 0, nr = o.dos ? o.random_vectors : 0, q = nk + nr;
  const int M = o.moments;
  Block X0(s.K, q), X1(s.K, q), X2(s.K, q);
  start_vectors(s, o, nk, X0);
  auto product = [&](const Block& x, Block& y) {
    for (int c = 0; c < q; ++c) check(MatMult(A, x.v[std::size_t(c)], y.v[std::size_t(c)]), "MatMult");
  };
  Eigen::MatrixXd mu(q, M);
  product(X0, X1);
  const Eigen::VectorXd mu0 = dots(X0, X0), mu1 = dots(X1, X0);
  mu.col(0) = mu0;
  if (M > 1) mu.col(1) = mu1;
  const int steps = (M - 1) / 2;
  ProgressThrottle tick(rank() == 0 ? o.progress : std::function<void(double)>());
  Block* a0 = &X0;
  Block* a1 = &X1;
  Block* a2 = &X2;
  // As the serial recursion: mu_{2j} = 2 <T_j, T_j> - mu_0, mu_{2j+1} = 2 <T_{j+1}, T_j> - mu_1.
  for (int j = 1; 2 * j < M; ++j) {
    mu.col(2 * j) = 2.0 * dots(*a1, *a1) - mu0;
    if (2 * j + 1 >= M) break;
    product(*a1, *a2);
    for (int c = 0; c < q; ++c) check(VecAXPBY(a2->v[std::size_t(c)], -1.0, 2.0, a0->v[std::size_t(c)]), "VecAXPBY");
    mu.col(2 * j + 1) = 2.0 * dots(*a2, *a1) - mu1;
    if (j < steps) tick(double(j) / steps);
    std::swap(a0, a1);
    std::swap(a1, a2);
  }
  tick.done();
  MatDestroy(&A);
  if (nk) r.spectral_moments = mu.topRows(nk);
  if (nr) r.dos_moments = mu.bottomRows(nr).colwise().mean().transpose();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace grainwave::mpi::detail
