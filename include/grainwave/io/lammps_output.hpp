#pragma once
// What the deck of io/lammps_deck.hpp makes LAMMPS write, read back for
// `grainwave import-lammps` (run/lammps_handoff.hpp): the per-layer sums of
// fix ave/chunk (norm none, layers.txt) and the energies (fix ave/time,
// energy.txt), one
// block or line per time step.  Every refusal is an InputError naming the
// file and the line.
#include <string>
#include <vector>

namespace grainwave {

/// The per-layer sums of layers.txt: frame f (time step step[f]) and layer l
/// (chunk l + 1) hold count, szz, sxz [Pa m^3], dz, dx [m], vz, vx [m/s].
struct LammpsLayerFrames {
  static constexpr int columns = 7;  ///< count, then the six sums
  int n_layers = 0;
  std::vector<long> step;
  std::vector<int> line;         ///< line of each frame's header "step rows"
  std::vector<double> values;    ///< [frame][layer][columns]
  double at(std::size_t f, int l, int c) const { return values[(f * std::size_t(n_layers) + std::size_t(l)) * columns + std::size_t(c)]; }
};

/// The energies of energy.txt: kinetic energy of translation and rotation of
/// the mobile particles [J] and twice the touching pairs, per time step.
struct LammpsEnergyFrames {
  std::vector<long> step;
  std::vector<int> line;
  std::vector<double> translation, rotation, contacts2;
};

/// Read layers.txt: the three header lines of fix ave/chunk, then per frame a
/// line "step chunks total-count" with chunks = n_layers and n_layers lines
/// "chunk count c1 .. c6" (chunk = 1..n_layers, the counts summing to the
/// total).  Steps are 0, 1, 2, ... with no gap.  Refused: a
/// missing or unreadable file, a line that is not that (too few or too many
/// numbers, a word, a non-finite value), a wrong row count or row number, a
/// step out of sequence, a frame cut short, fewer than `min_frames` frames.
LammpsLayerFrames read_lammps_layers(const std::string& path, int n_layers, long frames);

/// Read energy.txt: two header lines, then "step ke erot contacts" per step
/// (0, 1, 2, ...); the same refusals as read_lammps_layers.
LammpsEnergyFrames read_lammps_energy(const std::string& path, long frames);

}  // namespace grainwave
