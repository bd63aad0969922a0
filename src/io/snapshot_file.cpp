#include "grainwave/io/snapshot_file.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "grainwave/io/atomic_file.hpp"
#include "grainwave/io/vtk.hpp"

namespace grainwave {

namespace {

/// Lowest and highest particle surface in z [m].
std::pair<double, double> z_extent(const Packing& p) {
  double lo = 1e300, hi = -1e300;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double z = p.position(i).z();
    lo = std::min(lo, z - p.radius[i]);
    hi = std::max(hi, z + p.radius[i]);
  }
  return p.size() ? std::pair{lo, hi} : std::pair{0.0, 0.0};
}

void check(std::ofstream& out, const std::filesystem::path& path) {
  if (!out) throw std::runtime_error("cannot write " + path.string() + " (disk full?)");
}

/// One particle's values after the position: velocity, displacement, angular velocity, radius, stress.
void particle_values(std::ostream& out, const Snapshot& s, std::size_t i) {
  char line[512];
  const Vec3 &v = s.velocity[i], &u = s.packing.u[i], &w = s.angular_velocity[i];
  const auto& t = s.stress[i];
  std::snprintf(line, sizeof line,
                " %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g",
                v.x(), v.y(), v.z(), u.x(), u.y(), u.z(), w.x(), w.y(), w.z(), s.packing.radius[i], t[0], t[1], t[2],
                t[3], t[4], t[5]);
  out << line;
}

void write_dump_frame(std::ostream& out, const Snapshot& s) {
  const Packing& p = s.packing;
  const auto [zlo, zhi] = z_extent(p);
  char head[256];
  std::snprintf(head, sizeof head, "ITEM: TIME\n%.17g\nITEM: TIMESTEP\n%ld\nITEM: NUMBER OF ATOMS\n%zu\n", s.time,
                s.step, p.size());
  out << head;
  std::snprintf(head, sizeof head, "ITEM: BOX BOUNDS pp pp ff\n0 %.17g\n0 %.17g\n%.17g %.17g\n", p.box.lx, p.box.ly,
                zlo, zhi);
  out << head << "ITEM: ATOMS id type x y z vx vy vz ux uy uz wx wy wz radius sxx syy szz sxy sxz syz\n";
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 r = p.position(i);
    std::snprintf(head, sizeof head, "%zu %d %.15g %.15g %.15g", i + 1, p.fixed[i] ? 2 : 1, r.x(), r.y(), r.z());
    out << head;
    particle_values(out, s, i);
    out << "\n";
  }
}

void write_xyz_frame(std::ostream& out, const Snapshot& s) {
  const Packing& p = s.packing;
  const auto [zlo, zhi] = z_extent(p);
  char head[512];
  std::snprintf(head, sizeof head,
                "%zu\nLattice=\"%.17g 0 0 0 %.17g 0 0 0 %.17g\" Properties=species:S:1:pos:R:3:velo:R:3:"
                "displacement:R:3:omega:R:3:radius:R:1:particle_stress:R:6 Time=%.17g Step=%ld pbc=\"T T F\"\n",
                p.size(), p.box.lx, p.box.ly, zhi - zlo, s.time, s.step);
  out << head;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 r = p.position(i);
    std::snprintf(head, sizeof head, "%s %.15g %.15g %.15g", p.fixed[i] ? "He" : "H", r.x(), r.y(), r.z());
    out << head;
    particle_values(out, s, i);
    out << "\n";
  }
}

std::vector<double> flat(const std::vector<Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& x : v) out.insert(out.end(), {x.x(), x.y(), x.z()});
  return out;
}

void write_vtu_frame(const std::filesystem::path& path, const Snapshot& s) {
  const Packing& p = s.packing;
  std::vector<Vec3> r(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) r[i] = p.position(i);
  VtkField layer{"layer", 1, std::vector<double>(p.layer.begin(), p.layer.end())};
  VtkField stress{"stress", 6, {}};
  stress.values.reserve(6 * p.size());
  for (const auto& t : s.stress) stress.values.insert(stress.values.end(), t.begin(), t.end());
  write_vtu(path, r,
            {{"velocity", 3, flat(s.velocity)}, {"displacement", 3, flat(p.u)},
             {"angular_velocity", 3, flat(s.angular_velocity)}, {"radius", 1, p.radius}, layer, stress},
            s.time);
}

}  // namespace

SnapshotWriter::SnapshotWriter(const std::filesystem::path& dir)
    : dir_(dir),
      dump_tmp_(std::make_unique<TemporaryFile>(dir / "snapshots.lammpstrj")),
      xyz_tmp_(std::make_unique<TemporaryFile>(dir / "snapshots.xyz")),
      dump_(dump_tmp_->path()),
      xyz_(xyz_tmp_->path()) {
  check(dump_, dump_tmp_->path());
  check(xyz_, xyz_tmp_->path());
  // the frames of an earlier run in the same directory: this run's series replaces them
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir / "snapshots", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("snapshot-", 0) == 0 && e.path().extension() == ".vtu") std::filesystem::remove(e.path(), ec);
  }
}

SnapshotWriter::~SnapshotWriter() = default;  // an uncommitted series is removed by its TemporaryFile

void SnapshotWriter::write(const Snapshot& s) {
  write_dump_frame(dump_, s);
  check(dump_, dump_tmp_->path());
  write_xyz_frame(xyz_, s);
  check(xyz_, xyz_tmp_->path());
  char name[48];
  std::snprintf(name, sizeof name, "snapshot-%05ld.vtu", s.index);
  std::filesystem::create_directories(dir_ / "snapshots");
  write_vtu_frame(dir_ / "snapshots" / name, s);
  frames_.emplace_back(s.time, std::string("snapshots/") + name);
}

void SnapshotWriter::commit() {
  dump_.close();
  check(dump_, dump_tmp_->path());
  xyz_.close();
  check(xyz_, xyz_tmp_->path());
  dump_tmp_->commit();
  xyz_tmp_->commit();
  write_pvd(dir_ / "snapshots.pvd", frames_);
}

}  // namespace grainwave
