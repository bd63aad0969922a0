// The rule of solver = "auto" for a full spectrum and its cost model
// (modes/eigensolver.hpp plan_full_spectrum, full_spectrum_seconds).  The
// constants are one-core CPU seconds per flop-count measured with
// bench/full_spectrum.cpp (docs/performance.md, "Full spectrum: solvers and
// the rule of auto"); they describe the calibration machine, not a bound.
#include <cmath>
#include <numeric>

#include "grainwave/modes/eigensolver.hpp"

namespace grainwave {

namespace {

// Seconds per unit of the operation count of each stage (one core).
constexpr double kReduction = 8e-9;        // per n^2 entry: the dense A (zero fill + scatter of K)
constexpr double kTridiagonal = 8e-11;   // per (4/3) n^3 flop: dsytrd's panels (half BLAS-2, memory bound)
constexpr double kDivideConquer = 3e-11; // per n^3: dstedc's merges (deflation heavy on these spectra)
constexpr double kMrrr = 2.6e-7;           // per n^2: dstemr, or dstebz + dstein where it fails (lattice clusters)
constexpr double kSterf = 5e-9;            // per n^2: dsterf
constexpr double kBackTransform = 3.5e-11; // per 2 n^3 flop: dormtr (BLAS-3)
constexpr double kBandedValues = 2.5e-10;  // per 6 n^2 kd flop: dsbev (band reduction by rotations)
constexpr double kBandedVectors = 4.4e-10; // per n^3: dsbevd (the rotations applied to all n vectors)

double cube(double n) { return n * n * n; }

}  // namespace

std::vector<double> full_spectrum_stage_seconds(std::size_t nn, std::size_t kd, ModeSolver solver, bool vectors,
                                                DenseMethod method) {
  const double n = double(nn);
  if (solver == ModeSolver::banded)
    return {vectors ? kBandedVectors * cube(n) : kBandedValues * 6.0 * n * n * double(kd)};
  std::vector<double> t{kReduction * n * n, kTridiagonal * 4.0 / 3.0 * cube(n)};
  if (!vectors) {
    t.push_back(kSterf * n * n);
    return t;
  }
  t.push_back(method == DenseMethod::mrrr ? kMrrr * n * n : kDivideConquer * cube(n));
  t.push_back(kBackTransform * 2.0 * cube(n));
  return t;
}

double full_spectrum_seconds(std::size_t n, std::size_t kd, ModeSolver solver, bool vectors, DenseMethod method) {
  const std::vector<double> t = full_spectrum_stage_seconds(n, kd, solver, vectors, method);
  return std::accumulate(t.begin(), t.end(), 0.0);
}

FullSpectrumPlan plan_full_spectrum(std::size_t n, std::size_t kd, bool vectors, double limit) {
  FullSpectrumPlan p;
  auto fits = [&](double bytes) { return !(limit > 0.0) || bytes <= limit; };
  if (vectors) {
    // Dense always (dsbevd is 2-3 x slower at every size measured); divide and
    // conquer when its n^2 workspace fits, else MRRR.
    p.solver = ModeSolver::dense;
    p.method = DenseMethod::divide_conquer;
    if (!fits(double(full_spectrum_bytes(n, kd, p.solver, true, p.method)))) p.method = DenseMethod::mrrr;
  } else {
    const double banded = full_spectrum_seconds(n, kd, ModeSolver::banded, false, DenseMethod::automatic);
    const double dense = full_spectrum_seconds(n, kd, ModeSolver::dense, false, DenseMethod::automatic);
    const bool dense_fits = fits(double(full_spectrum_bytes(n, kd, ModeSolver::dense, false)));
    p.solver = banded <= dense || !dense_fits ? ModeSolver::banded : ModeSolver::dense;
    p.method = DenseMethod::divide_conquer;
  }
  p.bytes = double(full_spectrum_bytes(n, kd, p.solver, vectors, p.method));
  p.cpu_seconds = full_spectrum_seconds(n, kd, p.solver, vectors, p.method);
  p.fits = fits(p.bytes);
  return p;
}

}  // namespace grainwave
