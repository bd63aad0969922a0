#pragma once
// The LAMMPS input deck of a pulse handed to LAMMPS (`grainwave
// export-lammps`, run/lammps_handoff.hpp; docs/lammps.md): the packing of
// packing.data (io/lammps.hpp), the GRANULAR pair style of the contact law
// with damping off, velocity Verlet on the mobile particles, the velocity
// source on one layer, and one line of per-layer sums per time step.
//
// Only numbers and the fixed words of this file go into the deck: nothing of
// the case (its name, its paths) is written there.
#include <string>

namespace grainwave {

/// The pair style of the deck (both frictionless: no tangential force).
enum class LammpsPairStyle {
  hooke,  ///< pair_style gran/hooke Kn 0 0 0 0 0: f_n = Kn delta
  hertz,  ///< pair_style gran/hertz/history Kn 0 0 0 0 0: f_n = Kn sqrt(R_eff delta) delta, R_eff = a_i a_j / (a_i + a_j)
};

/// Every number of the deck, SI (`units si`).
struct LammpsDeck {
  LammpsPairStyle pair = LammpsPairStyle::hooke;
  double kn = 0.0;          ///< LAMMPS's Kn: N/m (hooke) or N/m^2 (hertz)
  double dt = 0.0;          ///< time step [s]
  long steps = 0;           ///< steps run; one output line per step 0..steps
  double skin = 0.0;        ///< neighbour-list skin [m]
  int n_layers = 0;         ///< nz + 2 (chunks 1..n_layers are layers 0..nz+1)
  double z_layer0 = 0.0;    ///< z of the bottom wall's plane [m]
  double layer_spacing = 0.0;  ///< h [m]
  int source_layer = 1;     ///< the layer that gets the velocity at t = 0
  double vx = 0.0, vz = 0.0;  ///< the source velocity [m/s]
  long thermo_every = 1000; ///< thermo output interval (log only)
};

/// File names the deck reads and writes, relative to its directory.
inline constexpr const char* lammps_deck_file = "in.pulse";
inline constexpr const char* lammps_data_file = "packing.data";
inline constexpr const char* lammps_layers_file = "layers.txt";
inline constexpr const char* lammps_energy_file = "energy.txt";

/// The text of in.pulse.  Throws std::invalid_argument for a number that is
/// not finite or out of range (a deck LAMMPS would misread).
std::string lammps_pulse_deck(const LammpsDeck& deck);

/// Write lammps_pulse_deck(deck) to PATH atomically (io/atomic_file.hpp).
void write_lammps_deck(const std::string& path, const LammpsDeck& deck);

}  // namespace grainwave
