#pragma once
// The wave source of the pulse route: what drives the packing at t = 0
// (docs/theory.md section 6).  Installed on the integrator by run_pulse
// (src/pulse/source.cpp).
#include <string>

#include "grainwave/core/polarisation.hpp"

namespace grainwave {

enum class SourceKind {
  velocity_pulse,  ///< the paper's source: every particle of `layer` gets velocity v at t = 0
  tone_burst,      ///< the fixed bottom layer (layer 0) moves as A w(t) sin(2 pi f t), w = Hann window over `cycles` periods
};
std::string to_string(SourceKind k);  ///< "pulse" or "tone"
SourceKind source_kind_from_string(const std::string& s);  ///< "pulse" or "tone"; throws std::invalid_argument

/// The source motion is along direction(polarisation) (core/polarisation.hpp):
/// z for P (compressional), x for S (shear).
struct SourceOptions {
  SourceKind kind = SourceKind::velocity_pulse;
  Polarisation polarisation = Polarisation::P;
  double velocity = 0.01;    ///< pulse velocity [m/s] (paper: 0.01)
  int layer = 1;             ///< pulse: the layer that gets the velocity (paper: 1, next to the bottom wall)
  double frequency = 10e3;   ///< tone burst frequency f [Hz], > 0
  double amplitude = 1e-8;   ///< tone burst displacement amplitude A [m] (keep << delta_bar)
  double cycles = 5.0;       ///< tone burst length in periods (Hann window length cycles / f), > 0
};

}  // namespace grainwave
