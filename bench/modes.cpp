// Benchmark of the modes route (one core).  Usage:
//   bench_modes [window] [full] [kpm]     (no argument: all three)
// window: 100 modes near 20 kHz, plain Spectra shift-invert (CHOLMOD LDL^T,
//         AMD ordering, one solve per vector) vs the block solver (block
//         Lanczos, dense block-tridiagonal factor by layer, blocked solves)
//         on 4x4x200 3-DOF, 8x8x200 3-DOF, 8x8x200 6-DOF (k_t = 0.2 k).
//         Wall and process CPU seconds of each solve.  Environment:
//         GRAINWAVE_BENCH_CASE=0|1|2 one system only, GRAINWAVE_BENCH_SKIP_PLAIN
//         no plain solve, GRAINWAVE_BENCH_BLOCK=b block size,
//         GRAINWAVE_DEBUG_MODES=1 the block solver's time split on stderr,
//         GRAINWAVE_SIMD=avx2 or generic the layer kernels of that
//         instruction set instead of AVX-512 (util/simd.hpp).
// full:   all eigenvalues of 4x4x200 3-DOF, banded dsbev vs dense dsyevd.
// kpm:    DOS and spectral function by the kernel polynomial method vs the
//         full diagonalisation with vectors, 4x4x200 3-DOF.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <algorithm>
#include <string>

#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/fit/gaps.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/util/timer.hpp"
#include "support/relaxed_system.hpp"

using namespace grainwave;

namespace {

using bench::System;

/// The FCC crystal nxy x nxy x 200, unrelaxed (every overlap delta_bar).
System make_system(int nxy, bool tangential) {
  bench::SystemOptions o;
  o.radius_spread_m = 0.0;
  o.relax = false;
  o.law.tangential = tangential;
  return bench::relaxed_system(nxy, nxy, 200, o);
}

double max_rel_diff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return 1e300;
  double d = 0;
  for (long i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]) / std::abs(b[i]));
  return d;
}

void window() {
  std::printf("\n## window: 100 modes nearest 20 kHz, one core\n\n");
  std::printf("| system | DOF | solver | factor s | total s | CPU s | solves | max residual | speed-up (wall) | speed-up (CPU) | max |df|/f vs plain |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  const struct { int nxy; bool tan; const char* name; } cases[] = {
      {4, false, "4x4x200 3-DOF"}, {8, false, "8x8x200 3-DOF"}, {8, true, "8x8x200 6-DOF, k_t = 0.2 k"}};
  const char* only = std::getenv("GRAINWAVE_BENCH_CASE");  // 0, 1 or 2: one case only
  for (int ci = 0; ci < 3; ++ci) {
    if (only && std::atoi(only) != ci) continue;
    const auto& c = cases[ci];
    System s = make_system(c.nxy, c.tan);
    ModeRequest rq;
    rq.nev = 100;
    rq.target_hz = 20e3;
    rq.solver = ModeSolver::spectra;
    rq.ordering = Ordering::amd;
    const bool skip_plain = std::getenv("GRAINWAVE_BENCH_SKIP_PLAIN") != nullptr;
    // The fast solver first: run after the plain one (whose CHOLMOD factor
    // of several GB has just been freed) it took longer (docs/performance.md).
    ModeRequest fq = rq;
    fq.solver = ModeSolver::block;
    fq.dof_block = dof_layers(s.p, s.dofs);
    if (const char* b = std::getenv("GRAINWAVE_BENCH_BLOCK")) fq.block_size = std::atoi(b);
    double c0 = cpu_seconds();
    const Modes fast = solve_modes(s.K, s.m, fq);
    const double fast_cpu = cpu_seconds() - c0;
    Modes plain;
    c0 = cpu_seconds();
    if (!skip_plain) plain = solve_modes(s.K, s.m, rq);
    const double plain_cpu = cpu_seconds() - c0;
    std::printf("| %s | %zu | plain: Spectra + CHOLMOD LDL^T (AMD), ncv %d | %.2f | %.2f | %.2f | %ld | %.1e | 1.0 | 1.0 | - |\n", c.name,
                s.dofs.size(), 2 * rq.nev + 1, plain.factor_seconds, plain.seconds, plain_cpu, plain.operations,
                plain.max_residual());
    // block size: the request's, or the solver's default nev / 12 in 4..16
    const int block = fq.block_size ? fq.block_size : std::clamp(fq.nev / 12, 4, 16);
    std::printf("| %s | %zu | fast: %s, block %d | %.2f | %.2f | %.2f | %ld | %.1e | %.1f | %.1f | %.1e |\n", c.name,
                s.dofs.size(), fast.solver.c_str(), block, fast.factor_seconds, fast.seconds, fast_cpu,
                fast.operations, fast.max_residual(), plain.seconds / fast.seconds, plain_cpu / fast_cpu,
                max_rel_diff(fast.frequency, plain.frequency));
    std::fflush(stdout);
    if (!plain.ok()) std::printf("plain: %s\n", plain.message.c_str());
    if (!fast.ok()) std::printf("fast: %s\n", fast.message.c_str());
  }
}

void full() {
  std::printf("\n## full spectrum, eigenvalues only, 4x4x200 3-DOF, one core\n\n");
  System s = make_system(4, false);
  ModeRequest rq;
  rq.vectors = false;
  rq.solver = ModeSolver::banded;
  const Modes b = solve_modes(s.K, s.m, rq);
  rq.solver = ModeSolver::dense;
  const Modes d = solve_modes(s.K, s.m, rq);
  std::printf("| solver | DOF | half-bandwidth | seconds | speed-up | max |d w^2|/w^2_max |\n| --- | --- | --- | --- | --- | --- |\n");
  std::printf("| dense dsyevd | %zu | - | %.2f | 1.0 | - |\n", s.dofs.size(), d.seconds);
  std::printf("| banded dsbev | %zu | %d | %.2f | %.1f | %.1e |\n", s.dofs.size(), half_bandwidth(s.K), b.seconds,
              d.seconds / b.seconds, (b.omega2 - d.omega2).cwiseAbs().maxCoeff() / d.omega2.maxCoeff());
}

void print_gaps(const char* what, const std::vector<fit::Interval>& g) {
  std::printf("%s:", what);
  for (const fit::Interval& i : g) std::printf(" [%.2f, %.2f]", fit::khz(i.lo_hz), fit::khz(i.hi_hz));
  std::printf(" kHz\n");
}

/// DOS and spectral function of the relaxed Da = 2 delta_bar packing
/// (4x4x200, seed 1): full diagonalisation with vectors vs KPM.
void kpm() {
  std::printf("\n## DOS and spectral function, Da = 2 delta_bar, 4x4x200 3-DOF, one core\n\n");
  const System sys = bench::relaxed_system(4, 4, 200);
  const Packing& p = sys.p;
  const RelaxReport& rr = sys.relax;
  const Structure& st = sys.structure;
  const DofMap& dofs = sys.dofs;
  const SparseMatrix& K = sys.K;
  const Eigen::VectorXd& m = sys.m;
  std::printf("relax: %s, converged %d, residual %.1e; coordination %.3f, rattlers %zu, DOF %zu\n", rr.method.c_str(),
              int(rr.converged), rr.relative_residual, st.coordination, st.rattlers, dofs.size());
  const FrequencyBins bins = make_bins(60e3, 240);
  const Eigen::VectorXd k = wavenumbers(p);

  Stopwatch t0;
  ModeRequest rq;
  rq.solver = ModeSolver::dense;
  const Modes md = solve_modes(K, m, rq);
  const Eigen::MatrixXd w = plane_wave_weights(p, dofs, m, md.vectors, Polarisation::P);
  const SpectralFunction sf = spectral_function(k, w, md.frequency, bins);
  const Eigen::VectorXd dos = dos_histogram(md.frequency, bins);
  const double t_full = t0.seconds();

  KpmOptions ko;
  const KpmResult kr = kpm_moments(p, dofs, K, m, ko);
  t0.restart();
  const SpectralFunction ks = kpm_spectral_function(kr, k, bins);
  const Eigen::VectorXd kd = kpm_dos(kr, bins);
  const double t_kpm = kr.seconds + t0.seconds();
  KpmOptions kd_only = ko;
  kd_only.spectral = false;
  const KpmResult kr2 = kpm_moments(p, dofs, K, m, kd_only);

  // agreement: same Jackson-smoothed quantities from the exact eigenpairs
  const Eigen::VectorXd dos_exact = kpm_binned(kpm_moments_from_eigenvalues(md.omega2, kr.a, kr.b, ko.moments), kr.a, kr.b, bins);
  const Eigen::MatrixXd smom = kpm_moments_from_weights(md.omega2, w, kr.a, kr.b, ko.moments);
  const double dmom = (smom - kr.spectral_moments).cwiseAbs().maxCoeff();
  const double ddos = (kd - dos_exact).cwiseAbs().sum() / dos_exact.cwiseAbs().sum();
  std::printf("| method | seconds | speed-up | agreement |\n| --- | --- | --- | --- |\n");
  std::printf("| dense dsyevd with vectors + weights + binning | %.2f | 1.0 | reference |\n", t_full);
  std::printf("| KPM, %d moments, DOS (%d random vectors) + S(k,f) (%d plane waves) | %.2f | %.1f | moments max |d mu| %.1e; DOS L1 %.1e |\n",
              ko.moments, ko.random_vectors, p.nz, t_kpm, t_full / t_kpm, dmom, ddos);
  std::printf("| KPM DOS only | %.2f | %.1f | |\n\n", kr2.seconds, t_full / kr2.seconds);

  // the spectral analysis
  const Eigen::VectorXd km = mean_wavenumber(sf, 6.0);
  const SpeedFit v = wave_speed(sf, km, 2e3, 8e3);
  const Eigen::VectorXd kmk = mean_wavenumber(ks, 6.0);
  const SpeedFit vk = wave_speed(ks, kmk, 2e3, 8e3);
  std::printf("V_P (slope of mean k, 2-8 kHz): modes %.1f m/s (%d points), KPM %.1f m/s\n", v.speed, v.points, vk.speed);
  for (double th : {0.05, 0.1, 0.2, 0.3}) {
    const auto g = fit::transmission_gaps(w, md.frequency, bins, th);
    std::printf("threshold %.2f: band edge %.2f kHz; ", th, fit::khz(fit::transmission_band_edge(g, bins)));
    print_gaps("transmission gaps", g);
  }
  print_gaps("DOS gaps (0.25 kHz bins)", fit::dos_gaps(md.frequency, bins));
  std::printf("mean-k gaps (no S above 6 x mean):");
  for (int b = 0; b < bins.nbins; ++b)
    if (std::isnan(km[b])) std::printf(" %.2f", bins.centre(b) * 1e-3);
  std::printf(" kHz\n");
  std::printf("highest mode %.2f kHz\n", md.frequency.maxCoeff() * 1e-3);
}

}  // namespace

int main(int argc, char** argv) {
  set_library_threads(1);
  auto want = [&](const char* w) {
    if (argc < 2) return true;
    for (int i = 1; i < argc; ++i)
      if (!std::strcmp(argv[i], w)) return true;
    return false;
  };
  if (want("window")) window();
  if (want("full")) full();
  if (want("kpm")) kpm();
  return 0;
}
