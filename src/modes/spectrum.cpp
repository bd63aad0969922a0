#include "grainwave/modes/spectrum.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

namespace grainwave {

namespace {
constexpr double pi = std::numbers::pi;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

std::vector<Interval> runs(const std::vector<char>& empty, const FrequencyBins& bins) {
  std::vector<Interval> out;
  int b = 0;
  while (b < bins.nbins) {
    if (!empty[b]) {
      ++b;
      continue;
    }
    int e = b;
    while (e < bins.nbins && empty[e]) ++e;
    out.push_back({b * bins.width() * 1e-3, e * bins.width() * 1e-3});
    b = e;
  }
  return out;
}

double x_of(double f, double a, double b) {
  const double w = 2.0 * pi * f;
  return std::clamp((w * w - b) / a, -1.0, 1.0);
}

}  // namespace

int FrequencyBins::bin(double f) const {
  if (!(f >= 0.0) || f >= f_max) return -1;
  return std::min(nbins - 1, int(f / width()));
}

FrequencyBins make_bins(double f_max_hz, int nbins) {
  if (!(f_max_hz > 0.0)) throw std::invalid_argument("make_bins: f_max must be > 0 Hz");
  if (nbins < 1) throw std::invalid_argument("make_bins: nbins must be >= 1");
  return {f_max_hz, nbins};
}

Eigen::VectorXd dos_histogram(const Eigen::VectorXd& f, const FrequencyBins& bins) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(bins.nbins);
  for (long i = 0; i < f.size(); ++i) {
    const int b = bins.bin(f[i]);
    if (b >= 0) g[b] += 1.0;
  }
  return g / bins.width();
}

Eigen::VectorXd dos_gaussian(const Eigen::VectorXd& f, const Eigen::VectorXd& grid, double s) {
  if (!(s > 0.0)) throw std::invalid_argument("dos_gaussian: width must be > 0 Hz");
  Eigen::VectorXd g = Eigen::VectorXd::Zero(grid.size());
  const double c = 1.0 / (std::sqrt(2.0 * pi) * s);
  for (long j = 0; j < grid.size(); ++j)
    for (long i = 0; i < f.size(); ++i) {
      const double x = (grid[j] - f[i]) / s;
      if (std::abs(x) < 10.0) g[j] += c * std::exp(-0.5 * x * x);
    }
  return g;
}

Eigen::VectorXd participation_ratio(const DofMap& dofs, const Eigen::VectorXd& m, const Eigen::MatrixXd& v) {
  if (m.size() != long(dofs.size()) || v.rows() != m.size())
    throw std::invalid_argument("participation_ratio: vectors must have ndof rows");
  const int q = dofs.dofs_per_particle;
  const long np = long(dofs.size()) / q;
  Eigen::VectorXd pr(v.cols());
  for (long j = 0; j < v.cols(); ++j) {
    double s1 = 0, s2 = 0;
    for (long i = 0; i < np; ++i) {
      double a = 0;
      for (int c = 0; c < q; ++c) a += m[i * q + c] * v(i * q + c, j) * v(i * q + c, j);
      s1 += a;
      s2 += a * a;
    }
    pr[j] = s1 * s1 / (double(np) * s2);
  }
  return pr;
}

Eigen::MatrixXd layer_amplitude(const Packing& p, const DofMap& dofs, const Eigen::VectorXd& m,
                                const Eigen::MatrixXd& v) {
  if (v.rows() != long(dofs.size())) throw std::invalid_argument("layer_amplitude: vectors must have ndof rows");
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(p.nz, v.cols());
  for (long r = 0; r < v.rows(); ++r) {
    const int l = p.layer[dofs.particle[r]] - 1;
    a.row(l) += m[r] * v.row(r).cwiseAbs2();
  }
  for (long j = 0; j < a.cols(); ++j) a.col(j) /= a.col(j).sum();
  return a;
}

Eigen::VectorXd wavenumbers(const Packing& p) {
  Eigen::VectorXd k(p.nz);
  for (int n = 1; n <= p.nz; ++n) k[n - 1] = n * pi / ((p.nz + 1) * p.layer_spacing);
  return k;
}

Eigen::MatrixXd plane_waves(const Packing& p, const DofMap& dofs, const Eigen::VectorXd& m, Polarisation pol) {
  const int comp = pol == Polarisation::P ? 2 : 0;
  std::vector<double> layer_mass(p.nz + 2, 0.0);
  for (std::size_t r = 0; r < dofs.size(); ++r)
    if (dofs.component[r] == comp) layer_mass[p.layer[dofs.particle[r]]] += m[r];
  Eigen::MatrixXd psi = Eigen::MatrixXd::Zero(dofs.size(), p.nz);
  const double norm = std::sqrt(2.0 / (p.nz + 1));
  for (std::size_t r = 0; r < dofs.size(); ++r) {
    if (dofs.component[r] != comp) continue;
    const int l = p.layer[dofs.particle[r]];
    const double s = std::sqrt(m[r] / layer_mass[l]) * norm;
    for (int n = 1; n <= p.nz; ++n) psi(r, n - 1) = s * std::sin(n * pi * l / (p.nz + 1));
  }
  return psi;
}

Eigen::MatrixXd plane_wave_weights(const Packing& p, const DofMap& dofs, const Eigen::VectorXd& m,
                                   const Eigen::MatrixXd& v, Polarisation pol) {
  const Eigen::MatrixXd psi = plane_waves(p, dofs, m, pol);
  const Eigen::MatrixXd y = m.cwiseSqrt().asDiagonal() * v;
  return (psi.transpose() * y).cwiseAbs2();
}

SpectralFunction spectral_function(const Eigen::VectorXd& k, const Eigen::MatrixXd& w, const Eigen::VectorXd& f,
                                   const FrequencyBins& bins) {
  if (w.rows() != k.size() || w.cols() != f.size())
    throw std::invalid_argument("spectral_function: weights must have shape (nk, nmodes)");
  SpectralFunction s{k, bins, Eigen::MatrixXd::Zero(k.size(), bins.nbins)};
  for (long j = 0; j < f.size(); ++j) {
    const int b = bins.bin(f[j]);
    if (b >= 0) s.S.col(b) += w.col(j);
  }
  s.S /= bins.width();
  return s;
}

Eigen::VectorXd mean_wavenumber(const SpectralFunction& s, double cutoff_factor, double f_mean_max) {
  int nb = s.bins.nbins;
  if (f_mean_max > 0.0) nb = std::clamp(int(f_mean_max / s.bins.width()), 1, s.bins.nbins);
  const double c = cutoff_factor * s.S.leftCols(nb).mean();
  Eigen::VectorXd km(s.bins.nbins);
  for (int b = 0; b < s.bins.nbins; ++b) {
    double sw = 0, swk = 0;
    for (long n = 0; n < s.k.size(); ++n)
      if (s.S(n, b) > c) {
        sw += s.S(n, b);
        swk += s.S(n, b) * s.k[n];
      }
    km[b] = sw > 0 ? swk / sw : std::numeric_limits<double>::quiet_NaN();
  }
  return km;
}

SpeedFit wave_speed(const SpectralFunction& s, const Eigen::VectorXd& km, double f_lo, double f_hi) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  std::vector<std::pair<double, double>> pts;
  for (int b = 0; b < s.bins.nbins; ++b) {
    const double f = s.bins.centre(b);
    if (f < f_lo || f > f_hi || std::isnan(km[b])) continue;
    const double x = km[b], y = 2.0 * pi * f;
    pts.emplace_back(x, y);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
    ++n;
  }
  SpeedFit fit;
  fit.points = n;
  if (n < 2) return fit;
  const double den = n * sxx - sx * sx;
  fit.speed = (n * sxy - sx * sy) / den;
  fit.intercept = (sy - fit.speed * sx) / n;
  double r2 = 0;
  for (auto [x, y] : pts) r2 += std::pow(y - fit.speed * x - fit.intercept, 2);
  fit.rms = std::sqrt(r2 / n);
  return fit;
}

std::vector<Interval> transmission_gaps(const Eigen::MatrixXd& w, const Eigen::VectorXd& f, const FrequencyBins& bins,
                                        double threshold) {
  if (w.cols() != f.size()) throw std::invalid_argument("transmission_gaps: weights must have one column per mode");
  std::vector<char> empty(bins.nbins, 1);
  for (long j = 0; j < f.size(); ++j) {
    const int b = bins.bin(f[j]);
    if (b >= 0 && w.col(j).maxCoeff() >= threshold) empty[b] = 0;
  }
  return runs(empty, bins);
}

double transmission_band_edge(const std::vector<Interval>& gaps, const FrequencyBins& bins, double min_width_khz) {
  for (const Interval& g : gaps)
    if (g.lo_khz > 0.0 && g.hi_khz - g.lo_khz >= min_width_khz) return g.lo_khz;
  return bins.f_max * 1e-3;
}

std::vector<Interval> dos_gaps(const Eigen::VectorXd& f, const FrequencyBins& bins) {
  std::vector<char> empty(bins.nbins, 1);
  for (long j = 0; j < f.size(); ++j) {
    const int b = bins.bin(f[j]);
    if (b >= 0) empty[b] = 0;
  }
  return runs(empty, bins);
}

SineFit fit_sine_dispersion(const Eigen::VectorXd& k, const Eigen::VectorXd& w, double h_lo, double h_hi) {
  if (k.size() != w.size() || k.size() < 2) throw std::invalid_argument("fit_sine_dispersion: need >= 2 (k, w) points");
  if (!(h_lo > 0 && h_hi > h_lo)) throw std::invalid_argument("fit_sine_dispersion: need 0 < h_lo < h_hi");
  auto eval = [&](double h, double& w0) {
    const Eigen::VectorXd s = (0.5 * h * k.array()).sin().abs().matrix();
    w0 = s.dot(w) / s.squaredNorm();
    return (w - w0 * s).squaredNorm();
  };
  double a = h_lo, b = h_hi, w0 = 0;
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = eval(c, w0), fd = eval(d, w0);
  for (int it = 0; it < 200 && (b - a) > 1e-15 * b; ++it) {
    if (fc < fd) {
      b = d; d = c; fd = fc; c = b - g * (b - a); fc = eval(c, w0);
    } else {
      a = c; c = d; fc = fd; d = a + g * (b - a); fd = eval(d, w0);
    }
  }
  // Gauss-Newton on (w0, h) from the golden-section estimate: converges to
  // machine precision when the data are an exact sine.
  double h = 0.5 * (a + b);
  eval(h, w0);
  for (int it = 0; it < 20; ++it) {
    Eigen::MatrixXd J(k.size(), 2);
    Eigen::VectorXd res(k.size());
    for (long i = 0; i < k.size(); ++i) {
      const double x = 0.5 * h * k[i], sg = std::sin(x) >= 0 ? 1.0 : -1.0;
      res[i] = w[i] - w0 * std::abs(std::sin(x));
      J(i, 0) = std::abs(std::sin(x));
      J(i, 1) = w0 * sg * std::cos(x) * 0.5 * k[i];
    }
    const Eigen::Vector2d step = J.colPivHouseholderQr().solve(res);
    w0 += step[0];
    h += step[1];
    if (std::abs(step[1]) <= 1e-16 * std::abs(h) && std::abs(step[0]) <= 1e-16 * std::abs(w0)) break;
  }
  SineFit fit;
  fit.h = h;
  fit.omega0 = w0;
  const double r2 = (w - w0 * (0.5 * h * k.array()).sin().abs().matrix()).squaredNorm();
  fit.residual = std::sqrt(r2 / w.squaredNorm());
  return fit;
}

// ---------------------------------------------------------------- KPM

namespace {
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
  Eigen::VectorXd row = Eigen::VectorXd::Zero(n);
  for (long i = 0; i < A.outerSize(); ++i)
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, i); it; ++it) row[i] += std::abs(it.value());
  KpmResult r;
  r.a = r.b = 0.5 * (1.0 + 1e-3) * row.maxCoeff();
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
  const int every = std::max(1, (steps + 49) / 50);
  // X0 = T_{j-1}, X1 = T_j: mu_{2j} = 2 <T_j, T_j> - mu_0, mu_{2j+1} = 2 <T_{j+1}, T_j> - mu_1.
  for (int j = 1; 2 * j < M; ++j) {
    mu.col(2 * j) = 2.0 * X1.cwiseProduct(X1).colwise().sum().transpose() - mu0;
    if (2 * j + 1 >= M) break;
    X2.noalias() = A * X1;
    X2 = 2.0 * X2 - X0;
    mu.col(2 * j + 1) = 2.0 * X2.cwiseProduct(X1).colwise().sum().transpose() - mu1;
    if (o.progress && j % every == 0 && j < steps) o.progress(double(j) / steps);
    X0.swap(X1);
    X1.swap(X2);
  }
  if (o.progress) o.progress(1.0);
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
