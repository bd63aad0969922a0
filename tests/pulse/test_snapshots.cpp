// Per-particle snapshots of a pulse: taken between steps, they leave the
// recorded signals the same bits; they come at the first grid time on or
// after each s x interval and hold the integrator's state; the files read
// back in ASE (extended XYZ and the LAMMPS dump), meshio and VTK (.vtu),
// and LAMMPS read_dump when lmp is installed.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "grainwave/io/snapshot_file.hpp"
#include "grainwave/pulse/run_pulse.hpp"
#include "grainwave/pulse/snapshot.hpp"
#include "support/python.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

/// A 4 x 4 x 8 crystal (relaxed as built: the FCC crystal is in equilibrium).
Packing small_crystal() {
  FccSpec spec;
  spec.nz = 8;
  return make_fcc(spec);
}

PulseOptions short_pulse(Sampling sampling, bool unilateral) {
  PulseOptions o;
  o.duration = 6e-5;
  o.record_interval = 1e-6;
  o.sampling = sampling;
  o.unilateral = unilateral;
  return o;
}

void check_same_bits(const PulseResult& a, const PulseResult& b) {
  REQUIRE(a.n_samples == b.n_samples);
  std::vector<const PulseResult::Samples*> bs;
  for_each_signal(b, [&](const char*, const char*, const PulseResult::Samples& s) { bs.push_back(&s); });
  std::size_t k = 0;
  for_each_signal(a, [&](const char* name, const char*, const PulseResult::Samples& s) {
    INFO(name);
    const PulseResult::Samples& t = *bs[k++];
    REQUIRE(s.size() == t.size());
    bool same = true;
    for (std::size_t i = 0; i < s.size(); ++i) same = same && std::memcmp(&s[i], &t[i], sizeof(double)) == 0;
    CHECK(same);
  });
  CHECK(a.steps == b.steps);
  CHECK(a.force_evaluations == b.force_evaluations);
}

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("grainwave-snap-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST_CASE("snapshots leave the signals the same bits and hold the state at their grid times", "[unit][pulse]") {
  const Packing p = small_crystal();
  const ContactLaw law;
  for (const Sampling sampling : {Sampling::interpolate, Sampling::split})
    for (const bool unilateral : {true, false}) {
      INFO("sampling " << int(sampling) << ", unilateral " << unilateral);
      PulseOptions off = short_pulse(sampling, unilateral);
      const PulseResult plain = run_pulse(p, law, off);
      REQUIRE(plain.completed);
      PulseOptions on = off;
      on.snapshot_interval = 7e-6;
      std::vector<Snapshot> snaps;
      on.snapshot = [&](const Snapshot& s) { snaps.push_back(s); };
      const PulseResult with = run_pulse(p, law, on);
      check_same_bits(plain, with);
      // s = 0 .. floor(60 / 7) = 8, each at the first grid time on or after s x 7 us
      REQUIRE(snaps.size() == 9);
      for (std::size_t s = 0; s < snaps.size(); ++s) {
        const double ts = double(s) * on.snapshot_interval;
        CHECK(snaps[s].index == long(s));
        CHECK(snaps[s].time >= ts - 1e-6 * plain.dt);
        if (sampling == Sampling::interpolate) {
          CHECK(snaps[s].time < ts + plain.dt);
          CHECK(std::abs(snaps[s].time - double(snaps[s].step) * plain.dt) <= 1e-9 * plain.dt * double(snaps[s].step + 1));
        }
        CHECK(snaps[s].packing.size() == p.size());
        CHECK(snaps[s].stress.size() == p.size());
      }
      // t = 0: the source layer moves at the source velocity, nothing else; the contacts are the crystal's
      const Snapshot& s0 = snaps[0];
      CHECK(s0.time == 0.0);
      for (std::size_t i = 0; i < p.size(); ++i)
        CHECK(s0.velocity[i].z() == (p.layer[i] == 1 ? off.source.velocity : 0.0));
      CHECK(std::int64_t(s0.contacts.size()) == plain.contacts_initial);
      // the mean per-particle stress of a layer at t = 0 is the static layer stress
      for (int l = 1; l <= p.nz; ++l) {
        double zz = 0.0, n = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i)
          if (p.layer[i] == l) zz += s0.stress[i][2], n += 1.0;
        CHECK(std::abs(zz / n - plain.sigma_zz_static[std::size_t(l)]) <= 1e-12 * plain.sigma_zz_static[std::size_t(l)]);
      }
      // the wave has moved the particles by the last snapshot; bonded contacts keep their network
      double moved = 0.0;
      for (std::size_t i = 0; i < p.size(); ++i) moved = std::max(moved, (snaps.back().packing.u[i] - p.u[i]).norm());
      CHECK(moved > 1e-10);
      if (!unilateral) CHECK(snaps.back().contacts.size() == s0.contacts.size());
    }
}

TEST_CASE("pulse snapshots read in ASE (extxyz, LAMMPS dump), meshio and VTK", "[io][pulse][python]") {
  const Packing p = small_crystal();
  const fs::path dir = scratch("readers");
  PulseOptions o = short_pulse(Sampling::interpolate, true);
  o.snapshot_interval = 2e-5;  // s = 0 .. 3
  std::vector<Snapshot> snaps;
  {
    SnapshotWriter w(dir);
    o.snapshot = [&](const Snapshot& s) {
      w.write(s);
      snaps.push_back(s);
    };
    REQUIRE(run_pulse(p, ContactLaw{}, o).completed);
    w.commit();
  }
  REQUIRE(snaps.size() == 4);
  for (const char* f : {"snapshots.lammpstrj", "snapshots.xyz", "snapshots.pvd", "snapshots/snapshot-00003.vtu"})
    CHECK(fs::exists(dir / f));
  // reference values: particle 37 at the last snapshot
  const std::size_t probe = 37;
  const Snapshot& last = snaps.back();
  const Vec3 r = last.packing.position(probe), v = last.velocity[probe];
  std::vector<std::string> args{dir.string(), std::to_string(p.size()), std::to_string(probe)};
  char num[64];
  for (double x : {last.time, r.x(), r.y(), r.z(), v.z(), last.stress[probe][2]}) {
    std::snprintf(num, sizeof num, "%.17g", x);
    args.push_back(num);
  }
  bool any = false;
  if (test::python_module("ase")) {
    any = true;
    const std::string script = R"(import sys, os, numpy as np, ase.io
d, n, k = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
t, x, y, z, vz, szz = map(float, sys.argv[4:10])
def near(a, b, rel):
    return abs(a - b) <= rel * max(abs(b), 1e-300)
frames = ase.io.read(os.path.join(d, "snapshots.xyz"), index=":")
print("extxyz", len(frames), frames[-1].info, list(frames[-1].arrays))
assert len(frames) == 4 and all(len(a) == n for a in frames)
a = frames[-1]
assert near(a.info["Time"], t, 1e-15), a.info["Time"]
assert all(near(u, w, 1e-14) for u, w in zip(a.positions[k], (x, y, z)))
assert near(a.arrays["particle_stress"][k][2], szz, 1e-9)
assert list(a.pbc) == [True, True, False]
# SI dump: ASE converts to its own units (positions in Angstrom, velocities in Angstrom per ASE time unit)
import ase.units
dump = ase.io.read(os.path.join(d, "snapshots.lammpstrj"), index=":", format="lammps-dump-text", units="si")
print("dump", len(dump), dump[-1].get_cell().lengths() * 1e-10)
assert len(dump) == 4 and len(dump[-1]) == n
assert all(near(u * 1e-10, w, 1e-12) for u, w in zip(dump[-1].positions[k], (x, y, z)))
assert near(dump[-1].get_velocities()[k][2] * 1e-10 * ase.units.s, vz, 1e-9)
)";
    const test::PythonRun r = test::run_python("ase", dir, "check_ase", script, args);
    INFO(r.output);
    CHECK(r.ok);
  }
  if (test::python_module("meshio")) {
    any = true;
    const std::string script = R"(import sys, os, meshio
import xml.etree.ElementTree as ET
d, n, k = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
t, x, y, z, vz, szz = map(float, sys.argv[4:10])
sets = ET.parse(os.path.join(d, "snapshots.pvd")).getroot().findall("./Collection/DataSet")
assert len(sets) == 4 and abs(float(sets[-1].get("timestep")) - t) <= 1e-11 * t
m = meshio.read(os.path.join(d, sets[-1].get("file")))
print(m.points.shape, m.cells[0].type, sorted(m.point_data))
assert m.points.shape == (n, 3) and m.cells[0].type == "vertex" and len(m.cells[0].data) == n
assert abs(m.point_data["velocity"][k][2] - vz) <= 1e-11 * abs(vz) and m.point_data["stress"].shape == (n, 6)
assert abs(m.points[k][2] - z) <= 1e-11 * z
)";
    const test::PythonRun r = test::run_python("meshio", dir, "check_meshio", script, args);
    INFO(r.output);
    CHECK(r.ok);
  }
  if (test::python_module("vtk")) {
    any = true;
    const std::string script = R"(import sys, os, vtk
d, n = sys.argv[1], int(sys.argv[2])
r = vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(os.path.join(d, "snapshots", "snapshot-00002.vtu")); r.Update()
g = r.GetOutput()
print(g.GetNumberOfPoints(), g.GetNumberOfCells())
assert g.GetNumberOfPoints() == n and g.GetNumberOfCells() == n
assert g.GetPointData().GetArray("stress").GetNumberOfComponents() == 6
)";
    const test::PythonRun r = test::run_python("vtk", dir, "check_vtk", script, args);
    INFO(r.output);
    CHECK(r.ok);
  }
  if (program_available("lmp")) {
    any = true;
    std::ofstream(dir / "in.read") << "units si\natom_style sphere\nboundary p p f\nregion box block 0 1 0 1 -1 1\n"
                                      "create_box 2 box\nread_dump snapshots.lammpstrj 0 x y z vx vy vz box yes add yes\n";
    CHECK(run_program({"lmp", "-in", "in.read", "-log", "none"}, dir, dir / "lmp.log").ok());
  } else {
    WARN("LAMMPS read_dump not tried: lmp is not installed here");
  }
  if (!any) WARN("skipped: none of ASE (python3-ase), meshio (python3-meshio), VTK (python3-vtk9) is available here");
  fs::remove_all(dir);
}
