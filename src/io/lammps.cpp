#include "grainwave/io/lammps.hpp"

#include "grainwave/util/errors.hpp"

#include <algorithm>
#include <cstdlib>
#include <cctype>
#include <vector>
#include <filesystem>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "grainwave/io/atomic_file.hpp"
#include "number_text.hpp"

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
      std::string atoms;  // per atom "%zu %d %.17g %.17g %.17g %.17g %.17g\n" (io_text: the same characters)
      atoms.reserve(p.size() * 120);
      for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3 r = p.position(i);
        io_text::append_integer(atoms, i + 1);
        atoms += p.fixed[i] ? " 2" : " 1";
        for (const double x : {2.0 * p.radius[i], p.density, r.x(), r.y(), r.z()}) {
          atoms.push_back(' ');
          io_text::append_general(atoms, x, 17);
        }
        atoms.push_back('\n');
      }
      out.write(atoms.data(), std::streamsize(atoms.size()));
    });
  } catch (const std::runtime_error& e) {
    throw InputError("LAMMPS data " + path + ": " + e.what());
  }
}

namespace {

struct Atom {
  long id = 0;
  int type = 0;
  double diameter = 0, density = 0;
  Vec3 r = Vec3::Zero();
  int line = 0;
};

/// What the header says: the atom count, the box, grainwave's title metadata.
struct Header {
  long natoms = -1;
  double xlo = 0, xhi = 0, ylo = 0, yhi = 0, zlo = NAN, zhi = NAN;
  bool have_x = false, have_y = false;
  int nz = -1;
  double h = 0.0;
};

[[noreturn]] void refuse(const std::string& path, int line, const std::string& what) {
  throw InputError("LAMMPS data " + path + (line > 0 ? ":" + std::to_string(line) : "") + ": " + what);
}

/// A whole-token number, or refuse.
double number(const std::string& path, int line, const std::string& token) {
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (token.empty() || *end != '\0') refuse(path, line, "'" + token + "' is not a number");
  return v;
}

/// The header up to the Atoms section; `in` is left at its first row.
Header read_header(std::istream& in, const std::string& path, int& lineno) {
  Header hd;
  std::string line;
  std::getline(in, line);
  if (auto pos = line.find("grainwave packing nz="); pos != std::string::npos)
    std::sscanf(line.c_str() + pos, "grainwave packing nz=%d h=%lg", &hd.nz, &hd.h);
  while (std::getline(in, line)) {
    ++lineno;
    if (line.rfind("Atoms", 0) == 0) {
      if (line.find("sphere") == std::string::npos && line.find('#') != std::string::npos)
        refuse(path, lineno, "Atoms section is not atom_style sphere: '" + line + "'");
      if (hd.natoms < 0) refuse(path, lineno, "Atoms section before the 'N atoms' line");
      return hd;
    }
    std::istringstream s(line.substr(0, line.find('#')));
    std::vector<std::string> t;
    for (std::string w; s >> w;) t.push_back(w);
    if (t.size() == 2 && t[1] == "atoms") {
      const double n = number(path, lineno, t[0]);
      if (!(n >= 0 && n <= 1e9 && n == std::floor(n))) refuse(path, lineno, "atom count " + t[0] + " (allowed: 0 to 1e9)");
      hd.natoms = long(n);
    } else if (t.size() == 4 && t[2] == "xlo") {
      hd.xlo = number(path, lineno, t[0]), hd.xhi = number(path, lineno, t[1]), hd.have_x = true;
    } else if (t.size() == 4 && t[2] == "ylo") {
      hd.ylo = number(path, lineno, t[0]), hd.yhi = number(path, lineno, t[1]), hd.have_y = true;
    } else if (t.size() == 4 && t[2] == "zlo") {
      hd.zlo = number(path, lineno, t[0]), hd.zhi = number(path, lineno, t[1]);
    }
  }
  refuse(path, lineno, hd.natoms < 0 ? "no 'N atoms' line" : "no Atoms section");
}

/// Exactly natoms rows; a further row before the next section is refused.
std::vector<Atom> read_atoms(std::istream& in, const std::string& path, int& lineno, long natoms) {
  std::vector<Atom> atoms;
  std::string line;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream r(line.substr(0, line.find('#')));
    std::vector<std::string> t;
    for (std::string w; r >> w;) t.push_back(w);
    if (t.empty()) continue;
    if (std::isalpha(static_cast<unsigned char>(t[0][0]))) break;  // the next section (Velocities, ...)
    if (long(atoms.size()) == natoms)
      refuse(path, lineno, "more rows than the " + std::to_string(natoms) + " atoms the header declares");
    if (t.size() < 7) refuse(path, lineno, "expected 'id type diameter density x y z' (atom_style sphere)");
    Atom at;
    at.line = lineno;
    const double id = number(path, lineno, t[0]), type = number(path, lineno, t[1]);
    if (!(id >= 1 && id <= 9e15 && id == std::floor(id))) refuse(path, lineno, "atom id " + t[0] + " (allowed: a positive integer)");
    at.id = long(id);
    at.type = int(type);
    at.diameter = number(path, lineno, t[2]);
    at.density = number(path, lineno, t[3]);
    at.r = Vec3(number(path, lineno, t[4]), number(path, lineno, t[5]), number(path, lineno, t[6]));
    if (!at.r.allFinite() || !std::isfinite(at.diameter) || !std::isfinite(at.density))
      refuse(path, lineno, "numbers must be finite");
    if (!(at.diameter > 0)) refuse(path, lineno, "diameter must be > 0");
    if (!(at.density > 0)) refuse(path, lineno, "density must be > 0");
    if (type != 1 && type != 2) refuse(path, lineno, "atom type must be 1 (mobile) or 2 (fixed)");
    atoms.push_back(at);
  }
  if (long(atoms.size()) != natoms)
    refuse(path, lineno, "the header declares " + std::to_string(natoms) + " atoms, the file has " +
                             std::to_string(atoms.size()));
  return atoms;
}

/// Ids unique; no two particles at one position (which no relaxation can separate).
void check_distinct(const std::vector<Atom>& atoms, const std::string& path) {
  for (std::size_t a = 1; a < atoms.size(); ++a)
    if (atoms[a].id == atoms[a - 1].id)
      refuse(path, atoms[a].line, "atom id " + std::to_string(atoms[a].id) + " appears twice (also line " +
                                      std::to_string(atoms[a - 1].line) + ")");
  std::map<std::array<long long, 3>, const Atom*> cell;
  for (const Atom& at : atoms) {
    const double q = 1e-3 * at.diameter;  // positions closer than this count as one
    std::array<long long, 3> key{};
    for (int c = 0; c < 3; ++c) key[std::size_t(c)] = std::llround(at.r[c] / q);
    if (auto [it, fresh] = cell.emplace(key, &at); !fresh)
      refuse(path, at.line, "atom " + std::to_string(at.id) + " is at the same position as atom " +
                                std::to_string(it->second->id) + " (line " + std::to_string(it->second->line) + ")");
  }
}

}  // namespace

Packing read_lammps_data(const std::string& path, const FccSpec& hint) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) refuse(path, 0, "not a regular file");
  std::ifstream in(path);
  if (!in) refuse(path, 0, "cannot open file");
  int lineno = 1;
  const Header hd = read_header(in, path, lineno);
  std::vector<Atom> atoms = read_atoms(in, path, lineno, hd.natoms);
  if (!hd.have_x || !hd.have_y) refuse(path, lineno, "missing xlo xhi or ylo yhi");
  if (!(hd.xhi > hd.xlo) || !(hd.yhi > hd.ylo) || !std::isfinite(hd.xhi - hd.xlo) || !std::isfinite(hd.yhi - hd.ylo))
    refuse(path, 0, "the box must have xhi > xlo and yhi > ylo (finite)");
  if (atoms.empty()) refuse(path, lineno, "no atoms");
  std::sort(atoms.begin(), atoms.end(), [](const Atom& x, const Atom& y) { return x.id < y.id; });
  check_distinct(atoms, path);

  Packing p;
  p.box.lx = hd.xhi - hd.xlo;
  p.box.ly = hd.yhi - hd.ylo;
  // One density: LAMMPS prints 2000 as 1999.9999999999998 or 2000.0000000000002.
  p.density = atoms[0].density;
  for (const Atom& at : atoms) {
    if (std::abs(at.density - p.density) > 1e-12 * p.density)
      refuse(path, at.line, "density " + std::to_string(at.density) + " differs from " + std::to_string(p.density) +
                                " (line " + std::to_string(atoms[0].line) + "); grainwave needs one density for all particles");
    if (!(at.diameter < 0.5 * std::min(p.box.lx, p.box.ly)))
      refuse(path, at.line, "diameter " + std::to_string(at.diameter) +
                                " m must be less than half the periodic box (minimum image)");
    // A relaxed particle of a boundary column may sit just outside [lo, hi)
    // (periodic in x and y); beyond half a period it belongs to no column.
    const double tx = 0.5 * p.box.lx, ty = 0.5 * p.box.ly;
    if (at.r.x() < hd.xlo - tx || at.r.x() > hd.xhi + tx || at.r.y() < hd.ylo - ty || at.r.y() > hd.yhi + ty)
      refuse(path, at.line, "atom " + std::to_string(at.id) + " lies outside the box in x or y");
  }
  const double h = hd.h > 0 ? hd.h : (2.0 * hint.radius - hint.overlap) / std::numbers::sqrt2;
  if (!(h > 0) || !std::isfinite(h)) refuse(path, 1, "layer spacing h must be > 0");
  p.layer_spacing = h;
  double zmin = INFINITY;
  for (const Atom& at : atoms) zmin = std::min(zmin, at.r.z());
  int maxlayer = 0;
  for (const Atom& at : atoms) {
    const double x = (at.r.z() - zmin) / h;
    if (!(x <= 1e7)) refuse(path, at.line, "atom " + std::to_string(at.id) + " is far from the layers (z = " +
                                              std::to_string(at.r.z()) + " m)");
    const int l = int(std::lround(x));
    if (std::abs(x - l) > 0.25)
      refuse(path, at.line, "atom " + std::to_string(at.id) + " is not on a layer (z - z_min = " + std::to_string(x) +
                                " h); grainwave reads packings of square layers with spacing h = " + std::to_string(h) + " m");
    p.ref.push_back(at.r);
    p.u.push_back(Vec3::Zero());
    p.radius.push_back(0.5 * at.diameter);
    p.fixed.push_back(at.type == 2 ? 1 : 0);
    p.layer.push_back(l);
    maxlayer = std::max(maxlayer, l);
  }
  if (maxlayer < 2) refuse(path, 0, "a packing needs at least 3 layers (two fixed walls and a mobile one)");
  if (hd.nz >= 0 && hd.nz != maxlayer - 1)
    refuse(path, 1, "the title line says nz=" + std::to_string(hd.nz) + " but the particles fill " +
                        std::to_string(maxlayer + 1) + " layers (nz = " + std::to_string(maxlayer - 1) + ")");
  // Every layer as full as the others (the layer stress divides by one layer area).
  std::vector<long> count(std::size_t(maxlayer) + 1, 0);
  for (int l : p.layer) ++count[std::size_t(l)];
  for (int l = 0; l <= maxlayer; ++l)
    if (count[std::size_t(l)] != count[0])
      refuse(path, 0, "layer " + std::to_string(l) + " has " + std::to_string(count[std::size_t(l)]) +
                          " particles, layer 0 has " + std::to_string(count[0]) + " (every layer must be complete)");
  p.nz = maxlayer - 1;
  p.update_masses();
  return p;
}

std::uint64_t file_content_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot be read");
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64 offset basis
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    for (std::streamsize i = 0; i < in.gcount(); ++i) {
      h ^= std::uint64_t(static_cast<unsigned char>(buf[i]));
      h *= 1099511628211ull;  // FNV 64 prime
    }
  }
  if (in.bad()) throw InputError(path + ": read error");
  return h;
}

}  // namespace grainwave
