#include "grainwave/modes/spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "grainwave/fit/line.hpp"

namespace grainwave {

namespace {
constexpr double pi = std::numbers::pi;
}  // namespace

Eigen::VectorXd dos_histogram(const Eigen::VectorXd& f, const FrequencyBins& bins) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(bins.nbins);
  for (long i = 0; i < f.size(); ++i) {
    const int b = bins.bin(f[i]);
    if (b >= 0) g[b] += 1.0;
  }
  return g / bins.width();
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
  const int comp = component(pol);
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

fit::KfMapView kf_map(const SpectralFunction& s, const std::vector<double>& centres) {
  if (s.S.rows() != s.k.size() || s.S.cols() != s.bins.nbins || centres.size() != std::size_t(s.bins.nbins))
    throw std::invalid_argument("kf_map: S must have shape (nk, nbins), with one centre per bin");
  return {{s.k.data(), std::size_t(s.k.size())}, centres, s.S.data()};
}

Eigen::VectorXd mean_wavenumber(const SpectralFunction& s, double cutoff_factor, double f_mean_max) {
  int nb = s.bins.nbins;
  if (f_mean_max > 0.0) nb = std::clamp(int(f_mean_max / s.bins.width()), 1, s.bins.nbins);
  const std::vector<double> centres = s.bins.centres();
  fit::MeanWavenumberOptions o;
  o.cutoff_factor = cutoff_factor;
  o.mean_f_max = centres[std::size_t(nb - 1)];  // the first nb bins
  const fit::MeanWavenumber mk = fit::mean_wavenumber(kf_map(s, centres), o);
  return Eigen::Map<const Eigen::VectorXd>(mk.k_mean.data(), Eigen::Index(mk.k_mean.size()));
}

SpeedFit wave_speed(const SpectralFunction& s, const Eigen::VectorXd& km, double f_lo, double f_hi) {
  std::vector<double> x, y;
  for (int b = 0; b < s.bins.nbins; ++b) {
    const double f = s.bins.centre(b);
    if (f < f_lo || f > f_hi || std::isnan(km[b])) continue;
    x.push_back(km[b]);
    y.push_back(2.0 * pi * f);
  }
  const fit::LineFit line = fit::fit_line(x, y);
  SpeedFit fit;
  fit.points = line.n;
  if (!line.defined) return fit;
  fit.speed = line.slope;
  fit.intercept = line.intercept;
  fit.rms = line.rms;
  return fit;
}

RidgeAnalysis ridge_analysis(const SpectralFunction& s, double cutoff_factor, long layers) {
  const std::vector<double> centres = s.bins.centres();
  RidgeAnalysis r;
  r.ridge = fit::ridge(kf_map(s, centres), cutoff_factor);
  if (s.k.size() == 0 || !(s.k[0] > 0.0)) return r;
  const double h_guess = pi / (double((layers > 0 ? layers : long(s.k.size())) + 1) * s.k[0]);
  r.sine = fit::fit_ridge_sine(r.ridge, h_guess);
  r.velocity = fit::ridge_velocity(r.ridge);
  return r;
}

}  // namespace grainwave
