#pragma once
// Normal modes of a packing: K phi = w^2 M phi with K the sparse symmetric
// stiffness of contact/stiffness.hpp and M diagonal (docs/theory.md
// sections 4 and 7; the solvers are in src/modes/).
//
// Every solver works on the symmetric standard form
//   A = M^(-1/2) K M^(-1/2),   A y = w^2 y,   phi = M^(-1/2) y,
// so the returned vectors are M-orthonormal (phi^T M phi = 1) whatever the
// solver.  Solvers:
//   dense    the dense A in LAPACK's stages (src/modes/dense_spectrum.cpp):
//            tridiagonalisation (dsytrd's panels: dlatrd + dsyr2k), the
//            tridiagonal eigenproblem (dsterf for values only; with vectors
//            dstedc, divide and conquer as in dsyevd, or dstemr, MRRR as in
//            dsyevr), back-transformation (dormtr by column blocks); O(n^3),
//            3 n^2 (divide and conquer) or 2 n^2 (MRRR) doubles with vectors.
//   banded   LAPACK dsbev (values only) / dsbevd (with vectors) on the banded
//            storage of A; K in DOF order is banded because particles are
//            stored layer by layer (bandwidth ~ 2 layers of DOFs).
//   spectra  Spectra SymEigsShiftSolver, shift-invert on a CHOLMOD simplicial
//            LDL^T factorisation of A - sigma I (= M^(-1/2) (K - sigma M)
//            M^(-1/2)), one solve per Krylov vector: the plain window solver.
//   arpack   ARPACK-NG dsaupd/dseupd, mode 3 (shift-invert), same factor.
//   block    block shift-invert Lanczos (thick restart, Krylov-Schur form)
//            with full reorthogonalisation and blocked solves (8 right-hand
//            sides per pass through the factor for 100 modes, BLAS-3
//            orthogonalisation), convergence checked every 4 blocks: the
//            fast window solver.  The factor is CHOLMOD's, or (default) a
//            dense block-tridiagonal factorisation by layer: Schur
//            complements S_t of A - sigma I inverted explicitly (LAPACK
//            dgetrf + dgetri), one block per lattice layer when every
//            coupling joins neighbouring layers; its solves use AVX-512
//            kernels when the CPU has them (util/simd.hpp: GRAINWAVE_SIMD=avx2
//            or generic chooses the plain loops of that instruction set).
// Window solvers return the nev eigenvalues w^2 nearest sigma = (2 pi
// target)^2, or the nev lowest ones (sigma slightly below 0).
#include <Eigen/Core>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/modes/shift_invert.hpp"

namespace grainwave {

enum class ModeSolver { dense, banded, spectra, arpack, block };
std::string_view to_string(ModeSolver s);
/// The dense solver's tridiagonal eigensolver with vectors (values only: dsterf).
enum class DenseMethod {
  automatic,       ///< divide_conquer when its 3 n^2 doubles fit the memory limit, else mrrr
  divide_conquer,  ///< dstedc (dsyevd's): the faster here, n^2 doubles of workspace
  mrrr,            ///< dstemr (dsyevr's): O(n) workspace
};
std::string_view to_string(DenseMethod m);
/// "dense", "banded", "spectra", "arpack", "block"; throws std::invalid_argument otherwise.
ModeSolver mode_solver_from_string(std::string_view s);

/// Factorisation behind the shift-invert solvers.
enum class ShiftFactor {
  automatic,   ///< layers if the couplings allow it and the solver is block, else cholmod
  cholmod,     ///< CHOLMOD simplicial LDL^T (indefinite allowed, no pivoting)
  layers,      ///< dense block-tridiagonal factorisation by layer (LU + inverse of each Schur complement)
};

struct ModeRequest {
  ModeSolver solver = ModeSolver::block;
  bool vectors = true;       ///< compute eigenvectors (always true internally for window solvers)
  /// Window: number of modes (1 <= nev < ndof; window solvers need
  /// nev + 1 < ncv <= ndof).  Ignored by dense/banded (full spectrum).
  int nev = 20;
  double target_hz = 0.0;    ///< centre of the window [Hz] (>= 0); ignored when lowest
  bool lowest = false;       ///< the nev lowest modes instead of those nearest target_hz
  /// Krylov subspace size: spectra/arpack: 0 -> max(2 nev + 1, nev + 20);
  /// block: the basis size at which it restarts, 0 -> max(2 nev + 4 block, nev + 8 block).
  /// Larger converges in fewer restarts/steps and costs ncv * ndof * 8 bytes.
  int ncv = 0;
  /// Convergence.  spectra, arpack: Ritz residual of the shift-inverted
  /// problem (theta = 1/(w^2 - sigma)) <= tolerance x |theta| of the pair.
  /// block: the residual it returns, |K phi - w^2 M phi| / |K phi| of every
  /// mode, <= tolerance, estimated from the Krylov relation (docs/theory.md);
  /// the factor's round-off comes on top (Modes::residual shows it).  The
  /// default 1e-11 keeps the block solver's residuals below those of the
  /// spectra route with the same number (docs/performance.md, "Window").
  double tolerance = 1e-11;
  int max_iterations = 1000; ///< restarts (spectra, arpack) or restart cycles (block)
  int block_size = 0;        ///< block solver: vectors per block, 0 -> nev / 12 clamped to 4..16
  ShiftFactor factor = ShiftFactor::automatic;
  Ordering ordering = Ordering::amd;  ///< CHOLMOD ordering
  bool check_memory = true;  ///< dense/banded: refuse when the estimate exceeds 90 % of the memory limit
  std::size_t memory_limit_bytes = 0;  ///< 0: MemAvailable of /proc/meminfo
  std::uint64_t seed = 1;    ///< random start vector(s)
  /// Layer (block) of each DOF row, nondecreasing, shape (ndof), e.g. from
  /// dof_layers(); lets the layers factor use one block per layer.  Empty:
  /// blocks of the half-bandwidth (always block-tridiagonal, but larger).
  std::vector<int> dof_block;
  /// Called with an estimate of the fraction of the solve done, in [0, 1],
  /// nondecreasing, at most ~50 times, the last time with 1.0; on the calling
  /// thread.  block: from the modes converged so far and the basis built in
  /// the current cycle; spectra, arpack: from the shift-invert solves done
  /// against the ~1.5 ncv a window usually needs (capped below 1 until done);
  /// dense, banded: 1.0 when LAPACK returns (one call, no finer steps).
  /// Empty: not called.
  std::function<void(double fraction_done)> progress;
  /// dense: the tridiagonal eigensolver (see DenseMethod).
  DenseMethod dense_method = DenseMethod::automatic;
  /// dense, banded: called at the start of each stage of the solve and
  /// during the long ones (after every panel of the tridiagonalisation, every
  /// column block of the back-transformation), on the calling thread, with
  /// the stage's number (0-based), the number of stages, its name
  /// ("reduction", "tridiagonalisation", "tridiagonal eigenproblem",
  /// "back-transformation", "banded solve") and the fraction of the stage
  /// done (work counted in flops).  Empty: not called.
  std::function<void(int stage, int stages, const char* name, double stage_fraction)> stage_progress;
};

enum class ModeStatus { ok, not_converged };

/// Result of one solve.  nmodes = frequency.size().
struct Modes {
  std::string solver;           ///< solver that produced it
  ModeStatus status = ModeStatus::ok;
  std::string message;          ///< empty when ok; else names the window and what to change
  Eigen::VectorXd omega2;       ///< eigenvalues w^2 [rad^2/s^2], ascending, shape (nmodes)
  /// f = sign(w^2) sqrt(|w^2|) / (2 pi) [Hz], shape (nmodes); negative only
  /// for round-off-negative zero modes or an unstable packing.
  Eigen::VectorXd frequency;
  /// M-orthonormal eigenvectors phi (columns), shape (ndof, nmodes); empty
  /// when not requested.  Units: phi^T M phi = 1, i.e. [kg^(-1/2)].
  Eigen::MatrixXd vectors;
  /// |K phi - w^2 M phi| / |K phi| per mode, shape (nmodes) (empty without
  /// vectors); when |K phi| is 0 (exact zero mode) the denominator is
  /// |K|_1 |phi| instead.
  Eigen::VectorXd residual;
  double sigma = 0.0;           ///< shift w^2 used [rad^2/s^2] (window solvers)
  int iterations = 0;           ///< restarts or block steps
  long operations = 0;          ///< shift-invert solves (vectors), window solvers
  double factor_seconds = 0.0;  ///< time of the factorisation
  double seconds = 0.0;         ///< total wall time
  double max_residual() const { return residual.size() ? residual.maxCoeff() : 0.0; }
  bool ok() const { return status == ModeStatus::ok; }
  /// Throws std::runtime_error(message) when not ok.
  void throw_if_failed() const;
};

/// Solve K phi = w^2 M phi.  K: symmetric, both triangles (contact/stiffness.hpp
/// assemble_stiffness), shape (n, n); m: positive diagonal of M, shape (n).
/// Throws std::invalid_argument on a bad request (the message states the
/// allowed range), std::runtime_error when a full spectrum would not fit in
/// memory (with a suggested window) or a factorisation fails.  A Krylov
/// solver that does not converge returns status not_converged with a message
/// naming target, nev and what to change (ncv, tolerance, max_iterations).
Modes solve_modes(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& request);

/// Lattice layer of each DOF row (p.layer of its particle), shape (ndof).
std::vector<int> dof_layers(const Packing& p, const DofMap& dofs);

/// Bytes a full-spectrum solve would allocate (matrix, vectors, LAPACK work);
/// dense with vectors: 3 n^2 doubles (divide_conquer, also automatic) or 2 n^2 (mrrr).
std::size_t full_spectrum_bytes(std::size_t n, std::size_t bandwidth, ModeSolver solver, bool vectors,
                                DenseMethod method = DenseMethod::automatic);

/// How a full spectrum is computed (the rule of solver = "auto",
/// docs/case-file.md; its measurements in docs/performance.md).
struct FullSpectrumPlan {
  ModeSolver solver = ModeSolver::dense;                 ///< dense or banded
  DenseMethod method = DenseMethod::divide_conquer;      ///< dense with vectors: the tridiagonal solver
  double bytes = 0.0;        ///< peak memory of its arrays [bytes] (full_spectrum_bytes)
  double cpu_seconds = 0.0;  ///< expected CPU time on one core of the calibration machine [s]
  bool fits = true;          ///< bytes <= the memory limit given
};
/// The rule: with vectors the dense solver (divide and conquer when 3 n^2
/// doubles fit `memory_limit_bytes`, else MRRR with 2 n^2; the banded dsbevd
/// is 2-3 x slower at every size measured); values only the banded dsbev when
/// its cost model (~ n^2 kd) is below the dense one (~ n^3), else dense with
/// dsterf.  `memory_limit_bytes` <= 0: no limit.  n: DOFs, kd: half-bandwidth.
FullSpectrumPlan plan_full_spectrum(std::size_t n, std::size_t kd, bool vectors, double memory_limit_bytes);
/// Expected CPU seconds [s] on one core of a full-spectrum solve (the cost
/// model behind plan_full_spectrum, calibrated in docs/performance.md), and of
/// each of its stages (reduction, tridiagonalisation, tridiagonal
/// eigenproblem, back-transformation; banded: one stage).
double full_spectrum_seconds(std::size_t n, std::size_t kd, ModeSolver solver, bool vectors, DenseMethod method);
std::vector<double> full_spectrum_stage_seconds(std::size_t n, std::size_t kd, ModeSolver solver, bool vectors,
                                                DenseMethod method);
/// MemAvailable of /proc/meminfo [bytes], or 0 when unknown.
std::size_t available_memory_bytes();
/// Half-bandwidth kd of K (max |i - j| over stored entries).
int half_bandwidth(const SparseMatrix& K);

/// |K phi - w^2 M phi| / |K phi| for each column (see Modes::residual).
Eigen::VectorXd mode_residuals(const SparseMatrix& K, const Eigen::VectorXd& m,
                               const Eigen::VectorXd& omega2, const Eigen::MatrixXd& vectors);

}  // namespace grainwave
