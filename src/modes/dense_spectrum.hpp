#pragma once
// Private to src/modes: the dense full-spectrum solver in LAPACK's stages
// (dense_spectrum.cpp), called by solve_modes.
#include <functional>

#include "grainwave/modes/eigensolver.hpp"

namespace grainwave::modes_internal {

/// (stage, stages, name, fraction of the stage done).
using StageReport = std::function<void(int, int, const char*, double)>;

/// All eigenvalues (and with r.vectors the M-orthonormal vectors) of
/// K phi = w^2 M phi by the dense route; method: divide_conquer or mrrr.
Modes solve_dense_staged(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r, DenseMethod method,
                         const StageReport& report);

}  // namespace grainwave::modes_internal
