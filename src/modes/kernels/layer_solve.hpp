#pragma once
// Private to src/modes: the inner loops of the layer factor and its solves
// (layer_factor.cpp), in one file with one dispatch on util/simd.hpp
// active_isa(): generic, AVX2 + FMA and AVX-512 versions of the same
// operations in the same order.
#include <cstddef>
#include <vector>

#include "grainwave/util/simd.hpp"

namespace grainwave::modes_internal {

/// Sparse block of A in compressed columns (rows and columns local to the
/// two layers it joins).
struct LocalSparse {
  int rows = 0, cols = 0;
  std::vector<int> ptr, idx;
  std::vector<double> val;
};

/// Lower triangle of a symmetric b x b matrix S in panels of 8 columns:
/// panel j0 = 0, 8, 16, ... holds rows i = j0..b-1 of columns j0..j0+w-1
/// (w = min(8, b - j0)), row by row, w values each (S(i, j0..j0+w-1)
/// contiguous, one cache line), so the diagonal w x w block is stored
/// whole.  (b^2 + 8 b) / 2 doubles instead of b^2.
std::size_t packed_size(int b);

/// Pack the lower triangle of the symmetric column-major b x b S (read by
/// symmetry along its columns: S(i, j0 + jj) = S(j0 + jj, i)).
void pack_lower(const double* S, int b, double* P);

/// The kernels of one instruction set.  Pick them once per factorisation or
/// per block solve (layer_kernels()), call them per layer.
struct LayerKernels {
  /// Gather: Y(:, c) += alpha sum_k B(r_k, c) X(:, r_k) for every column c
  /// of B (columns of X and Y of length len, leading dimensions ldx, ldy).
  void (*gather)(const LocalSparse& B, const double* X, int ldx, double* Y, int ldy, int len, double alpha);
  /// The gather of the solves: p-row X and Y (len = ldx = ldy = p).
  void (*solve_gather)(const LocalSparse& B, const double* X, double* Y, int p, double alpha);
  /// Scatter of the solves: Y(:, r_k) += alpha B(r_k, c) X(:, c) for every entry of B, p-row X and Y.
  void (*solve_scatter)(const LocalSparse& B, const double* X, double* Y, int p, double alpha);
  /// Yt = Zt S for a symmetric b x b S packed by pack_lower and Zt of shape
  /// (p, b), column-major: Yt(:, j) = sum_i Zt(:, i) S(i, j).
  void (*zt_times_s)(const double* Zt, const double* P, int b, int p, double* Yt);
};

/// The kernels for `isa` (the best version compiled at or below it).
const LayerKernels& layer_kernels(Isa isa = active_isa());

}  // namespace grainwave::modes_internal
