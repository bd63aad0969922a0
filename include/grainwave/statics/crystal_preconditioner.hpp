#pragma once
// The stiffness of the packing's crystal, inverted exactly in O(N log N):
// a preconditioner for K x = b on packings too large to factorise.
//
// The FCC crystal of square layers is translation invariant in x and y and
// made of identical layers, so with the Fourier transform of each layer on
// the particles' physical positions (docs/theory.md section 5.1) its
// translational stiffness becomes, for every in-plane wavevector k, one
// block-tridiagonal system over the mobile layers with the same 3 x 3
// Hermitian blocks on every layer:
//   L(k) x_{l-1} + D(k) x_l + L(k)^H x_{l+1} = r_l,  l = 1 .. nz,
// which block Gaussian elimination solves in O(nz).  The blocks come from
// the contact's own stiffness (contact/stiffness.hpp contact_blocks) on a
// small crystal with the packing's mean radius and contact distance, so the
// preconditioner is the exact K of the monodisperse crystal (plus the same
// diagonal shift), and K of the relaxed packing differs from it by the
// disorder alone.  Memory: nz nx ny Hermitian 3 x 3 inverses (144 B each).
#include <Eigen/Dense>
#include <complex>
#include <cstdint>
#include <vector>

#include "grainwave/contact/stiffness.hpp"

namespace grainwave {

class CrystalPreconditioner {
 public:
  /// For the translational DOF map `dofs` (3 per mobile particle) of `p`,
  /// with the prestress term scaled by `prestress` as in the matrix it
  /// preconditions, and `shift` [N/m] added to the diagonal.  Throws
  /// std::invalid_argument when p is not an FCC packing of square layers made
  /// by make_fcc (every mobile particle's lattice site must be found).
  CrystalPreconditioner(const Packing& p, const ContactLaw& law, const DofMap& dofs, double prestress, double shift);
  ~CrystalPreconditioner();
  CrystalPreconditioner(const CrystalPreconditioner&) = delete;
  CrystalPreconditioner& operator=(const CrystalPreconditioner&) = delete;

  /// z = P^-1 r (same bits for any thread count: every k and every layer is
  /// computed on its own).
  void apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const;
  /// The crystal operator itself, y = P x (for tests).
  void multiply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;
  std::size_t bytes() const;

 private:
  using Block = Eigen::Matrix<std::complex<double>, 3, 3>;
  void forward(const Eigen::VectorXd& v) const;
  void backward(Eigen::VectorXd& v) const;

  int nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<int> slot_;              ///< per DOF: index in the layer-major buffer
  std::vector<Block> diag_, up_, down_;  ///< D(k) and the couplings to the layer above and below, per k
  std::vector<Block> inverse_;         ///< Lambda_l(k)^-1 of the elimination, [l][k]
  std::vector<std::complex<double>> phase_;  ///< e^{-i k . s d} of odd layers, per k
  mutable std::vector<std::complex<double>> buffer_;  ///< [l][component][iy][ix]
  void* plan_forward_ = nullptr;
  void* plan_backward_ = nullptr;
};

/// K x = b by conjugate gradients with a symmetric two-level preconditioner:
/// a damped block-Jacobi sweep (3 x 3 diagonal blocks of K, weight
/// crystal_cg_omega), the crystal's exact inverse on the remaining residual,
/// and the same sweep again.  The sweeps take the local stiffness of each
/// particle (fewer contacts than the crystal's twelve, rattlers held by the
/// shift alone); the crystal takes the long waves, which block-Jacobi alone
/// would need O(nz^2) iterations for.  On the Da = 2 delta_bar column this
/// takes ~12 iterations per Newton step to 1e-6 (docs/performance.md).  K
/// symmetric positive definite, both triangles stored, 3 DOFs per particle.
inline constexpr double crystal_cg_omega = 0.7;
struct CgResult {
  Eigen::VectorXd x;
  int iterations = 0;
  double relative_residual = 0.0;  ///< |b - K x| / |b| at the end
  bool converged = false;          ///< reached the tolerance
  bool indefinite = false;         ///< stopped on a direction with d.K d <= 0
};
CgResult crystal_cg(const SparseMatrix& K, const CrystalPreconditioner& P, const Eigen::VectorXd& b,
                    double tolerance, int max_iterations);

/// y = K x for a symmetric K stored column-major (both triangles): row r is
/// column r, summed in its stored order, rows in parallel (same bits for any
/// thread count).
void symmetric_multiply(const SparseMatrix& K, const Eigen::VectorXd& x, Eigen::VectorXd& y);

/// The same product on K copied into 3 x 3 blocks (3 DOFs per particle), the
/// CG's operator: y_r is still the sum over column r's stored entries in
/// increasing row order, so the result is symmetric_multiply's to the bit
/// (an entry of a block that K does not store is a zero, and a product with
/// it adds nothing: s + 0 x = s for every s but -0, which a sum started at
/// +0 never becomes).  The three rows of a particle are summed side by side
/// in one vector.  The product streams K from memory, so when K is
/// symmetric to the bit (the assembler's is) only the blocks on and right
/// of the diagonal are kept, and a row reads those left of it from their
/// mirrors, which the rows before it have just brought into the cache
/// (docs/performance.md, "Relaxation").
class SymmetricBlocks {
 public:
  /// K square, of 3 n rows, both triangles stored.
  explicit SymmetricBlocks(const SparseMatrix& K);
  /// y = K x (y resized), block rows in parallel.
  void multiply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const;
  /// Whether the blocks right of the diagonal stand for those left of it.
  bool half() const { return !lower_ptr_.empty(); }
  std::size_t bytes() const;

 private:
  bool build(const SparseMatrix& K, bool half);
  long block_rows_ = 0;
  // Row p's blocks q >= p, or all of its blocks when K is not symmetric to
  // the bit (then lower_ptr_ is empty).
  std::vector<std::int64_t> ptr_;     ///< first block of each block row (block_rows + 1)
  std::vector<std::int32_t> column_;  ///< block column of each block, increasing within a row
  std::vector<double> value_;         ///< 9 per block, (a, b) = K(3 q + b, 3 p + a) at 3 b + a; one zero after the last
  // Row p's blocks q < p: block (q, p) of row q, transposed.
  std::vector<std::int64_t> lower_ptr_;     ///< first of each block row (block_rows + 1)
  std::vector<std::int32_t> lower_column_;  ///< q, increasing within a row
  std::vector<std::int64_t> lower_source_;  ///< index of block (q, p) in column_ and value_
};

}  // namespace grainwave
