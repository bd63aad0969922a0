#include "grainwave/io/packing_file.hpp"

#include <stdexcept>

#include "grainwave/io/h5.hpp"
#include "grainwave/version.hpp"

namespace grainwave {

void save_packing(const std::string& path, const Packing& p, const ContactList& cl, const std::string& parameters,
                  std::uint64_t seed) {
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
  f.set_attribute("grainwave_version", version);
  f.set_attribute("parameters", parameters);
  f.set_attribute("seed", std::to_string(seed));
  f.commit();
}

SavedPacking load_packing(const std::string& path, double skin) {
  H5File f = H5File::open(path);
  SavedPacking s;
  Packing& p = s.packing;
  std::vector<std::size_t> shape;
  const auto ref = f.read_doubles("packing/ref", &shape);
  if (shape.size() != 2 || shape[1] != 3) throw std::runtime_error(path + ": packing/ref must have shape [N,3]");
  const std::size_t n = shape[0];
  const auto u = f.read_doubles("packing/u");
  p.radius = f.read_doubles("packing/radius");
  const auto fixed = f.read_ints("packing/fixed");
  const auto layer = f.read_ints("packing/layer");
  if (u.size() != 3 * n || p.radius.size() != n || fixed.size() != n || layer.size() != n)
    throw std::runtime_error(path + ": packing datasets disagree in length");
  for (std::size_t i = 0; i < n; ++i) {
    p.ref.emplace_back(ref[3 * i], ref[3 * i + 1], ref[3 * i + 2]);
    p.u.emplace_back(u[3 * i], u[3 * i + 1], u[3 * i + 2]);
    p.fixed.push_back(std::uint8_t(fixed[i]));
    p.layer.push_back(int(layer[i]));
  }
  p.box.lx = f.read_scalar("packing/box_lx");
  p.box.ly = f.read_scalar("packing/box_ly");
  p.layer_spacing = f.read_scalar("packing/layer_spacing");
  p.density = f.read_scalar("packing/density");
  p.nz = int(f.read_scalar("packing/nz"));
  p.update_masses();
  s.contacts = ContactList(skin);
  s.contacts.build(p);
  // Restore the spring history of the stored pairs.
  const auto pairs = f.read_ints("contacts/pairs");
  const auto xi = f.read_doubles("contacts/xi");
  ContactList stored;
  for (std::size_t k = 0; 2 * k + 1 < pairs.size() && 3 * k + 2 < xi.size(); ++k) {
    stored.pairs.push_back({std::uint32_t(pairs[2 * k]), std::uint32_t(pairs[2 * k + 1])});
    stored.xi.emplace_back(xi[3 * k], xi[3 * k + 1], xi[3 * k + 2]);
  }
  s.contacts.copy_springs_from(stored);
  s.parameters = f.read_string_attribute("parameters");
  s.seed = std::stoull(f.read_string_attribute("seed"));
  return s;
}

}  // namespace grainwave
