#pragma once
// DIR/modes.h5 (docs/output-files.md): the dataset names in one place, with
// the writer (run/modes_stage.cpp, run/ensemble.cpp) and the readers
// (run/ensemble.cpp average_modes, run/figures.cpp).  Row-major matrices;
// every dataset carries its unit.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/polarisation.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/modes/slicing.hpp"
#include "grainwave/modes/spectrum.hpp"

namespace grainwave {

/// The grid and the densities: DOS [1/Hz] and S(k, f) of P and S, [nk][nb] row-major [1/Hz].
struct ModesSpectra {
  std::vector<double> k;          ///< spectral/k [rad/m]
  std::vector<double> frequency;  ///< spectral/frequency, bin centres [Hz]
  std::vector<double> dos;        ///< dos
  std::vector<double> S_P, S_S;   ///< spectral/S_P, spectral/S_S
  const std::vector<double>& S(Polarisation p) const { return p == Polarisation::P ? S_P : S_S; }
};

/// Plane-wave dominance of one polarisation and its threshold (spectral/dominance_P|S).
struct ModesDominance {
  std::vector<double> dominance;
  double threshold = 0.0;
};

/// A list of computed modes: frequency [Hz] and participation ratio
/// (full/... for a full spectrum, window/... for a window).
struct ModeList {
  std::vector<double> frequency, participation_ratio;
};

/// The ridge of one polarisation's S(k, f) as modes.h5 stores it: the
/// velocities along it (velocity/P|S) and the crystal's closed form stored
/// beside them (NaN when none).
struct ModesVelocity {
  fit::RidgeVelocity velocity;
  double crystal_f0_hz = 0.0, crystal_speed_m_s = 0.0;
};

/// Writes modes.h5 atomically: the parts in any order, then commit().
class ModesFileWriter {
 public:
  ModesFileWriter(const std::string& path, const std::string& version, const std::string& case_text);
  /// The DOF map: particle and component (0..2 = u, 3..5 = theta) of every DOF.
  void dofs(const DofMap& dofs);
  /// spectral/k and spectral/frequency.
  void grid(const std::vector<double>& k, const std::vector<double>& frequency);
  /// dos, spectral/S_P, spectral/S_S.
  void spectra(const std::vector<double>& dos, const std::vector<double>& S_P, const std::vector<double>& S_S,
               std::size_t nk, std::size_t nb);
  void spectra(const Eigen::VectorXd& dos, const Eigen::MatrixXd& S_P, const Eigen::MatrixXd& S_S);
  /// spectral/mean_k_P|S [rad/m].
  void mean_wavenumber(Polarisation p, const Eigen::VectorXd& k_mean);
  /// spectral/dominance_P|S with its threshold attribute.
  void dominance(Polarisation p, const Eigen::VectorXd& dominance, double threshold);
  /// full/frequency, full/participation_ratio, full/residual.
  void full(const Eigen::VectorXd& frequency, const Eigen::VectorXd& participation, const Eigen::VectorXd& residual);
  /// window/frequency, residual, participation_ratio, layer_amplitude [modes][layers], vectors [dofs][modes].
  void window(const Eigen::VectorXd& frequency, const Eigen::VectorXd& residual, const Eigen::VectorXd& participation,
              const Eigen::MatrixXd& layer_amplitude, const Eigen::MatrixXd& vectors);
  /// matrices/K and matrices/M as CSR (indptr, indices, data, shape), rows
  /// and columns in the order of dofs/* (io/matrix_file.hpp).
  void matrices(const SparseMatrix& K, const Eigen::VectorXd& m, const DofMap& dofs);
  /// ridge/P|S (k, omega), sine_fit/P|S (f0, h, speed, residual, points,
  /// k_min, k_max, converged), velocity/P|S (frequency, k, phase, group,
  /// group_error; crystal_f0, crystal_speed when finite).
  void ridge(Polarisation p, const RidgeAnalysis& r, double crystal_f0_hz, double crystal_speed_m_s);
  /// participation/*: the PR per bin by spectrum slicing (edges [Hz],
  /// count, found, mean_pr, std_pr, stderr_pr, histogram [bins][H]; the
  /// modes found: frequency [Hz], pr), attributes estimator, band_modes.
  void participation(const ParticipationBins& p);
  /// typical_dos/typical, typical_dos/mean [1/Hz] on the bins (local DOS per
  /// DOF: typical = geometric, mean = arithmetic mean over the sampled
  /// particles), typical_dos/particles (packing indices), attribute floor [1/Hz].
  void typical_dos(const Eigen::VectorXd& typical, const Eigen::VectorXd& mean,
                   const std::vector<std::uint32_t>& particles, double floor);
  /// The root attribute "ensemble" of an average.
  void ensemble_note(const std::string& text);
  void commit() { file_.commit(); }

 private:
  H5File file_;
};

/// The window of modes.h5 (window/*): W modes of n DOFs, nz layers; the
/// matrices row-major as stored, layer_amplitude [nz][W], vectors [n][W].
struct ModesWindow {
  std::vector<double> frequency, residual, participation_ratio;  ///< [W] (Hz, 1, 1)
  std::vector<double> layer_amplitude;                           ///< [nz][W]
  std::vector<double> vectors;                                   ///< [n][W] kg^-1/2
  std::size_t dofs = 0, layers = 0;                              ///< n, nz
};

/// participation/* of modes.h5 (the PR per bin by slicing): bins edges
/// [nb + 1] Hz increasing, mean_pr and stderr_pr [nb] (NaN where no mode was
/// found), the modes found (frequency [Hz], pr).
struct ModesParticipation {
  std::vector<double> edges_hz, mean_pr, stderr_pr, frequency_hz, pr;
  std::vector<std::int64_t> count, found;
  std::string estimator;
};
/// nullopt when the file has no participation group.
std::optional<ModesParticipation> read_modes_participation(const std::string& path);

/// Checked: k [nk] and frequency [nb] finite, nb >= 2 increasing bin centres,
/// dos [nb], S_P and S_S [nk][nb], finite.  Throws InputError naming the file.
ModesSpectra read_modes_spectra(const std::string& path);
/// nullopt when the file has no dominance of `p` (older files).
std::optional<ModesDominance> read_modes_dominance(const std::string& path, Polarisation p);
/// velocity/P|S, checked (arrays of one length, k and frequency finite);
/// nullopt when the file has none (older files).
std::optional<ModesVelocity> read_modes_velocity(const std::string& path, Polarisation p);
/// The full spectrum's modes if present, else the window's; nullopt when neither.
/// `full` (if given) tells which it was.
std::optional<ModeList> read_mode_list(const std::string& path, bool* full = nullptr);
/// The window's modes with their vectors, checked (every array finite, the
/// shapes [W], [nz][W] and [n][W] with n the length of dofs/particle);
/// nullopt when the file has no window.
std::optional<ModesWindow> read_modes_window(const std::string& path);

}  // namespace grainwave
