#pragma once
// A pulse handed to LAMMPS and taken back (docs/lammps.md):
//
//   grainwave export-lammps CASE -o DIR   relax (or reuse) the packing, write
//                                         DIR/packing.data, DIR/in.pulse (the
//                                         deck, io/lammps_deck.hpp) and
//                                         DIR/handoff.json (what the import needs)
//   mpirun -np N lmp -in in.pulse         in DIR: layers.txt, energy.txt
//   grainwave import-lammps DIR           DIR/pulse.h5, the datasets of
//                                         grainwave's own (io/pulse_file.hpp),
//                                         root attribute source = "lammps"
//
// The deck runs the regular grid t_n = n dt of grainwave's pulse and writes
// every step; the import takes the samples at t_s = s x record_interval by
// the same 6-point Lagrange interpolation as Sampling::interpolate
// (pulse/run_pulse.hpp), so both records hold the same quantities at the
// same times.
#include <filesystem>

#include "grainwave/io/lammps_deck.hpp"
#include "grainwave/pulse/record.hpp"
#include "grainwave/run/case.hpp"

namespace grainwave {

/// The metadata file the export writes beside the deck.
inline constexpr const char* lammps_handoff_file = "handoff.json";

/// Refuse (CaseError naming the case file, the key and why) what LAMMPS's
/// pair styles cannot reproduce exactly: tangential springs, a Hertz law on
/// unequal radii, the tone source, bonded contacts, split sampling, several
/// seeds.  Reads a lammps_data packing (cheap) but writes nothing.
void check_lammps_handoff(const Case& c);

struct LammpsExport {
  LammpsDeck deck;
  long frames = 0;         ///< output frames the deck writes (steps + 1)
  std::size_t particles = 0;
  bool reused = false;     ///< the packing came from DIR/packing.h5
};

/// check_lammps_handoff, then prepare the packing in DIR (packing.h5,
/// packing.data), choose dt as the pulse route does (refusing an unstable
/// one), and write DIR/in.pulse and DIR/handoff.json.
LammpsExport export_lammps(const Case& c, const std::filesystem::path& dir, bool progress);

/// Read DIR/handoff.json, DIR/layers.txt and DIR/energy.txt, interpolate
/// the samples, and write DIR/pulse.h5.  Bad or truncated output is refused
/// (InputError with the file and line) before anything is written.
PulseResult import_lammps(const std::filesystem::path& dir);

}  // namespace grainwave
