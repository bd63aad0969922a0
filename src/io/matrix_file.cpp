#include "grainwave/io/matrix_file.hpp"

#include <Eigen/SparseCore>
#include <cstdint>
#include <cstdio>
#include <ostream>
#include <vector>

#include "grainwave/io/atomic_file.hpp"

namespace grainwave {

void write_csr(H5File& file, const std::string& group, const SparseMatrix& a, const std::string& unit) {
  Eigen::SparseMatrix<double, Eigen::RowMajor, std::int64_t> r = a;  // sorted columns in every row
  r.makeCompressed();
  const std::size_t rows = std::size_t(r.rows()), nnz = std::size_t(r.nonZeros());
  std::vector<std::int64_t> indptr(r.outerIndexPtr(), r.outerIndexPtr() + rows + 1);
  std::vector<std::int64_t> indices(r.innerIndexPtr(), r.innerIndexPtr() + nnz);
  std::vector<double> data(r.valuePtr(), r.valuePtr() + nnz);
  std::vector<std::int64_t> shape{std::int64_t(r.rows()), std::int64_t(r.cols())};
  file.write(group + "/indptr", indptr, {indptr.size()});
  file.write(group + "/indices", indices, {indices.size()});
  file.write(group + "/data", data, {data.size()}, unit);
  file.write(group + "/shape", shape, {2});
  file.set_attribute("format", "csr", "/" + group);
}

SparseMatrix diagonal_matrix(const Eigen::VectorXd& m) {
  SparseMatrix d(m.size(), m.size());
  d.reserve(Eigen::VectorXi::Constant(m.size(), 1));
  for (Eigen::Index i = 0; i < m.size(); ++i) d.insert(i, i) = m[i];
  d.makeCompressed();
  return d;
}

std::string stiffness_unit(const DofMap& dofs) {
  return dofs.dofs_per_particle == 6 ? "N/m (u-u), N/rad (u-theta), N m/rad (theta-theta)" : "N/m";
}

std::string mass_unit(const DofMap& dofs) { return dofs.dofs_per_particle == 6 ? "kg (u), kg m^2 (theta)" : "kg"; }

void write_matrix_market(const std::filesystem::path& path, const SparseMatrix& a, const std::string& comment) {
  std::size_t lower = 0;
  for (int c = 0; c < a.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(a, c); it; ++it) lower += it.row() >= it.col();
  write_file_atomically(path, [&](std::ostream& out) {
    out << "%%MatrixMarket matrix coordinate real symmetric\n% " << comment << "\n"
        << a.rows() << " " << a.cols() << " " << lower << "\n";
    char line[64];
    for (int c = 0; c < a.outerSize(); ++c)
      for (SparseMatrix::InnerIterator it(a, c); it; ++it)
        if (it.row() >= it.col()) {
          std::snprintf(line, sizeof line, "%lld %lld %.17g\n", static_cast<long long>(it.row()) + 1,
                        static_cast<long long>(it.col()) + 1, it.value());
          out << line;
        }
  });
}

void write_matrix_files(const std::filesystem::path& dir, const SparseMatrix& K, const Eigen::VectorXd& m,
                        const DofMap& dofs) {
  write_matrix_market(dir / "K.mtx", K,
                      "grainwave stiffness matrix K [" + stiffness_unit(dofs) + "], DOFs as modes.h5 /dofs");
  write_matrix_market(dir / "M.mtx", diagonal_matrix(m),
                      "grainwave mass matrix M [" + mass_unit(dofs) + "], DOFs as modes.h5 /dofs; K u = w^2 M u");
}

}  // namespace grainwave
