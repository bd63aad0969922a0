#pragma once
// The system of the modes stage (run/modes_stage.cpp) for the bindings: K,
// M and the grids of one prepared packing with a case's [modes] settings,
// built with the same calls in the same order, so that the DOS, S(k, f) and
// windows computed from it are the command line's to the bit.
#include <Eigen/Core>
#include <string>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/fit/kf_map.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/run/stages.hpp"

namespace grainwave::python {

struct ModesSystem {
  ModesConfig config;
  AnalysisConfig analysis;
  Packing packing;  ///< a copy of the prepared packing (the plane waves need it)
  DofMap dofs;
  SparseMatrix K;
  Eigen::VectorXd m;
  double f_bound_hz = 0.0;
  FrequencyBins bins;
  Eigen::VectorXd k;
  std::size_t rattlers = 0;
};

/// The DOS and the P and S spectral functions with their mean wavenumbers
/// and wave speeds; for a full spectrum also all frequencies and
/// participation ratios.
struct Spectra {
  std::string method;  ///< "kpm" or "full"
  Eigen::VectorXd frequency, dos, k;
  Eigen::MatrixXd S_P, S_S;
  Eigen::VectorXd mean_k_P, mean_k_S;
  SpeedFit speed_P, speed_S;
  Eigen::VectorXd full_frequency, full_participation, full_residual;
  double seconds = 0.0;
};

/// A window of modes with participation ratios and layer amplitudes.
struct ModeWindow {
  Modes modes;
  Eigen::VectorXd participation_ratio;
  Eigen::MatrixXd layer_amplitude;  ///< (nz, nmodes)
};

ModesSystem make_modes_system(const Case& c, const PreparedPacking& prep);
Spectra compute_spectra(const ModesSystem& sys);
ModeWindow compute_window(const ModesSystem& sys, int nev, double target_hz, bool lowest, const std::string& solver);

}  // namespace grainwave::python
