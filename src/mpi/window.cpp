// The window of modes on the distributed K and M: SLEPc Krylov-Schur on
// K x = w^2 M x (generalised Hermitian), shift-invert at the serial
// solvers' sigma with a MUMPS factorisation (KSPPREONLY + PCCHOLESKY), the
// nev eigenvalues nearest sigma, M-normalised vectors gathered on rank 0.
// PETSC_OPTIONS (e.g. "-eps_view -st_pc_type lu") can change the setup.
#include <slepceps.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "grainwave/mpi/session.hpp"
#include "system.hpp"

namespace grainwave::mpi::detail {

namespace {

void configure(EPS eps, const System& s, const ModeRequest& r, double sigma) {
  krylov_schur_shift_invert(eps, s);
  check(EPSSetDimensions(eps, r.nev, r.ncv > 0 ? r.ncv : PETSC_DEFAULT, PETSC_DEFAULT), "EPSSetDimensions");
  check(EPSSetTarget(eps, sigma), "EPSSetTarget");
  check(EPSSetWhichEigenpairs(eps, EPS_TARGET_MAGNITUDE), "EPSSetWhichEigenpairs");
  check(EPSSetTolerances(eps, r.tolerance, r.max_iterations), "EPSSetTolerances");
  ST st;
  check(EPSGetST(eps, &st), "EPSGetST");
  KSP ksp;
  check(STGetKSP(st, &ksp), "STGetKSP");
  check(KSPSetType(ksp, KSPPREONLY), "KSPSetType");
  PC pc;
  check(KSPGetPC(ksp, &pc), "KSPGetPC");
  mumps_cholesky(pc);
  check(EPSSetFromOptions(eps), "EPSSetFromOptions");
}

/// The window's progress on rank 0 (the callback is empty elsewhere),
/// never decreasing: up to 0.9 for the solves of the first Krylov basis
/// (ncv of them, after the factorisation; counted by the KSP's post-solve
/// hook, which runs for KSPPREONLY too), then the share of the nev modes
/// converged at each Krylov-Schur restart (SLEPc's monitor).
struct WindowMonitor {
  const std::function<void(double)>* progress;
  int nev = 1, ncv = 1;
  long solves = 0;
  double shown = 0.0;
  void report(double x) {
    if (!*progress || !(x > shown)) return;
    shown = x;
    (*progress)(std::min(0.99, x));
  }
};

PetscErrorCode monitor_restart(EPS, PetscInt, PetscInt nconv, PetscScalar*, PetscScalar*, PetscReal*, PetscInt,
                               void* context) {
  auto* m = static_cast<WindowMonitor*>(context);
  m->report(double(nconv) / double(std::max(1, m->nev)));
  return 0;
}

PetscErrorCode count_solve(KSP, Vec, Vec, void* context) {
  auto* m = static_cast<WindowMonitor*>(context);
  ++m->solves;
  m->report(0.9 * std::min(1.0, double(m->solves) / double(std::max(1, m->ncv))));
  return 0;
}

/// Installs m on eps after its setup (which fixes ncv); m must outlive EPSSolve.
void monitor(EPS eps, WindowMonitor& m) {
  check(EPSSetUp(eps), "EPSSetUp");
  PetscInt nev = 0, ncv = 0, mpd = 0;
  check(EPSGetDimensions(eps, &nev, &ncv, &mpd), "EPSGetDimensions");
  m.nev = int(nev);
  m.ncv = int(ncv);
  check(EPSMonitorSet(eps, monitor_restart, &m, nullptr), "EPSMonitorSet");
  ST st;
  check(EPSGetST(eps, &st), "EPSGetST");
  KSP ksp;
  check(STGetKSP(st, &ksp), "STGetKSP");
  check(KSPSetPostSolve(ksp, count_solve, &m), "KSPSetPostSolve");
}

}  // namespace

/// Column j of `out` on rank 0 from the distributed x (x^T M x = 1 first).
void gather(const System& s, Vec x, Eigen::MatrixXd& out, long j) {
  Vec mx;
  check(VecDuplicate(x, &mx), "VecDuplicate");
  check(MatMult(s.M, x, mx), "MatMult(M)");
  PetscScalar xmx;
  check(VecDot(x, mx, &xmx), "VecDot");
  check(VecScale(x, 1.0 / std::sqrt(xmx)), "VecScale");
  VecDestroy(&mx);
  VecScatter sc;
  Vec all;
  check(VecScatterCreateToZero(x, &sc, &all), "VecScatterCreateToZero");
  check(VecScatterBegin(sc, x, all, INSERT_VALUES, SCATTER_FORWARD), "VecScatterBegin");
  check(VecScatterEnd(sc, x, all, INSERT_VALUES, SCATTER_FORWARD), "VecScatterEnd");
  if (rank() == 0) {
    const PetscScalar* a;
    check(VecGetArrayRead(all, &a), "VecGetArrayRead");
    for (long i = 0; i < out.rows(); ++i) out(i, j) = a[i];
    VecRestoreArrayRead(all, &a);
  }
  VecScatterDestroy(&sc);
  VecDestroy(&all);
}

Modes run_window(System& s, const ModeRequest& r, double sigma, bool residuals) {
  const auto t0 = std::chrono::steady_clock::now();
  const long n = long(s.dofs.size());
  if (r.nev < 1 || r.nev >= n) throw std::invalid_argument("window: nev must be in [1, ndof)");
  EPS eps;
  check(EPSCreate(PETSC_COMM_WORLD, &eps), "EPSCreate");
  configure(eps, s, r, sigma);
  WindowMonitor progress{&r.progress};
  monitor(eps, progress);
  check(EPSSolve(eps), "EPSSolve");
  PetscInt nconv = 0, its = 0;
  check(EPSGetConverged(eps, &nconv), "EPSGetConverged");
  check(EPSGetIterationNumber(eps, &its), "EPSGetIterationNumber");
  Modes out;
  out.solver = "slepc";
  out.sigma = sigma;
  out.iterations = int(its);
  if (nconv < r.nev) {
    std::ostringstream m;
    m << "slepc Krylov-Schur converged " << nconv << " of " << r.nev << " modes near sigma = " << sigma
      << " rad^2/s^2 in " << its << " restarts; raise max_iterations or ncv, or loosen the tolerance";
    out.status = ModeStatus::not_converged;
    out.message = m.str();
    EPSDestroy(&eps);
    return out;
  }
  // The nev nearest sigma (SLEPc's order), then ascending.
  std::vector<double> lambda(static_cast<std::size_t>(r.nev));
  for (int i = 0; i < r.nev; ++i) check(EPSGetEigenvalue(eps, i, &lambda[std::size_t(i)], nullptr), "EPSGetEigenvalue");
  std::vector<int> order(static_cast<std::size_t>(r.nev));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return lambda[std::size_t(a)] < lambda[std::size_t(b)]; });
  out.omega2.resize(r.nev);
  out.frequency.resize(r.nev);
  if (rank() == 0) out.vectors.resize(n, r.nev);
  if (residuals) out.residual.resize(r.nev);
  Vec x;
  check(MatCreateVecs(s.K, &x, nullptr), "MatCreateVecs");
  for (int k = 0; k < r.nev; ++k) {
    const int i = order[std::size_t(k)];
    const double w2 = lambda[std::size_t(i)];
    out.omega2[k] = w2;
    out.frequency[k] = std::copysign(std::sqrt(std::abs(w2)), w2) / (2.0 * std::numbers::pi);
    check(EPSGetEigenvector(eps, i, x, nullptr), "EPSGetEigenvector");
    gather(s, x, out.vectors, k);
    if (residuals) out.residual[k] = residual(s, x, w2);
  }
  VecDestroy(&x);
  EPSDestroy(&eps);
  out.operations = 0;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace grainwave::mpi::detail
