#include "grainwave/io/vtk.hpp"

#include <ostream>

#include "grainwave/io/atomic_file.hpp"

namespace grainwave {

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
    out << "POINT_DATA " << p.size() << "\nSCALARS radius double 1\nLOOKUP_TABLE default\n";
    for (double a : p.radius) out << a << "\n";
    out << "SCALARS layer int 1\nLOOKUP_TABLE default\n";
    for (int l : p.layer) out << l << "\n";
    for (int part = 0; part < (dofs.dofs_per_particle == 6 ? 2 : 1); ++part) {
      out << "VECTORS " << (part == 0 ? "displacement" : "rotation") << " double\n";
      for (std::size_t i = 0; i < p.size(); ++i) {
        const int d = dofs.first_dof[i];
        if (d < 0) {
          out << "0 0 0\n";
        } else {
          const int o = d + 3 * part;
          out << phi[o] << " " << phi[o + 1] << " " << phi[o + 2] << "\n";
        }
      }
    }
  });
}

}  // namespace grainwave
