// Benchmark of the participation ratio per bin by spectrum slicing
// (modes/slicing.hpp) against the full dense diagonalisation, on the paper's
// Da = 2 delta_bar column (radii a0 + U(-2, 2) delta_bar, seed 1, relaxed).
// One method per process, so that the peak memory (getrusage ru_maxrss)
// is that method's:
//   bench_slicing slices NXY NZ F_LO_KHZ F_HI_KHZ BINS PER_SLICE [PER_BIN [STRIDE]]
//   bench_slicing dense  NXY NZ F_LO_KHZ F_HI_KHZ BINS
// F_HI_KHZ = 0: 1.02 x the Gershgorin bound of the highest frequency (the
// whole band).  Prints the CPU and wall seconds of the method (the packing
// and K excluded), the peak resident memory, and one line per bin
// "bin b count mean_pr stderr_pr" (%.12g) for comparing the two methods.
// One core for the libraries (set_library_threads(1)).
#include <sys/resource.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <string>

#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/slicing.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/util/timer.hpp"
#include "support/relaxed_system.hpp"

using namespace grainwave;

namespace {

using bench::System;

/// The relaxed Da = 2 delta_bar column (bench/support/relaxed_system.hpp).
System make_system(int nxy, int nz) {
  System s = bench::relaxed_system(nxy, nxy, nz);
  if (!s.relax.converged) std::fprintf(stderr, "warning: relaxation did not converge\n");
  return s;
}

double peak_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kB on Linux
}

void print_bins(const std::vector<double>& edges, const std::vector<long>& count, const std::vector<double>& mean,
                const std::vector<double>& se) {
  for (std::size_t b = 0; b < count.size(); ++b)
    std::printf("bin %zu %.6g %.6g %ld %.12g %.12g\n", b, edges[b], edges[b + 1], count[b], mean[b], se[b]);
}

/// All modes with vectors by dsyevd, PR, binned by w^2 as the inertia bins them.
void dense(const System& s, const std::vector<double>& edges) {
  const double mb0 = peak_mb();
  const double c0 = cpu_seconds();
  const Stopwatch w;
  ModeRequest rq;
  rq.solver = ModeSolver::dense;
  const Modes md = solve_modes(s.K, s.m, rq);
  const Eigen::VectorXd pr = participation_ratio(s.dofs, s.m, md.vectors);
  const std::size_t nb = edges.size() - 1;
  std::vector<long> count(nb, 0);
  std::vector<double> sum(nb, 0.0), se(nb, 0.0);
  for (long j = 0; j < md.omega2.size(); ++j)
    for (std::size_t b = 0; b < nb; ++b) {
      const double lo = std::pow(2 * std::numbers::pi * edges[b], 2), hi = std::pow(2 * std::numbers::pi * edges[b + 1], 2);
      if (md.omega2[j] >= lo && md.omega2[j] < hi) {
        ++count[b];
        sum[b] += pr[j];
      }
    }
  for (std::size_t b = 0; b < nb; ++b) sum[b] = count[b] ? sum[b] / double(count[b]) : std::nan("");
  const double cpu = cpu_seconds() - c0, wall = w.seconds();
  std::printf("dense: %zu DOF, %ld modes, max residual %.2e, CPU %.2f s, wall %.2f s, peak memory %.0f MB (%.0f MB before)\n",
              s.dofs.size(), long(md.omega2.size()), md.max_residual(), cpu, wall, peak_mb(), mb0);
  print_bins(edges, count, sum, se);
}

void slices(const System& s, const SliceOptions& o) {
  const double mb0 = peak_mb();
  const double c0 = cpu_seconds();
  const Stopwatch w;
  const ParticipationBins r = participation_by_slices(s.dofs, s.K, s.m, o);
  const double cpu = cpu_seconds() - c0, wall = w.seconds();
  std::printf("slices: %zu DOF, band %.3f-%.3f kHz, %d bins, %d per slice, %d per bin, stride %d (%s): "
              "%ld modes in the band, %zu found, %ld windows, %ld inertia counts, %ld solves, max residual %.2e, "
              "CPU %.2f s, wall %.2f s, peak memory %.0f MB (%.0f MB before)\n",
              s.dofs.size(), o.f_lo_hz / 1e3, o.f_hi_hz / 1e3, o.bins, r.modes_per_slice, o.modes_per_bin,
              o.bin_stride, r.estimator.c_str(), r.band_modes, r.pr.size(), r.slices, r.inertia_counts, r.solves,
              r.max_residual, cpu, wall, peak_mb(), mb0);
  print_bins(r.edges_hz, r.count, r.mean_pr, r.stderr_pr);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 7 || (std::strcmp(argv[1], "slices") != 0 && std::strcmp(argv[1], "dense") != 0) ||
      (std::strcmp(argv[1], "slices") == 0 && argc < 8)) {
    std::fprintf(stderr, "usage: bench_slicing slices NXY NZ F_LO_KHZ F_HI_KHZ BINS PER_SLICE [PER_BIN [STRIDE]]\n"
                         "       bench_slicing dense  NXY NZ F_LO_KHZ F_HI_KHZ BINS\n");
    return 2;
  }
  set_library_threads(1);
  const System s = make_system(std::atoi(argv[2]), std::atoi(argv[3]));
  SliceOptions o;
  o.f_lo_hz = 1e3 * std::atof(argv[4]);
  o.f_hi_hz = 1e3 * std::atof(argv[5]);
  if (o.f_hi_hz <= 0) o.f_hi_hz = 1.02 * frequency_bound_hz(s.K, s.m);
  o.bins = std::atoi(argv[6]);
  o.window.dof_block = dof_layers(s.p, s.dofs);
  if (std::strcmp(argv[1], "dense") == 0) {
    std::vector<double> edges;
    for (int e = 0; e <= o.bins; ++e)
      edges.push_back(e == o.bins ? o.f_hi_hz : o.f_lo_hz + (o.f_hi_hz - o.f_lo_hz) * double(e) / double(o.bins));
    dense(s, edges);
    return 0;
  }
  o.modes_per_slice = std::atoi(argv[7]);
  if (argc > 8) o.modes_per_bin = std::atoi(argv[8]);
  if (argc > 9) o.bin_stride = std::atoi(argv[9]);
  slices(s, o);
  return 0;
}
