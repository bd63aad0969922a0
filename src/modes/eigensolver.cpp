// solve_modes (modes/eigensolver.hpp): the request's checks, the two
// full-spectrum solvers (LAPACK dsyevd on the dense A, dsbev/dsbevd on its
// banded storage), the dispatch to the window solvers (shift_invert.cpp,
// block_lanczos.cpp) and the common finish (ascending order, frequencies,
// residuals).  docs/theory.md section 7.
#include "grainwave/modes/eigensolver.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "grainwave/util/timer.hpp"
#include "dense_spectrum.hpp"
#include "lapack.hpp"
#include "solvers.hpp"

namespace grainwave {

namespace modes_internal {

std::string window_name(const ModeRequest& r) {
  std::ostringstream s;
  if (r.lowest)
    s << "the " << r.nev << " lowest modes";
  else
    s << r.nev << " modes nearest " << r.target_hz << " Hz";
  return s.str();
}

std::string not_converged(const ModeRequest& r, const char* solver, int found, double sigma) {
  std::ostringstream s;
  s << solver << " shift-invert did not converge for " << window_name(r) << " (sigma = " << sigma
    << " rad^2/s^2): " << found << " of " << r.nev << " modes converged; raise ncv (now "
    << (r.ncv ? std::to_string(r.ncv) : std::string("auto")) << "), max_iterations (now " << r.max_iterations
    << ") or the tolerance (now " << r.tolerance << ")";
  return s.str();
}

}  // namespace modes_internal

namespace {

void validate(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r) {
  const long n = K.rows();
  if (K.rows() != K.cols()) throw std::invalid_argument("solve_modes: K must be square");
  if (m.size() != n)
    throw std::invalid_argument("solve_modes: the mass diagonal has " + std::to_string(m.size()) +
                                " entries, K has " + std::to_string(n) + " rows; they must agree");
  if (n < 2) throw std::invalid_argument("solve_modes: need at least 2 DOFs");
  if (!(m.minCoeff() > 0.0)) throw std::invalid_argument("solve_modes: every mass entry must be > 0");
  if (r.solver == ModeSolver::dense || r.solver == ModeSolver::banded) return;
  if (r.nev < 1 || r.nev >= n)
    throw std::invalid_argument("solve_modes: nev = " + std::to_string(r.nev) + " must satisfy 1 <= nev < ndof = " +
                                std::to_string(n));
  if (!r.lowest && !(r.target_hz >= 0.0) )
    throw std::invalid_argument("solve_modes: target_hz must be >= 0 (got " + std::to_string(r.target_hz) + ")");
  if (!(r.tolerance > 0.0 && r.tolerance < 1.0))
    throw std::invalid_argument("solve_modes: tolerance must be in (0, 1)");
  if (r.max_iterations < 1) throw std::invalid_argument("solve_modes: max_iterations must be >= 1");
  if (r.block_size < 0) throw std::invalid_argument("solve_modes: block_size must be >= 0 (0 = automatic)");
  if (r.ncv != 0 && (r.solver == ModeSolver::spectra || r.solver == ModeSolver::arpack) &&
      (r.ncv <= r.nev + 1 || r.ncv > n))
    throw std::invalid_argument("solve_modes: ncv = " + std::to_string(r.ncv) + " must satisfy nev + 1 < ncv <= ndof (nev = " +
                                std::to_string(r.nev) + ", ndof = " + std::to_string(n) + ")");
  if (r.ncv != 0 && r.solver == ModeSolver::block && (r.ncv < r.nev + 1 || r.ncv > n))
    throw std::invalid_argument("solve_modes: block ncv = " + std::to_string(r.ncv) +
                                " must satisfy nev < ncv <= ndof (nev = " + std::to_string(r.nev) + ")");
}

void finish(Modes& out, const SparseMatrix& K, const Eigen::VectorXd& m) {
  // ascending order
  const long k = out.omega2.size();
  std::vector<long> idx(k);
  for (long i = 0; i < k; ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](long a, long b) { return out.omega2[a] < out.omega2[b]; });
  Eigen::VectorXd w2(k);
  for (long i = 0; i < k; ++i) w2[i] = out.omega2[idx[i]];
  if (out.vectors.cols() == k && k > 0) {
    bool sorted = true;
    for (long i = 0; i < k; ++i) sorted = sorted && idx[i] == i;
    if (!sorted) {
      Eigen::MatrixXd v(out.vectors.rows(), k);
      for (long i = 0; i < k; ++i) v.col(i) = out.vectors.col(idx[i]);
      out.vectors.swap(v);
    }
  }
  out.omega2 = w2;
  out.frequency.resize(k);
  for (long i = 0; i < k; ++i)
    out.frequency[i] = std::copysign(std::sqrt(std::abs(w2[i])), w2[i]) / (2.0 * std::numbers::pi);
  if (out.vectors.cols() == k && k > 0) out.residual = mode_residuals(K, m, out.omega2, out.vectors);
}

// ---------------------------------------------------------------- full spectrum

double request_limit(const ModeRequest& r);

void check_memory(std::size_t need, long n, const ModeRequest& r, const char* what) {
  if (!r.check_memory) return;
  const std::size_t avail = std::size_t(request_limit(r));
  if (avail == 0 || need <= avail * 0.9) return;
  std::ostringstream s;
  s.precision(3);
  s << what << " full spectrum of " << n << " DOFs" << (r.vectors ? " with vectors" : "") << " needs about "
    << double(need) / 1e9 << " GB but only " << double(avail) / 1e9 << " GB are available ("
    << (r.memory_limit_bytes ? "memory_limit_bytes" : "MemAvailable")
    << "); use spectrum = \"kpm\" (DOS and spectral functions without eigenvectors), a window of modes (nev modes"
       " around target_hz), or participation ratios per frequency bin from windows (slices)"
    << (r.vectors ? ", or the eigenvalues only (vectors = false) with the banded solver" : "");
  throw std::runtime_error(s.str());
}

/// The memory limit of a request [bytes] (0: unknown).
double request_limit(const ModeRequest& r) {
  return double(r.memory_limit_bytes ? r.memory_limit_bytes : available_memory_bytes());
}

/// The request's stage callback and the overall fraction (stages weighted by the cost model).
modes_internal::StageReport stage_reporter(const ModeRequest& r, ProgressThrottle& progress,
                                           const std::vector<double>& stage_seconds) {
  std::vector<double> start(stage_seconds.size() + 1, 0.0);
  for (std::size_t i = 0; i < stage_seconds.size(); ++i) start[i + 1] = start[i] + stage_seconds[i];
  return [&r, &progress, start](int stage, int stages, const char* name, double f) {
    if (r.stage_progress) r.stage_progress(stage, stages, name, f);
    const double total = start.back();
    if (total > 0 && stage + 1 < int(start.size())) progress((start[stage] + f * (start[stage + 1] - start[stage])) / total);
  };
}

Modes solve_dense(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, ProgressThrottle& progress) {
  const std::size_t n = std::size_t(K.rows());
  DenseMethod method = r.dense_method;
  if (method == DenseMethod::automatic)
    method = plan_full_spectrum(n, n, r.vectors, r.check_memory ? 0.9 * request_limit(r) : 0.0).method;
  check_memory(full_spectrum_bytes(n, 0, ModeSolver::dense, r.vectors, method), long(n), r, "the dense");
  return modes_internal::solve_dense_staged(
      K, m, r, method, stage_reporter(r, progress, full_spectrum_stage_seconds(n, 0, ModeSolver::dense, r.vectors, method)));
}

Modes solve_banded(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r) {
  const int n = int(K.rows());
  const int kd = std::max(1, half_bandwidth(K));
  check_memory(full_spectrum_bytes(n, kd, ModeSolver::banded, r.vectors), n, r, "the banded");
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  const int ldab = kd + 1;
  std::vector<double> ab(std::size_t(ldab) * n, 0.0);
  for (int c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it)
      if (it.row() >= c) ab[std::size_t(c) * ldab + (it.row() - c)] = it.value() * s[it.row()] * s[c];
  if (r.stage_progress) r.stage_progress(0, 1, "banded solve", 0.0);
  Modes out;
  out.solver = "banded";
  Eigen::VectorXd w(n);
  const char uplo = 'L';
  int info = 0;
  if (!r.vectors) {
    const char jobz = 'N';
    std::vector<double> work(std::size_t(std::max(1, 3 * n - 2)));
    int ldz = 1;
    double z = 0;
    dsbev_(&jobz, &uplo, &n, &kd, ab.data(), &ldab, w.data(), &z, &ldz, work.data(), &info, 1, 1);
  } else {
    const char jobz = 'V';
    Eigen::MatrixXd Z(n, n);
    int lwork = -1, liwork = -1, iq = 0;
    double wq = 0;
    dsbevd_(&jobz, &uplo, &n, &kd, ab.data(), &ldab, w.data(), Z.data(), &n, &wq, &lwork, &iq, &liwork, &info, 1, 1);
    lwork = int(wq);
    liwork = iq;
    std::vector<double> work(std::size_t(std::max(lwork, 1)));
    std::vector<int> iwork(std::size_t(std::max(liwork, 1)));
    dsbevd_(&jobz, &uplo, &n, &kd, ab.data(), &ldab, w.data(), Z.data(), &n, work.data(), &lwork, iwork.data(),
            &liwork, &info, 1, 1);
    Z.array().colwise() *= s.array();  // phi = M^-1/2 y, in place
    out.vectors.swap(Z);
  }
  if (info != 0) throw std::runtime_error("banded eigensolver dsbev(d) failed, info = " + std::to_string(info));
  if (r.stage_progress) r.stage_progress(0, 1, "banded solve", 1.0);
  out.omega2 = w;
  return out;
}

}  // namespace

// ---------------------------------------------------------------- public helpers

std::string_view to_string(ModeSolver s) {
  switch (s) {
    case ModeSolver::dense: return "dense";
    case ModeSolver::banded: return "banded";
    case ModeSolver::spectra: return "spectra";
    case ModeSolver::arpack: return "arpack";
    case ModeSolver::block: return "block";
  }
  return "?";
}

ModeSolver mode_solver_from_string(std::string_view s) {
  for (ModeSolver x : {ModeSolver::dense, ModeSolver::banded, ModeSolver::spectra, ModeSolver::arpack, ModeSolver::block})
    if (s == to_string(x)) return x;
  throw std::invalid_argument("unknown mode solver '" + std::string(s) + "' (allowed: dense, banded, spectra, arpack, block)");
}

void Modes::throw_if_failed() const {
  if (status != ModeStatus::ok) throw std::runtime_error(message);
}

std::size_t available_memory_bytes() {
  std::ifstream f("/proc/meminfo");
  std::string key;
  std::size_t value = 0;
  std::string unit;
  while (f >> key >> value >> unit)
    if (key == "MemAvailable:") return value * 1024;
  return 0;
}

std::string_view to_string(DenseMethod m) {
  switch (m) {
    case DenseMethod::automatic: return "auto";
    case DenseMethod::divide_conquer: return "divide and conquer";
    case DenseMethod::mrrr: return "MRRR";
  }
  return "?";
}

std::size_t full_spectrum_bytes(std::size_t n, std::size_t kd, ModeSolver solver, bool vectors, DenseMethod method) {
  const std::size_t d = sizeof(double);
  if (solver == ModeSolver::banded)
    return vectors ? ((kd + 1) * n + 3 * n * n + 6 * n) * d  // AB, Z, work 1+5n+2n^2
                   : ((kd + 1) * n + 4 * n) * d;
  if (!vectors) return (n * n + 4 * n) * d;  // A, d, e, tau
  // A (reflectors), Z, and dstedc's workspace 1 + 4n + n^2; dstemr's 18n + 10n ints
  return method == DenseMethod::mrrr ? (2 * n * n + 24 * n) * d : (3 * n * n + 10 * n) * d;
}

int half_bandwidth(const SparseMatrix& K) {
  int kd = 0;
  for (int c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) kd = std::max(kd, std::abs(int(it.row()) - c));
  return kd;
}

std::vector<int> dof_layers(const Packing& p, const DofMap& dofs) {
  std::vector<int> l(dofs.size());
  for (std::size_t r = 0; r < dofs.size(); ++r) l[r] = p.layer[dofs.particle[r]];
  return l;
}

Modes solve_modes(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& request) {
  using namespace modes_internal;
  validate(K, m, request);
  const Stopwatch clock;
  Modes out;
  ProgressThrottle progress(request.progress);
  switch (request.solver) {
    case ModeSolver::dense: out = solve_dense(K, m, request, progress); break;
    case ModeSolver::banded: out = solve_banded(K, m, request); break;
    case ModeSolver::spectra: out = solve_spectra(K, m, request, progress); break;
    case ModeSolver::arpack: out = solve_arpack(K, m, request, progress); break;
    case ModeSolver::block: out = solve_block_krylov_schur(K, m, request, progress); break;
  }
  const double tfin = cpu_seconds();
  finish(out, K, m);
  if (std::getenv("GRAINWAVE_DEBUG_MODES")) std::fprintf(stderr, "finish (sort, residuals) %.2f s (CPU)\n", cpu_seconds() - tfin);
  progress.done();
  out.seconds = clock.seconds();
  return out;
}

}  // namespace grainwave
