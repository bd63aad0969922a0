// Benchmark of the kernel polynomial method (modes/kpm.hpp) on the settings
// of cases/default.toml: 1024 moments, 16 Rademacher vectors, the P and the
// S plane waves, on the Da = 2 delta_bar packing (randomise_radii(p, 2e-6,
// 1), relaxed), nxy x nxy x nz, 3 DOF per particle.  Usage:
//   bench_kpm [nxy [nz [threads [panel [eigen]]]]]   (defaults 4 200 1 0)
// Prints the block recursion's wall and process CPU seconds, its rate, and
// the peak resident memory; with a fifth argument "eigen" also the
// recursion of commit e413632 (Eigen's sparse x dense product, P and S as two
// recursions, kept here as the reference) and the largest relative
// difference of the moments.  GRAINWAVE_SIMD=generic|avx2 limits the kernels.
#include <sys/resource.h>

#include <Eigen/SparseCore>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/util/simd.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/util/timer.hpp"
#include "support/relaxed_system.hpp"

using namespace grainwave;

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// The recursion of commit e413632 (src/modes/kpm.cpp): moments of the
/// columns of X0 (q x M).
Eigen::MatrixXd eigen_recursion(const SparseMatrix& K, const Eigen::VectorXd& m, double a, RowMatrix X0, int M) {
  const long n = K.rows();
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  Eigen::SparseMatrix<double, Eigen::RowMajor> A = (s.asDiagonal() * K * s.asDiagonal());
  Eigen::SparseMatrix<double, Eigen::RowMajor> I(n, n);
  I.setIdentity();
  A = (A - a * I) / a;
  A.makeCompressed();
  Eigen::MatrixXd mu(X0.cols(), M);
  RowMatrix X1 = A * X0;
  const Eigen::VectorXd mu0 = X0.cwiseProduct(X0).colwise().sum().transpose();
  const Eigen::VectorXd mu1 = X1.cwiseProduct(X0).colwise().sum().transpose();
  mu.col(0) = mu0;
  mu.col(1) = mu1;
  RowMatrix X2(n, X0.cols());
  for (int j = 1; 2 * j < M; ++j) {
    mu.col(2 * j) = 2.0 * X1.cwiseProduct(X1).colwise().sum().transpose() - mu0;
    if (2 * j + 1 >= M) break;
    X2.noalias() = A * X1;
    X2 = 2.0 * X2 - X0;
    mu.col(2 * j + 1) = 2.0 * X2.cwiseProduct(X1).colwise().sum().transpose() - mu1;
    X0.swap(X1);
    X1.swap(X2);
  }
  return mu;
}

double peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;
}

double max_rel(const Eigen::MatrixXd& x, const Eigen::MatrixXd& ref) {
  return (x - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff();
}

}  // namespace

int main(int argc, char** argv) {
  const int nxy = argc > 1 ? std::atoi(argv[1]) : 4;
  const int nz = argc > 2 ? std::atoi(argv[2]) : 200;
  const int nthreads = argc > 3 ? std::atoi(argv[3]) : 1;
  const int panel = argc > 4 ? std::atoi(argv[4]) : 0;
  const bool eigen = argc > 5 && !std::strcmp(argv[5], "eigen");
  set_library_threads(1);
  set_threads(nthreads);
  const bench::System sys = bench::relaxed_system(nxy, nxy, nz);
  const Packing& p = sys.p;
  const DofMap& dofs = sys.dofs;
  const SparseMatrix& K = sys.K;
  const Eigen::VectorXd& m = sys.m;
  std::printf("%dx%dx%d: relax converged %d, DOF %zu, K nonzeros %ld, threads %d, kernels %s, peak RSS before KPM %.0f MB\n",
              nxy, nxy, nz, int(sys.relax.converged), dofs.size(), long(K.nonZeros()), threads(), isa_name(active_isa()),
              peak_rss_mb());
  KpmSpectrumOptions o;  // cases/default.toml: 1024 moments, 16 vectors, P and S
  o.panel = panel;
  double c0 = cpu_seconds();
  const KpmSpectrumResult r = kpm_spectrum_moments(p, dofs, K, m, o);
  const double cpu = cpu_seconds() - c0;
  const double products = double((o.moments - 2) / 2 + 1) * double(r.vectors);
  const double flops = 2.0 * products * double(K.nonZeros());
  std::printf("block KPM: %ld vectors, panel %d, %d moments: wall %.2f s, CPU %.2f s, %.1f GFLOP/s (2 nnz(K) per vector "
              "product), peak RSS %.0f MB\n",
              r.vectors, r.panel, o.moments, r.seconds, cpu, flops / r.seconds * 1e-9, peak_rss_mb());
  if (!eigen) return 0;
  // The e413632 recursion: P (plane waves + random vectors), then S.
  c0 = cpu_seconds();
  Stopwatch t;
  const long n = long(dofs.size());
  RowMatrix XP(n, nz + o.random_vectors);
  XP.leftCols(nz) = plane_waves(p, dofs, m, Polarisation::P);
  std::mt19937_64 gen(o.seed);
  for (long i = 0; i < n; ++i)
    for (long c = nz; c < XP.cols(); ++c) XP(i, c) = (gen() & 1) ? 1.0 : -1.0;
  const Eigen::MatrixXd muP = eigen_recursion(K, m, r.a, XP, o.moments);
  const Eigen::MatrixXd muS = eigen_recursion(K, m, r.a, plane_waves(p, dofs, m, Polarisation::S), o.moments);
  const double wall_e = t.seconds(), cpu_e = cpu_seconds() - c0;
  const Eigen::VectorXd dos = muP.bottomRows(o.random_vectors).colwise().mean().transpose();
  std::printf("e413632 recursion (Eigen, two runs): wall %.2f s, CPU %.2f s; CPU ratio %.2f\n", wall_e, cpu_e,
              cpu_e / cpu);
  std::printf("max |d mu| / max |mu|: spectral P %.1e, spectral S %.1e, DOS %.1e\n", max_rel(r.spectral_P, muP.topRows(nz)),
              max_rel(r.spectral_S, muS), max_rel(r.dos_moments, dos));
  return 0;
}
