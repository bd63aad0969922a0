#include "grainwave/io/packing_file.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "grainwave/io/h5.hpp"
#include "grainwave/util/errors.hpp"
#include "grainwave/version.hpp"

namespace grainwave {

namespace {

/// /contacts/network: the touching contacts with their forces (contact/network.hpp).
void write_network(H5File& f, const ContactNetwork& net) {
  const std::size_t m = net.size();
  std::vector<std::int64_t> pairs(2 * m);
  std::vector<double> ft(3 * m), branch(3 * m);
  for (std::size_t c = 0; c < m; ++c) {
    pairs[2 * c] = net.pairs[c].i;
    pairs[2 * c + 1] = net.pairs[c].j;
    for (int k = 0; k < 3; ++k) {
      ft[3 * c + k] = net.tangential_force[c][k];
      branch[3 * c + k] = net.branch[c][k];
    }
  }
  f.write("contacts/network/pairs", pairs, {m, 2});
  f.write("contacts/network/overlap", net.overlap, {m}, "m");
  f.write("contacts/network/normal_force", net.normal_force, {m}, "N");
  f.write("contacts/network/tangential_force", ft, {m, 3}, "N");
  f.write("contacts/network/branch", branch, {m, 3}, "m");
  f.set_attribute("note",
                  "touching pairs (i < j): force on j = normal_force n + tangential_force, n = branch / |branch|, "
                  "branch = r_j - r_i (minimum image); the force on i is the opposite",
                  "/contacts/network");
}

}  // namespace

void save_packing(const std::string& path, const Packing& p, const ContactList& cl, const std::string& parameters,
                  std::uint64_t seed, const ContactNetwork* network) {
  H5File f = H5File::create(path);
  const std::size_t n = p.size();
  std::vector<double> ref(3 * n), u(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      ref[3 * i + c] = p.ref[i][c];
      u[3 * i + c] = p.u[i][c];
    }
  f.write("packing/ref", ref, {n, 3}, "m");
  f.write("packing/u", u, {n, 3}, "m");
  f.write("packing/radius", p.radius, {n}, "m");
  f.write("packing/fixed", std::vector<std::int64_t>(p.fixed.begin(), p.fixed.end()), {n});
  f.write("packing/layer", std::vector<std::int64_t>(p.layer.begin(), p.layer.end()), {n});
  f.write_scalar("packing/box_lx", p.box.lx, "m");
  f.write_scalar("packing/box_ly", p.box.ly, "m");
  f.write_scalar("packing/layer_spacing", p.layer_spacing, "m");
  f.write_scalar("packing/density", p.density, "kg/m^3");
  f.write_scalar("packing/nz", p.nz, "1");
  const std::size_t m = cl.size();
  std::vector<std::int64_t> pairs(2 * m);
  std::vector<double> xi(3 * m);
  for (std::size_t c = 0; c < m; ++c) {
    pairs[2 * c] = cl.pairs[c].i;
    pairs[2 * c + 1] = cl.pairs[c].j;
    for (int k = 0; k < 3; ++k) xi[3 * c + k] = c < cl.xi.size() ? cl.xi[c][k] : 0.0;
  }
  f.write("contacts/pairs", pairs, {m, 2});
  f.write("contacts/xi", xi, {m, 3}, "m");
  if (network) write_network(f, *network);
  f.set_attribute("grainwave_version", version);
  f.set_attribute("parameters", parameters);
  f.set_attribute("seed", std::to_string(seed));
  f.commit();
}

namespace {

[[noreturn]] void refuse(const std::string& path, const std::string& what) {
  throw InputError("packing file " + path + ": " + what);
}

/// A scalar that must be finite and positive.
double positive_scalar(const H5File& f, const char* name) {
  const double v = f.read_finite_scalar(name);
  if (!(v > 0)) refuse(f.path(), std::string(name) + " = " + std::to_string(v) + " must be positive");
  return v;
}

/// Positions near the periodic box in x and y (within half a period, as
/// the LAMMPS reader allows) and near the layers in z; radii below a quarter
/// of the box (minimum image), so the contact list's cells hold every particle.
void check_geometry(const std::string& path, const Packing& p) {
  double zmin = INFINITY;
  for (std::size_t i = 0; i < p.size(); ++i) zmin = std::min(zmin, p.ref[i].z());
  const double lx = p.box.lx, ly = p.box.ly;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3 x = p.ref[i] + p.u[i];
    if (x.x() < -0.5 * lx || x.x() > 1.5 * lx || x.y() < -0.5 * ly || x.y() > 1.5 * ly)
      refuse(path, "particle " + std::to_string(i) + " lies outside the box in x or y");
    if (!(std::abs(x.z() - zmin) <= 1e7 * p.layer_spacing))
      refuse(path, "particle " + std::to_string(i) + " is far from the layers (z = " + std::to_string(x.z()) + " m)");
    if (!(p.radius[i] < 0.25 * std::min(lx, ly)))
      refuse(path, "packing/radius[" + std::to_string(i) + "] must be less than a quarter of the periodic box");
  }
}

/// The particles of the file: shapes [N, 3] and [N], finite positions,
/// positive radii, fixed in {0, 1}, layers in [0, nz + 1], positions near the box.
void read_particles(const H5File& f, Packing& p) {
  const std::string& path = f.path();
  const std::size_t n = f.require_shape("packing/ref", {H5File::any, 3})[0];
  if (n == 0) refuse(path, "packing/ref holds no particles");
  const auto ref = f.read_doubles("packing/ref", {n, 3}, true);
  const auto u = f.read_doubles("packing/u", {n, 3}, true);
  p.radius = f.read_doubles("packing/radius", {n}, true);
  const auto fixed = f.read_ints("packing/fixed", {n});
  const auto layer = f.read_ints("packing/layer", {n});
  p.box.lx = positive_scalar(f, "packing/box_lx");
  p.box.ly = positive_scalar(f, "packing/box_ly");
  p.layer_spacing = positive_scalar(f, "packing/layer_spacing");
  p.density = positive_scalar(f, "packing/density");
  const double nz = f.read_finite_scalar("packing/nz");
  if (nz < 1 || nz > double(n) || nz != std::floor(nz))
    refuse(path, "packing/nz = " + std::to_string(nz) + " must be a whole number in [1, " + std::to_string(n) + "]");
  p.nz = int(nz);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(p.radius[i] > 0)) refuse(path, "packing/radius[" + std::to_string(i) + "] must be positive");
    if (fixed[i] != 0 && fixed[i] != 1) refuse(path, "packing/fixed[" + std::to_string(i) + "] must be 0 or 1");
    if (layer[i] < 0 || layer[i] > p.nz + 1)
      refuse(path, "packing/layer[" + std::to_string(i) + "] = " + std::to_string(layer[i]) + " is outside [0, nz + 1 = " +
                       std::to_string(p.nz + 1) + "]");
    p.ref.emplace_back(ref[3 * i], ref[3 * i + 1], ref[3 * i + 2]);
    p.u.emplace_back(u[3 * i], u[3 * i + 1], u[3 * i + 2]);
    p.fixed.push_back(std::uint8_t(fixed[i]));
    p.layer.push_back(int(layer[i]));
  }
  check_geometry(path, p);
}

/// The stored spring history: pairs [M, 2] of particles i < j < N, xi [M, 3] finite.
ContactList read_springs(const H5File& f, std::size_t n) {
  const std::string& path = f.path();
  const std::size_t m = f.require_shape("contacts/pairs", {H5File::any, 2})[0];
  const auto pairs = f.read_ints("contacts/pairs", {m, 2});
  const auto xi = f.read_doubles("contacts/xi", {m, 3}, true);
  ContactList stored;
  for (std::size_t k = 0; k < m; ++k) {
    const std::int64_t i = pairs[2 * k], j = pairs[2 * k + 1];
    if (i < 0 || j <= i || j >= std::int64_t(n))
      refuse(path, "contacts/pairs[" + std::to_string(k) + "] = (" + std::to_string(i) + ", " + std::to_string(j) +
                       ") must be particles i < j < " + std::to_string(n));
    stored.pairs.push_back({std::uint32_t(i), std::uint32_t(j)});
    stored.xi.emplace_back(xi[3 * k], xi[3 * k + 1], xi[3 * k + 2]);
  }
  return stored;
}

std::uint64_t read_seed(const H5File& f) {
  const std::string text = f.read_string_attribute("seed");
  std::uint64_t seed = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), seed);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size())
    refuse(f.path(), "attribute seed = '" + text + "' is not a whole number");
  return seed;
}

}  // namespace

std::string read_packing_parameters(const std::string& path) {
  return H5File::open(path).read_string_attribute("parameters");
}

SavedPacking load_packing(const std::string& path, double skin) {
  const H5File f = H5File::open(path);
  SavedPacking s;
  Packing& p = s.packing;
  read_particles(f, p);
  const ContactList stored = read_springs(f, p.size());
  s.parameters = f.read_string_attribute("parameters");
  s.seed = read_seed(f);
  p.update_masses();
  s.contacts = ContactList(skin);
  s.contacts.build(p);
  s.contacts.copy_springs_from(stored);  // restore the spring history of the stored pairs
  return s;
}

}  // namespace grainwave
