// Benchmark of the modes route (one core).  Usage:
//   bench_modes [window] [full] [kpm]     (no argument: all three)
// window: 100 modes near 20 kHz, plain Spectra shift-invert (CHOLMOD LDL^T,
//         AMD ordering, one solve per vector) vs the block solver (block
//         Lanczos, dense block-tridiagonal factor by layer, blocked solves)
//         on 4x4x200 3-DOF, 8x8x200 3-DOF, 8x8x200 6-DOF (k_t = 0.2 k).
// full:   all eigenvalues of 4x4x200 3-DOF, banded dsbev vs dense dsyevd.
// kpm:    DOS and spectral function by the kernel polynomial method vs the
//         full diagonalisation with vectors, 4x4x200 3-DOF.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <algorithm>
#include <string>

#include "grainwave/dynmat.hpp"
#include "grainwave/modes.hpp"

#include "grainwave/structure.hpp"
#include "grainwave/threads.hpp"

using namespace grainwave;

namespace {

struct System {
  Packing p;
  ContactLaw law;
  DofMap dofs;
  SparseMatrix K;
  Eigen::VectorXd m;
};

System make_system(int nxy, bool tangential) {
  System s;
  FccSpec spec;
  spec.nx = spec.ny = nxy;
  spec.nz = 200;
  s.p = make_fcc(spec);
  s.law.tangential = tangential;
  ContactList cl(0.05e-3);
  cl.build(s.p);
  const Structure st = analyse_structure(s.p, s.law, cl);
  s.dofs = make_dof_map(s.p, tangential, st.rattler);
  s.K = assemble_stiffness(s.p, s.law, cl, s.dofs);
  s.m = mass_diagonal(s.p, s.dofs);
  return s;
}

double max_rel_diff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return 1e300;
  double d = 0;
  for (long i = 0; i < a.size(); ++i) d = std::max(d, std::abs(a[i] - b[i]) / std::abs(b[i]));
  return d;
}

void window() {
  std::printf("\n## window: 100 modes nearest 20 kHz, one core\n\n");
  std::printf("| system | DOF | solver | factor s | total s | solves | max residual | speed-up | max |df|/f vs plain |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  const struct { int nxy; bool tan; const char* name; } cases[] = {
      {4, false, "4x4x200 3-DOF"}, {8, false, "8x8x200 3-DOF"}, {8, true, "8x8x200 6-DOF, k_t = 0.2 k"}};
  for (const auto& c : cases) {
    System s = make_system(c.nxy, c.tan);
    ModeRequest rq;
    rq.nev = 100;
    rq.target_hz = 20e3;
    rq.solver = ModeSolver::spectra;
    rq.ordering = Ordering::amd;
    const bool skip_plain = std::getenv("GRAINWAVE_BENCH_SKIP_PLAIN") != nullptr;
    Modes plain;
    if (!skip_plain) plain = solve_modes(s.K, s.m, rq);
    std::printf("| %s | %zu | plain: Spectra + CHOLMOD LDL^T (AMD), ncv %d | %.2f | %.2f | %ld | %.1e | 1.0 | - |\n", c.name,
                s.dofs.size(), 2 * rq.nev + 1, plain.factor_seconds, plain.seconds, plain.operations,
                plain.max_residual());
    std::fflush(stdout);
    rq.solver = ModeSolver::block;
    rq.dof_block = dof_layers(s.p, s.dofs);
    if (const char* b = std::getenv("GRAINWAVE_BENCH_BLOCK")) rq.block_size = std::atoi(b);
    const Modes fast = solve_modes(s.K, s.m, rq);
    std::printf("| %s | %zu | fast: %s, block %d | %.2f | %.2f | %ld | %.1e | %.1f | %.1e |\n", c.name,
                s.dofs.size(), fast.solver.c_str(), std::clamp(rq.nev / 8, 4, 24), fast.factor_seconds, fast.seconds,
                fast.operations, fast.max_residual(), plain.seconds / fast.seconds,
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
  return 0;
}
