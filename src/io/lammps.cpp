#include "grainwave/io/lammps.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "grainwave/io/atomic_file.hpp"

namespace grainwave {

void write_lammps_data(const std::string& path, const Packing& p) {
  try {
    write_file_atomically(path, [&](std::ostream& out) {
      char line[256];
      double zmin = 1e300, zmax = -1e300;
      for (std::size_t i = 0; i < p.size(); ++i) {
        zmin = std::min(zmin, p.position(i).z() - p.radius[i]);
        zmax = std::max(zmax, p.position(i).z() + p.radius[i]);
      }
      std::snprintf(line, sizeof line, "grainwave packing nz=%d h=%.17g (atom_style sphere; type 1 mobile, 2 fixed)\n\n",
                    p.nz, p.layer_spacing);
      out << line;
      out << p.size() << " atoms\n2 atom types\n\n";
      std::snprintf(line, sizeof line, "%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n%.17g %.17g zlo zhi\n\n", 0.0,
                    p.box.lx, 0.0, p.box.ly, zmin, zmax);
      out << line << "Atoms # sphere\n\n";
      for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3 r = p.position(i);
        std::snprintf(line, sizeof line, "%zu %d %.17g %.17g %.17g %.17g %.17g\n", i + 1, p.fixed[i] ? 2 : 1,
                      2.0 * p.radius[i], p.density, r.x(), r.y(), r.z());
        out << line;
      }
    });
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("LAMMPS data " + path + ": " + e.what());
  }
}

Packing read_lammps_data(const std::string& path, const FccSpec& hint) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("LAMMPS data " + path + ": cannot open file");
  auto fail = [&](int line, const std::string& what) -> void {
    throw std::runtime_error("LAMMPS data " + path + ":" + std::to_string(line) + ": " + what);
  };
  std::string line;
  int lineno = 1;
  std::getline(in, line);
  int nz = -1;
  double h = 0.0;
  if (auto pos = line.find("grainwave packing nz="); pos != std::string::npos)
    std::sscanf(line.c_str() + pos, "grainwave packing nz=%d h=%lg", &nz, &h);
  long natoms = -1;
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0;
  bool have_x = false, have_y = false;
  struct Atom { long id; int type; double diameter, density; Vec3 r; };
  std::vector<Atom> atoms;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string body = line.substr(0, line.find('#'));
    std::istringstream s(body);
    std::string a, b, c, d;
    if (line.rfind("Atoms", 0) == 0) {
      {
        if (line.find("sphere") == std::string::npos && line.find('#') != std::string::npos)
          fail(lineno, "Atoms section is not atom_style sphere: '" + line + "'");
        if (natoms < 0) fail(lineno, "Atoms section before the atom count");
        // Skip blank line(s), then read natoms rows.
        while (long(atoms.size()) < natoms && std::getline(in, line)) {
          ++lineno;
          std::istringstream r(line);
          Atom at;
          if (!(r >> at.id)) continue;  // blank
          if (!(r >> at.type >> at.diameter >> at.density >> at.r.x() >> at.r.y() >> at.r.z()))
            fail(lineno, "expected 'id type diameter density x y z' (atom_style sphere)");
          if (!(at.diameter > 0)) fail(lineno, "diameter must be > 0");
          if (!(at.density > 0)) fail(lineno, "density must be > 0");
          if (at.type != 1 && at.type != 2) fail(lineno, "atom type must be 1 (mobile) or 2 (fixed)");
          atoms.push_back(at);
        }
        break;
      }
    }
    if (!(s >> a)) continue;
    s >> b;
    if (b == "atoms") natoms = std::stol(a);
    else if ((s >> c >> d) && c == "xlo") { xlo = std::stod(a); xhi = std::stod(b); have_x = true; }
    else if (c == "ylo") { ylo = std::stod(a); yhi = std::stod(b); have_y = true; }
  }
  if (natoms < 0) fail(lineno, "no 'N atoms' line");
  if (long(atoms.size()) != natoms) fail(lineno, "expected " + std::to_string(natoms) + " atoms, found " + std::to_string(atoms.size()));
  if (!have_x || !have_y) fail(lineno, "missing xlo xhi or ylo yhi");
  std::sort(atoms.begin(), atoms.end(), [](const Atom& x, const Atom& y) { return x.id < y.id; });

  Packing p;
  p.box.lx = xhi - xlo;
  p.box.ly = yhi - ylo;
  p.density = atoms.empty() ? hint.density : atoms[0].density;
  for (auto& at : atoms)
    if (at.density != p.density) throw std::runtime_error("LAMMPS data " + path + ": grainwave needs one density for all particles");
  if (h <= 0) h = (2.0 * hint.radius - hint.overlap) / std::numbers::sqrt2;
  p.layer_spacing = h;
  double zmin = 1e300;
  for (auto& at : atoms) zmin = std::min(zmin, at.r.z());
  int maxlayer = 0;
  for (auto& at : atoms) {
    p.ref.push_back(at.r);
    p.u.push_back(Vec3::Zero());
    p.radius.push_back(0.5 * at.diameter);
    p.fixed.push_back(at.type == 2 ? 1 : 0);
    const int l = int(std::lround((at.r.z() - zmin) / h));
    p.layer.push_back(l);
    maxlayer = std::max(maxlayer, l);
  }
  p.nz = nz >= 0 ? nz : std::max(0, maxlayer - 1);
  p.update_masses();
  return p;
}

}  // namespace grainwave
