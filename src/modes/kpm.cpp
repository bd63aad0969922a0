#include "grainwave/modes/kpm.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "grainwave/util/progress.hpp"

namespace grainwave {

namespace {

constexpr double pi = std::numbers::pi;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

double x_of(double f, double a, double b) {
  const double w = 2.0 * pi * f;
  return std::clamp((w * w - b) / a, -1.0, 1.0);
}

double jackson(int m, int M) {
  const double q = pi / (M + 1);
  return ((M - m + 1) * std::cos(q * m) + std::sin(q * m) / std::tan(q)) / (M + 1);
}
}  // namespace

KpmResult kpm_moments(const Packing& p, const DofMap& dofs, const SparseMatrix& K, const Eigen::VectorXd& m,
                      const KpmOptions& o) {
  if (o.moments < 2) throw std::invalid_argument("kpm_moments: moments must be >= 2");
  if (o.dos && o.random_vectors < 1) throw std::invalid_argument("kpm_moments: random_vectors must be >= 1");
  if (K.rows() != m.size() || long(dofs.size()) != m.size())
    throw std::invalid_argument("kpm_moments: K, m and dofs must have the same size");
  const auto t0 = std::chrono::steady_clock::now();
  const long n = K.rows();
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  Eigen::SparseMatrix<double, Eigen::RowMajor> A = (s.asDiagonal() * K * s.asDiagonal());
  KpmResult r;
  r.a = r.b = 0.5 * (1.0 + 1e-3) * gershgorin_bound(K, m);
  Eigen::SparseMatrix<double, Eigen::RowMajor> I(n, n);
  I.setIdentity();
  A = (A - r.b * I) / r.a;
  A.makeCompressed();

  const int nk = o.spectral ? p.nz : 0, nr = o.dos ? o.random_vectors : 0, q = nk + nr;
  RowMatrix X0(n, q);
  if (nk) X0.leftCols(nk) = plane_waves(p, dofs, m, o.polarisation);
  std::mt19937_64 gen(o.seed);
  for (long i = 0; i < n; ++i)
    for (int c = nk; c < q; ++c) X0(i, c) = (gen() & 1) ? 1.0 : -1.0;
  const int M = o.moments;
  Eigen::MatrixXd mu(q, M);
  RowMatrix X1 = A * X0;
  const Eigen::VectorXd mu0 = X0.cwiseProduct(X0).colwise().sum().transpose();
  const Eigen::VectorXd mu1 = X1.cwiseProduct(X0).colwise().sum().transpose();
  mu.col(0) = mu0;
  if (M > 1) mu.col(1) = mu1;
  RowMatrix X2(n, q);
  const int steps = (M - 1) / 2;  // products A X1 in the loop below
  ProgressThrottle tick(o.progress);
  // X0 = T_{j-1}, X1 = T_j: mu_{2j} = 2 <T_j, T_j> - mu_0, mu_{2j+1} = 2 <T_{j+1}, T_j> - mu_1.
  for (int j = 1; 2 * j < M; ++j) {
    mu.col(2 * j) = 2.0 * X1.cwiseProduct(X1).colwise().sum().transpose() - mu0;
    if (2 * j + 1 >= M) break;
    X2.noalias() = A * X1;
    X2 = 2.0 * X2 - X0;
    mu.col(2 * j + 1) = 2.0 * X2.cwiseProduct(X1).colwise().sum().transpose() - mu1;
    if (j < steps) tick(double(j) / steps);
    X0.swap(X1);
    X1.swap(X2);
  }
  tick.done();
  if (nk) r.spectral_moments = mu.topRows(nk);
  if (nr) r.dos_moments = mu.bottomRows(nr).colwise().mean().transpose();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

Eigen::VectorXd kpm_moments_from_eigenvalues(const Eigen::VectorXd& w2, double a, double b, int M) {
  Eigen::VectorXd mu = Eigen::VectorXd::Zero(M);
  for (long j = 0; j < w2.size(); ++j) {
    const double th = std::acos(std::clamp((w2[j] - b) / a, -1.0, 1.0));
    for (int k = 0; k < M; ++k) mu[k] += std::cos(k * th);
  }
  return mu;
}

Eigen::MatrixXd kpm_moments_from_weights(const Eigen::VectorXd& w2, const Eigen::MatrixXd& w, double a, double b,
                                         int M) {
  Eigen::MatrixXd T(w2.size(), M);
  for (long j = 0; j < w2.size(); ++j) {
    const double th = std::acos(std::clamp((w2[j] - b) / a, -1.0, 1.0));
    for (int k = 0; k < M; ++k) T(j, k) = std::cos(k * th);
  }
  return w * T;
}

Eigen::VectorXd kpm_binned(const Eigen::VectorXd& mu, double a, double b, const FrequencyBins& bins) {
  const int M = int(mu.size());
  Eigen::VectorXd g(M);
  for (int k = 0; k < M; ++k) g[k] = jackson(k, M) * mu[k];
  Eigen::VectorXd out(bins.nbins);
  for (int bb = 0; bb < bins.nbins; ++bb) {
    const double t1 = std::acos(x_of(bb * bins.width(), a, b));
    const double t2 = std::acos(x_of((bb + 1) * bins.width(), a, b));
    double c = g[0] * (t1 - t2);
    for (int k = 1; k < M; ++k) c += 2.0 * g[k] * (std::sin(k * t1) - std::sin(k * t2)) / k;
    out[bb] = c / (pi * bins.width());
  }
  return out;
}

Eigen::VectorXd kpm_dos(const KpmResult& r, const FrequencyBins& bins) {
  if (r.dos_moments.size() == 0) throw std::invalid_argument("kpm_dos: the moments were computed without dos");
  return kpm_binned(r.dos_moments, r.a, r.b, bins);
}

SpectralFunction kpm_spectral_function(const KpmResult& r, const Eigen::VectorXd& k, const FrequencyBins& bins) {
  if (r.spectral_moments.rows() != k.size())
    throw std::invalid_argument("kpm_spectral_function: moments and k grid differ in size");
  SpectralFunction s{k, bins, Eigen::MatrixXd(k.size(), bins.nbins)};
  for (long n = 0; n < k.size(); ++n) s.S.row(n) = kpm_binned(r.spectral_moments.row(n).transpose(), r.a, r.b, bins).transpose();
  return s;
}

}  // namespace grainwave
