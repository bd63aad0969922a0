#include "grainwave/modes/kpm.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "grainwave/modes/bsr.hpp"
#include "grainwave/modes/kpm_start.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/util/threads.hpp"

namespace grainwave {

namespace {

constexpr double pi = std::numbers::pi;

double x_of(double f, double a, double b) {
  const double w = 2.0 * pi * f;
  return std::clamp((w * w - b) / a, -1.0, 1.0);
}

double jackson(int m, int M) {
  const double q = pi / (M + 1);
  return ((M - m + 1) * std::cos(q * m) + std::sin(q * m) / std::tan(q)) / (M + 1);
}
}  // namespace

StartVectors::StartVectors(const Packing& p, const DofMap& dofs, const Eigen::VectorXd& m, int random,
                           std::uint64_t seed)
    : nz_(p.nz), random_(random), layer_(dofs.size()) {
  for (std::size_t r = 0; r < dofs.size(); ++r) layer_[r] = p.layer[dofs.particle[r]];
  for (const Polarisation pol : {Polarisation::P, Polarisation::S}) {
    const int comp = component(pol);
    std::vector<double> layer_mass(std::size_t(p.nz) + 2, 0.0);
    for (std::size_t r = 0; r < dofs.size(); ++r)
      if (dofs.component[r] == comp) layer_mass[std::size_t(layer_[r])] += m[long(r)];
    const double norm = std::sqrt(2.0 / (p.nz + 1));
    std::vector<double>& amp = pol == Polarisation::P ? amp_P_ : amp_S_;
    std::vector<std::uint8_t>& on = pol == Polarisation::P ? on_P_ : on_S_;
    amp.assign(dofs.size(), 0.0);
    on.assign(dofs.size(), 0);
    for (std::size_t r = 0; r < dofs.size(); ++r)
      if (dofs.component[r] == comp) {
        amp[r] = std::sqrt(m[long(r)] / layer_mass[std::size_t(layer_[r])]) * norm;
        on[r] = 1;
      }
  }
  const std::size_t draws = dofs.size() * std::size_t(random);
  bits_.assign((draws + 63) / 64, 0);
  std::mt19937_64 gen(seed);
  for (std::size_t d = 0; d < draws; ++d)
    if (gen() & 1) bits_[d / 64] |= std::uint64_t(1) << (d % 64);
}

void StartVectors::fill(const StartColumn& col, double* X, int W, int cc, long r0, long r1) const {
  if (r1 < 0) r1 = long(layer_.size());
  switch (col.kind) {
    case StartColumn::plane_P:
    case StartColumn::plane_S: {
      const std::vector<double>& amp = col.kind == StartColumn::plane_P ? amp_P_ : amp_S_;
      const std::vector<std::uint8_t>& on = col.kind == StartColumn::plane_P ? on_P_ : on_S_;
      const int k = int(col.index) + 1;
      for (long r = r0; r < r1; ++r)
        X[(r - r0) * W + cc] =
            on[std::size_t(r)] ? amp[std::size_t(r)] * std::sin(k * pi * layer_[std::size_t(r)] / (nz_ + 1)) : 0.0;
      break;
    }
    case StartColumn::random:
      for (long r = r0; r < r1; ++r) {
        const std::size_t d = std::size_t(r) * std::size_t(random_) + std::size_t(col.index);
        X[(r - r0) * W + cc] = (bits_[d / 64] >> (d % 64)) & 1 ? 1.0 : -1.0;
      }
      break;
    case StartColumn::unit:
      for (long r = r0; r < r1; ++r) X[(r - r0) * W + cc] = r == col.index ? 1.0 : 0.0;
      break;
  }
}

int kpm_panel_width(const KpmSpectrumOptions& o) {
  if (o.moments < 2) throw std::invalid_argument("kpm_moments: moments must be >= 2");
  if (o.random_vectors < 0) throw std::invalid_argument("kpm_moments: random_vectors must be >= 0");
  const int W = o.panel ? o.panel : kpm_default_panel;
  if (!bsr_panel_supported(W)) throw std::invalid_argument("kpm_moments: panel must be 8, 16 or 32");
  return W;
}

std::vector<StartColumn> kpm_start_columns(const Packing& p, const DofMap& dofs, const KpmSpectrumOptions& o) {
  if (o.k_stride < 1) throw std::invalid_argument("kpm_moments: k_stride must be >= 1");
  std::vector<StartColumn> cols;
  if (o.spectral_P)
    for (int n = 0; n < p.nz; n += o.k_stride) cols.push_back({StartColumn::plane_P, n});
  if (o.spectral_S)
    for (int n = 0; n < p.nz; n += o.k_stride) cols.push_back({StartColumn::plane_S, n});
  for (int v = 0; v < o.random_vectors; ++v) cols.push_back({StartColumn::random, v});
  const int B = dofs.dofs_per_particle;
  for (const std::uint32_t i : o.ldos_particles) {
    if (i >= dofs.first_dof.size() || dofs.first_dof[i] < 0)
      throw std::invalid_argument("kpm_moments: ldos particle " + std::to_string(i) + " has no DOFs");
    for (int c = 0; c < B; ++c) cols.push_back({StartColumn::unit, long(dofs.first_dof[i]) + c});
  }
  return cols;
}

void kpm_collect(const Eigen::MatrixXd& mu, const Packing& p, const DofMap& dofs, const KpmSpectrumOptions& o,
                 KpmSpectrumResult& r) {
  const int nk = kpm_strided_count(p.nz, o.k_stride), B = dofs.dofs_per_particle;
  const long M = mu.cols();
  long row = 0;
  if (o.spectral_P) r.spectral_P = mu.middleRows(std::exchange(row, row + nk), nk);
  if (o.spectral_S) r.spectral_S = mu.middleRows(std::exchange(row, row + nk), nk);
  if (o.random_vectors > 0) {
    r.dos_moments = Eigen::VectorXd::Zero(M);
    for (int v = 0; v < o.random_vectors; ++v) r.dos_moments += mu.row(row + v).transpose();
    r.dos_moments /= double(o.random_vectors);
    row += o.random_vectors;
  }
  r.ldos_particles = o.ldos_particles;
  r.ldos_moments = Eigen::MatrixXd::Zero(long(o.ldos_particles.size()), M);
  for (std::size_t i = 0; i < o.ldos_particles.size(); ++i) {
    for (int c = 0; c < B; ++c) r.ldos_moments.row(long(i)) += mu.row(row++);
    r.ldos_moments.row(long(i)) /= double(B);
  }
}

namespace {

/// The order in which the steps of a sweep (SweepSchedule) may visit the row
/// chunks: need[I] is the last chunk whose previous step must be done before
/// chunk I of the next step runs.  Chunk I of step t + 1 reads T_(j+t) on
/// the block columns of its rows and overwrites T_(j+t-1) on its own rows,
/// which step t still reads for every chunk J whose rows have a block column
/// in I; so need[I] = max(the chunk of the largest block column of I's rows,
/// the largest such J), made non-decreasing.
std::vector<long> sweep_need(const BsrMatrix& A, long grain) {
  const long chunks = (A.block_rows + grain - 1) / grain;
  std::vector<long> need(std::size_t(chunks), 0);
  for (long I = 0; I < A.block_rows; ++I) {
    const long ci = I / grain;
    for (std::int64_t k = A.ptr[std::size_t(I)]; k < A.ptr[std::size_t(I) + 1]; ++k) {
      const long cj = long(A.column[std::size_t(k)]) / grain;
      need[std::size_t(ci)] = std::max(need[std::size_t(ci)], cj);  // I reads cj
      need[std::size_t(cj)] = std::max(need[std::size_t(cj)], ci);  // ci reads cj's rows
    }
  }
  for (long c = 0; c < chunks; ++c) {
    need[std::size_t(c)] = std::max(need[std::size_t(c)], c);
    if (c > 0) need[std::size_t(c)] = std::max(need[std::size_t(c)], need[std::size_t(c) - 1]);
  }
  return need;
}

/// Chebyshev steps fused per sweep over the rows (with one thread on the
/// panel): up to kpm_sweep_steps steps j -> j + 1 -> ... are advanced chunk
/// by chunk, each step trailing the one before by the chunks of sweep_need,
/// so that a chunk's rows of A and of the two vectors are still in cache
/// when the next step reaches them, instead of one pass over all of A per
/// step.  Every chunk of every step is the chebyshev_step of the unfused
/// recursion on the same inputs, and its dot products are kept per chunk
/// and step and summed in chunk order: the same bits.
inline constexpr int kpm_sweep_steps = 4;

/// The Chebyshev recursion of one panel of W start vectors (columns
/// [c0, c0 + W) of `cols`, zero beyond its end): moments mu(c, 0..M-1) of
/// each of its columns.  X = T_j, Z = T_(j-1) -> T_(j+1) in place;
/// mu_2j = 2 <T_j, T_j> - mu_0, mu_(2j+1) = 2 <T_(j+1), T_j> - mu_1.
/// `step_done` is called on this thread after every product.  With
/// `sweep`, the steps run in fused sweeps on this thread; without, each
/// step's row chunks run on util/threads.hpp parallel_chunks.
template <class Tick>
void panel_recursion(const BsrMatrix& A, const StartVectors& sv, const std::vector<StartColumn>& cols, long c0,
                     int W, int M, Eigen::MatrixXd& mu, const std::vector<long>* sweep, Tick&& step_done) {
  const long n = A.rows();
  std::vector<double> Xb(std::size_t(n) * std::size_t(W)), Zb(std::size_t(n) * std::size_t(W), 0.0);
  const int used = int(std::min<long>(W, long(cols.size()) - c0));
  for (int cc = 0; cc < W; ++cc) {
    if (cc < used) sv.fill(cols[std::size_t(c0 + cc)], Xb.data(), W, cc);
    else
      for (long r = 0; r < n; ++r) Xb[std::size_t(r * W + cc)] = 0.0;
  }
  const long grain = kpm_chunk_particles;
  const long chunks = (A.block_rows + grain - 1) / grain;
  const std::size_t per_step = std::size_t(chunks) * 3 * std::size_t(W);
  const int depth = sweep ? kpm_sweep_steps : 1;
  std::vector<double> part(per_step * std::size_t(depth));
  double* X = Xb.data();
  double* Z = Zb.data();
  // chunk c of step t of a batch (t = 0: X, Z as on entry to the batch)
  auto chunk_step = [&](int t, long c, bool first) {
    const long I0 = c * grain, I1 = std::min(A.block_rows, (c + 1) * grain);
    double* q = part.data() + std::size_t(t) * per_step + std::size_t(c) * 3 * std::size_t(W);
    const bool even = t % 2 == 0;
    chebyshev_step(A, I0, I1, even ? X : Z, even ? Z : X, W, first, q, q + W, first ? q + 2 * W : nullptr);
  };
  // sums[k][c] over the chunks, in chunk order, of part of step t (k = zx, zz, xx)
  std::vector<double> sums(3 * std::size_t(W));
  auto sum_step = [&](int t, bool first) {
    std::fill(sums.begin(), sums.end(), 0.0);
    const double* pt = part.data() + std::size_t(t) * per_step;
    for (long ch = 0; ch < chunks; ++ch)
      for (int k = 0; k < (first ? 3 : 2); ++k)
        for (int c = 0; c < W; ++c) sums[std::size_t(k * W + c)] += pt[std::size_t((ch * 3 + k) * W + c)];
  };
  // `steps` steps, the dot products of each in part[t]; X = T_(j+steps) and
  // Z = T_(j+steps-1) on return
  auto run_steps = [&](int steps, bool first) {
    if (steps == 1) {
      if (sweep)
        for (long c = 0; c < chunks; ++c) chunk_step(0, c, first);
      else
        parallel_chunks(A.block_rows, grain, [&](long I0, long) { chunk_step(0, I0 / grain, first); });
      std::swap(X, Z);
      return;
    }
    const std::vector<long>& need = *sweep;
    std::vector<long> done(std::size_t(steps), -1);  // last chunk done per step
    for (long c = 0; c < chunks; ++c) {
      chunk_step(0, c, first);
      done[0] = c;
      for (int t = 1; t < steps; ++t)
        while (done[std::size_t(t)] + 1 < chunks && need[std::size_t(done[std::size_t(t)] + 1)] <= done[std::size_t(t) - 1])
          chunk_step(t, ++done[std::size_t(t)], false);
    }
    if (steps % 2 == 1) std::swap(X, Z);
  };
  run_steps(1, true);
  step_done();
  sum_step(0, true);
  for (int c = 0; c < used; ++c)
    kpm_step_moments(mu, c0 + c, 0, sums[std::size_t(c)], sums[std::size_t(W + c)], sums[std::size_t(2 * W + c)]);
  // the steps j = 1 .. last (2 j + 1 < M), in batches of `depth`
  const int last = (M - 2) / 2;
  for (int j = 1; j <= last;) {
    const int steps = std::min(depth, last - j + 1);
    run_steps(steps, false);
    for (int t = 0; t < steps; ++t, ++j) {
      step_done();
      sum_step(t, false);
      for (int c = 0; c < used; ++c) kpm_step_moments(mu, c0 + c, j, sums[std::size_t(c)], sums[std::size_t(W + c)], 0.0);
    }
  }
}

}  // namespace

KpmSpectrumResult kpm_spectrum_moments(const Packing& p, const DofMap& dofs, const SparseMatrix& K,
                                       const Eigen::VectorXd& m, const KpmSpectrumOptions& o) {
  const int W = kpm_panel_width(o);
  if (K.rows() != m.size() || long(dofs.size()) != m.size())
    throw std::invalid_argument("kpm_moments: K, m and dofs must have the same size");
  const auto t0 = std::chrono::steady_clock::now();
  KpmSpectrumResult r;
  r.a = r.b = 0.5 * (1.0 + 1e-3) * gershgorin_bound(K, m);
  const int B = dofs.dofs_per_particle;
  const BsrMatrix A = scaled_bsr(K, m, B, r.a, r.b);

  const std::vector<StartColumn> cols = kpm_start_columns(p, dofs, o);
  const StartVectors sv(p, dofs, m, o.random_vectors, o.seed);
  const int M = o.moments;
  Eigen::MatrixXd mu = Eigen::MatrixXd::Zero(long(cols.size()), M);
  const long panels = (long(cols.size()) + W - 1) / W;
  const long products = panels * ((M - 2) / 2 + 1);
  // With as many panels as threads, the panels run side by side (each on
  // one thread, its row chunks in order: one synchronisation per panel, not
  // per product); else one panel after another, its row chunks on all
  // threads.  The same bits either way.
  std::atomic<long> done{0};
  ProgressThrottle tick(o.progress);
  auto step_done = [&] {
    const long d = ++done;
    if (omp_get_thread_num() == 0) tick(double(d) / double(products));  // the calling thread
  };
  const std::vector<long> need = sweep_need(A, kpm_chunk_particles);
  if (threads() > 1 && panels >= threads())
    parallel_tasks(int(panels), [&](int k) { panel_recursion(A, sv, cols, long(k) * W, W, M, mu, &need, step_done); });
  else
    for (long c0 = 0; c0 < long(cols.size()); c0 += W)
      panel_recursion(A, sv, cols, c0, W, M, mu, threads() > 1 ? nullptr : &need, step_done);
  tick.done();

  kpm_collect(mu, p, dofs, o, r);
  r.panel = W;
  r.vectors = long(cols.size());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

KpmResult KpmSpectrumResult::polarisation(Polarisation pol) const {
  KpmResult k;
  k.a = a;
  k.b = b;
  k.dos_moments = dos_moments;
  k.spectral_moments = pol == Polarisation::P ? spectral_P : spectral_S;
  k.seconds = seconds;
  return k;
}

KpmResult kpm_moments(const Packing& p, const DofMap& dofs, const SparseMatrix& K, const Eigen::VectorXd& m,
                      const KpmOptions& o) {
  if (o.dos && o.random_vectors < 1) throw std::invalid_argument("kpm_moments: random_vectors must be >= 1");
  KpmSpectrumOptions so;
  so.moments = o.moments;
  so.random_vectors = o.dos ? o.random_vectors : 0;
  so.seed = o.seed;
  so.spectral_P = o.spectral && o.polarisation == Polarisation::P;
  so.spectral_S = o.spectral && o.polarisation == Polarisation::S;
  so.progress = o.progress;
  return kpm_spectrum_moments(p, dofs, K, m, so).polarisation(o.polarisation);
}

std::vector<std::uint32_t> typical_dos_particles(const DofMap& dofs, int count) {
  const int B = dofs.dofs_per_particle;
  const long nb = long(dofs.size()) / B;
  const long c = std::min<long>(std::max(count, 0), nb);
  std::vector<std::uint32_t> out;
  for (long k = 0; k < c; ++k) {
    const long blk = long((double(k) + 0.5) * double(nb) / double(c));
    out.push_back(dofs.particle[std::size_t(blk * B)]);
  }
  return out;
}

TypicalDos kpm_typical_dos(const KpmSpectrumResult& r, const FrequencyBins& bins) {
  const long S = r.ldos_moments.rows();
  if (S == 0) throw std::invalid_argument("kpm_typical_dos: the moments were computed without ldos particles");
  const Eigen::MatrixXd rho = kpm_binned_rows(r.ldos_moments, r.a, r.b, bins);
  TypicalDos t;
  t.mean = Eigen::VectorXd::Zero(bins.nbins);
  for (long i = 0; i < S; ++i) t.mean += rho.row(i).transpose();
  t.mean /= double(S);
  t.floor = 1e-10 * std::max(t.mean.maxCoeff(), 0.0);
  t.typical = Eigen::VectorXd::Zero(bins.nbins);
  for (int b = 0; b < bins.nbins; ++b) {
    double l = 0.0;
    for (long i = 0; i < S; ++i) l += std::log(std::max(rho(i, b), t.floor));
    t.typical[b] = t.mean[b] > t.floor ? std::exp(l / double(S)) : 0.0;  // 0: no states in the bin
  }
  return t;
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

Eigen::MatrixXd kpm_binned_rows(const Eigen::MatrixXd& mu, double a, double b, const FrequencyBins& bins) {
  const long R = mu.rows();
  const int M = int(mu.cols());
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> g(R, M);
  for (long r = 0; r < R; ++r)
    for (int k = 0; k < M; ++k) g(r, k) = jackson(k, M) * mu(r, k);
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(R, bins.nbins);
  if (M == 0) return out;
  // sin(k t) at the lower and upper edge of bin bb; the upper edge of bb is
  // the lower edge of bb + 1 (the same angle), so each edge's sines are
  // computed once for all rows
  std::vector<double> s1(static_cast<std::size_t>(M)), s2(s1.size());
  double t1 = std::acos(x_of(0 * bins.width(), a, b));
  for (int k = 1; k < M; ++k) s1[std::size_t(k)] = std::sin(k * t1);
  for (int bb = 0; bb < bins.nbins; ++bb) {
    const double t2 = std::acos(x_of((bb + 1) * bins.width(), a, b));
    for (int k = 1; k < M; ++k) s2[std::size_t(k)] = std::sin(k * t2);
    for (long r = 0; r < R; ++r) {
      const double* gr = g.data() + r * M;
      double c = gr[0] * (t1 - t2);
      for (int k = 1; k < M; ++k) c += 2.0 * gr[k] * (s1[std::size_t(k)] - s2[std::size_t(k)]) / k;
      out(r, bb) = c / (pi * bins.width());
    }
    std::swap(s1, s2);
    t1 = t2;
  }
  return out;
}

Eigen::VectorXd kpm_binned(const Eigen::VectorXd& mu, double a, double b, const FrequencyBins& bins) {
  return kpm_binned_rows(mu.transpose(), a, b, bins).row(0).transpose();
}

Eigen::VectorXd kpm_dos(const KpmResult& r, const FrequencyBins& bins) {
  if (r.dos_moments.size() == 0) throw std::invalid_argument("kpm_dos: the moments were computed without dos");
  return kpm_binned(r.dos_moments, r.a, r.b, bins);
}

SpectralFunction kpm_spectral_function(const KpmResult& r, const Eigen::VectorXd& k, const FrequencyBins& bins) {
  if (r.spectral_moments.rows() != k.size())
    throw std::invalid_argument("kpm_spectral_function: moments and k grid differ in size");
  return SpectralFunction{k, bins, kpm_binned_rows(r.spectral_moments, r.a, r.b, bins)};
}

}  // namespace grainwave
