#pragma once
// The pulse snapshots (pulse/snapshot.hpp) as files the particle viewers
// read (docs/output-files.md), in DIR:
// - snapshots.lammpstrj: LAMMPS text dump, one frame per snapshot
//   (ITEM: TIME, TIMESTEP, NUMBER OF ATOMS, BOX BOUNDS pp pp ff, ATOMS id
//   type x y z vx vy vz ux uy uz wx wy wz radius sxx syy szz sxy sxz syz):
//   OVITO, ASE (lammps-dump-text), LAMMPS read_dump;
// - snapshots.xyz: extended XYZ (Lattice, Properties, Time, pbc): ASE, OVITO;
// - snapshots.pvd with snapshots/snapshot-SSSSS.vtu (vertex cells): ParaView,
//   VTK, meshio.
// SI units throughout (m, m/s, rad/s, Pa); type 1 / species H = mobile,
// type 2 / species He = fixed wall (labels: ASE needs element symbols).
// The two series files grow under temporary names and appear on commit();
// every .vtu is written atomically; nothing remains of an uncommitted writer
// but the finished .vtu frames.  The writer first removes the
// snapshots/snapshot-*.vtu of an earlier run in the same directory.
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "grainwave/pulse/snapshot.hpp"

namespace grainwave {

class TemporaryFile;

/// Bytes on disk per particle and snapshot of the three formats (an upper
/// bound for run/limits.cpp).
inline constexpr double kSnapshotBytesPerParticle = 1400.0;

class SnapshotWriter {
 public:
  explicit SnapshotWriter(const std::filesystem::path& dir);
  ~SnapshotWriter();
  SnapshotWriter(const SnapshotWriter&) = delete;
  SnapshotWriter& operator=(const SnapshotWriter&) = delete;
  /// Append one snapshot to the three series.  Throws std::runtime_error
  /// naming the file when a write fails.
  void write(const Snapshot& s);
  /// Move the series into place and write snapshots.pvd.
  void commit();
  std::size_t count() const { return frames_.size(); }

 private:
  std::filesystem::path dir_;
  std::unique_ptr<TemporaryFile> dump_tmp_, xyz_tmp_;
  std::ofstream dump_, xyz_;
  std::vector<std::pair<double, std::string>> frames_;
};

}  // namespace grainwave
