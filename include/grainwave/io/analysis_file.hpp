#pragma once
// DIR/analysis.h5 (docs/output-files.md): the signal analyses of a pulse
// record, the dataset names in one place with the writer
// (run/pulse_stage.cpp) and the reader (run/figures.cpp, tests).
#include <limits>
#include <string>

#include "grainwave/pulse/analysis.hpp"

namespace grainwave {

/// Everything analysis.h5 holds.  The transforms are unnormalised sums
/// (pulse/analysis.hpp): their unit is the signal's, `unit`.
struct AnalysisFile {
  std::string quantity, window, baseline;  ///< root attributes
  std::string unit;                        ///< of the recorded quantity: Pa, m or m/s
  int spectrum_layer = 0;                  ///< attribute "layer" of /spectrum
  Spectrum spectrum;                       ///< spectrum/frequency, amplitude (power is not stored)
  FrequencyMap frequency_map;              ///< frequency_map/frequency, amplitude [n_freq][n_layers]
  DispersionMap dispersion;                ///< dispersion/frequency, wavenumber, amplitude; attribute space_transform
  MeanWavenumber mean_wavenumber;          ///< mean_wavenumber/frequency, k_mean, cutoff (count is not stored)
  DispersionPoints ridge;                  ///< ridge/k, omega
  RidgeVelocity velocity;                  ///< velocity/frequency, k, phase, group, group_error (of the ridge)
  /// velocity/crystal_f0, crystal_speed: the crystal's closed form (modes/bloch.hpp) for the
  /// analysed polarisation, [Hz] and [m/s]; NaN when none (not written).
  double crystal_f0_hz = std::numeric_limits<double>::quiet_NaN();
  double crystal_speed_m_s = std::numeric_limits<double>::quiet_NaN();
  Transmission transmission;               ///< transmission/frequency, decay_per_layer (ratio is not stored)
};

/// The unit of a recorded quantity: "Pa" for the stresses, "m" for u, "m/s" for v.
std::string unit_of(Quantity q);

/// Write atomically, with the tool's version and the case text as attributes.
void write_analysis_h5(const std::string& path, const AnalysisFile& a, const std::string& version,
                       const std::string& case_text);

/// Read back what write_analysis_h5 wrote (the parts that are stored),
/// checked: every map's shape against its axes, the spectrum's layer in
/// [0, n_layers), a known quantity and space transform, finite axes and maps;
/// velocity/ when the file has it (older files: empty), arrays of one length.
/// Throws InputError naming the file.
AnalysisFile read_analysis_h5(const std::string& path);

}  // namespace grainwave
