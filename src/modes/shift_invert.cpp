// The CHOLMOD shift-invert operator (modes/shift_invert.hpp) and the two
// window solvers on it: Spectra's SymEigsShiftSolver and ARPACK-NG's
// dsaupd/dseupd in mode 3 (docs/theory.md section 7).
#include "grainwave/modes/shift_invert.hpp"

#include <arpack.h>
#include <cholmod.h>

#include <Spectra/SymEigsShiftSolver.h>
#include <algorithm>
#include <random>
#include <sstream>
#include <stdexcept>

#include "grainwave/util/timer.hpp"
#include "grainwave/util/threads.hpp"
#include "solvers.hpp"

namespace grainwave {

namespace {

/// CHOLMOD's view of the lower triangle `low` (compressed columns, sorted):
/// its values, or its pattern alone.
cholmod_sparse lower_triangle_view(SparseMatrix& low, bool values) {
  cholmod_sparse cs{};
  cs.nrow = cs.ncol = std::size_t(low.rows());
  cs.nzmax = std::size_t(low.nonZeros());
  cs.p = low.outerIndexPtr();
  cs.i = low.innerIndexPtr();
  cs.x = values ? low.valuePtr() : nullptr;
  cs.stype = -1;
  cs.itype = CHOLMOD_INT;
  cs.xtype = values ? CHOLMOD_REAL : CHOLMOD_PATTERN;
  cs.dtype = CHOLMOD_DOUBLE;
  cs.sorted = 1;
  cs.packed = 1;
  return cs;
}

}  // namespace

FactorFill symbolic_fill(const SparseMatrix& K, Ordering ordering) {
  if (K.rows() != K.cols()) throw std::invalid_argument("symbolic_fill: K must be square");
  SparseMatrix low = K.triangularView<Eigen::Lower>();
  low.makeCompressed();
  cholmod_common c;
  cholmod_start(&c);
  c.supernodal = CHOLMOD_SIMPLICIAL;
  c.nmethods = ordering == Ordering::best ? 0 : 1;
  c.method[0].ordering = ordering == Ordering::natural ? CHOLMOD_NATURAL
                         : ordering == Ordering::metis ? CHOLMOD_METIS
                                                       : CHOLMOD_AMD;
  cholmod_sparse cs = lower_triangle_view(low, false);
  cholmod_factor* L = cholmod_analyze(&cs, &c);
  const FactorFill f{c.lnz, c.fl};
  const int status = c.status;
  const bool analysed = L != nullptr;
  if (L) cholmod_free_factor(&L, &c);
  cholmod_finish(&c);
  if (!analysed)
    throw std::runtime_error("symbolic_fill: CHOLMOD analysis failed (status " + std::to_string(status) + ")");
  return f;
}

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
  SparseMatrix A = modes_internal::scaled(K, s);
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
  cholmod_sparse cs = lower_triangle_view(A, true);
  if (!impl_->L) {
    impl_->L = cholmod_analyze(&cs, &impl_->c);
    if (!impl_->L) throw std::runtime_error("CHOLMOD analyse failed (status " + std::to_string(impl_->c.status) + ")");
  }
  {
    const ScopedBoundedTeams bounded;  // CHOLMOD's team no larger than the library threads
    cholmod_factorize(&cs, impl_->L, &impl_->c);
  }
  if (impl_->c.status != CHOLMOD_OK || impl_->L->minor < impl_->L->n) {
    std::ostringstream s;
    s << "CHOLMOD LDL^T of A - sigma I failed at sigma = " << sigma << " rad^2/s^2 (status " << impl_->c.status
      << ", column " << impl_->L->minor << " of " << n_ << "): sigma is (numerically) an eigenvalue; move the target"
      << " frequency slightly";
    throw std::runtime_error(s.str());
  }
}

long CholmodShiftInvert::negative_pivots() const {
  const cholmod_factor* L = impl_->L;
  if (!L || L->is_super || L->is_ll)
    throw std::logic_error("CholmodShiftInvert::negative_pivots needs a simplicial LDL^T factor (call set_shift first)");
  // Simplicial LDL^T: the first entry of column j is D(j, j).
  const int* p = static_cast<const int*>(L->p);
  const double* x = static_cast<const double*>(L->x);
  long neg = 0;
  for (std::size_t j = 0; j < L->n; ++j) neg += x[p[j]] < 0.0;
  return neg;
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

namespace modes_internal {

namespace {

int default_ncv(const ModeRequest& r, long n) {
  int ncv = r.ncv ? r.ncv : std::max(2 * r.nev + 1, r.nev + 20);
  return int(std::min<long>(ncv, n));
}

/// CholmodShiftInvert for Spectra with a progress estimate: solves done
/// against the ~1.5 ncv a window usually needs.
struct ProgressShiftInvert {
  using Scalar = double;
  CholmodShiftInvert& op;
  ProgressThrottle& progress;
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

}  // namespace

Modes solve_spectra(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, ProgressThrottle& progress) {
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  const double sigma = shift_of(r, K, m);
  Modes out;
  out.solver = "spectra";
  out.sigma = sigma;
  CholmodShiftInvert cop(K, m, r.ordering);
  const int ncv = default_ncv(r, K.rows());
  ProgressShiftInvert op{cop, progress, 1.5 * ncv};
  const Stopwatch t0;
  Spectra::SymEigsShiftSolver<ProgressShiftInvert> eigs(op, r.nev, ncv, sigma);
  out.factor_seconds = t0.seconds();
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

Modes solve_arpack(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, ProgressThrottle& progress) {
  const Eigen::VectorXd s = m.cwiseSqrt().cwiseInverse();
  const double sigma = shift_of(r, K, m);
  Modes out;
  out.solver = "arpack";
  out.sigma = sigma;
  CholmodShiftInvert op(K, m, r.ordering);
  const Stopwatch t0;
  op.set_shift(sigma);
  out.factor_seconds = t0.seconds();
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
  if (info < 0) throw std::runtime_error("ARPACK dsaupd failed with info = " + std::to_string(info) + " for " + window_name(r));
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
  if (info2 != 0) throw std::runtime_error("ARPACK dseupd failed with info = " + std::to_string(info2) + " for " + window_name(r));
  const int k = std::min(nconv, nev);
  out.omega2 = d.head(k);
  out.vectors = s.asDiagonal() * Z.leftCols(k);
  return out;
}

}  // namespace modes_internal

}  // namespace grainwave
