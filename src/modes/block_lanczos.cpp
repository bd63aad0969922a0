// The block window solver: block shift-invert Lanczos with thick restarts
// in Krylov-Schur form (docs/theory.md section 7), in the shape of Spectra's
// SymEigsBase::compute().  The operator is make_shift_inverse's
// (layer_factor.cpp); the orthogonalisation is block_orthogonalise.cpp's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <memory>
#include <random>

#include "block_orthogonalise.hpp"
#include "grainwave/util/memory.hpp"
#include "grainwave/util/timer.hpp"
#include "lapack.hpp"
#include "layer_factor.hpp"
#include "solvers.hpp"

namespace grainwave::modes_internal {

namespace {

/// Block size p, the basis size mmax at which a cycle restarts, and the
/// nkeep Ritz vectors a thick restart keeps.
struct Sizes {
  int p, mmax, nkeep;
};

Sizes choose_sizes(const ModeRequest& r, int n) {
  const int nev = r.nev;
  // Block of 8 for 100 modes: smaller blocks converge in fewer solves
  // (docs/performance.md, "Modes route"), and 8 right-hand sides already
  // keep the layer solves near memory speed.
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
  return {p, mmax, std::min(mmax - p, nev + (9 * (mmax - nev)) / 20)};
}

/// CPU seconds of the solver's parts and its counters, printed on stderr
/// when GRAINWAVE_DEBUG_MODES is set.
struct BlockStats {
  double solve = 0, orth = 0, qr = 0, rr = 0, restart = 0, test = 0, vectors = 0;
  int reorth = 0, householder = 0, residual_checks = 0, vector_checks = 0;
  void print(const char* head) const {
    std::fprintf(stderr, "%s; CPU: solve %.2f s, orth %.2f s (%d second passes, %d Householder), qr %.2f s, rr %.2f s, restart %.2f s, test %.2f s (%d), vectors %.2f s (%d)\n",
                 head, solve, orth, reorth, householder, qr, rr, restart, test, residual_checks, vectors, vector_checks);
  }
};

/// Adds the CPU seconds of its scope to one of BlockStats' timers.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& total) : total_(total), t0_(cpu_seconds()) {}
  ~ScopedTimer() { total_ += cpu_seconds() - t0_; }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& total_;
  double t0_;
};

/// The convergence test: the residual the solver returns, estimated from the
/// Krylov-Schur relation (A - sigma I)^-1 V_k = V_k H_k + V_res H_res
/// (docs/theory.md section 7).  For a Ritz pair (theta, y = V_k s) the
/// shift-inverted residual is r = V_res c, c = H_res s_(last p), and with
/// w^2 = sigma + 1/theta, phi = M^-1/2 y,
///   K phi - w^2 M phi = M^1/2 (A y - w^2 y) = -M^1/2 (A - sigma I) r / theta
///                     = -(K X - sigma M X) c / theta,   X = M^-1/2 V_res,
///   |K phi| >= |w^2| |M^1/2 y| - |K phi - w^2 M phi|,
/// so with Z = K X - sigma M X (one sparse product with p columns) and
/// G = Z^T Z (p x p), every pair's residual |K phi - w^2 M phi| / |K phi|
/// is at most sqrt(c^T G c) / (|theta| (|w^2| mu - sqrt(c^T G c) / |theta|))
/// with mu = |M^1/2 y| (exact in exact arithmetic; the returned residuals
/// differ from it by round-off, ~1e-14).
/// Computing K phi in floating point leaves a relative residual of about
/// eps |A| / |w^2|, so a pair with |w^2| < zero_level = eps |A| / tolerance
/// (|A| by Gershgorin) cannot meet the test: such numerically zero modes
/// (e.g. the free motions of a rattler) are converged when the
/// shift-inverted residual is <= tolerance x |theta|, the test of the other
/// window solvers.
class ResidualTest {
 public:
  ResidualTest(const SparseMatrix& K, const Eigen::VectorXd& m, const Eigen::VectorXd& s, double sigma, double tol)
      : K_(K), m_(m), s_(s), sigma_(sigma), tol_(tol) {}

  /// num_q = sqrt(c_q^T G c_q) / |theta_q| for the residual block Vres
  /// (n x p, column-major), the columns c_q of Cres and theta_q.
  void prepare(const double* Vres, int p, const Eigen::MatrixXd& Cres, const Eigen::VectorXd& theta) {
    const int n = int(K_.rows());
    if (zero_level_ < 0.0) zero_level_ = std::numeric_limits<double>::epsilon() * gershgorin_bound(K_, m_) / tol_;
    Xr_.resize(n, p);
    KXr_.setZero(n, p);
    for (int i = 0; i < n; ++i)
      for (int q = 0; q < p; ++q) Xr_(i, q) = s_[i] * Vres[std::size_t(q) * n + i];
    sparse_times_rows(K_, Xr_.data(), KXr_.data(), p);
    for (int i = 0; i < n; ++i)
      for (int q = 0; q < p; ++q) KXr_(i, q) -= sigma_ * m_[i] * Xr_(i, q);
    const Eigen::MatrixXd G = KXr_.transpose() * KXr_;
    num_.resize(Cres.cols());
    for (int q = 0; q < Cres.cols(); ++q)
      num_[q] = std::sqrt(std::max(0.0, Cres.col(q).dot(G * Cres.col(q)))) / std::abs(theta[q]);
  }

  /// Pairs that pass with mass norms mu (theta, rshift: of the same pairs as
  /// prepare); `worst` is the largest estimate of the pairs tested by it.
  int converged(const Eigen::VectorXd& mu, const Eigen::VectorXd& theta, const Eigen::VectorXd& rshift,
                double& worst) const {
    int nconv = 0;
    worst = 0.0;
    for (int q = 0; q < mu.size(); ++q) {
      const double lam = std::abs(sigma_ + 1.0 / theta[q]);
      if (lam < zero_level_) {  // numerically zero mode: the shift-inverted test
        nconv += rshift[q] <= tol_;
        continue;
      }
      const double den = lam * mu[q] - num_[q];
      const double est = den > 0.0 ? num_[q] / den : 1e300;
      worst = std::max(worst, est);
      if (est <= tol_) ++nconv;
    }
    return nconv;
  }

 private:
  const SparseMatrix& K_;
  const Eigen::VectorXd &m_, &s_;
  double sigma_, tol_;
  double zero_level_ = -1.0;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Xr_, KXr_;  // X = M^-1/2 V_res, K X
  Eigen::VectorXd num_;
};

/// Block shift-invert Lanczos with full reorthogonalisation and thick
/// restarts, Krylov-Schur form.  One cycle extends the basis V block by
/// block (p solves at a time), checks convergence every few blocks
/// (Rayleigh-Ritz of a k x k matrix, cheap against a block of solves) and, when the basis is full,
/// restarts from the nkeep Ritz vectors of largest |theta| and the residual
/// block.  The relation (A - sigma I)^-1 V_k = V_k H_k + V_{k+p} H_res
/// holds after every block, so the last cycle stops as soon as its last
/// mode has converged.
class BlockKrylovSchur {
 public:
  BlockKrylovSchur(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, ProgressThrottle& progress);
  Modes solve();

 private:
  const SparseMatrix& K_;  // compressed
  const Eigen::VectorXd& m_;
  const ModeRequest& r_;
  ProgressThrottle& progress_;
  const bool debug_ = std::getenv("GRAINWAVE_DEBUG_MODES") != nullptr;
  const int n_, nev_;
  const Eigen::VectorXd s_;  // M^-1/2
  const Sizes z_;
  const int p_, ldh_;
  const double sigma_;
  const Stopwatch clock_;
  Modes out_;
  std::unique_ptr<BlockInverse> inv_;
  ResidualTest residual_;
  BlockOrthogonaliser orth_;
  BlockStats stats_;
  // The basis V (n x (mmax + p)) is an Eigen matrix so that the Ritz
  // vectors, formed in place in its first nev columns, become out.vectors
  // without a fresh array to touch: conservativeResize shrinks it by realloc.
  Eigen::MatrixXd V_, H_;
  // Mass-weighted squared norm |M^1/2 v_j|^2 of every basis column, for the
  // convergence estimate (one pass over each new block).
  std::vector<double> vmass_;
  // Rayleigh-Ritz: theta, S; sel orders them by |theta|, descending; order
  // holds the nev wanted (indices into theta), ascending in w^2.
  Eigen::VectorXd theta_;
  Eigen::MatrixXd S_, Hres_, Cres_, tmp_;
  std::vector<int> sel_, order_;
  Eigen::VectorXd theta_wanted_, rshift_;
  double worst_shift_ = 0.0, worst_ = -1.0;
  int kcur_ = 0, k_ = 0, kstart_ = 0, nconv_ = 0, cycles_ = 0;
  double done_before_ = 0.0;  // progress estimate at the start of the cycle
  bool formed_ = false;       // V(:, 0:nev) holds the Ritz vectors of order_
  bool converged_ = false;

  enum class Check { open, accepted, restarted };
  void start_basis();
  void extend();
  void orthogonalise_block();
  bool check_due(bool full) const { return full || ((k_ - kstart_) % (4 * p_) == 0 && k_ >= nev_ + p_); }
  void rayleigh_ritz();
  Check check_convergence();
  void wanted_ascending();
  void mass_norms(const double* X, int j0);
  Eigen::VectorXd apply_in_panels(const Eigen::MatrixXd& Sx);
  Eigen::VectorXd form_ritz_vectors();
  void restart_from_ritz(const Eigen::VectorXd& mu);
  void thick_restart();
  void reset_relation(int keep, const Eigen::VectorXd& diagonal, const Eigen::MatrixXd& Sx);
  void print_cycle(const char* what) const;
  Modes output();
};

BlockKrylovSchur::BlockKrylovSchur(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r,
                                   ProgressThrottle& progress)
    : K_(K), m_(m), r_(r), progress_(progress), n_(int(K.rows())), nev_(r.nev),
      // A = M^-1/2 K M^-1/2 is never formed: the factor scales the entries
      // of K as it reads them.
      s_(m.cwiseSqrt().cwiseInverse()), z_(choose_sizes(r, n_)), p_(z_.p), ldh_(z_.mmax + z_.p),
      sigma_(shift_of(r, K, m)), residual_(K, m, s_, sigma_, r.tolerance), orth_(n_, ldh_, p_) {
  out_.sigma = sigma_;
  inv_ = make_shift_inverse(K, m, s_, r, sigma_, out_.solver);
  out_.factor_seconds = clock_.seconds();
  progress_(0.0);
  V_.resize(n_, z_.mmax + p_);
  advise_huge(V_.data(), std::size_t(n_) * (z_.mmax + p_) * sizeof(double));
  H_ = Eigen::MatrixXd::Zero(ldh_, z_.mmax);
  vmass_.assign(std::size_t(z_.mmax + p_), 0.0);
}

Modes BlockKrylovSchur::solve() {
  start_basis();
  while (true) {
    formed_ = false;
    extend();
    orthogonalise_block();
    const bool full = kcur_ + p_ > z_.mmax;
    if (!check_due(full)) continue;
    rayleigh_ritz();
    const Check c = check_convergence();
    if (c == Check::restarted) {
      if (cycles_ >= r_.max_iterations) break;
      continue;
    }
    if (debug_ && (full || c == Check::accepted)) print_cycle("block cycle");
    if (c == Check::accepted) {
      converged_ = true;
      ++cycles_;
      break;
    }
    if (!full) continue;
    ++cycles_;
    done_before_ = std::max(done_before_ + 0.5 * (1.0 - done_before_), double(nconv_) / nev_);
    progress_(done_before_);
    if (cycles_ >= r_.max_iterations) break;
    thick_restart();
  }
  return output();
}

void BlockKrylovSchur::start_basis() {
  std::mt19937_64 gen(r_.seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (long i = 0; i < long(n_) * p_; ++i) V_.data()[i] = U(gen);
  householder_qr(V_.data(), orth_);
  mass_norms(V_.data(), 0);
}

/// V(:, k:k+p) = (A - sigma I)^-1 V(:, kcur:kcur+p).
void BlockKrylovSchur::extend() {
  k_ = kcur_ + p_;
  ScopedTimer t(stats_.solve);
  inv_->solve(V_.col(kcur_).data(), n_, p_, V_.col(k_).data(), n_);
  out_.operations += p_;
}

/// Block classical Gram-Schmidt of the new block against the whole basis
/// with its QR folded in (fused Cholesky QR); when a column lost more than
/// half its norm or R is far from well conditioned, DGKS and Householder.
void BlockKrylovSchur::orthogonalise_block() {
  double* W = V_.col(k_).data();
  bool lost = false, fused = false;
  {
    ScopedTimer t(stats_.orth);
    fused = cholesky_qr_fused(V_.data(), k_, W, orth_, lost);
    if (!fused) dgks(V_.data(), k_, W, orth_, lost);
  }
  H_.block(0, kcur_, k_, p_) = orth_.C.topRows(k_);
  {
    ScopedTimer t(stats_.qr);
    if (fused) {
      cholesky_qr_repeat(W, orth_);
    } else {
      householder_qr(W, orth_);
      stats_.reorth += lost;
      ++stats_.householder;
    }
    H_.block(k_, kcur_, p_, p_) = orth_.R;
    mass_norms(W, k_);
  }
  kcur_ = k_;
  // estimate: this cycle converges half of what is left
  progress_(done_before_ + 0.5 * (1.0 - done_before_) * double(k_ - kstart_) / double(std::max(1, z_.mmax - kstart_)));
}

/// Ritz pairs of the projected (symmetrised) matrix, and the shift-inverted
/// residual |c| / |theta| of the wanted ones.
void BlockKrylovSchur::rayleigh_ritz() {
  ScopedTimer t(stats_.rr);
  const int k = k_;
  const Eigen::MatrixXd T = 0.5 * (H_.topLeftCorner(k, k) + H_.topLeftCorner(k, k).transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(T);
  theta_ = es.eigenvalues();
  S_ = es.eigenvectors();
  sel_.resize(k);
  for (int i = 0; i < k; ++i) sel_[i] = i;
  std::sort(sel_.begin(), sel_.end(), [&](int a, int b) { return std::abs(theta_[a]) > std::abs(theta_[b]); });
  Hres_ = H_.block(k, k - p_, p_, p_);
  wanted_ascending();
  Cres_.resize(p_, nev_);  // c of each wanted pair
  rshift_.resize(nev_);
  worst_shift_ = 0.0;
  nconv_ = 0;
  for (int q = 0; q < nev_; ++q) {
    const int i = order_[q];
    Cres_.col(q) = Hres_ * S_.block(k - p_, i, p_, 1);
    rshift_[q] = Cres_.col(q).norm() / std::abs(theta_[i]);
    worst_shift_ = std::max(worst_shift_, rshift_[q]);
    if (rshift_[q] <= r_.tolerance) ++nconv_;  // progress only, until the residual estimate is formed
  }
}

/// ResidualTest once every pair's shift-inverted residual is <= 1e3 x
/// tolerance (the factor between the two: docs/performance.md, "Window"),
/// with mu first estimated from the mass norms of the basis
/// columns (sum_j s_j^2 |M^1/2 v_j|^2); when every pair passes, the Ritz
/// vectors are formed and the test repeated with their exact mu: the solve
/// stops only when it holds with the exact mu.
BlockKrylovSchur::Check BlockKrylovSchur::check_convergence() {
  worst_ = -1.0;
  if (worst_shift_ > 1e3 * r_.tolerance) return Check::open;
  Eigen::VectorXd mu(nev_);
  {
    ScopedTimer t(stats_.test);
    ++stats_.residual_checks;
    residual_.prepare(V_.col(k_).data(), p_, Cres_, theta_wanted_);
    for (int q = 0; q < nev_; ++q) {
      double a = 0.0;
      for (int j = 0; j < k_; ++j) a += S_(j, order_[q]) * S_(j, order_[q]) * vmass_[j];
      mu[q] = std::sqrt(a);
    }
    nconv_ = residual_.converged(mu, theta_wanted_, rshift_, worst_);
  }
  if (nconv_ != nev_) return Check::open;
  ++stats_.vector_checks;
  const Eigen::VectorXd mu_exact = form_ritz_vectors();
  nconv_ = residual_.converged(mu_exact, theta_wanted_, rshift_, worst_);
  if (nconv_ == nev_) return Check::accepted;
  restart_from_ritz(mu_exact);
  return Check::restarted;
}

void BlockKrylovSchur::wanted_ascending() {
  order_.assign(sel_.begin(), sel_.begin() + nev_);
  std::sort(order_.begin(), order_.end(), [&](int a, int b) { return 1.0 / theta_[a] < 1.0 / theta_[b]; });
  theta_wanted_.resize(nev_);
  for (int q = 0; q < nev_; ++q) theta_wanted_[q] = theta_[order_[q]];
}

void BlockKrylovSchur::mass_norms(const double* X, int j0) {
  for (int q = 0; q < p_; ++q) {
    const double* x = X + std::size_t(q) * n_;
    double a = 0.0;
    for (int i = 0; i < n_; ++i) a += m_[i] * x[i] * x[i];
    vmass_[j0 + q] = a;
  }
}

/// V(:, 0:c) = V(:, 0:k) Sx (Sx of shape k x c) in row panels, in place
/// (the residual block V(:, k:k+p) is untouched); returns |M^1/2 y|^2 of
/// each new column y.
Eigen::VectorXd BlockKrylovSchur::apply_in_panels(const Eigen::MatrixXd& Sx) {
  const int c = int(Sx.cols());
  constexpr int panel = 2048;
  tmp_.resize(panel, c);
  Eigen::VectorXd mass2 = Eigen::VectorXd::Zero(c);
  for (int r0 = 0; r0 < n_; r0 += panel) {
    const int rows = std::min(panel, n_ - r0);
    gemm('N', 'N', rows, c, k_, 1.0, V_.data() + r0, n_, Sx.data(), k_, 0.0, tmp_.data(), panel);
    V_.block(r0, 0, rows, c) = tmp_.topRows(rows);
    for (int q = 0; q < c; ++q) {
      const double* y = tmp_.col(q).data();
      double a = 0.0;
      for (int i = 0; i < rows; ++i) a += m_[r0 + i] * y[i] * y[i];
      mass2[q] += a;
    }
  }
  return mass2;
}

/// The Ritz vectors y = V_k s of order_ in V(:, 0:nev), unit |y|; returns
/// |M^1/2 y| of each, exactly.  output() makes them the result, phi = M^-1/2 y.
Eigen::VectorXd BlockKrylovSchur::form_ritz_vectors() {
  ScopedTimer t(stats_.vectors);
  Eigen::MatrixXd Ssel(k_, nev_);
  for (int q = 0; q < nev_; ++q) Ssel.col(q) = S_.col(order_[q]);
  const Eigen::VectorXd mu = apply_in_panels(Ssel).cwiseSqrt();
  formed_ = true;
  return mu;
}

/// The relation after a restart that keeps `keep` Ritz vectors (coefficients
/// Sx, values `diagonal`): V(:, keep:keep+p) = residual block, H = diag,
/// coupling H_res Sx(last p rows).
void BlockKrylovSchur::reset_relation(int keep, const Eigen::VectorXd& diagonal, const Eigen::MatrixXd& Sx) {
  std::copy_n(V_.col(k_).data(), std::size_t(n_) * p_, V_.col(keep).data());
  std::copy_n(vmass_.begin() + k_, p_, vmass_.begin() + keep);
  const Eigen::MatrixXd coupling = Hres_ * Sx.bottomRows(p_);
  H_.setZero();
  H_.topLeftCorner(keep, keep).diagonal() = diagonal;
  H_.block(keep, 0, p_, keep) = coupling;
  kcur_ = kstart_ = keep;
}

/// The residual test failed on the formed Ritz vectors: go on from a thick
/// restart that keeps just them and the residual block.
void BlockKrylovSchur::restart_from_ritz(const Eigen::VectorXd& mu) {
  Eigen::MatrixXd Ssel(k_, nev_);
  for (int q = 0; q < nev_; ++q) Ssel.col(q) = S_.col(order_[q]);
  reset_relation(nev_, theta_wanted_, Ssel);
  for (int q = 0; q < nev_; ++q) vmass_[q] = mu[q] * mu[q];
  ++cycles_;
  if (debug_) std::fprintf(stderr, "block: residual test failed on the formed Ritz vectors (worst %.2e); restart from them\n", worst_);
  formed_ = true;
}

/// Keep the nkeep Ritz vectors of largest |theta| and the residual block.
void BlockKrylovSchur::thick_restart() {
  ScopedTimer t(stats_.restart);
  const int nkeep = z_.nkeep;
  Eigen::MatrixXd Sk(k_, nkeep);
  Eigen::VectorXd tk(nkeep);
  for (int q = 0; q < nkeep; ++q) {
    Sk.col(q) = S_.col(sel_[q]);
    tk[q] = theta_[sel_[q]];
  }
  const Eigen::VectorXd kept_mass = apply_in_panels(Sk);
  reset_relation(nkeep, tk, Sk);
  std::copy(kept_mass.begin(), kept_mass.end(), vmass_.begin());
}

void BlockKrylovSchur::print_cycle(const char* what) const {
  char head[256];
  std::snprintf(head, sizeof head, "%s %d: k %d, converged %d/%d, solves %ld, worst shift-inverted %.2e, residual %.2e",
                what, cycles_ + 1, k_, nconv_, nev_, out_.operations, worst_shift_, worst_);
  stats_.print(head);
}

Modes BlockKrylovSchur::output() {
  out_.iterations = cycles_;
  if (!converged_) {
    out_.status = ModeStatus::not_converged;
    out_.message = not_converged(r_, "block", nconv_, sigma_);
    // the nev Ritz pairs of the last check, ascending in w^2
    if (!formed_) {
      wanted_ascending();
      form_ritz_vectors();
    }
  }
  {
    ScopedTimer t(stats_.vectors);
    out_.omega2.resize(nev_);
    for (int q = 0; q < nev_; ++q) out_.omega2[q] = sigma_ + 1.0 / theta_wanted_[q];
    V_.leftCols(nev_).array().colwise() *= s_.array();
    V_.conservativeResize(n_, nev_);
    out_.vectors.swap(V_);
  }
  if (debug_) {
    char head[96];
    std::snprintf(head, sizeof head, "block solver: total %.2f s (wall)", clock_.seconds());
    stats_.print(head);
  }
  return std::move(out_);
}

}  // namespace

Modes solve_block_krylov_schur(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r,
                               ProgressThrottle& progress) {
  if (K.isCompressed()) return BlockKrylovSchur(K, m, r, progress).solve();
  SparseMatrix Kc = K;
  Kc.makeCompressed();
  return BlockKrylovSchur(Kc, m, r, progress).solve();
}

}  // namespace grainwave::modes_internal
