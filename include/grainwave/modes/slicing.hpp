#pragma once
// Participation ratio per frequency bin without a full diagonalisation:
// spectrum slicing (docs/theory.md section 8, "Participation ratio by
// spectrum slicing").  The band [f_lo, f_hi] is cut into bins; Sylvester's
// law of inertia (the number of negative pivots of A - sigma I = L D L^T)
// counts the modes below every bin edge, so each bin's mode count is exact;
// the bins are tiled with intervals of at most modes_per_slice modes, each
// solved by the block shift-invert window solver at its midpoint (in w^2),
// and only the modes inside the interval are kept, so every mode belongs to
// one interval; the number kept must equal the interval's inertia count.
// Each interval's vectors are reduced to the frequency and participation
// ratio of its modes and dropped before the next interval.
//
// Sampling, when the band is too wide to slice fully: bin_stride = k slices
// only the bins b with b % k == 0 (the others keep their exact count, no
// PR); modes_per_bin = N takes, in a bin of more than N modes, the N modes
// nearest the bin's midpoint instead of all of them.  The mean PR of such a
// bin is then an estimate with a standard error (ParticipationBins).
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/modes/eigensolver.hpp"

namespace grainwave {

/// Number of eigenvalues w^2 < sigma of K phi = w^2 M phi [sigma in
/// rad^2/s^2], by Sylvester's law of inertia on the factor the block solver
/// would use for `r` (r.factor, r.dof_block, r.ordering: the layer factor's
/// Schur complements, counted by LDL^T, or CHOLMOD's simplicial LDL^T).
/// Throws std::runtime_error when sigma is numerically an eigenvalue.
long modes_below(const SparseMatrix& K, const Eigen::VectorXd& m, double sigma, const ModeRequest& r = {});

struct SliceOptions {
  double f_lo_hz = 0.0;       ///< bottom of the band [Hz], >= 0
  double f_hi_hz = 0.0;       ///< top of the band [Hz], > f_lo_hz
  int bins = 50;              ///< equal bins on [f_lo, f_hi], >= 1
  /// Modes per shift-invert window (>= 1): larger windows need fewer
  /// factorisations but more orthogonalisation per mode; capped at ndof / 4.
  int modes_per_slice = 64;
  /// 0: every mode of each sliced bin; N > 0: in a bin with more than N
  /// modes, the N nearest its midpoint in w^2 (one window per bin).
  int modes_per_bin = 0;
  int bin_stride = 1;         ///< slice the bins b with b % bin_stride == 0 only (>= 1)
  int histogram_bins = 20;    ///< PR histogram per bin, equal bins on [0, 1] (>= 1)
  /// Settings of each window (tolerance, block_size, factor, dof_block,
  /// seed, max_iterations, at most 40 cycles); solver, nev, target and
  /// vectors are set per slice.
  ModeRequest window;
  /// Fraction done in [0, 1] (modes of the slices done over all to compute).
  std::function<void(double)> progress;
};

/// The participation ratio per bin.  Arrays of bins have shape (bins);
/// histogram is [bins][histogram_bins] row-major.
struct ParticipationBins {
  std::vector<double> edges_hz;   ///< bin edges [Hz], shape (bins + 1)
  std::vector<long> count;        ///< modes in the bin, from the inertia (exact)
  std::vector<long> found;        ///< modes computed in the bin (= count where the bin was sliced fully)
  std::vector<double> mean_pr;    ///< mean PR of the modes found [1]; NaN where none
  /// Sample standard deviation of the PR of the modes found (n - 1 in the
  /// denominator) [1]; NaN where fewer than 2.
  std::vector<double> std_pr;
  /// Standard error of mean_pr as an estimate of the mean PR of all `count`
  /// modes of the bin [1]: 0 where every mode was found; otherwise
  /// std_pr / sqrt(n) x sqrt(1 - n / count) (a sample of n of count modes
  /// without replacement); NaN where n < 2 and n < count.
  std::vector<double> stderr_pr;
  std::vector<long> histogram;    ///< modes found per PR bin, [bins][histogram_bins]
  int histogram_bins = 0;
  std::vector<double> frequency_hz;  ///< every mode found, ascending [Hz]
  std::vector<double> pr;            ///< its participation ratio [1]
  long band_modes = 0;            ///< modes in [f_lo, f_hi) (inertia)
  long slices = 0;                ///< windows solved
  long inertia_counts = 0;        ///< factorisations for the inertia
  long solves = 0;                ///< shift-invert solves (vectors) of all windows
  int modes_per_slice = 0;        ///< as used (after the cap)
  double max_residual = 0.0;      ///< largest |K phi - w^2 M phi| / |K phi| of the modes kept
  double seconds = 0.0;           ///< wall time
  std::string estimator;          ///< "all modes", or what was sampled
};

/// PR per bin by spectrum slicing.  dofs, K, m as for the modes stage (K both
/// triangles, m the mass diagonal).  Throws std::invalid_argument on bad
/// options (the message states the range), std::runtime_error when a window
/// does not converge or does not find the modes the inertia counts (after
/// one retry with a larger window and another start vector).
ParticipationBins participation_by_slices(const DofMap& dofs, const SparseMatrix& K, const Eigen::VectorXd& m,
                                          const SliceOptions& o);

/// The per-bin part of `out` from the modes kept (w^2 [rad^2/s^2] and PR,
/// ascending in w^2): found, mean_pr, std_pr, stderr_pr, histogram,
/// frequency_hz and pr, each mode assigned to its bin by w^2 against
/// (2 pi edges_hz)^2; out.edges_hz, count and histogram_bins must be set.
/// Shared by participation_by_slices and the distributed slicing (src/mpi).
void participation_statistics(ParticipationBins& out, const std::vector<double>& omega2, const std::vector<double>& pr);

/// Throws std::invalid_argument (message "participation_by_slices: ...")
/// for options outside their ranges: the band, bins, modes per slice and
/// per bin, the stride and the histogram bins.
void validate_slice_options(const SliceOptions& o);

/// The estimator's name for the options (ParticipationBins::estimator).
std::string slice_estimator(const SliceOptions& o);

}  // namespace grainwave
