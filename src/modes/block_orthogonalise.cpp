// Orthogonalisation of a new block of the block Krylov basis
// (block_orthogonalise.hpp): block classical Gram-Schmidt with the QR of the
// block folded in (fused Cholesky QR), and the DGKS + Householder fallback.
#include "block_orthogonalise.hpp"

#include "lapack.hpp"

namespace grainwave::modes_internal {

bool cholesky_qr_fused(const double* V, int k, double* W, BlockOrthogonaliser& o, bool& lost) {
  const int n = o.n, p = o.p;
  Eigen::Map<Eigen::MatrixXd> w(W, n, p);
  gemm('T', 'N', k + p, p, n, 1.0, V, n, W, n, 0.0, o.C.data(), o.ldh);
  const Eigen::MatrixXd G0 = o.C.block(k, 0, p, p);
  Eigen::MatrixXd G1 = G0;
  G1.noalias() -= o.C.topRows(k).transpose() * o.C.topRows(k);
  lost = false;
  for (int q = 0; q < p; ++q) lost = lost || !(G1(q, q) >= 0.25 * G0(q, q));
  if (lost) return false;
  o.llt.compute(0.5 * (G1 + G1.transpose()));
  o.R = o.llt.matrixU();
  const Eigen::ArrayXd d = o.R.diagonal().array().abs();
  if (!(o.llt.info() == Eigen::Success && d.minCoeff() > 1e-4 * d.maxCoeff())) return false;
  auto Ru = o.R.triangularView<Eigen::Upper>();
  Ru.solveInPlace<Eigen::OnTheRight>(w);
  o.C2.topRows(k) = o.C.topRows(k);
  Eigen::Block<Eigen::MatrixXd> c2 = o.C2.topRows(k);
  Ru.solveInPlace<Eigen::OnTheRight>(c2);
  gemm('N', 'N', n, p, k, -1.0, V, n, o.C2.data(), o.ldh, 1.0, W, n);
  return true;
}

void cholesky_qr_repeat(double* W, BlockOrthogonaliser& o) {
  const int n = o.n, p = o.p;
  Eigen::Map<Eigen::MatrixXd> w(W, n, p);
  Eigen::MatrixXd G2(p, p);
  gemm('T', 'N', p, p, n, 1.0, W, n, W, n, 0.0, G2.data(), p);
  o.llt.compute(G2);
  if (o.llt.info() == Eigen::Success) {
    const Eigen::MatrixXd R2 = o.llt.matrixU();
    R2.triangularView<Eigen::Upper>().solveInPlace<Eigen::OnTheRight>(w);
    o.R = (R2 * o.R).eval();
    o.R.triangularView<Eigen::StrictlyLower>().setZero();
  } else {
    const Eigen::MatrixXd R1 = o.R;
    householder_qr(W, o);
    o.R = (o.R * R1).eval();
  }
}

void dgks(const double* V, int k, double* W, BlockOrthogonaliser& o, bool lost) {
  const int n = o.n, p = o.p;
  gemm('N', 'N', n, p, k, -1.0, V, n, o.C.data(), o.ldh, 1.0, W, n);
  if (!lost) return;
  gemm('T', 'N', k, p, n, 1.0, V, n, W, n, 0.0, o.C2.data(), o.ldh);
  gemm('N', 'N', n, p, k, -1.0, V, n, o.C2.data(), o.ldh, 1.0, W, n);
  o.C.topRows(k) += o.C2.topRows(k);
}

void householder_qr(double* W, BlockOrthogonaliser& o) {
  Eigen::Map<Eigen::MatrixXd> w(W, o.n, o.p);
  o.qr.compute(w);
  o.R = o.qr.matrixQR().topRows(o.p).triangularView<Eigen::Upper>();
  o.Q.setIdentity(o.n, o.p);
  o.qr.householderQ().applyThisOnTheLeft(o.Q);
  w = o.Q;
}

}  // namespace grainwave::modes_internal
