#include "grainwave/io/vtk.hpp"

#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>

#include "grainwave/io/atomic_file.hpp"
#include "number_text.hpp"

namespace grainwave {

namespace {

/// The u (part 0) or theta (part 1) vector of particle i in `phi` (zero without DOFs).
Vec3 dof_vector(const DofMap& dofs, const Eigen::VectorXd& phi, std::size_t i, int part) {
  const int d = dofs.first_dof[i];
  if (d < 0 || (part == 1 && dofs.dofs_per_particle != 6)) return Vec3::Zero();
  const int o = d + 3 * part;
  return Vec3(phi[o], phi[o + 1], phi[o + 2]);
}

std::vector<double> flatten(const std::vector<Vec3>& v) {
  std::vector<double> out;
  out.reserve(3 * v.size());
  for (const Vec3& x : v) out.insert(out.end(), {x.x(), x.y(), x.z()});
  return out;
}

void data_array(std::ostream& out, const std::string& type, const std::string& name, int components) {
  out << "<DataArray type=\"" << type << "\"";
  if (!name.empty()) out << " Name=\"" << name << "\"";
  out << " NumberOfComponents=\"" << components << "\" format=\"ascii\">\n";
}

/// The values, per_line to a line, as `out << v[k]` writes them with the
/// stream's precision (%.{precision}g; the writers set no other format flag).
void write_values(std::ostream& out, const std::vector<double>& v, int per_line) {
  std::string text;
  text.reserve(v.size() * 20 + 1);
  const int precision = int(out.precision());
  for (std::size_t k = 0; k < v.size(); ++k) {
    io_text::append_general(text, v[k], precision);
    text.push_back((k + 1) % std::size_t(per_line) ? ' ' : '\n');
  }
  if (v.size() % std::size_t(per_line)) text.push_back('\n');
  out.write(text.data(), std::streamsize(text.size()));
}

void field_arrays(std::ostream& out, const std::vector<VtkField>& fields) {
  for (const VtkField& f : fields) {
    data_array(out, "Float64", f.name, f.components);
    write_values(out, f.values, f.components);
    out << "</DataArray>\n";
  }
}

void time_field(std::ostream& out, double time) {
  if (time < 0.0) return;
  out << "<FieldData>\n<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">\n"
      << time << "\n</DataArray>\n</FieldData>\n";
}

void points_array(std::ostream& out, const std::vector<Vec3>& points) {
  out << "<Points>\n";
  data_array(out, "Float64", "", 3);
  write_values(out, flatten(points), 3);
  out << "</DataArray>\n</Points>\n";
}

/// Radius and layer of every particle as point data.
std::vector<VtkField> particle_fields(const Packing& p) {
  VtkField radius{"radius", 1, p.radius}, layer{"layer", 1, {}};
  layer.values.assign(p.layer.begin(), p.layer.end());
  return {radius, layer};
}

std::vector<Vec3> positions(const Packing& p) {
  std::vector<Vec3> r(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) r[i] = p.position(i);
  return r;
}

}  // namespace

void write_vtk(const std::filesystem::path& path, const Packing& p, const DofMap& dofs, const Eigen::VectorXd& phi,
               double f_hz) {
  write_file_atomically(path, [&](std::ostream& out) {
    out.precision(10);
    out << "# vtk DataFile Version 3.0\ngrainwave mode f = " << f_hz << " Hz (M-normalised shape)\nASCII\n"
        << "DATASET POLYDATA\nPOINTS " << p.size() << " double\n";
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3 r = p.position(i);
      out << r.x() << " " << r.y() << " " << r.z() << "\n";
    }
    // one vertex cell per point, so that VTK 9 shows the particles without a glyph filter
    out << "VERTICES " << p.size() << " " << 2 * p.size() << "\n";
    for (std::size_t i = 0; i < p.size(); ++i) out << "1 " << i << "\n";
    out << "POINT_DATA " << p.size() << "\nSCALARS radius double 1\nLOOKUP_TABLE default\n";
    for (double a : p.radius) out << a << "\n";
    out << "SCALARS layer int 1\nLOOKUP_TABLE default\n";
    for (int l : p.layer) out << l << "\n";
    for (int part = 0; part < (dofs.dofs_per_particle == 6 ? 2 : 1); ++part) {
      out << "VECTORS " << (part == 0 ? "displacement" : "rotation") << " double\n";
      for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec3 v = dof_vector(dofs, phi, i, part);
        out << v.x() << " " << v.y() << " " << v.z() << "\n";
      }
    }
  });
}

void write_vtu(const std::filesystem::path& path, const std::vector<Vec3>& points, const std::vector<VtkField>& fields,
               double time) {
  write_file_atomically(path, [&](std::ostream& out) {
    out.precision(12);
    const std::size_t n = points.size();
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
        << "<UnstructuredGrid>\n";
    time_field(out, time);
    out << "<Piece NumberOfPoints=\"" << n << "\" NumberOfCells=\"" << n << "\">\n<PointData>\n";
    field_arrays(out, fields);
    out << "</PointData>\n";
    points_array(out, points);
    out << "<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) out << i << ((i + 1) % 16 && i + 1 < n ? " " : "\n");
    out << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) out << i + 1 << ((i + 1) % 16 && i + 1 < n ? " " : "\n");
    out << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) out << "1" << ((i + 1) % 32 && i + 1 < n ? " " : "\n");  // VTK_VERTEX
    out << "</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  });
}

void write_pvd(const std::filesystem::path& path, const std::vector<std::pair<double, std::string>>& frames) {
  write_file_atomically(path, [&](std::ostream& out) {
    out.precision(12);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
    for (const auto& [t, file] : frames)
      out << "<DataSet timestep=\"" << t << "\" part=\"0\" file=\"" << file << "\"/>\n";
    out << "</Collection>\n</VTKFile>\n";
  });
}

void write_mode_vtu(const std::filesystem::path& dir, int index, const Packing& p, const DofMap& dofs,
                    const Eigen::VectorXd& phi, double f_hz) {
  const std::string stem = "mode-" + std::to_string(index);
  const std::size_t n = p.size();
  std::vector<Vec3> u(n), theta(n);
  double largest = 0.0, mean_radius = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    u[i] = dof_vector(dofs, phi, i, 0);
    theta[i] = dof_vector(dofs, phi, i, 1);
    largest = std::max(largest, u[i].norm());
    mean_radius += p.radius[i] / double(n);
  }
  const std::vector<Vec3> r0 = positions(p);
  std::vector<VtkField> shape = particle_fields(p);
  shape.push_back({"displacement", 3, flatten(u)});
  if (dofs.dofs_per_particle == 6) shape.push_back({"rotation", 3, flatten(theta)});
  write_vtu(dir / (stem + ".vtu"), r0, shape);
  // The animation: frames of A phi sin(w t) over one period.
  const double amplitude = largest > 0.0 ? kModeAmplitude * mean_radius / largest : 0.0;
  const double period = f_hz > 0.0 ? 1.0 / f_hz : 1.0;
  std::filesystem::create_directories(dir / stem);
  std::vector<std::pair<double, std::string>> frames;
  for (int k = 0; k < kModeFrames; ++k) {
    const double t = period * k / kModeFrames, s = amplitude * std::sin(2.0 * M_PI * k / kModeFrames);
    std::vector<Vec3> r(n), uk(n), thk(n);
    for (std::size_t i = 0; i < n; ++i) {
      uk[i] = s * u[i];
      thk[i] = s * theta[i];
      r[i] = r0[i] + uk[i];
    }
    std::vector<VtkField> f = particle_fields(p);
    f.push_back({"displacement", 3, flatten(uk)});
    if (dofs.dofs_per_particle == 6) f.push_back({"rotation", 3, flatten(thk)});
    char name[32];
    std::snprintf(name, sizeof name, "frame-%02d.vtu", k);
    write_vtu(dir / stem / name, r, f, t);
    frames.emplace_back(t, stem + "/" + name);
  }
  write_pvd(dir / (stem + ".pvd"), frames);
}

void write_contacts_vtp(const std::filesystem::path& path, const Packing& p, const ContactNetwork& net) {
  std::vector<Vec3> points = positions(p);
  std::vector<std::pair<std::size_t, std::size_t>> lines;
  const double tol = 1e-9 * std::max(p.box.lx, p.box.ly);
  for (std::size_t c = 0; c < net.size(); ++c) {
    const auto [i, j] = net.pairs[c];
    const Vec3 end = points[i] + net.branch[c];
    std::size_t k = j;
    if ((end - points[j]).norm() > tol) {  // across the periodic boundary: the image of j
      k = points.size();
      points.push_back(end);
    }
    lines.emplace_back(i, k);
  }
  std::vector<double> radius(points.size(), 0.0), layer(points.size(), -1.0);
  for (std::size_t i = 0; i < p.size(); ++i) radius[i] = p.radius[i], layer[i] = p.layer[i];
  for (std::size_t c = 0; c < net.size(); ++c)
    if (lines[c].second >= p.size()) {
      radius[lines[c].second] = p.radius[net.pairs[c].j];
      layer[lines[c].second] = p.layer[net.pairs[c].j];
    }
  write_file_atomically(path, [&](std::ostream& out) {
    out.precision(12);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">\n"
        << "<PolyData>\n<Piece NumberOfPoints=\"" << points.size() << "\" NumberOfVerts=\"0\" NumberOfLines=\""
        << lines.size() << "\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n<PointData>\n";
    field_arrays(out, {{"radius", 1, radius}, {"layer", 1, layer}});
    out << "</PointData>\n<CellData>\n";
    field_arrays(out, {{"overlap", 1, net.overlap},
                       {"normal_force", 1, net.normal_force},
                       {"tangential_force", 3, flatten(net.tangential_force)},
                       {"branch", 3, flatten(net.branch)}});
    out << "</CellData>\n";
    points_array(out, points);
    out << "<Lines>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
    std::string text;
    for (const auto& [a, b] : lines) {
      io_text::append_integer(text, a);
      text.push_back(' ');
      io_text::append_integer(text, b);
      text.push_back('\n');
    }
    text += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t c = 0; c < lines.size(); ++c) {
      io_text::append_integer(text, 2 * (c + 1));
      text.push_back('\n');
    }
    out.write(text.data(), std::streamsize(text.size()));
    out << "</DataArray>\n</Lines>\n</Piece>\n</PolyData>\n</VTKFile>\n";
  });
}

}  // namespace grainwave
