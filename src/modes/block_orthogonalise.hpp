#pragma once
// Private to src/modes: orthogonalisation of a new block W (n x p) of the
// block Krylov basis against the basis V_k before it, and its QR, for
// block_lanczos.cpp (as Spectra's LinAlg/Orthogonalization.h beside
// SymEigsBase).  All matrices column-major with leading dimension n.
#include <Eigen/Dense>

namespace grainwave::modes_internal {

/// Scratch of one orthogonalisation, kept across blocks.
struct BlockOrthogonaliser {
  BlockOrthogonaliser(int n, int ldh, int p) : n(n), p(p), ldh(ldh), C(ldh, p), C2(ldh, p), qr(n, p) {}
  int n, p, ldh;
  Eigen::MatrixXd C, C2;  ///< C(0:k, :) = V_k^T W; C2 scratch of the same shape
  Eigen::MatrixXd Q, R;   ///< R: the triangular factor of the block, W_in - V_k C = W_out R
  Eigen::HouseholderQR<Eigen::MatrixXd> qr;
  Eigen::LLT<Eigen::MatrixXd> llt;
};

/// Fused Cholesky QR, first part: one product [V_k W]^T W gives C = V_k^T W
/// and W^T W, so that (W - V_k C)^T (W - V_k C) = W^T W - C^T C = R^T R.
/// Returns true and R when that holds well enough: no column lost more than
/// a half of its norm (`lost` otherwise: cancellation spoils the
/// Pythagorean Gram) and R is far from singular.  Then W <- (W - V_k C)
/// R^-1 = W R^-1 - V_k (C R^-1), the second product.
bool cholesky_qr_fused(const double* V, int k, double* W, BlockOrthogonaliser& o, bool& lost);

/// After cholesky_qr_fused: a Cholesky QR of the result (one pass over the
/// block) restores orthonormality to round-off, W = W2 R2, R <- R2 R
/// (Householder if that Cholesky fails).
void cholesky_qr_repeat(double* W, BlockOrthogonaliser& o);

/// The fallback when cholesky_qr_fused returns false: W -= V_k C, and a
/// second Gram-Schmidt pass (DGKS: C2 = V_k^T W, W -= V_k C2, C += C2) when
/// `lost`; householder_qr() follows.
void dgks(const double* V, int k, double* W, BlockOrthogonaliser& o, bool lost);

/// Orthonormalise the n x p block W in place (Householder QR), W = Q R.
void householder_qr(double* W, BlockOrthogonaliser& o);

}  // namespace grainwave::modes_internal
