// Benchmark: the memory a sparse direct factor of K - sigma M needs, from
// CHOLMOD's symbolic analysis alone (modes/shift_invert.hpp symbolic_fill; no
// numerical factorisation), for FCC columns of nx x ny x nz mobile layers
// (Da = 2 delta_bar, seed 1, unrelaxed: the pattern is the contact network,
// which relaxation changes only by the few contacts that open; 3 DOFs per
// particle, frictionless).  Beside it what the serial route's layer factor
// stores (modes/layer_factor.cpp: the packed lower triangle of every
// layer's inverse, b (b + 1) / 2 doubles for b = 3 nx ny), the band
// estimate `grainwave check` used for it before (DOFs x half bandwidth
// 6 nx ny x 12 bytes) and check's nested-dissection estimate for solver =
// "slepc" (nested_dissection_factor_entries).  Orderings: METIS
// nested dissection and AMD; the entries of L (diagonal included) as an
// LDL^T with 8-byte values and 4-byte row indices, and the flops of the
// factorisation.
//   build/bench/bench_factor_fill [NX NY NZ]...   (default: 4 4 200  16 16 200  32 32 200)
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "grainwave/modes/shift_invert.hpp"
#include "grainwave/run/limits.hpp"
#include "grainwave/util/timer.hpp"
#include "support/relaxed_system.hpp"

using namespace grainwave;

namespace {

double gib(double bytes) { return bytes / (1024.0 * 1024.0 * 1024.0); }

void run(int nx, int ny, int nz) {
  bench::SystemOptions o;
  o.relax = false;
  o.analyse = false;
  const Stopwatch build;
  const bench::System sys = bench::relaxed_system(nx, ny, nz, o);
  const double n = double(sys.K.rows());
  const double band = 6.0 * nx * ny;  // half bandwidth of K in particle order (run/limits.cpp)
  std::printf("%d x %d x %d: %zu particles, %.0f DOFs, %ld entries of K (built in %.1f s)\n", nx, ny, nz,
              sys.p.size(), n, long(sys.K.nonZeros()), build.seconds());
  const double b = 3.0 * nx * ny, layer = nz * b * (b + 1.0) / 2.0;
  std::printf("  layer factor (packed inverses of %d layers of %.0f DOFs): %.3g entries, %.2f GiB\n", nz, b, layer,
              gib(8.0 * layer));
  std::printf("  band estimate (half bandwidth %.0f, grainwave check before): %.3g entries, %.2f GiB\n", band,
              n * band, gib(12.0 * n * band));
  Case c = parse_case("", "column.toml");
  c.packing.fcc.nx = nx;
  c.packing.fcc.ny = ny;
  c.packing.fcc.nz = nz;
  const double nd = nested_dissection_factor_entries(c);
  std::printf("  nested-dissection estimate of grainwave check: %.3g entries, %.2f GiB of values\n", nd, gib(8.0 * nd));
  const struct {
    const char* name;
    Ordering ordering;
  } orderings[] = {{"METIS", Ordering::metis}, {"AMD", Ordering::amd}};
  for (const auto& ord : orderings) {
    const Stopwatch clock;
    const FactorFill f = symbolic_fill(sys.K, ord.ordering);
    std::printf("  %-5s L %.3g entries (%.1f per DOF), %.2f GiB (values + row indices), %.3g flops; analysis %.1f s\n",
                ord.name, f.entries, f.entries / n, gib(12.0 * f.entries), f.flops, clock.seconds());
  }
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes;
  for (int a = 1; a < argc; ++a) sizes.push_back(std::atoi(argv[a]));
  if (sizes.empty()) sizes = {4, 4, 200, 16, 16, 200, 32, 32, 200};
  if (sizes.size() % 3 != 0) {
    std::fprintf(stderr, "usage: bench_factor_fill [NX NY NZ]...\n");
    return 2;
  }
  for (std::size_t k = 0; k < sizes.size(); k += 3) run(sizes[k], sizes[k + 1], sizes[k + 2]);
  return 0;
}
