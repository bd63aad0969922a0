// The participation ratio per bin by SLEPc's spectrum slicing on the
// distributed K and M (modes/slicing.hpp has the serial one and the
// definitions): the modes below every bin edge by the inertia of a MUMPS
// LDL^T factor of K - sigma M (Sylvester), every mode of the sliced bins by
// Krylov-Schur with EPSSetInterval (EPS_ALL, shift-invert, MUMPS Cholesky
// with its inertia, zero detection), each vector M-normalised and gathered
// on rank 0 for its participation ratio, its residual computed on the ranks;
// a sampled bin (modes_per_bin) by the distributed window at its midpoint,
// its nearest modes checked by the inertia as in the serial slicing.
// The options prefix "slice_" (PETSC_OPTIONS "-slice_eps_view",
// "-slice_eps_krylovschur_partitions 2") keeps the window's "-eps_" apart.
#include <mpi.h>
#include <slepceps.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "grainwave/modes/slicing.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/mpi/session.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/util/timer.hpp"
#include "system.hpp"

namespace grainwave::mpi::detail {

namespace {

double omega2_of(double f_hz) {
  const double w = 2.0 * std::numbers::pi * f_hz;
  return w * w;
}

/// MUMPS's settings for an inertia: no ScaLAPACK on the root node (ICNTL(13),
/// whose root factor gives no inertia), null pivots detected (ICNTL(24),
/// CNTL(3) = 1e-12 of the matrix's norm), as SLEPc's slicing needs them.
void mumps_for_inertia(PC pc) {
  mumps_cholesky(pc);
  check(PCFactorSetUpMatSolverType(pc), "PCFactorSetUpMatSolverType");
  Mat F;
  check(PCFactorGetMatrix(pc, &F), "PCFactorGetMatrix");
  check(MatMumpsSetIcntl(F, 13, 1), "MatMumpsSetIcntl(13)");
  check(MatMumpsSetIcntl(F, 24, 1), "MatMumpsSetIcntl(24)");
  check(MatMumpsSetCntl(F, 3, 1e-12), "MatMumpsSetCntl(3)");
}

/// The number of modes with w^2 < sigma: the negative pivots of the MUMPS
/// LDL^T factor of K - sigma M; -1 when a pivot is null (sigma is
/// numerically an eigenvalue).  The same on every rank (the inertia is global).
long modes_below(const System& s, double sigma) {
  Mat A;
  check(MatDuplicate(s.K, MAT_COPY_VALUES, &A), "MatDuplicate");
  check(MatAXPY(A, -sigma, s.M, SUBSET_NONZERO_PATTERN), "MatAXPY");  // K stores its diagonal
  check(MatSetOption(A, MAT_SYMMETRIC, PETSC_TRUE), "MatSetOption");
  PC pc;
  check(PCCreate(PETSC_COMM_WORLD, &pc), "PCCreate");
  check(PCSetOperators(pc, A, A), "PCSetOperators");
  mumps_for_inertia(pc);
  check(PCSetUp(pc), "PCSetUp");
  Mat F;
  check(PCFactorGetMatrix(pc, &F), "PCFactorGetMatrix");
  PetscInt neg = 0, zero = 0, pos = 0;
  check(MatGetInertia(F, &neg, &zero, &pos), "MatGetInertia");
  PCDestroy(&pc);
  MatDestroy(&A);
  return zero > 0 ? -1 : long(neg);
}

/// The eigensolver of one interval [lo, hi] of w^2: every pair, nev per shift.
void configure(EPS eps, const System& s, const SliceOptions& o, double lo, double hi, int nev) {
  check(EPSSetOptionsPrefix(eps, "slice_"), "EPSSetOptionsPrefix");
  krylov_schur_shift_invert(eps, s);
  check(EPSSetInterval(eps, lo, hi), "EPSSetInterval");
  check(EPSSetWhichEigenpairs(eps, EPS_ALL), "EPSSetWhichEigenpairs");
  check(EPSSetTolerances(eps, o.window.tolerance, o.window.max_iterations), "EPSSetTolerances");
  check(EPSKrylovSchurSetDimensions(eps, nev, PETSC_DEFAULT, PETSC_DEFAULT), "EPSKrylovSchurSetDimensions");
  check(EPSKrylovSchurSetDetectZeros(eps, PETSC_TRUE), "EPSKrylovSchurSetDetectZeros");
  KSP ksp;
  check(EPSKrylovSchurGetKSP(eps, &ksp), "EPSKrylovSchurGetKSP");
  check(KSPSetType(ksp, KSPPREONLY), "KSPSetType");
  PC pc;
  check(KSPGetPC(ksp, &pc), "KSPGetPC");
  mumps_for_inertia(pc);
  check(EPSSetFromOptions(eps), "EPSSetFromOptions");
}

/// What one interval gives: the w^2 of its modes in [lo, hi), ascending, and
/// (rank 0) their PR; the largest residual; the shifts SLEPc factored.
struct Interval {
  std::vector<double> omega2, pr;
  double max_residual = 0.0;
  long shifts = 0, solves = 0;
};

Interval solve_interval(const System& s, const SliceOptions& o, double lo, double hi, int nev) {
  EPS eps;
  check(EPSCreate(PETSC_COMM_WORLD, &eps), "EPSCreate");
  configure(eps, s, o, lo, hi, nev);
  check(EPSSolve(eps), "EPSSolve");
  PetscInt nconv = 0, ns = 0;
  check(EPSGetConverged(eps, &nconv), "EPSGetConverged");
  PetscReal* shifts = nullptr;
  PetscInt* inertias = nullptr;
  check(EPSKrylovSchurGetInertias(eps, &ns, &shifts, &inertias), "EPSKrylovSchurGetInertias");
  PetscFree(shifts);
  PetscFree(inertias);
  // The solves of every partition (-slice_eps_krylovschur_partitions p: p
  // sub-communicators, each its own KSP), counted once per sub-communicator.
  KSP ksp;
  PetscInt its = 0;
  check(EPSKrylovSchurGetKSP(eps, &ksp), "EPSKrylovSchurGetKSP");
  check(KSPGetTotalIterations(ksp, &its), "KSPGetTotalIterations");
  int subrank = 0;
  MPI_Comm_rank(PetscObjectComm(PetscObject(ksp)), &subrank);
  long mine = subrank == 0 ? long(its) : 0, solves = 0;
  MPI_Allreduce(&mine, &solves, 1, MPI_LONG, MPI_SUM, PETSC_COMM_WORLD);
  Interval out;
  out.shifts = long(ns);
  out.solves = solves;
  std::vector<double> lambda(static_cast<std::size_t>(nconv));
  for (PetscInt i = 0; i < nconv; ++i) check(EPSGetEigenvalue(eps, i, &lambda[std::size_t(i)], nullptr), "EPSGetEigenvalue");
  std::vector<int> keep;  // [lo, hi), ascending
  for (int i = 0; i < int(nconv); ++i)
    if (lambda[std::size_t(i)] >= lo && lambda[std::size_t(i)] < hi) keep.push_back(i);
  std::stable_sort(keep.begin(), keep.end(), [&](int a, int b) { return lambda[std::size_t(a)] < lambda[std::size_t(b)]; });
  const long n = long(s.dofs.size()), block = 64;
  Vec x;
  check(MatCreateVecs(s.K, &x, nullptr), "MatCreateVecs");
  Eigen::MatrixXd v;
  for (std::size_t j0 = 0; j0 < keep.size(); j0 += block) {  // blocks of vectors on rank 0, reduced to their PR
    const long w = std::min<long>(block, long(keep.size() - j0));
    if (rank() == 0) v.resize(n, w);
    for (long c = 0; c < w; ++c) {
      const int i = keep[j0 + std::size_t(c)];
      const double w2 = lambda[std::size_t(i)];
      check(EPSGetEigenvector(eps, i, x, nullptr), "EPSGetEigenvector");
      out.max_residual = std::max(out.max_residual, residual(s, x, w2));
      gather(s, x, v, c);
      out.omega2.push_back(w2);
    }
    if (rank() == 0) {
      const Eigen::VectorXd pr = participation_ratio(s.dofs, s.m, v);
      out.pr.insert(out.pr.end(), pr.data(), pr.data() + pr.size());
    }
  }
  VecDestroy(&x);
  EPSDestroy(&eps);
  return out;
}

/// The pieces of the band in ascending order: runs of consecutive bins
/// sliced fully [first, last) (one interval each: all bins one interval
/// with bin_stride 1 and no sampling), and sampled bins alone (a bin of more
/// than modes_per_bin > 0 modes).
struct Piece {
  int first, last;
  bool sampled;
};
std::vector<Piece> pieces_of(const std::vector<long>& count, const SliceOptions& o) {
  std::vector<Piece> out;
  for (int b = 0; b < int(count.size()); ++b) {
    if (b % o.bin_stride != 0) continue;
    const bool sampled = o.modes_per_bin > 0 && count[std::size_t(b)] > o.modes_per_bin;
    if (!sampled && !out.empty() && !out.back().sampled && out.back().last == b) out.back().last = b + 1;
    else out.push_back({b, b + 1, sampled});
  }
  return out;
}

/// A sampled bin [lo, hi) of w^2: the `want` modes nearest its midpoint
/// sigma_b, by one window of want + max(4, want / 8) modes at sigma_b (run_window,
/// as the serial slicing's first window), checked by the inertia of
/// [sigma_b - r, sigma_b + r] (r their largest distance, widened by 1e-12
/// relative): it must count `want`.  A failure is written to `failure`.
Interval sample_bin(System& s, const SliceOptions& o, double lo, double hi, long want, std::ostringstream& failure) {
  const long n = long(s.dofs.size()), margin = std::max<long>(4, want / 8);
  ModeRequest rq = o.window;
  rq.nev = int(std::min<long>(want + margin, n - 2));
  const double mid = 0.5 * (lo + hi);
  const Modes md = run_window(s, rq, mid, true);
  Interval out;
  out.shifts = 1;
  if (!md.ok()) {
    failure << md.message;
    return out;
  }
  std::vector<long> inside;
  for (long j = 0; j < md.omega2.size(); ++j)
    if (md.omega2[j] >= lo && md.omega2[j] < hi) inside.push_back(j);
  std::stable_sort(inside.begin(), inside.end(),
                   [&](long x, long y) { return std::abs(md.omega2[x] - mid) < std::abs(md.omega2[y] - mid); });
  if (long(inside.size()) < want) {
    failure << "the window of " << rq.nev << " modes nearest the midpoint of a sampled bin found " << inside.size()
            << " inside it, " << want << " wanted (this route does not retry: change participation_modes_per_bin "
            << "(0: every mode of the bins) or participation_bins)";
    return out;
  }
  inside.resize(std::size_t(want));
  std::sort(inside.begin(), inside.end());
  double r = 0.0;
  for (long j : inside) r = std::max(r, std::abs(md.omega2[j] - mid));
  r += 1e-12 * std::abs(mid) + 1e-300;
  const long above = modes_below(s, mid + r), below = modes_below(s, mid - r);
  if (above < 0 || below < 0 || above - below != want) {
    failure << "the " << want << " modes found nearest the midpoint of a sampled bin are not the nearest: the inertia "
            << "counts " << above - below << " as close (this route does not retry: change participation_modes_per_bin "
            << "(0: every mode of the bins) or participation_bins)";
    return out;
  }
  Eigen::MatrixXd v;
  if (rank() == 0) v.resize(n, want);
  for (long q = 0; q < want; ++q) {
    const long j = inside[std::size_t(q)];
    out.omega2.push_back(md.omega2[j]);
    out.max_residual = std::max(out.max_residual, md.residual[j]);
    if (rank() == 0) v.col(q) = md.vectors.col(j);
  }
  if (rank() == 0) {
    const Eigen::VectorXd pr = participation_ratio(s.dofs, s.m, v);
    out.pr.assign(pr.data(), pr.data() + pr.size());
  }
  return out;
}

}  // namespace

/// |K x - w^2 M x| / |K x| (as modes/eigensolver.hpp mode_residuals; |K x| = 0
/// does not occur for w^2 in a band above 0 Hz with x != 0).
double residual(const System& s, Vec x, double omega2) {
  Vec kx, mx;
  check(VecDuplicate(x, &kx), "VecDuplicate");
  check(VecDuplicate(x, &mx), "VecDuplicate");
  check(MatMult(s.K, x, kx), "MatMult(K)");
  check(MatMult(s.M, x, mx), "MatMult(M)");
  PetscReal kn = 0.0, rn = 0.0;
  check(VecNorm(kx, NORM_2, &kn), "VecNorm");
  check(VecAXPY(kx, -omega2, mx), "VecAXPY");
  check(VecNorm(kx, NORM_2, &rn), "VecNorm");
  VecDestroy(&kx);
  VecDestroy(&mx);
  return kn > 0.0 ? rn / kn : rn;
}

ParticipationBins run_slicing(System& s, const SliceOptions& o) {
  const Stopwatch clock;
  const long n = long(s.dofs.size());
  const int nb = o.bins;
  ParticipationBins out;
  out.histogram_bins = o.histogram_bins;
  out.estimator = slice_estimator(o);
  out.modes_per_slice = int(std::min<long>(o.modes_per_slice, std::max<long>(1, n / 4)));
  ProgressThrottle progress(rank() == 0 ? o.progress : std::function<void(double)>());
  // A failure is the same on every rank (inertias and eigenvalues are
  // global): the ranks return, rank 0 throws after the last collective call.
  std::ostringstream failure;
  std::vector<double> edge(std::size_t(nb) + 1);
  std::vector<long> nu(std::size_t(nb) + 1);
  for (int e = 0; e <= nb; ++e) {  // the serial edges, to the bit
    const double f = o.f_lo_hz + (o.f_hi_hz - o.f_lo_hz) * double(e) / double(nb);
    out.edges_hz.push_back(e == nb ? o.f_hi_hz : f);
    edge[std::size_t(e)] = omega2_of(out.edges_hz[std::size_t(e)]);
    nu[std::size_t(e)] = modes_below(s, edge[std::size_t(e)]);
    if (nu[std::size_t(e)] < 0) {
      failure << "the bin edge " << out.edges_hz[std::size_t(e)] << " Hz is numerically an eigenvalue (null pivots "
              << "of K - sigma M): move participation_f_min_khz or participation_f_max_khz, or change "
              << "participation_bins";
      break;
    }
  }
  out.inertia_counts = nb + 1;
  std::vector<double> omega2, pr;
  std::vector<Piece> pieces;
  long total = 0, done = 0;
  if (failure.tellp() == 0) {
    for (int b = 0; b < nb; ++b) out.count.push_back(nu[std::size_t(b) + 1] - nu[std::size_t(b)]);
    out.band_modes = nu[std::size_t(nb)] - nu[0];
    pieces = pieces_of(out.count, o);
    for (const Piece& p : pieces)
      total += p.sampled ? o.modes_per_bin : nu[std::size_t(p.last)] - nu[std::size_t(p.first)];
  }
  for (std::size_t k = 0; k < pieces.size() && failure.tellp() == 0; ++k) {
    const Piece& p = pieces[k];
    const long count = nu[std::size_t(p.last)] - nu[std::size_t(p.first)], want = p.sampled ? o.modes_per_bin : count;
    if (want == 0) continue;
    const double lo = edge[std::size_t(p.first)], hi = edge[std::size_t(p.last)];
    const Interval r = p.sampled ? sample_bin(s, o, lo, hi, want, failure) : solve_interval(s, o, lo, hi, out.modes_per_slice);
    if (!p.sampled && long(r.omega2.size()) != want)
      failure << "the inertia counts " << want << " modes in [" << out.edges_hz[std::size_t(p.first)] << ", "
              << out.edges_hz[std::size_t(p.last)] << ") Hz, SLEPc's slicing found " << r.omega2.size()
              << "; tighten SLEPc's tolerance (PETSC_OPTIONS=\"-slice_eps_tol 1e-13\") or change "
              << "participation_modes_per_slice";
    if (failure.tellp() != 0) break;
    omega2.insert(omega2.end(), r.omega2.begin(), r.omega2.end());
    pr.insert(pr.end(), r.pr.begin(), r.pr.end());
    out.max_residual = std::max(out.max_residual, r.max_residual);
    out.slices += r.shifts;
    out.inertia_counts += r.shifts + (p.sampled ? 2 : 0);
    out.solves += r.solves;
    done += want;
    progress(double(done) / double(std::max<long>(1, total)));
  }
  if (rank() > 0) return out;
  if (failure.tellp() == 0) participation_statistics(out, omega2, pr);
  // Each sliced bin holds the modes its edges' inertia counts (a mode put
  // across an edge by round-off would show here).
  for (int b = 0; b < nb && failure.tellp() == 0; ++b)
    if (b % o.bin_stride == 0 &&
        out.found[std::size_t(b)] != std::min<long>(out.count[std::size_t(b)], o.modes_per_bin > 0 ? o.modes_per_bin : out.count[std::size_t(b)]))
      failure << "bin [" << out.edges_hz[std::size_t(b)] << ", " << out.edges_hz[std::size_t(b) + 1]
              << ") Hz: the inertia counts " << out.count[std::size_t(b)] << " modes, the slicing found "
              << out.found[std::size_t(b)];
  if (failure.tellp() != 0) throw std::runtime_error("participation by SLEPc spectrum slicing: " + failure.str());
  progress.done();
  out.seconds = clock.seconds();
  return out;
}

}  // namespace grainwave::mpi::detail
