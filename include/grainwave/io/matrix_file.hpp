#pragma once
// The dynamical matrix on request ([modes] write_matrices = true,
// docs/output-files.md): K and M in modes.h5 as CSR groups and as Matrix
// Market files DIR/K.mtx, DIR/M.mtx (coordinate real symmetric, the lower
// triangle, 1-based, 17 significant digits so the numbers read back to the
// bit).  Rows and columns follow the DOF map (modes.h5 /dofs: particle and
// component of each row).
#include <Eigen/Core>
#include <filesystem>
#include <string>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/io/h5.hpp"

namespace grainwave {

/// GROUP/indptr [rows + 1], GROUP/indices [nnz] (int64), GROUP/data [nnz]
/// (unit), GROUP/shape [2]: compressed sparse rows, columns sorted in a row.
void write_csr(H5File& file, const std::string& group, const SparseMatrix& a, const std::string& unit);
/// The diagonal matrix of `m` (the mass matrix is diagonal).
SparseMatrix diagonal_matrix(const Eigen::VectorXd& m);
/// Units of K and M with 3 (translations) or 6 DOFs per particle.
std::string stiffness_unit(const DofMap& dofs);
std::string mass_unit(const DofMap& dofs);
/// Matrix Market file of a symmetric matrix (lower triangle written), atomically.
void write_matrix_market(const std::filesystem::path& path, const SparseMatrix& a, const std::string& comment);
/// DIR/K.mtx and DIR/M.mtx.
void write_matrix_files(const std::filesystem::path& dir, const SparseMatrix& K, const Eigen::VectorXd& m,
                        const DofMap& dofs);

}  // namespace grainwave
