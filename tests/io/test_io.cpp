// Saving and loading: LAMMPS data round trip bit for bit, HDF5 packing files.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "grainwave/io/lammps.hpp"
#include "grainwave/io/packing_file.hpp"
#include "grainwave/io/vtk.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/util/process.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

/// Spacing of the doubles at x (x > 0).
double ulp(double x) { return std::nextafter(x, INFINITY) - x; }

Packing relaxed_packing(ContactList& cl) {
  FccSpec spec;
  spec.nz = 20;
  Packing p = make_fcc(spec);
  randomise_radii(p, 2e-6, 11);
  cl = ContactList(5e-5);
  cl.build(p);
  relax(p, ContactLaw{}, cl, {});
  return p;
}

}  // namespace

TEST_CASE("LAMMPS export then import gives back the same packing bit for bit", "[unit][io]") {
  ContactList cl;
  const Packing p = relaxed_packing(cl);
  const fs::path file = fs::temp_directory_path() / ("grainwave-test.data-" + std::to_string(::getpid()));
  write_lammps_data(file.string(), p);
  const Packing q = read_lammps_data(file.string());
  REQUIRE(q.size() == p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 a = p.position(i), b = q.position(i);
    CHECK(a.x() == b.x());
    CHECK(a.y() == b.y());
    CHECK(a.z() == b.z());
    CHECK(p.radius[i] == q.radius[i]);
    CHECK(p.mass[i] == q.mass[i]);
    CHECK(p.fixed[i] == q.fixed[i]);
    CHECK(p.layer[i] == q.layer[i]);
  }
  CHECK(q.box.lx == p.box.lx);
  CHECK(q.box.ly == p.box.ly);
  CHECK(q.nz == p.nz);
  CHECK(q.layer_spacing == p.layer_spacing);
  // A second export of the import is byte-identical to the first.
  const fs::path file2 = fs::temp_directory_path() / ("grainwave-test2.data-" + std::to_string(::getpid()));
  write_lammps_data(file2.string(), q);
  std::ifstream a(file), b(file2);
  const std::string ta((std::istreambuf_iterator<char>(a)), {}), tb((std::istreambuf_iterator<char>(b)), {});
  CHECK(ta == tb);
  // Written through a temporary beside the file, which is gone afterwards.
  for (const auto& e : fs::directory_iterator(fs::temp_directory_path()))
    CHECK(e.path().filename().string().rfind(file.filename().string() + ".tmp", 0) == std::string::npos);
  fs::remove(file);
  fs::remove(file2);
}

TEST_CASE("LAMMPS export: every atom line is printf's %.17g of its numbers", "[unit][io]") {
  // The writer formats with std::to_chars; the characters must be printf's
  // (the format the file has always had), for every kind of value.
  ContactList cl;
  Packing p = relaxed_packing(cl);
  p.radius[0] = 1e-300;  // subnormal-range products and exponents
  p.radius[1] = 5e-324 * 0.5 + 1e-17;
  p.density = 2000.0;
  const fs::path file = fs::temp_directory_path() / ("grainwave-test3.data-" + std::to_string(::getpid()));
  write_lammps_data(file.string(), p);
  std::ifstream in(file);
  std::string text;
  std::vector<std::string> atoms;
  bool body = false;
  while (std::getline(in, text)) {
    if (text == "Atoms # sphere") body = true;
    else if (body && !text.empty()) atoms.push_back(text);
  }
  REQUIRE(atoms.size() == p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 r = p.position(i);
    char line[256];
    std::snprintf(line, sizeof line, "%zu %d %.17g %.17g %.17g %.17g %.17g", i + 1, p.fixed[i] ? 2 : 1,
                  2.0 * p.radius[i], p.density, r.x(), r.y(), r.z());
    INFO(i);
    CHECK(atoms[i] == line);
  }
  fs::remove(file);
}

TEST_CASE("VTK ASCII arrays: each value as std::ostream writes it at precision 12", "[unit][io]") {
  // write_vtu formats with std::to_chars; the text must be the stream's.
  const std::vector<double> values{0.0, -0.0, 1.0, -2.5, 1.0 / 3.0, 1e-300, 4.9e-324, 1.7976931348623157e308,
                                   123456789012345.0, 1e12, 1e-5, 0.1, -7.000000000004e-7};
  std::vector<Vec3> points;
  for (std::size_t k = 0; k < values.size(); ++k) points.emplace_back(values[k], -values[k], 0.5 * values[k]);
  const fs::path file = fs::temp_directory_path() / ("grainwave-test.vtu-" + std::to_string(::getpid()));
  write_vtu(file, points, {{"v", 1, values}});
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  std::ostringstream expected_v, expected_p;
  expected_v.precision(12);
  expected_p.precision(12);
  for (double v : values) expected_v << v << "\n";  // one component: one value per line
  for (const Vec3& x : points) expected_p << x.x() << " " << x.y() << " " << x.z() << "\n";
  const std::string ev = expected_v.str();
  const std::size_t at = text.find("Name=\"v\" NumberOfComponents=\"1\" format=\"ascii\">\n");
  REQUIRE(at != std::string::npos);
  const std::size_t start = text.find('\n', at) + 1;
  CHECK(text.substr(start, ev.size()) == ev);
  CHECK(text.find(expected_p.str()) != std::string::npos);
  fs::remove(file);
}

TEST_CASE("LAMMPS itself reads the export; its write_data comes back as the same packing", "[unit][io][lammps]") {
  if (!program_available("lmp")) {
    WARN("skipped: lmp (Debian package lammps) is not installed");
    return;
  }
  ContactList cl;
  const Packing p = relaxed_packing(cl);
  const fs::path dir = fs::temp_directory_path() / ("grainwave-lmp-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  write_lammps_data((dir / "out.data").string(), p);
  std::ofstream(dir / "in.roundtrip") << "atom_style sphere\nboundary p p f\nread_data out.data\nwrite_data back.data\n";
  const ProgramResult r = run_program({"lmp", "-in", "in.roundtrip", "-log", "none", "-screen", "none"}, dir, dir / "lmp.log");
  REQUIRE(r.ok());
  // LAMMPS drops the title (so layers are found from z, with the spacing of
  // the spec as the hint), writes image flags and recomputes each density
  // from its mass (round-off: 2000 comes back as 1999.9999999999998).
  const Packing q = read_lammps_data((dir / "back.data").string(), FccSpec{});
  REQUIRE(q.size() == p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    INFO("particle " << i);
    // LAMMPS wraps x and y into [0, L): the same point up to the one rounding
    // of x + L (half an ulp of L); z (fixed boundary) is untouched.
    const Vec3 a = p.position(i), b = q.position(i);
    const Vec3 d = p.box.minimum_image(b - a);
    CHECK(std::abs(d.x()) <= 0.5 * ulp(p.box.lx));
    CHECK(std::abs(d.y()) <= 0.5 * ulp(p.box.ly));
    CHECK(a.z() == b.z());
    CHECK(p.radius[i] == q.radius[i]);
    CHECK(std::abs(q.mass[i] - p.mass[i]) <= 4e-16 * p.mass[i]);
    CHECK(p.fixed[i] == q.fixed[i]);
    CHECK(p.layer[i] == q.layer[i]);
  }
  CHECK(q.box.lx == p.box.lx);
  CHECK(q.box.ly == p.box.ly);
  CHECK(q.nz == p.nz);
  fs::remove_all(dir);
}

TEST_CASE("LAMMPS export into a missing folder fails naming the file and leaves nothing", "[unit][io]") {
  const fs::path dir = fs::temp_directory_path() / ("grainwave-no-such-folder-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  FccSpec spec;
  spec.nz = 2;
  try {
    write_lammps_data((dir / "p.data").string(), make_fcc(spec));
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find("LAMMPS data " + (dir / "p.data").string()) == 0);
  }
  CHECK(!fs::exists(dir));
}

TEST_CASE("LAMMPS import refuses malformed files with the line", "[unit][io]") {
  const fs::path file = fs::temp_directory_path() / ("grainwave-bad.data-" + std::to_string(::getpid()));
  std::ofstream(file) << "title\n\n2 atoms\n1 atom types\n0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\nAtoms # sphere\n\n1 1 0.002 2000 0 0 0\n2 1 -1 2000 0 0 0.1\n";
  try {
    read_lammps_data(file.string());
    FAIL("no error");
  } catch (const std::runtime_error& e) {
    CHECK(std::string(e.what()).find(":12: diameter must be > 0") != std::string::npos);
  }
  fs::remove(file);
}

TEST_CASE("HDF5 packing file: save, load, same packing and springs", "[unit][io]") {
  ContactList cl;
  Packing p = relaxed_packing(cl);
  cl.xi[3] = Vec3(1e-9, 2e-9, -3e-9);  // a spring history to carry along
  const fs::path file = fs::temp_directory_path() / ("grainwave-test.h5-" + std::to_string(::getpid()));
  save_packing(file.string(), p, cl, "parameters text", 11);
  const SavedPacking s = load_packing(file.string(), 5e-5);
  REQUIRE(s.packing.size() == p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    CHECK(s.packing.ref[i] == p.ref[i]);
    CHECK(s.packing.u[i] == p.u[i]);
    CHECK(s.packing.radius[i] == p.radius[i]);
  }
  CHECK(s.parameters == "parameters text");
  CHECK(s.seed == 11);
  bool found = false;
  for (std::size_t c = 0; c < s.contacts.size(); ++c)
    if (s.contacts.pairs[c].i == cl.pairs[3].i && s.contacts.pairs[c].j == cl.pairs[3].j)
      found = s.contacts.xi[c] == cl.xi[3];
  CHECK(found);
  CHECK(!fs::exists(file.string() + ".tmp"));
  fs::remove(file);
}
