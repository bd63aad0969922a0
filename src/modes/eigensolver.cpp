#include "grainwave/modes/eigensolver.hpp"

#include <arpack.h>
#include <cholmod.h>

#include <Eigen/Dense>
#include <Spectra/SymEigsShiftSolver.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include <time.h>

#include "grainwave/util/memory.hpp"

extern "C" {
void dsyevd_(const char* jobz, const char* uplo, const int* n, double* a, const int* lda, double* w, double* work,
             const int* lwork, int* iwork, const int* liwork, int* info, std::size_t, std::size_t);
void dsbev_(const char* jobz, const char* uplo, const int* n, const int* kd, double* ab, const int* ldab, double* w,
            double* z, const int* ldz, double* work, int* info, std::size_t, std::size_t);
void dsbevd_(const char* jobz, const char* uplo, const int* n, const int* kd, double* ab, const int* ldab,
             double* w, double* z, const int* ldz, double* work, const int* lwork, int* iwork, const int* liwork,
             int* info, std::size_t, std::size_t);
void dgetri_(const int* n, double* a, const int* lda, const int* ipiv, double* work, const int* lwork, int* info);
void dgetrf_(const int* m, const int* n, double* a, const int* lda, int* ipiv, int* info);
void dgetrs_(const char* trans, const int* n, const int* nrhs, const double* a, const int* lda, const int* ipiv,
             double* b, const int* ldb, int* info, std::size_t);
void dgemm_(const char* ta, const char* tb, const int* m, const int* n, const int* k, const double* alpha,
            const double* a, const int* lda, const double* b, const int* ldb, const double* beta, double* c,
            const int* ldc, std::size_t, std::size_t);
}

namespace grainwave {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
/// Process CPU seconds (user + system), for the debug split of the block
/// solver (steadier than wall time on a shared machine).
double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

std::string fmt_window(const ModeRequest& r) {
  std::ostringstream s;
  if (r.lowest)
    s << "the " << r.nev << " lowest modes";
  else
    s << r.nev << " modes nearest " << r.target_hz << " Hz";
  return s.str();
}

/// Throttled ModeRequest::progress: nondecreasing fractions, at most ~50
/// calls, 1.0 exactly once (by done()).
class Progress {
 public:
  explicit Progress(const std::function<void(double)>& f) : f_(f) {}
  void operator()(double x) {
    if (!f_ || done_) return;
    x = std::clamp(x, 0.0, 0.99);
    if (last_ >= 0.0 && x < last_ + 0.02) return;
    last_ = x;
    f_(x);
  }
  void done() {
    if (!f_ || done_) return;
    done_ = true;
    f_(1.0);
  }

 private:
  const std::function<void(double)>& f_;
  double last_ = -1.0;
  bool done_ = false;
};

/// C = alpha op(A) op(B) + beta C with column-major Eigen matrices (BLAS dgemm).
void gemm(char ta, char tb, int m, int n, int k, double alpha, const double* a, int lda, const double* b, int ldb,
          double beta, double* c, int ldc) {
  if (m == 0 || n == 0) return;
  dgemm_(&ta, &tb, &m, &n, &k, &alpha, a, &lda, b, &ldb, &beta, c, &ldc, 1, 1);
}

/// Scaled standard form A = M^-1/2 K M^-1/2 (sparse, both triangles).
SparseMatrix scaled(const SparseMatrix& K, const Eigen::VectorXd& s) {
  SparseMatrix A = K;
  for (int c = 0; c < A.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(A, c); it; ++it) it.valueRef() *= s[it.row()] * s[c];
  return A;
}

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

/// Gershgorin bound of the largest eigenvalue of A = S K S, S = diag(sc) = M^-1/2.
double gershgorin(const SparseMatrix& K, const Eigen::VectorXd& sc) {
  Eigen::VectorXd row = Eigen::VectorXd::Zero(K.rows());
  for (int c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) row[it.row()] += std::abs(it.value() * (sc[it.row()] * sc[c]));
  return row.maxCoeff();
}

double shift_of(const ModeRequest& r, const SparseMatrix& K, const Eigen::VectorXd& sc) {
  if (r.lowest) return -1e-8 * gershgorin(K, sc);
  const double w = 2.0 * std::numbers::pi * r.target_hz;
  return w * w;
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

void check_memory(std::size_t need, long n, const ModeRequest& r, const char* what) {
  if (!r.check_memory) return;
  const std::size_t avail = r.memory_limit_bytes ? r.memory_limit_bytes : available_memory_bytes();
  if (avail == 0 || need <= avail * 0.9) return;
  std::ostringstream s;
  s << what << " full spectrum of " << n << " DOFs needs about " << need / 1e9 << " GB but only " << avail / 1e9
    << " GB are available (" << (r.memory_limit_bytes ? "memory_limit_bytes" : "MemAvailable") << "); ask for a window instead (solver block/spectra/arpack with nev modes"
       " around target_hz), or the eigenvalues only (vectors = false) with the banded solver";
  throw std::runtime_error(s.str());
}

Modes solve_dense(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r) {
  const int n = int(K.rows());
  check_memory(full_spectrum_bytes(n, 0, ModeSolver::dense, r.vectors), n, r, "the dense");
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  Eigen::MatrixXd A = Eigen::MatrixXd(scaled(K, s));
  Modes out;
  out.solver = "dense";
  Eigen::VectorXd w(n);
  const char jobz = r.vectors ? 'V' : 'N', uplo = 'L';
  int lwork = -1, liwork = -1, info = 0, iq = 0;
  double wq = 0;
  dsyevd_(&jobz, &uplo, &n, A.data(), &n, w.data(), &wq, &lwork, &iq, &liwork, &info, 1, 1);
  lwork = int(wq);
  liwork = iq;
  std::vector<double> work(std::size_t(std::max(lwork, 1)));
  std::vector<int> iwork(std::size_t(std::max(liwork, 1)));
  dsyevd_(&jobz, &uplo, &n, A.data(), &n, w.data(), work.data(), &lwork, iwork.data(), &liwork, &info, 1, 1);
  if (info != 0) throw std::runtime_error("dense eigensolver dsyevd failed, info = " + std::to_string(info));
  out.omega2 = w;
  if (r.vectors) out.vectors = s.asDiagonal() * A;
  return out;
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
    out.vectors = s.asDiagonal() * Z;
  }
  if (info != 0) throw std::runtime_error("banded eigensolver dsbev(d) failed, info = " + std::to_string(info));
  out.omega2 = w;
  return out;
}

// ---------------------------------------------------------------- window solvers

std::string not_converged(const ModeRequest& r, const char* solver, int found, double sigma) {
  std::ostringstream s;
  s << solver << " shift-invert did not converge for " << fmt_window(r) << " (sigma = " << sigma
    << " rad^2/s^2): " << found << " of " << r.nev << " modes converged; raise ncv (now "
    << (r.ncv ? std::to_string(r.ncv) : std::string("auto")) << "), max_iterations (now " << r.max_iterations
    << ") or the tolerance (now " << r.tolerance << ")";
  return s.str();
}

int default_ncv(const ModeRequest& r, long n) {
  int ncv = r.ncv ? r.ncv : std::max(2 * r.nev + 1, r.nev + 20);
  return int(std::min<long>(ncv, n));
}

/// CholmodShiftInvert for Spectra with a progress estimate: solves done
/// against the ~1.5 ncv a window usually needs.
struct ProgressShiftInvert {
  using Scalar = double;
  CholmodShiftInvert& op;
  Progress& progress;
  double expected;
  mutable long ops = 0;
  Eigen::Index rows() const { return op.rows(); }
  Eigen::Index cols() const { return op.cols(); }
  void set_shift(double sigma) { op.set_shift(sigma); }
  void perform_op(const double* x, double* y) const {
    op.perform_op(x, y);
    progress(double(++ops) / expected);
  }
};

Modes solve_spectra(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, Progress& progress) {
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  const double sigma = shift_of(r, K, s);
  Modes out;
  out.solver = "spectra";
  out.sigma = sigma;
  CholmodShiftInvert cop(K, m, r.ordering);
  const int ncv = default_ncv(r, K.rows());
  ProgressShiftInvert op{cop, progress, 1.5 * ncv};
  const auto t0 = Clock::now();
  Spectra::SymEigsShiftSolver<ProgressShiftInvert> eigs(op, r.nev, ncv, sigma);
  out.factor_seconds = since(t0);
  eigs.init();
  const int nconv = int(eigs.compute(Spectra::SortRule::LargestMagn, r.max_iterations, r.tolerance,
                                     Spectra::SortRule::SmallestAlge));
  out.iterations = int(eigs.num_iterations());
  out.operations = long(eigs.num_operations());
  if (eigs.info() != Spectra::CompInfo::Successful) {
    out.status = ModeStatus::not_converged;
    out.message = not_converged(r, "spectra", nconv, sigma);
  }
  if (nconv > 0) {
    out.omega2 = eigs.eigenvalues();
    out.vectors = s.asDiagonal() * eigs.eigenvectors();
  }
  return out;
}

Modes solve_arpack(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, Progress& progress) {
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  const double sigma = shift_of(r, K, s);
  Modes out;
  out.solver = "arpack";
  out.sigma = sigma;
  CholmodShiftInvert op(K, m, r.ordering);
  auto t0 = Clock::now();
  op.set_shift(sigma);
  out.factor_seconds = since(t0);
  const int n = int(K.rows()), nev = r.nev, ncv = default_ncv(r, n);
  int ido = 0, info = 1;
  Eigen::VectorXd resid(n);
  std::mt19937_64 gen(r.seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int i = 0; i < n; ++i) resid[i] = U(gen);
  Eigen::MatrixXd V(n, ncv);
  int iparam[11] = {0}, ipntr[14] = {0};
  iparam[0] = 1;
  iparam[2] = r.max_iterations;
  iparam[6] = 3;
  const int lworkl = ncv * (ncv + 8);
  std::vector<double> workd(3 * std::size_t(n)), workl(lworkl);
  long ops = 0;
  while (true) {
    dsaupd_c(&ido, "I", n, "LM", nev, r.tolerance, resid.data(), ncv, V.data(), n, iparam, ipntr, workd.data(),
             workl.data(), lworkl, &info);
    if (ido == -1 || ido == 1) {
      op.perform_op(&workd[ipntr[0] - 1], &workd[ipntr[1] - 1]);
      ++ops;
      progress(double(ops) / (1.5 * ncv));
    } else {
      break;
    }
  }
  out.iterations = iparam[2];
  out.operations = ops;
  if (info < 0) throw std::runtime_error("ARPACK dsaupd failed with info = " + std::to_string(info) + " for " + fmt_window(r));
  if (info == 1 || iparam[4] < nev) {
    out.status = ModeStatus::not_converged;
    out.message = not_converged(r, "arpack", iparam[4], sigma);
  }
  const int nconv = iparam[4];
  if (nconv <= 0) return out;
  std::vector<int> select(ncv, 1);
  Eigen::VectorXd d(nev);
  Eigen::MatrixXd Z(n, nev);
  int info2 = 0;
  dseupd_c(1, "A", select.data(), d.data(), Z.data(), n, sigma, "I", n, "LM", nev, r.tolerance, resid.data(), ncv,
           V.data(), n, iparam, ipntr, workd.data(), workl.data(), lworkl, &info2);
  if (info2 != 0) throw std::runtime_error("ARPACK dseupd failed with info = " + std::to_string(info2) + " for " + fmt_window(r));
  const int k = std::min(nconv, nev);
  out.omega2 = d.head(k);
  out.vectors = s.asDiagonal() * Z.leftCols(k);
  return out;
}

}  // namespace

// ---------------------------------------------------------------- CHOLMOD operator

struct CholmodShiftInvert::Impl {
  cholmod_common c;
  cholmod_factor* L = nullptr;
  SparseMatrix A;          // scaled, lower triangle incl. full diagonal pattern
  Eigen::VectorXd diag0;   // diagonal of A
  std::vector<int> diag_pos;
  Ordering ordering;
};

CholmodShiftInvert::CholmodShiftInvert(const SparseMatrix& K, const Eigen::VectorXd& m, Ordering ordering)
    : impl_(new Impl), n_(K.rows()) {
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  SparseMatrix A = scaled(K, s);
  SparseMatrix I(n_, n_);
  I.setIdentity();
  // Lower triangle with an explicit diagonal (the shift goes there).
  SparseMatrix low = SparseMatrix(A.triangularView<Eigen::Lower>()) + 0.0 * I;
  low.makeCompressed();
  impl_->A = low;
  impl_->diag_pos.assign(n_, -1);
  impl_->diag0.resize(n_);
  for (int c = 0; c < low.outerSize(); ++c)
    for (int p = low.outerIndexPtr()[c]; p < low.outerIndexPtr()[c + 1]; ++p)
      if (low.innerIndexPtr()[p] == c) {
        impl_->diag_pos[c] = p;
        impl_->diag0[c] = low.valuePtr()[p];
      }
  impl_->ordering = ordering;
  cholmod_start(&impl_->c);
  impl_->c.supernodal = CHOLMOD_SIMPLICIAL;
  impl_->c.final_ll = 0;
  impl_->c.quick_return_if_not_posdef = 0;
  switch (ordering) {
    case Ordering::natural:
      impl_->c.nmethods = 1;
      impl_->c.method[0].ordering = CHOLMOD_NATURAL;
      impl_->c.postorder = 0;
      break;
    case Ordering::amd:
      impl_->c.nmethods = 1;
      impl_->c.method[0].ordering = CHOLMOD_AMD;
      break;
    case Ordering::metis:
      impl_->c.nmethods = 1;
      impl_->c.method[0].ordering = CHOLMOD_METIS;
      break;
    case Ordering::best:
      impl_->c.nmethods = 0;
      break;
  }
}

CholmodShiftInvert::~CholmodShiftInvert() {
  if (impl_->L) cholmod_free_factor(&impl_->L, &impl_->c);
  cholmod_finish(&impl_->c);
  delete impl_;
}

void CholmodShiftInvert::set_shift(double sigma) {
  SparseMatrix& A = impl_->A;
  for (Eigen::Index i = 0; i < n_; ++i) A.valuePtr()[impl_->diag_pos[i]] = impl_->diag0[i] - sigma;
  cholmod_sparse cs{};
  cs.nrow = cs.ncol = std::size_t(n_);
  cs.nzmax = std::size_t(A.nonZeros());
  cs.p = A.outerIndexPtr();
  cs.i = A.innerIndexPtr();
  cs.x = A.valuePtr();
  cs.stype = -1;
  cs.itype = CHOLMOD_INT;
  cs.xtype = CHOLMOD_REAL;
  cs.dtype = CHOLMOD_DOUBLE;
  cs.sorted = 1;
  cs.packed = 1;
  if (!impl_->L) {
    impl_->L = cholmod_analyze(&cs, &impl_->c);
    if (!impl_->L) throw std::runtime_error("CHOLMOD analyse failed (status " + std::to_string(impl_->c.status) + ")");
  }
  cholmod_factorize(&cs, impl_->L, &impl_->c);
  if (impl_->c.status != CHOLMOD_OK || impl_->L->minor < impl_->L->n) {
    std::ostringstream s;
    s << "CHOLMOD LDL^T of A - sigma I failed at sigma = " << sigma << " rad^2/s^2 (status " << impl_->c.status
      << ", column " << impl_->L->minor << " of " << n_ << "): sigma is (numerically) an eigenvalue; move the target"
      << " frequency slightly";
    throw std::runtime_error(s.str());
  }
}

void CholmodShiftInvert::perform_op(const double* x, double* y) const {
  cholmod_dense b{};
  b.nrow = std::size_t(n_);
  b.ncol = 1;
  b.nzmax = b.nrow;
  b.d = b.nrow;
  b.x = const_cast<double*>(x);
  b.xtype = CHOLMOD_REAL;
  b.dtype = CHOLMOD_DOUBLE;
  cholmod_dense* r = cholmod_solve(CHOLMOD_A, impl_->L, &b, &impl_->c);
  if (!r) throw std::runtime_error("CHOLMOD solve failed");
  std::copy_n(static_cast<double*>(r->x), n_, y);
  cholmod_free_dense(&r, &impl_->c);
  ++solves_;
}

void CholmodShiftInvert::solve_block(const Eigen::MatrixXd& X, Eigen::MatrixXd& Y) const {
  cholmod_dense b{};
  b.nrow = std::size_t(n_);
  b.ncol = std::size_t(X.cols());
  b.nzmax = b.nrow * b.ncol;
  b.d = b.nrow;
  b.x = const_cast<double*>(X.data());
  b.xtype = CHOLMOD_REAL;
  b.dtype = CHOLMOD_DOUBLE;
  cholmod_dense* r = cholmod_solve(CHOLMOD_A, impl_->L, &b, &impl_->c);
  if (!r) throw std::runtime_error("CHOLMOD solve failed");
  Y.resize(n_, X.cols());
  std::copy_n(static_cast<double*>(r->x), n_ * X.cols(), Y.data());
  cholmod_free_dense(&r, &impl_->c);
  solves_ += X.cols();
}

double CholmodShiftInvert::factor_nonzeros() const {
  if (!impl_->L || !impl_->L->is_super) {
    if (!impl_->L) return 0.0;
    const int* nz = static_cast<const int*>(impl_->L->nz);
    double s = 0;
    for (std::size_t j = 0; j < impl_->L->n; ++j) s += nz[j];
    return s;
  }
  return double(impl_->L->xsize);
}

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

std::size_t full_spectrum_bytes(std::size_t n, std::size_t kd, ModeSolver solver, bool vectors) {
  const std::size_t d = sizeof(double);
  if (solver == ModeSolver::banded)
    return vectors ? ((kd + 1) * n + 3 * n * n + 6 * n) * d  // AB, Z, work 1+5n+2n^2
                   : ((kd + 1) * n + 4 * n) * d;
  // dense: A (n^2) plus dsyevd work 1+6n+2n^2 (vectors) or 2n+1
  return vectors ? (3 * n * n + 8 * n) * d : (n * n + 4 * n) * d;
}

int half_bandwidth(const SparseMatrix& K) {
  int kd = 0;
  for (int c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) kd = std::max(kd, std::abs(int(it.row()) - c));
  return kd;
}

namespace {
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#endif
/// Y += K X for row-major X, Y of w columns (each stored entry one axpy of length w).
void sparse_times_rows(const SparseMatrix& K, const double* X, double* Y, int w) {
  const int* ptr = K.outerIndexPtr();
  const int* idx = K.innerIndexPtr();
  const double* val = K.valuePtr();
  for (int c = 0; c < K.outerSize(); ++c) {
    const double* __restrict xc = X + std::size_t(c) * w;
    for (int k = ptr[c]; k < ptr[c + 1]; ++k) {
      double* __restrict y = Y + std::size_t(idx[k]) * w;
      const double v = val[k];
      for (int q = 0; q < w; ++q) y[q] += v * xc[q];
    }
  }
}
}  // namespace

Eigen::VectorXd mode_residuals(const SparseMatrix& K, const Eigen::VectorXd& m, const Eigen::VectorXd& omega2,
                               const Eigen::MatrixXd& vectors) {
  const long k = vectors.cols();
  Eigen::VectorXd res(k);
  double knorm1 = 0.0;
  for (int c = 0; c < K.outerSize(); ++c) {
    double s = 0;
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) s += std::abs(it.value());
    knorm1 = std::max(knorm1, s);
  }
  // K V in column blocks, with the block stored row-major so that each
  // stored entry of K is one short axpy (one pass over K per block).
  const long n = vectors.rows();
  SparseMatrix compressed;
  const SparseMatrix* Kc = &K;
  if (!K.isCompressed()) {
    compressed = K;
    compressed.makeCompressed();
    Kc = &compressed;
  }
  constexpr long cb = 16;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X, KX;
  for (long j0 = 0; j0 < k; j0 += cb) {
    const long w = std::min(cb, k - j0);
    X = vectors.middleCols(j0, w);
    KX.setZero(n, w);
    sparse_times_rows(*Kc, X.data(), KX.data(), int(w));
    double kn2[cb] = {}, r2[cb] = {}, x2[cb] = {};
    for (long row = 0; row < n; ++row) {
      const double* kx = KX.data() + row * w;
      const double* x = X.data() + row * w;
      for (long q = 0; q < w; ++q) {
        const double d = kx[q] - omega2[j0 + q] * m[row] * x[q];
        kn2[q] += kx[q] * kx[q];
        r2[q] += d * d;
        x2[q] += x[q] * x[q];
      }
    }
    for (long q = 0; q < w; ++q) {
      const double kn = std::sqrt(kn2[q]);
      res[j0 + q] = std::sqrt(r2[q]) / (kn > 0.0 ? kn : knorm1 * std::sqrt(x2[q]));
    }
  }
  return res;
}

namespace {
Modes solve_block_lanczos(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, Progress& progress);
}

Modes solve_modes(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& request) {
  validate(K, m, request);
  const auto t0 = Clock::now();
  Modes out;
  Progress progress(request.progress);
  switch (request.solver) {
    case ModeSolver::dense: out = solve_dense(K, m, request); break;
    case ModeSolver::banded: out = solve_banded(K, m, request); break;
    case ModeSolver::spectra: out = solve_spectra(K, m, request, progress); break;
    case ModeSolver::arpack: out = solve_arpack(K, m, request, progress); break;
    case ModeSolver::block: out = solve_block_lanczos(K, m, request, progress); break;
  }
  const double tfin = cpu_now();
  finish(out, K, m);
  if (std::getenv("GRAINWAVE_DEBUG_MODES")) std::fprintf(stderr, "finish (sort, residuals) %.2f s (CPU)\n", cpu_now() - tfin);
  progress.done();
  out.seconds = since(t0);
  return out;
}

}  // namespace grainwave

// ---------------------------------------------------------------- block solver

namespace grainwave {

std::vector<int> dof_layers(const Packing& p, const DofMap& dofs) {
  std::vector<int> l(dofs.size());
  for (std::size_t r = 0; r < dofs.size(); ++r) l[r] = p.layer[dofs.particle[r]];
  return l;
}

namespace {

/// Y = (A - sigma I)^-1 X for blocks of p right-hand sides (column-major,
/// n rows, leading dimensions ldx, ldy; X and Y do not overlap).
struct BlockInverse {
  virtual ~BlockInverse() = default;
  virtual void solve(const double* X, int ldx, int p, double* Y, int ldy) = 0;
};

struct CholmodBlockInverse : BlockInverse {
  CholmodShiftInvert op;
  Eigen::MatrixXd x, y;
  CholmodBlockInverse(const SparseMatrix& K, const Eigen::VectorXd& m, Ordering o, double sigma) : op(K, m, o) {
    op.set_shift(sigma);
  }
  void solve(const double* X, int ldx, int p, double* Y, int ldy) override {
    const long n = op.rows();
    x = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>(X, n, p, Eigen::OuterStride<>(ldx));
    op.solve_block(x, y);
    Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>(Y, n, p, Eigen::OuterStride<>(ldy)) = y;
  }
};

/// Sparse block of A in compressed columns (rows and columns local to the
/// two layers it joins).
struct LocalSparse {
  int rows = 0, cols = 0;
  std::vector<int> ptr, idx;
  std::vector<double> val;
};

// The kernels below are the inner loops of the layer factor and its solves;
// they are compiled for AVX-512, AVX2 + FMA and the baseline, picked at run time.
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define GRAINWAVE_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define GRAINWAVE_CLONES
#endif

/// Gather: Y(:, c) += alpha sum_k B(r_k, c) X(:, r_k) for every column c of B
/// (columns of X and Y of length len, leading dimensions ldx, ldy).
GRAINWAVE_CLONES void sparse_gather(const LocalSparse& B, const double* X, int ldx, double* Y, int ldy, int len,
                                    double alpha) {
  for (int c = 0; c < B.cols; ++c) {
    double* __restrict y = Y + std::size_t(c) * ldy;
    for (int k = B.ptr[c]; k < B.ptr[c + 1]; ++k) {
      const double v = alpha * B.val[k];
      const double* __restrict x = X + std::size_t(B.idx[k]) * ldx;
      for (int i = 0; i < len; ++i) y[i] += v * x[i];
    }
  }
}

/// Scatter: Y(:, r_k) += alpha B(r_k, c) X(:, c) for every entry of B.
GRAINWAVE_CLONES void sparse_scatter(const LocalSparse& B, const double* X, int ldx, double* Y, int ldy, int len,
                                     double alpha) {
  for (int c = 0; c < B.cols; ++c) {
    const double* __restrict x = X + std::size_t(c) * ldx;
    for (int k = B.ptr[c]; k < B.ptr[c + 1]; ++k) {
      const double v = alpha * B.val[k];
      double* __restrict y = Y + std::size_t(B.idx[k]) * ldy;
      for (int i = 0; i < len; ++i) y[i] += v * x[i];
    }
  }
}

/// Lower triangle of a symmetric b x b matrix S in panels of 8 columns:
/// panel j0 = 0, 8, 16, ... holds rows i = j0..b-1 of columns j0..j0+w-1
/// (w = min(8, b - j0)), row by row, w values each (S(i, j0..j0+w-1)
/// contiguous, one cache line), so the diagonal w x w block is stored
/// whole.  (b^2 + 8 b) / 2 doubles instead of b^2.
std::size_t packed_size(int b) {
  std::size_t s = 0;
  for (int j0 = 0; j0 < b; j0 += 8) s += std::size_t(b - j0) * std::min(8, b - j0);
  return s;
}

/// Pack the lower triangle of the symmetric column-major b x b S (read by
/// symmetry along its columns: S(i, j0 + jj) = S(j0 + jj, i)).
void pack_lower(const double* S, int b, double* P) {
  for (int j0 = 0; j0 < b; j0 += 8) {
    const int w = std::min(8, b - j0);
    for (int i = j0; i < b; ++i) {
      const double* col = S + std::size_t(i) * b + j0;
      for (int jj = 0; jj < w; ++jj) P[jj] = col[jj];
      P += w;
    }
  }
}

/// Yt = Zt S for a symmetric b x b S packed by pack_lower and Zt of shape
/// (p, b), column-major: Yt(:, j) = sum_i Zt(:, i) S(i, j).  Panel J of S
/// gives Yt(:, J) += Zt(:, i) S(i, J) for every stored row i and, for the
/// rows below the diagonal block, Yt(:, i) += Zt(:, J) S(i, J)^T (the
/// upper-triangle half).  Portable version, any p.
GRAINWAVE_CLONES void zt_times_packed(const double* Zt, const double* P, int b, int p, double* Yt) {
  std::fill(Yt, Yt + std::size_t(p) * b, 0.0);
  for (int j0 = 0; j0 < b; j0 += 8) {
    const int w = std::min(8, b - j0);
    for (int i = j0; i < b; ++i, P += w) {
      const double* zi = Zt + std::size_t(i) * p;
      double* yi = Yt + std::size_t(i) * p;
      for (int jj = 0; jj < w; ++jj) {
        const double sv = P[jj];
        double* __restrict yj = Yt + std::size_t(j0 + jj) * p;
        for (int q = 0; q < p; ++q) yj[q] += zi[q] * sv;
      }
      if (i >= j0 + w)
        for (int jj = 0; jj < w; ++jj) {
          const double sv = P[jj];
          const double* __restrict zj = Zt + std::size_t(j0 + jj) * p;
          for (int q = 0; q < p; ++q) yi[q] += zj[q] * sv;
        }
    }
  }
}

#if defined(__GNUC__) && defined(__x86_64__)
/// The AVX-512 kernels of the layer solves run when the CPU has AVX-512F,
/// unless GRAINWAVE_NO_AVX512 is set (for comparisons).
bool use_avx512() { return __builtin_cpu_supports("avx512f") && !std::getenv("GRAINWAVE_NO_AVX512"); }

#include <immintrin.h>
/// The same for p = 8 or 16 in AVX-512 registers, eight columns of Yt at a
/// time.  OpenBLAS 0.3.21 does not know this CPU (Zen 5) and runs its AVX2
/// kernels, which reach ~40 % of this on such skinny products (and need the
/// full matrix).  zt_times_s falls back to zt_times_packed when the CPU lacks
/// AVX-512 or p is not 8 or 16.
template <int Q>
__attribute__((target("avx512f"))) void zt_times_s_avx512(const double* Zt, const double* P, int b, double* Yt) {
  constexpr int p = 8 * Q;
  std::fill(Yt, Yt + std::size_t(p) * b, 0.0);
  int j0 = 0;
  for (; j0 + 8 <= b; j0 += 8) {
    __m512d acc[Q][8], zj[Q][8];
    for (int jj = 0; jj < 8; ++jj)
      for (int q = 0; q < Q; ++q) {
        acc[q][jj] = _mm512_loadu_pd(Yt + std::size_t(j0 + jj) * p + 8 * q);
        zj[q][jj] = _mm512_loadu_pd(Zt + std::size_t(j0 + jj) * p + 8 * q);
      }
    for (int i = j0; i < j0 + 8; ++i, P += 8) {  // diagonal 8 x 8 block, both triangles stored
      __m512d z[Q];
      for (int q = 0; q < Q; ++q) z[q] = _mm512_loadu_pd(Zt + std::size_t(i) * p + 8 * q);
      for (int jj = 0; jj < 8; ++jj) {
        const __m512d sv = _mm512_set1_pd(P[jj]);
        for (int q = 0; q < Q; ++q) acc[q][jj] = _mm512_fmadd_pd(z[q], sv, acc[q][jj]);
      }
    }
    for (int i = j0 + 8; i < b; ++i, P += 8) {
      __m512d z[Q], y[Q];
      for (int q = 0; q < Q; ++q) {
        z[q] = _mm512_loadu_pd(Zt + std::size_t(i) * p + 8 * q);
        y[q] = _mm512_loadu_pd(Yt + std::size_t(i) * p + 8 * q);
      }
      for (int jj = 0; jj < 8; ++jj) {
        const __m512d sv = _mm512_set1_pd(P[jj]);
        for (int q = 0; q < Q; ++q) {
          acc[q][jj] = _mm512_fmadd_pd(z[q], sv, acc[q][jj]);
          y[q] = _mm512_fmadd_pd(zj[q][jj], sv, y[q]);
        }
      }
      for (int q = 0; q < Q; ++q) _mm512_storeu_pd(Yt + std::size_t(i) * p + 8 * q, y[q]);
    }
    for (int jj = 0; jj < 8; ++jj)
      for (int q = 0; q < Q; ++q) _mm512_storeu_pd(Yt + std::size_t(j0 + jj) * p + 8 * q, acc[q][jj]);
  }
  if (j0 < b) {  // last panel, w = b - j0 < 8 columns: only its w x w diagonal block
    const int w = b - j0;
    for (int i = j0; i < b; ++i, P += w) {
      __m512d z[Q];
      for (int q = 0; q < Q; ++q) z[q] = _mm512_loadu_pd(Zt + std::size_t(i) * p + 8 * q);
      for (int jj = 0; jj < w; ++jj) {
        const __m512d sv = _mm512_set1_pd(P[jj]);
        for (int q = 0; q < Q; ++q) {
          double* y = Yt + std::size_t(j0 + jj) * p + 8 * q;
          _mm512_storeu_pd(y, _mm512_fmadd_pd(z[q], sv, _mm512_loadu_pd(y)));
        }
      }
    }
  }
}
void zt_times_s(const double* Zt, const double* P, int b, int p, double* Yt) {
  static const bool avx512 = use_avx512();
  if (avx512 && p == 8) return zt_times_s_avx512<1>(Zt, P, b, Yt);
  if (avx512 && p == 16) return zt_times_s_avx512<2>(Zt, P, b, Yt);
  zt_times_packed(Zt, P, b, p, Yt);
}

/// sparse_gather and sparse_scatter of the solves (len = ldx = ldy = p = 8
/// or 16 right-hand sides, each DOF's p values one or two registers): the
/// generic loops over a run-time length of 8 cost ~0.5 s of the 76,800-DOF
/// window solve.  Same operations in the same order.
template <int Q>
__attribute__((target("avx512f"))) void sparse_gather_avx512(const LocalSparse& B, const double* X, double* Y,
                                                             double alpha) {
  constexpr int p = 8 * Q;
  for (int c = 0; c < B.cols; ++c) {
    __m512d y[Q];
    for (int q = 0; q < Q; ++q) y[q] = _mm512_loadu_pd(Y + std::size_t(c) * p + 8 * q);
    for (int k = B.ptr[c]; k < B.ptr[c + 1]; ++k) {
      const __m512d v = _mm512_set1_pd(alpha * B.val[k]);
      const double* x = X + std::size_t(B.idx[k]) * p;
      for (int q = 0; q < Q; ++q) y[q] = _mm512_fmadd_pd(v, _mm512_loadu_pd(x + 8 * q), y[q]);
    }
    for (int q = 0; q < Q; ++q) _mm512_storeu_pd(Y + std::size_t(c) * p + 8 * q, y[q]);
  }
}
template <int Q>
__attribute__((target("avx512f"))) void sparse_scatter_avx512(const LocalSparse& B, const double* X, double* Y,
                                                              double alpha) {
  constexpr int p = 8 * Q;
  for (int c = 0; c < B.cols; ++c) {
    __m512d x[Q];
    for (int q = 0; q < Q; ++q) x[q] = _mm512_loadu_pd(X + std::size_t(c) * p + 8 * q);
    for (int k = B.ptr[c]; k < B.ptr[c + 1]; ++k) {
      const __m512d v = _mm512_set1_pd(alpha * B.val[k]);
      double* y = Y + std::size_t(B.idx[k]) * p;
      for (int q = 0; q < Q; ++q) _mm512_storeu_pd(y + 8 * q, _mm512_fmadd_pd(v, x[q], _mm512_loadu_pd(y + 8 * q)));
    }
  }
}
/// Y(:, c) += alpha sum_k B(r_k, c) X(:, r_k) and Y(:, r_k) += alpha B(r_k, c) X(:, c) for p-row X, Y.
void solve_gather(const LocalSparse& B, const double* X, double* Y, int p, double alpha) {
  static const bool avx512 = use_avx512();
  if (avx512 && p == 8) return sparse_gather_avx512<1>(B, X, Y, alpha);
  if (avx512 && p == 16) return sparse_gather_avx512<2>(B, X, Y, alpha);
  sparse_gather(B, X, p, Y, p, p, alpha);
}
void solve_scatter(const LocalSparse& B, const double* X, double* Y, int p, double alpha) {
  static const bool avx512 = use_avx512();
  if (avx512 && p == 8) return sparse_scatter_avx512<1>(B, X, Y, alpha);
  if (avx512 && p == 16) return sparse_scatter_avx512<2>(B, X, Y, alpha);
  sparse_scatter(B, X, p, Y, p, p, alpha);
}
#else
void zt_times_s(const double* Zt, const double* P, int b, int p, double* Yt) { zt_times_packed(Zt, P, b, p, Yt); }
void solve_gather(const LocalSparse& B, const double* X, double* Y, int p, double alpha) {
  sparse_gather(B, X, p, Y, p, p, alpha);
}
void solve_scatter(const LocalSparse& B, const double* X, double* Y, int p, double alpha) {
  sparse_scatter(B, X, p, Y, p, p, alpha);
}
#endif

/// Array of doubles for the solver's large buffers, allocated once, 2 MB
/// aligned and advised for transparent huge pages (allocate_huge): on the
/// benchmark VM the first touch of fresh 4 KB pages costs ~5 ms per MB (1.2 s
/// for the 236 MB of Schur inverses of 76,800 DOF), with huge pages 4-6x less.
class BigArray {
 public:
  explicit BigArray(std::size_t count)
      : bytes_(std::max<std::size_t>(count, 1) * sizeof(double)), p_(static_cast<double*>(allocate_huge(bytes_))) {}
  ~BigArray() { release_huge(p_, bytes_); }
  BigArray(const BigArray&) = delete;
  BigArray& operator=(const BigArray&) = delete;
  double* data() const { return p_; }

 private:
  std::size_t bytes_;
  double* p_ = nullptr;
};

/// Dense block-tridiagonal factorisation of A - sigma I by layers: blocks
/// t = 0..T-1 of rows [start_t, start_t + size_t), diagonal blocks D_t and
/// sparse couplings B_t (rows of t, columns of t+1).  Schur complements
/// S_0 = D_0, S_{t+1} = D_{t+1} - B_t^T S_t^-1 B_t; each S_t is inverted
/// explicitly (LAPACK dgetrf + dgetri, LU with partial pivoting, BLAS-3) in
/// a full scratch block, and only the lower triangle of the (symmetrised)
/// inverse is kept, packed by pack_lower (half the memory and half the
/// first-touch page faults of full blocks).  A solve is two dense products
/// per layer plus sparse ones:
///   forward  y_t = S_t^-1 z_t,  z_{t+1} = x_{t+1} - B_t^T y_t,
///   backward x_t = S_t^-1 (z_t - B_t x_{t+1}).
/// The right-hand sides are held transposed per layer (p x size_t, each DOF's
/// p values contiguous), so the sparse products are short axpys over p and
/// the dense ones are Z^T S_t^-1 (S_t^-1 symmetric).
/// The symmetric-indefinite alternative (dsytrf + dsytri2 or dsytri_3) was
/// slower here: ~10 ms against ~6.5 ms for dgetrf + dgetri on a 384 x 384
/// block with OpenBLAS 0.3.21, whose dgetrf/dgetri are its own blocked
/// kernels while dsytrf/dsytri2 are reference LAPACK.
struct LayerBlockInverse : BlockInverse {
  std::vector<int> start, size;
  std::vector<std::size_t> offset;  // of the packed S_t^-1 in store
  std::unique_ptr<BigArray> store;
  std::vector<LocalSparse> B;
  int n = 0;
  double t_assemble = 0, t_lu = 0, t_pack = 0, t_schur = 0;

  const double* Sinv(int t) const { return store->data() + offset[t]; }

  /// D_t = diagonal block of A - sigma I (full, column-major, size_t^2),
  /// A = S K S with S = diag(sc) = M^-1/2 (scaled on the fly: no copy of K).
  void diagonal_block(const SparseMatrix& K, const Eigen::VectorXd& sc, double sigma,
                      const std::vector<int>& blk_of_row, int t, double* D) const {
    const int b = size[t];
    std::fill(D, D + std::size_t(b) * b, 0.0);
    for (int j = 0; j < b; ++j) {
      double* d = D + std::size_t(j) * b;
      d[j] = -sigma;
      const int c = start[t] + j;
      for (SparseMatrix::InnerIterator it(K, c); it; ++it)
        if (blk_of_row[it.row()] == t) d[it.row() - start[t]] += it.value() * (sc[it.row()] * sc[c]);
    }
  }

  LayerBlockInverse(const SparseMatrix& K, const Eigen::VectorXd& sc, double sigma, const std::vector<int>& blk_of_row) {
    const double ta = cpu_now();
    n = int(K.rows());
    const int T = blk_of_row.back() + 1;
    start.assign(T, 0);
    size.assign(T, 0);
    for (int i = n - 1; i >= 0; --i) start[blk_of_row[i]] = i;
    for (int i = 0; i < n; ++i) ++size[blk_of_row[i]];
    offset.assign(T + 1, 0);
    int bmax = 0;
    for (int t = 0; t < T; ++t) {
      offset[t + 1] = offset[t] + packed_size(size[t]);
      bmax = std::max(bmax, size[t]);
    }
    store = std::make_unique<BigArray>(offset[T]);
    // Couplings B_t from the columns of layer t+1 (rows of layer t).
    B.resize(T > 1 ? T - 1 : 0);
    for (int t = 0; t + 1 < T; ++t) {
      B[t].rows = size[t];
      B[t].cols = size[t + 1];
      B[t].ptr.assign(1, 0);
    }
    for (int c = 0; c < K.outerSize(); ++c) {
      const int tc = blk_of_row[c];
      for (SparseMatrix::InnerIterator it(K, c); it; ++it) {
        const int r = int(it.row()), tr = blk_of_row[r];
        if (tr + 1 == tc) {
          B[tr].idx.push_back(r - start[tr]);
          B[tr].val.push_back(it.value() * (sc[r] * sc[c]));
        }
      }
      if (tc > 0) B[tc - 1].ptr.push_back(int(B[tc - 1].idx.size()));
    }
    // Two full scratch blocks: S_t (inverted in place) and S_{t+1}.
    std::vector<double> cur(std::size_t(bmax) * bmax), next(std::size_t(bmax) * bmax);
    diagonal_block(K, sc, sigma, blk_of_row, 0, cur.data());
    t_assemble = cpu_now() - ta;
    Eigen::MatrixXd Y, Yt;
    std::vector<int> ipiv;
    std::vector<double> work;
    for (int t = 0; t < T; ++t) {
      const int b = size[t];
      const double t0 = cpu_now();
      Eigen::Map<Eigen::MatrixXd> S(cur.data(), b, b);
      ipiv.resize(b);
      int info = 0;
      dgetrf_(&b, &b, S.data(), &b, ipiv.data(), &info);
      if (info == 0) {
        int lwork = -1;
        double wq = 0;
        dgetri_(&b, S.data(), &b, ipiv.data(), &wq, &lwork, &info);
        lwork = std::max(1, int(wq));
        work.resize(lwork);
        dgetri_(&b, S.data(), &b, ipiv.data(), work.data(), &lwork, &info);
      }
      if (info != 0) {
        std::ostringstream s;
        s << "block factorisation of A - sigma I failed at layer block " << t << " (sigma = " << sigma
          << " rad^2/s^2, LAPACK info " << info << "): singular Schur complement; move the target frequency"
          << " slightly or use factor = cholmod";
        throw std::runtime_error(s.str());
      }
      for (int j = 0; j < b; ++j)  // symmetrise
        for (int i = j + 1; i < b; ++i) S(i, j) = S(j, i) = 0.5 * (S(i, j) + S(j, i));
      const double t1 = cpu_now();
      t_lu += t1 - t0;
      pack_lower(S.data(), b, store->data() + offset[t]);
      const double t2 = cpu_now();
      t_pack += t2 - t1;
      if (t + 1 < T) {
        // S_{t+1} = D_{t+1} - B^T (S_t^-1 B): Y = S_t^-1 B column by column,
        // then (B^T Y)(:, i) = sum_k B(r_k, i) Y^T(:, r_k) (B^T Y is symmetric).
        const int b1 = size[t + 1];
        diagonal_block(K, sc, sigma, blk_of_row, t + 1, next.data());
        Y.setZero(b, b1);
        sparse_gather(B[t], S.data(), b, Y.data(), b, b, 1.0);
        Yt = Y.transpose();
        sparse_gather(B[t], Yt.data(), b1, next.data(), b1, b1, -1.0);
        cur.swap(next);
      }
      t_schur += cpu_now() - t2;
    }
    if (std::getenv("GRAINWAVE_DEBUG_MODES"))
      std::fprintf(stderr, "layer factor (CPU): assembly %.2f s, lu+inverse %.2f s, pack (first touch) %.2f s, schur %.2f s\n",
                   t_assemble, t_lu, t_pack, t_schur);
  }

  void solve(const double* X, int ldx, int p, double* Y, int ldy) override {
    const int T = int(start.size());
    if (int(zs.size()) != T) {
      zs.resize(T);
      ys.resize(T);
    }
    using CMap = Eigen::Map<const Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
    using MMap = Eigen::Map<Eigen::MatrixXd, 0, Eigen::OuterStride<>>;
    for (int t = 0; t < T; ++t) {
      zs[t] = CMap(X + start[t], size[t], p, Eigen::OuterStride<>(ldx)).transpose();
      ys[t].resize(p, size[t]);
    }
    // Forward: y_t = S_t^-1 z_t (transposed: y^T = z^T S_t^-1), z_{t+1} -= B_t^T y_t.
    for (int t = 0; t < T; ++t) {
      zt_times_s(zs[t].data(), Sinv(t), size[t], p, ys[t].data());
      if (t + 1 < T) solve_gather(B[t], ys[t].data(), zs[t + 1].data(), p, -1.0);
    }
    // Backward: x_{T-1} = y_{T-1}; x_t = S_t^-1 (z_t - B_t x_{t+1}).
    for (int t = T - 2; t >= 0; --t) {
      solve_scatter(B[t], ys[t + 1].data(), zs[t].data(), p, -1.0);
      zt_times_s(zs[t].data(), Sinv(t), size[t], p, ys[t].data());
    }
    for (int t = 0; t < T; ++t) MMap(Y + start[t], size[t], p, Eigen::OuterStride<>(ldy)) = ys[t].transpose();
  }
  std::vector<Eigen::MatrixXd> zs, ys;
};

/// Blocks for the layer factor: the request's dof_block when it is valid
/// (nondecreasing, couplings only between neighbouring blocks), otherwise
/// consecutive blocks of kd rows.  Returns an empty vector if dof_block was
/// given but couples non-neighbouring layers.
std::vector<int> layer_blocks(const SparseMatrix& K, const std::vector<int>& given) {
  const int n = int(K.rows());
  std::vector<int> blk(n);
  if (!given.empty()) {
    if (int(given.size()) != n)
      throw std::invalid_argument("solve_modes: dof_block has " + std::to_string(given.size()) +
                                  " entries; it must have one per DOF (" + std::to_string(n) + ")");
    int cur = 0;
    for (int i = 0; i < n; ++i) {
      if (i > 0 && given[i] < given[i - 1])
        throw std::invalid_argument("solve_modes: dof_block must be nondecreasing");
      if (i > 0 && given[i] != given[i - 1]) ++cur;
      blk[i] = cur;
    }
    for (int c = 0; c < K.outerSize(); ++c)
      for (SparseMatrix::InnerIterator it(K, c); it; ++it)
        if (std::abs(blk[it.row()] - blk[c]) > 1) return {};
    return blk;
  }
  const int kd = std::max(1, half_bandwidth(K));
  for (int i = 0; i < n; ++i) blk[i] = i / kd;
  return blk;
}

/// Orthonormalise the n x p block W in place (Householder QR), W = Q R.
void orthonormalise(double* W, int n, int p, Eigen::HouseholderQR<Eigen::MatrixXd>& qr, Eigen::MatrixXd& Q,
                    Eigen::MatrixXd& R) {
  Eigen::Map<Eigen::MatrixXd> w(W, n, p);
  qr.compute(w);
  R = qr.matrixQR().topRows(p).triangularView<Eigen::Upper>();
  Q.setIdentity(n, p);
  qr.householderQ().applyThisOnTheLeft(Q);
  w = Q;
}

Modes solve_block_lanczos(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, Progress& progress) {
  const bool debug = std::getenv("GRAINWAVE_DEBUG_MODES") != nullptr;
  const int n = int(K.rows());
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  // A = M^-1/2 K M^-1/2 is never formed: the factor scales the entries of
  // K as it reads them (a scaled copy of the 6e6 entries of 76,800 DOF cost
  // ~0.27 s, mostly the first touch of its 72 MB).
  const double sigma = shift_of(r, K, s);
  Modes out;
  out.sigma = sigma;
  const int nev = r.nev;
  // Block of 8 for 100 modes: smaller blocks converge in fewer solves
  // (400 for 100 modes of 76,800 DOF against 512 with 16 and 696 with 24),
  // and 8 right-hand sides already keep the layer solves near memory speed.
  int p = r.block_size ? r.block_size : std::clamp(nev / 12, 4, 16);
  // Basis: at most mmax vectors plus one residual block; restarts keep
  // nkeep Ritz vectors (thick restart, Krylov-Schur form): the nev wanted
  // and 45 % of the rest.
  int mmax = r.ncv ? r.ncv : std::max(2 * nev + 4 * p, nev + 8 * p);
  mmax = ((mmax + p - 1) / p) * p;
  if (mmax + p > n) {
    p = std::max(1, std::min(p, n / 4));
    mmax = std::max(nev + p, ((n - p) / p) * p);
  }
  if (mmax + p > n || mmax < nev + p)
    throw std::invalid_argument("solve_modes: block solver needs nev + 2 block_size <= ndof; lower nev or block_size");
  int nkeep = std::min(mmax - p, nev + (9 * (mmax - nev)) / 20);

  const auto tf = Clock::now();
  std::unique_ptr<BlockInverse> inv;
  ShiftFactor f = r.factor;
  std::vector<int> blk;
  if (f != ShiftFactor::cholmod) {
    blk = layer_blocks(K, r.dof_block);
    if (blk.empty()) {
      if (f == ShiftFactor::layers)
        throw std::invalid_argument("solve_modes: factor = layers needs couplings between neighbouring layers only; "
                                    "dof_block couples layers further apart (use factor = cholmod)");
      f = ShiftFactor::cholmod;
    } else {
      f = ShiftFactor::layers;
    }
  }
  if (f == ShiftFactor::layers) {
    inv = std::make_unique<LayerBlockInverse>(K, s, sigma, blk);
    out.solver = "block/layers";
  } else {
    inv = std::make_unique<CholmodBlockInverse>(K, m, r.ordering, sigma);
    out.solver = "block/cholmod";
  }
  out.factor_seconds = since(tf);
  progress(0.0);

  const int ldh = mmax + p;
  // The basis is an Eigen matrix so that the Ritz vectors, formed in place
  // in its first nev columns, become out.vectors without a fresh 61 MB
  // (76,800 DOF) to touch: conservativeResize shrinks it by realloc.
  Eigen::MatrixXd vstore(n, mmax + p);
  advise_huge(vstore.data(), std::size_t(n) * (mmax + p) * sizeof(double));
  Eigen::Map<Eigen::MatrixXd> V(vstore.data(), n, mmax + p);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(ldh, mmax);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(n, p);
  Eigen::MatrixXd Q, R;
  {
    std::mt19937_64 gen(r.seed);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    for (long i = 0; i < long(n) * p; ++i) V.data()[i] = U(gen);
    orthonormalise(V.data(), n, p, qr, Q, R);
  }
  Eigen::MatrixXd C(ldh, p), C2(ldh, p), tmp;
  Eigen::VectorXd theta;
  Eigen::MatrixXd S;
  std::vector<int> sel;
  bool converged = false;
  int kcur = 0, k = 0, nconv = 0, cycles = 0;
  double t_solve = 0, t_orth = 0, t_qr = 0, t_rr = 0, t_restart = 0, t_test = 0, t_vec = 0;
  int reorth = 0, householder = 0, residual_checks = 0, vector_checks = 0;
  double done_before = 0.0;  // progress estimate at the start of the cycle
  // Mass-weighted squared norm |M^1/2 v_j|^2 of every basis column, for the
  // convergence estimate below (one pass over each new block).
  std::vector<double> vmass(std::size_t(mmax + p), 0.0);
  auto mass_norms = [&](const double* X, int j0) {
    for (int q = 0; q < p; ++q) {
      const double* x = X + std::size_t(q) * n;
      double a = 0.0;
      for (int i = 0; i < n; ++i) a += m[i] * x[i] * x[i];
      vmass[j0 + q] = a;
    }
  };
  mass_norms(V.data(), 0);
  // Row-major scratch of the residual check: X = M^-1/2 V_res and K X.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Xr, KXr;
  SparseMatrix Kcompressed;
  const SparseMatrix* Kc = &K;
  if (!K.isCompressed()) {
    Kcompressed = K;
    Kcompressed.makeCompressed();
    Kc = &Kcompressed;
  }
  // The nev wanted Ritz pairs (indices into theta), ascending in w^2.
  std::vector<int> order;
  auto wanted_ascending = [&]() {
    order.assign(sel.begin(), sel.begin() + nev);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return 1.0 / theta[a] < 1.0 / theta[b]; });
  };
  // The Ritz vectors y = V_k s of `order` in place, V(:, 0:nev) = V_k Ssel
  // in row panels (the residual block V(:, k:k+p) is untouched); returns
  // |M^1/2 y| of each (unit |y|), exactly.  ritz_output() then makes them
  // the result, phi = M^-1/2 y.
  Eigen::MatrixXd Ssel;
  auto ritz_in_place = [&]() {
    const double tv = cpu_now();
    Ssel.resize(k, nev);
    for (int q = 0; q < nev; ++q) Ssel.col(q) = S.col(order[q]);
    constexpr int panel = 2048;
    tmp.resize(panel, nev);
    Eigen::VectorXd mu2 = Eigen::VectorXd::Zero(nev);
    for (int r0 = 0; r0 < n; r0 += panel) {
      const int rows = std::min(panel, n - r0);
      gemm('N', 'N', rows, nev, k, 1.0, V.data() + r0, n, Ssel.data(), k, 0.0, tmp.data(), panel);
      V.block(r0, 0, rows, nev) = tmp.topRows(rows);
      for (int q = 0; q < nev; ++q) {
        const double* y = tmp.col(q).data();
        double a = 0.0;
        for (int i = 0; i < rows; ++i) a += m[r0 + i] * y[i] * y[i];
        mu2[q] += a;
      }
    }
    t_vec += cpu_now() - tv;
    return Eigen::VectorXd(mu2.cwiseSqrt());
  };
  auto ritz_output = [&]() {
    const double tv = cpu_now();
    out.omega2.resize(nev);
    for (int q = 0; q < nev; ++q) out.omega2[q] = sigma + 1.0 / theta[order[q]];
    V.leftCols(nev).array().colwise() *= s.array();
    vstore.conservativeResize(n, nev);
    out.vectors.swap(vstore);
    t_vec += cpu_now() - tv;
  };
  // The Krylov-Schur relation (A - sigma I)^-1 V_k = V_k H_k + V_{k+p} H_res
  // holds after every block, so convergence is checked every few blocks
  // (Rayleigh-Ritz of a k x k matrix, ~10 ms) as well as before a restart:
  // the last cycle stops as soon as the last mode has converged.
  //
  // Convergence test: the residual the solver returns, estimated from that
  // relation (docs/theory.md, "Block Lanczos").  For a Ritz pair (theta,
  // y = V_k s) the shift-inverted residual is r = V_res c, c = H_res s_(last p),
  // and with w^2 = sigma + 1/theta, phi = M^-1/2 y,
  //   K phi - w^2 M phi = M^1/2 (A y - w^2 y) = -M^1/2 (A - sigma I) r / theta
  //                     = -(K X - sigma M X) c / theta,   X = M^-1/2 V_res,
  //   |K phi| >= |w^2| |M^1/2 y| - |K phi - w^2 M phi|,
  // so with Z = K X - sigma M X (one sparse product with p columns) and
  // G = Z^T Z (p x p), every pair's residual |K phi - w^2 M phi| / |K phi|
  // is at most sqrt(c^T G c) / (|theta| (|w^2| mu - sqrt(c^T G c) / |theta|))
  // with mu = |M^1/2 y| (exact in exact arithmetic; the returned residuals
  // differ from it by round-off, ~1e-14).  mu is first estimated from the
  // mass norms of the basis columns (sum_j s_j^2 |M^1/2 v_j|^2); when every
  // pair passes, the Ritz vectors are formed, mu is computed from them and
  // the test repeated: the solve stops only when it holds with the exact mu.
  // The shift-inverted residual |c| / |theta| only screens the checks: the
  // product with K is formed once it is <= 1e3 x tolerance for every pair
  // (the factor between the two was 0.1-300 on the window benchmark).
  // Computing K phi in floating point leaves a relative residual of about
  // eps |A| / |w^2|, so a pair with |w^2| < eps |A| / tolerance (|A| by
  // Gershgorin) cannot meet the test: such numerically zero modes (e.g. the
  // free motions of a rattler) are converged when the shift-inverted residual
  // is <= tolerance x |theta|, the test of the other window solvers.
  double zero_level = -1.0;
  const int check_every = 4 * p;
  int kstart = 0;
  bool formed = false;  // V(:, 0:nev) holds the Ritz vectors of `order`
  while (true) {
    formed = false;
    // Extend the basis by one block.
    k = kcur + p;
    double* W = V.col(k).data();
    const double ts = cpu_now();
    inv->solve(V.col(kcur).data(), n, p, W, n);
    t_solve += cpu_now() - ts;
    const double to = cpu_now();
    out.operations += p;
    // Block classical Gram-Schmidt against the whole basis with the QR of
    // the block folded in (Cholesky QR on the Pythagorean Gram matrix):
    // one product [V_k W]^T W gives C = V_k^T W and W^T W, so that
    // (W - V_k C)^T (W - V_k C) = W^T W - C^T C = R^T R, and
    // W <- (W - V_k C) R^-1 = W R^-1 - V_k (C R^-1) is the second product.
    // A Cholesky QR of the result (one pass over the n x p block) restores
    // orthonormality to round-off.  When a column lost more than half its
    // norm (cancellation spoils the Pythagorean Gram) or R is far from
    // well conditioned, the block takes the previous path instead: a second
    // Gram-Schmidt pass (DGKS) and a Householder QR.
    Eigen::Map<Eigen::MatrixXd> w(W, n, p);
    gemm('T', 'N', k + p, p, n, 1.0, V.data(), n, W, n, 0.0, C.data(), ldh);
    const Eigen::MatrixXd G0 = C.block(k, 0, p, p);
    Eigen::MatrixXd G1 = G0;
    G1.noalias() -= C.topRows(k).transpose() * C.topRows(k);
    bool lost = false;
    for (int q = 0; q < p; ++q) lost = lost || !(G1(q, q) >= 0.25 * G0(q, q));
    bool fused = !lost;
    Eigen::LLT<Eigen::MatrixXd> llt;
    if (fused) {
      llt.compute(0.5 * (G1 + G1.transpose()));
      R = llt.matrixU();
      const Eigen::ArrayXd d = R.diagonal().array().abs();
      fused = llt.info() == Eigen::Success && d.minCoeff() > 1e-4 * d.maxCoeff();
    }
    H.block(0, kcur, k, p) = C.topRows(k);
    if (fused) {
      auto Ru = R.triangularView<Eigen::Upper>();
      Ru.solveInPlace<Eigen::OnTheRight>(w);
      C2.topRows(k) = C.topRows(k);
      Eigen::Block<Eigen::MatrixXd> c2 = C2.topRows(k);
      Ru.solveInPlace<Eigen::OnTheRight>(c2);
      gemm('N', 'N', n, p, k, -1.0, V.data(), n, C2.data(), ldh, 1.0, W, n);
      const double tq = cpu_now();
      t_orth += tq - to;
      // Cholesky QR of the result: W = W2 R2, R <- R2 R.
      Eigen::MatrixXd G2(p, p);
      gemm('T', 'N', p, p, n, 1.0, W, n, W, n, 0.0, G2.data(), p);
      llt.compute(G2);
      if (llt.info() == Eigen::Success) {
        const Eigen::MatrixXd R2 = llt.matrixU();
        R2.triangularView<Eigen::Upper>().solveInPlace<Eigen::OnTheRight>(w);
        R = (R2 * R).eval();
        R.triangularView<Eigen::StrictlyLower>().setZero();
      } else {
        Eigen::MatrixXd R1 = R;
        orthonormalise(W, n, p, qr, Q, R);
        R = (R * R1).eval();
      }
      H.block(k, kcur, p, p) = R;
      mass_norms(W, k);
      t_qr += cpu_now() - tq;
    } else {
      gemm('N', 'N', n, p, k, -1.0, V.data(), n, C.data(), ldh, 1.0, W, n);
      if (lost) {
        gemm('T', 'N', k, p, n, 1.0, V.data(), n, W, n, 0.0, C2.data(), ldh);
        gemm('N', 'N', n, p, k, -1.0, V.data(), n, C2.data(), ldh, 1.0, W, n);
        H.block(0, kcur, k, p) += C2.topRows(k);
        ++reorth;
      }
      const double tq = cpu_now();
      t_orth += tq - to;
      orthonormalise(W, n, p, qr, Q, R);
      H.block(k, kcur, p, p) = R;
      mass_norms(W, k);
      t_qr += cpu_now() - tq;
      ++householder;
    }
    kcur = k;
    // estimate: this cycle converges half of what is left
    progress(done_before + 0.5 * (1.0 - done_before) * double(k - kstart) / double(std::max(1, mmax - kstart)));
    const bool full = kcur + p > mmax;
    if (!full && ((k - kstart) % check_every != 0 || k < nev + p)) continue;
    const double tr = cpu_now();
    // Rayleigh-Ritz on the projected (symmetrised) matrix.
    const Eigen::MatrixXd T = 0.5 * (H.topLeftCorner(k, k) + H.topLeftCorner(k, k).transpose());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(T);
    theta = es.eigenvalues();
    S = es.eigenvectors();
    sel.resize(k);
    for (int i = 0; i < k; ++i) sel[i] = i;
    std::sort(sel.begin(), sel.end(), [&](int a, int b) { return std::abs(theta[a]) > std::abs(theta[b]); });
    const Eigen::MatrixXd Hres = H.block(k, k - p, p, p);
    wanted_ascending();
    Eigen::MatrixXd Cres(p, nev);  // c of each wanted pair
    Eigen::VectorXd rshift(nev);
    double worst_shift = 0.0;
    nconv = 0;
    for (int q = 0; q < nev; ++q) {
      const int i = order[q];
      Cres.col(q) = Hres * S.block(k - p, i, p, 1);
      rshift[q] = Cres.col(q).norm() / std::abs(theta[i]);
      worst_shift = std::max(worst_shift, rshift[q]);
      if (rshift[q] <= r.tolerance) ++nconv;  // progress only, until the residual estimate is formed
    }
    t_rr += cpu_now() - tr;
    double worst = -1.0;  // worst estimated residual |K phi - w^2 M phi| / |K phi|, when formed
    bool accept = false;
    if (worst_shift <= 1e3 * r.tolerance) {
      const double tt = cpu_now();
      ++residual_checks;
      if (zero_level < 0.0) zero_level = std::numeric_limits<double>::epsilon() * gershgorin(*Kc, s) / r.tolerance;
      Xr.resize(n, p);
      KXr.setZero(n, p);
      for (int i = 0; i < n; ++i)
        for (int q = 0; q < p; ++q) Xr(i, q) = s[i] * V(i, k + q);
      sparse_times_rows(*Kc, Xr.data(), KXr.data(), p);
      for (int i = 0; i < n; ++i)
        for (int q = 0; q < p; ++q) KXr(i, q) -= sigma * m[i] * Xr(i, q);
      const Eigen::MatrixXd G = KXr.transpose() * KXr;
      Eigen::VectorXd num(nev);
      for (int q = 0; q < nev; ++q)
        num[q] = std::sqrt(std::max(0.0, Cres.col(q).dot(G * Cres.col(q)))) / std::abs(theta[order[q]]);
      auto test = [&](const Eigen::VectorXd& mu) {
        nconv = 0;
        worst = 0.0;
        for (int q = 0; q < nev; ++q) {
          const double lam = std::abs(sigma + 1.0 / theta[order[q]]);
          if (lam < zero_level) {  // numerically zero mode: the shift-inverted test
            nconv += rshift[q] <= r.tolerance;
            continue;
          }
          const double den = lam * mu[q] - num[q];
          const double est = den > 0.0 ? num[q] / den : 1e300;
          worst = std::max(worst, est);
          if (est <= r.tolerance) ++nconv;
        }
      };
      Eigen::VectorXd mu(nev);
      for (int q = 0; q < nev; ++q) {
        double a = 0.0;
        for (int j = 0; j < k; ++j) a += S(j, order[q]) * S(j, order[q]) * vmass[j];
        mu[q] = std::sqrt(a);
      }
      test(mu);
      t_test += cpu_now() - tt;
      if (nconv == nev) {
        ++vector_checks;
        const Eigen::VectorXd mu_exact = ritz_in_place();
        test(mu_exact);
        accept = nconv == nev;
        if (!accept) {
          // The basis now starts with the nev Ritz vectors: go on from a
          // thick restart that keeps just them and the residual block.
          std::copy_n(V.col(k).data(), std::size_t(n) * p, V.col(nev).data());
          std::copy_n(vmass.begin() + k, p, vmass.begin() + nev);
          for (int q = 0; q < nev; ++q) vmass[q] = mu_exact[q] * mu_exact[q];
          const Eigen::MatrixXd coupling = Hres * Ssel.bottomRows(p);
          H.setZero();
          for (int q = 0; q < nev; ++q) H(q, q) = theta[order[q]];
          H.block(nev, 0, p, nev) = coupling;
          kcur = kstart = nev;
          ++cycles;
          if (debug) std::fprintf(stderr, "block: residual test failed on the formed Ritz vectors (worst %.2e); restart from them\n", worst);
          formed = true;
          if (cycles >= r.max_iterations) break;
          continue;
        }
      }
    }
    if (debug && (full || accept))
      std::fprintf(stderr, "block cycle %d: k %d, converged %d/%d, solves %ld, worst shift-inverted %.2e, residual %.2e; CPU: solve %.2f s, orth %.2f s (%d second passes, %d Householder), qr %.2f s, rr %.2f s, restart %.2f s, test %.2f s (%d), vectors %.2f s (%d)\n",
                   cycles + 1, k, nconv, nev, out.operations, worst_shift, worst, t_solve, t_orth, reorth, householder, t_qr, t_rr,
                   t_restart, t_test, residual_checks, t_vec, vector_checks);
    if (accept) {
      converged = true;
      ++cycles;
      break;
    }
    if (!full) continue;
    ++cycles;
    done_before = std::max(done_before + 0.5 * (1.0 - done_before), double(nconv) / nev);
    progress(done_before);
    if (cycles >= r.max_iterations) break;
    // Thick restart: keep the nkeep Ritz vectors of largest |theta| and the
    // residual block; V(:, 0:nkeep) = V(:, 0:k) S_k in row panels.
    const double tx = cpu_now();
    Eigen::MatrixXd Sk(k, nkeep);
    Eigen::VectorXd tk(nkeep);
    for (int q = 0; q < nkeep; ++q) {
      Sk.col(q) = S.col(sel[q]);
      tk[q] = theta[sel[q]];
    }
    constexpr int panel = 2048;
    tmp.resize(panel, nkeep);
    std::vector<double> kept_mass(nkeep, 0.0);
    for (int r0 = 0; r0 < n; r0 += panel) {
      const int rows = std::min(panel, n - r0);
      gemm('N', 'N', rows, nkeep, k, 1.0, V.data() + r0, n, Sk.data(), k, 0.0, tmp.data(), panel);
      V.block(r0, 0, rows, nkeep) = tmp.topRows(rows);
      for (int q = 0; q < nkeep; ++q) {
        const double* x = tmp.col(q).data();
        double a = 0.0;
        for (int i = 0; i < rows; ++i) a += m[r0 + i] * x[i] * x[i];
        kept_mass[q] += a;
      }
    }
    std::copy_n(V.col(k).data(), std::size_t(n) * p, V.col(nkeep).data());
    std::copy_n(vmass.begin() + k, p, vmass.begin() + nkeep);
    std::copy(kept_mass.begin(), kept_mass.end(), vmass.begin());
    const Eigen::MatrixXd coupling = Hres * Sk.bottomRows(p);
    H.setZero();
    H.topLeftCorner(nkeep, nkeep).diagonal() = tk;
    H.block(nkeep, 0, p, nkeep) = coupling;
    kcur = kstart = nkeep;
    t_restart += cpu_now() - tx;
  }
  out.iterations = cycles;
  if (!converged) {
    out.status = ModeStatus::not_converged;
    out.message = not_converged(r, "block", nconv, sigma);
    // the nev Ritz pairs of the last check, ascending in w^2
    if (!formed) {
      wanted_ascending();
      ritz_in_place();
    }
  }
  ritz_output();
  if (debug) std::fprintf(stderr, "block solver: vectors %.2f s (CPU), total %.2f s (wall)\n", t_vec, since(tf));
  return out;
}

}  // namespace

}  // namespace grainwave
