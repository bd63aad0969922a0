#include "grainwave/statics/crystal_preconditioner.hpp"

#include <fftw3.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>

#include "grainwave/util/threads.hpp"

namespace grainwave {

namespace {

using cd = std::complex<double>;

/// FFTW's planner is not thread-safe; realisations relax side by side.
std::mutex& planner_mutex() {
  static std::mutex m;
  return m;
}

struct Neighbour {
  Eigen::Matrix3d block;  ///< K_ij = -uu of the contact
  double dx, dy;          ///< in-plane offset r_j - r_i [m]
  int dl;                 ///< layer of j minus layer of i
};

/// The 12 contacts of an interior particle of a small crystal with the
/// packing's mean radius and contact distance, and its diagonal block.
std::vector<Neighbour> crystal_contacts(const Packing& p, const ContactLaw& law, double d, double prestress,
                                        Eigen::Matrix3d& diagonal) {
  double mean_radius = 0.0;
  for (double a : p.radius) mean_radius += a;
  mean_radius /= double(p.size());
  const double overlap = 2.0 * mean_radius - d;
  if (!(overlap > 0.0))
    throw std::invalid_argument("crystal preconditioner: the mean radius gives no overlap at the lattice spacing");
  FccSpec spec;
  spec.nx = spec.ny = 3;
  spec.nz = 3;
  spec.radius = mean_radius;
  spec.overlap = overlap;
  spec.density = p.density > 0 ? p.density : 1.0;
  const Packing c = make_fcc(spec);
  const std::uint32_t i = 2 * 9 + 4;  // layer 2, site (1, 1)
  diagonal.setZero();
  std::vector<Neighbour> out;
  for (std::uint32_t j = 0; j < c.size(); ++j) {
    if (j == i) continue;
    ContactBlocks b;
    const Pair pair{std::min(i, j), std::max(i, j)};
    if (!contact_blocks(c, law, pair, prestress, b)) continue;
    const Vec3 s = c.separation(i, j);
    diagonal += b.uu;
    out.push_back({-b.uu, s.x(), s.y(), c.layer[j] - c.layer[i]});
  }
  if (out.size() != 12)
    throw std::invalid_argument("crystal preconditioner: the crystal has " + std::to_string(out.size()) +
                                " contacts per particle, expected 12");
  return out;
}

using Block3 = Eigen::Matrix<cd, 3, 3>;
using Vec3c = Eigen::Matrix<cd, 3, 1>;
}  // namespace

CrystalPreconditioner::CrystalPreconditioner(const Packing& p, const ContactLaw& law, const DofMap& dofs,
                                             double prestress, double shift) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("crystal preconditioner: " + what); };
  if (dofs.dofs_per_particle != 3) fail("needs the translational DOF map (3 per particle)");
  const double d = p.layer_spacing * std::numbers::sqrt2;
  if (!(d > 0)) fail("the packing has no layer spacing");
  nx_ = int(std::lround(p.box.lx / d));
  ny_ = int(std::lround(p.box.ly / d));
  nz_ = p.nz;
  if (nx_ < 3 || ny_ < 3 || std::abs(nx_ * d - p.box.lx) > 1e-9 * p.box.lx ||
      std::abs(ny_ * d - p.box.ly) > 1e-9 * p.box.ly)
    fail("the box is not a whole number (>= 3) of lattice spacings");
  const int nn = nx_ * ny_;
  const std::size_t layer_stride = 3 * std::size_t(nn);

  // Lattice site of every DOF.
  slot_.resize(dofs.size());
  std::vector<std::uint8_t> seen(std::size_t(nz_) * layer_stride, 0);
  for (std::size_t r = 0; r < dofs.size(); ++r) {
    const std::uint32_t i = dofs.particle[r];
    const int l = p.layer[i], c = dofs.component[r];
    if (l < 1 || l > nz_ || c > 2) fail("DOF " + std::to_string(r) + " is not a translation of a mobile layer");
    const double shift_l = (l % 2) * 0.5 * d;
    const double fx = (p.ref[i].x() - shift_l) / d, fy = (p.ref[i].y() - shift_l) / d;
    const long ix = std::lround(fx), iy = std::lround(fy);
    if (std::abs(fx - double(ix)) > 1e-6 || std::abs(fy - double(iy)) > 1e-6)
      fail("particle " + std::to_string(i) + " is not on a lattice site of its layer");
    const long sx = ((ix % nx_) + nx_) % nx_, sy = ((iy % ny_) + ny_) % ny_;
    const std::size_t s = std::size_t(l - 1) * layer_stride + std::size_t(c) * nn + std::size_t(sy) * nx_ + sx;
    if (seen[s]++) fail("two particles on one lattice site (layer " + std::to_string(l) + ")");
    slot_[r] = int(s);
  }

  // Blocks per in-plane wavevector k = 2 pi (mx / (nx d), my / (ny d)).
  Eigen::Matrix3d D0;
  const std::vector<Neighbour> nb = crystal_contacts(p, law, d, prestress, D0);
  diag_.resize(nn);
  up_.resize(nn);
  std::vector<Block> down(nn);
  phase_.resize(nn);
  const double two_pi = 2.0 * std::numbers::pi;
  for (int my = 0; my < ny_; ++my)
    for (int mx = 0; mx < nx_; ++mx) {
      const int k = my * nx_ + mx;
      const double kx = two_pi * mx / (nx_ * d), ky = two_pi * my / (ny_ * d);
      Block D = (D0 + shift * Eigen::Matrix3d::Identity()).cast<cd>(), U = Block::Zero(), L = Block::Zero();
      for (const Neighbour& n : nb) {
        const cd e = std::polar(1.0, kx * n.dx + ky * n.dy);
        Block& target = n.dl == 0 ? D : (n.dl > 0 ? U : L);
        target += e * n.block.cast<cd>();
      }
      diag_[k] = D;
      up_[k] = U;
      down[k] = L;
      phase_[k] = std::polar(1.0, -0.5 * d * (kx + ky));
    }

  // Block elimination: Lambda_1 = D, Lambda_l = D - L Lambda_{l-1}^-1 U.
  inverse_.resize(std::size_t(nz_) * nn);
  parallel_chunks(nn, 16, [&](long k0, long k1) {
    for (long k = k0; k < k1; ++k) {
      Block lambda = diag_[k];
      for (int l = 0; l < nz_; ++l) {
        if (l > 0) lambda = diag_[k] - down[k] * inverse_[std::size_t(l - 1) * nn + k] * up_[k];
        inverse_[std::size_t(l) * nn + k] = lambda.inverse();
      }
    }
  });
  // The coupling to the layer below is kept as up_ = L^H's partner: store L.
  down_ = std::move(down);

  buffer_.assign(std::size_t(nz_) * layer_stride, cd(0.0, 0.0));
  const std::lock_guard<std::mutex> lock(planner_mutex());
  int n2[2] = {ny_, nx_};
  auto* b = reinterpret_cast<fftw_complex*>(buffer_.data());
  const unsigned flags = FFTW_ESTIMATE | FFTW_UNALIGNED;
  plan_forward_ = fftw_plan_many_dft(2, n2, 3, b, nullptr, 1, nn, b, nullptr, 1, nn, FFTW_FORWARD, flags);
  plan_backward_ = fftw_plan_many_dft(2, n2, 3, b, nullptr, 1, nn, b, nullptr, 1, nn, FFTW_BACKWARD, flags);
  if (!plan_forward_ || !plan_backward_) fail("FFTW could not plan the layer transforms");
}

CrystalPreconditioner::~CrystalPreconditioner() {
  const std::lock_guard<std::mutex> lock(planner_mutex());
  if (plan_forward_) fftw_destroy_plan(static_cast<fftw_plan>(plan_forward_));
  if (plan_backward_) fftw_destroy_plan(static_cast<fftw_plan>(plan_backward_));
}

std::size_t CrystalPreconditioner::bytes() const {
  return inverse_.size() * sizeof(Block) + buffer_.size() * sizeof(cd) + slot_.size() * sizeof(int);
}

void CrystalPreconditioner::forward(const Eigen::VectorXd& v) const {
  std::fill(buffer_.begin(), buffer_.end(), cd(0.0, 0.0));
  for (std::size_t r = 0; r < slot_.size(); ++r) buffer_[slot_[r]] = v[Eigen::Index(r)];
  const int nn = nx_ * ny_;
  parallel_chunks(nz_, 8, [&](long l0, long l1) {
    for (long l = l0; l < l1; ++l) {
      auto* b = reinterpret_cast<fftw_complex*>(buffer_.data() + std::size_t(l) * 3 * nn);
      fftw_execute_dft(static_cast<fftw_plan>(plan_forward_), b, b);
      if ((l + 1) % 2 == 0) continue;  // layer index l + 1 even: no half-spacing shift
      for (int c = 0; c < 3; ++c)
        for (int k = 0; k < nn; ++k) buffer_[std::size_t(l) * 3 * nn + std::size_t(c) * nn + k] *= phase_[k];
    }
  });
}

void CrystalPreconditioner::backward(Eigen::VectorXd& v) const {
  const int nn = nx_ * ny_;
  parallel_chunks(nz_, 8, [&](long l0, long l1) {
    for (long l = l0; l < l1; ++l) {
      if ((l + 1) % 2 != 0)
        for (int c = 0; c < 3; ++c)
          for (int k = 0; k < nn; ++k)
            buffer_[std::size_t(l) * 3 * nn + std::size_t(c) * nn + k] *= std::conj(phase_[k]);
      auto* b = reinterpret_cast<fftw_complex*>(buffer_.data() + std::size_t(l) * 3 * nn);
      fftw_execute_dft(static_cast<fftw_plan>(plan_backward_), b, b);
    }
  });
  const double scale = 1.0 / nn;
  v.resize(Eigen::Index(slot_.size()));
  for (std::size_t r = 0; r < slot_.size(); ++r) v[Eigen::Index(r)] = buffer_[slot_[r]].real() * scale;
}

void CrystalPreconditioner::apply(const Eigen::VectorXd& r, Eigen::VectorXd& z) const {
  forward(r);
  const int nn = nx_ * ny_;
  auto at = [&](int l, long k) {
    const std::size_t base = std::size_t(l) * 3 * nn + std::size_t(k);
    return Eigen::Map<Vec3c, 0, Eigen::InnerStride<>>(buffer_.data() + base, Eigen::InnerStride<>(nn));
  };
  // Every k is its own recursion over the layers; a chunk of consecutive k
  // takes each layer step for all of them, so that the buffer and inverse_
  // are read in runs of the chunk's k instead of one k per cache line.
  parallel_chunks(nn, 16, [&](long k0, long k1) {
    // y_l = r_l - L W_{l-1} y_{l-1}, then x_l = W_l (y_l - U x_{l+1}).
    for (int l = 1; l < nz_; ++l)
      for (long k = k0; k < k1; ++k) {
        const Vec3c prev = at(l - 1, k);
        at(l, k) -= down_[k] * (inverse_[std::size_t(l - 1) * nn + k] * prev);
      }
    for (long k = k0; k < k1; ++k)
      at(nz_ - 1, k) = (inverse_[std::size_t(nz_ - 1) * nn + k] * Vec3c(at(nz_ - 1, k))).eval();
    for (int l = nz_ - 2; l >= 0; --l)
      for (long k = k0; k < k1; ++k) {
        const Vec3c next = at(l + 1, k);
        const Vec3c y = Vec3c(at(l, k)) - up_[k] * next;
        at(l, k) = inverse_[std::size_t(l) * nn + k] * y;
      }
  });
  backward(z);
}

void CrystalPreconditioner::multiply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  forward(x);
  const int nn = nx_ * ny_;
  std::vector<cd> out(buffer_.size());
  for (int l = 0; l < nz_; ++l)
    for (int k = 0; k < nn; ++k) {
      auto get = [&](int m) {
        Vec3c v;
        for (int c = 0; c < 3; ++c) v[c] = buffer_[std::size_t(m) * 3 * nn + std::size_t(c) * nn + k];
        return v;
      };
      Vec3c s = diag_[k] * get(l);
      if (l > 0) s += down_[k] * get(l - 1);
      if (l + 1 < nz_) s += up_[k] * get(l + 1);
      for (int c = 0; c < 3; ++c) out[std::size_t(l) * 3 * nn + std::size_t(c) * nn + k] = s[c];
    }
  buffer_ = std::move(out);
  backward(y);
}

void symmetric_multiply(const SparseMatrix& K, const Eigen::VectorXd& x, Eigen::VectorXd& y) {
  y.resize(K.rows());
  const int* outer = K.outerIndexPtr();
  const int* inner = K.innerIndexPtr();
  const double* value = K.valuePtr();
  parallel_chunks(K.cols(), 4096, [&](long c0, long c1) {
    for (long c = c0; c < c1; ++c) {
      double s = 0.0;
      for (int k = outer[c]; k < outer[c + 1]; ++k) s += value[k] * x[inner[k]];
      y[c] = s;
    }
  });
}

namespace {
typedef double Lanes __attribute__((vector_size(4 * sizeof(double))));

/// The upper blocks of block row p (or all of them): lane a sums row 3 p + a
/// over column 3 p + a of each block; lane 3 sums the next stored entries
/// and is dropped.  -ffp-contract=off: every lane multiplies, then adds.
inline __attribute__((always_inline)) void add_blocks(Lanes& s, const std::int64_t k0, const std::int64_t k1,
                                                      const std::int32_t* column, const double* value,
                                                      const double* x) {
  for (std::int64_t k = k0; k < k1; ++k) {
    const double* v = value + 9 * k;
    const double* xq = x + 3 * std::int64_t(column[k]);
    for (int b = 0; b < 3; ++b) {
      Lanes entries;
      std::memcpy(&entries, v + 3 * b, sizeof entries);
      s += entries * xq[b];
    }
  }
}

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#endif
void block_rows_multiply(const std::int64_t* ptr, const std::int32_t* column, const double* value,
                         const std::int64_t* lower_ptr, const std::int32_t* lower_column,
                         const std::int64_t* lower_source, const double* x, double* y, long p0, long p1) {
  for (long p = p0; p < p1; ++p) {
    Lanes s = {0.0, 0.0, 0.0, 0.0};
    if (lower_ptr) {
      // Blocks left of the diagonal: block (q, p) of row q transposed, its
      // (b, a) entry for lane a and column b.
      for (std::int64_t k = lower_ptr[p]; k < lower_ptr[p + 1]; ++k) {
        const double* v = value + 9 * lower_source[k];
        const double* xq = x + 3 * std::int64_t(lower_column[k]);
        for (int b = 0; b < 3; ++b) {
          const Lanes entries = {v[b], v[3 + b], v[6 + b], 0.0};
          s += entries * xq[b];
        }
      }
    }
    add_blocks(s, ptr[p], ptr[p + 1], column, value, x);
    y[3 * p] = s[0];
    y[3 * p + 1] = s[1];
    y[3 * p + 2] = s[2];
  }
}
}  // namespace

SymmetricBlocks::SymmetricBlocks(const SparseMatrix& K) {
  if (K.rows() != K.cols() || K.rows() % 3 != 0)
    throw std::invalid_argument("SymmetricBlocks: K must be square, of 3 n rows");
  block_rows_ = K.rows() / 3;
  if (!build(K, true)) build(K, false);
}

bool SymmetricBlocks::build(const SparseMatrix& K, bool half) {
  const int* outer = K.outerIndexPtr();
  const int* inner = K.innerIndexPtr();
  const double* entry = K.valuePtr();
  // The block columns of block row p: those of the rows stored in columns
  // 3 p .. 3 p + 2 (K symmetric: column r is row r), increasing.
  // Each column's rows increase, so its blocks form one increasing run: q
  // is the union of the three runs (merged through `run` and `merged`).
  struct Scratch {
    std::vector<std::int32_t> q, run, merged;
  };
  auto blocks_of = [&](long p, Scratch& w) {
    w.q.clear();
    for (long c = 3 * p; c < 3 * p + 3; ++c) {
      w.run.clear();
      for (int k = outer[c]; k < outer[c + 1]; ++k) {
        const std::int32_t b = std::int32_t(inner[k] / 3);
        if (w.run.empty() || w.run.back() != b) w.run.push_back(b);
      }
      w.merged.clear();
      std::set_union(w.q.begin(), w.q.end(), w.run.begin(), w.run.end(), std::back_inserter(w.merged));
      std::swap(w.q, w.merged);
    }
  };
  // With `half`, row p keeps its blocks q >= p and refers to block (q, p)
  // of row q for each q < p.
  auto first_kept = [&](const std::vector<std::int32_t>& q, long p) {
    return half ? std::size_t(std::lower_bound(q.begin(), q.end(), std::int32_t(p)) - q.begin()) : std::size_t(0);
  };
  ptr_.assign(std::size_t(block_rows_) + 1, 0);
  lower_ptr_.assign(half ? std::size_t(block_rows_) + 1 : 0, 0);
  parallel_chunks(block_rows_, 4096, [&](long p0, long p1) {
    Scratch w;
    for (long p = p0; p < p1; ++p) {
      blocks_of(p, w);
      const std::size_t lower = first_kept(w.q, p);
      ptr_[std::size_t(p) + 1] = std::int64_t(w.q.size() - lower);
      if (half) lower_ptr_[std::size_t(p) + 1] = std::int64_t(lower);
    }
  });
  for (long p = 0; p < block_rows_; ++p) {
    ptr_[std::size_t(p) + 1] += ptr_[std::size_t(p)];
    if (half) lower_ptr_[std::size_t(p) + 1] += lower_ptr_[std::size_t(p)];
  }
  column_.resize(std::size_t(ptr_.back()));
  value_.assign(9 * column_.size() + 1, 0.0);
  lower_column_.resize(half ? std::size_t(lower_ptr_.back()) : 0);
  lower_source_.resize(lower_column_.size());
  parallel_chunks(block_rows_, 4096, [&](long p0, long p1) {
    Scratch w;
    for (long p = p0; p < p1; ++p) {
      blocks_of(p, w);
      const std::size_t lower = first_kept(w.q, p);
      const std::int64_t first = ptr_[std::size_t(p)];
      std::copy(w.q.begin() + std::ptrdiff_t(lower), w.q.end(), column_.begin() + first);
      if (half) std::copy(w.q.begin(), w.q.begin() + std::ptrdiff_t(lower), lower_column_.begin() + lower_ptr_[std::size_t(p)]);
      for (int a = 0; a < 3; ++a) {
        const long c = 3 * p + a;
        std::size_t blk = std::size_t(first);  // the rows of column c increase, so do their blocks
        for (int k = outer[c]; k < outer[c + 1]; ++k) {
          const std::int32_t qk = std::int32_t(inner[k] / 3);
          if (qk < std::int32_t(p) && half) continue;
          while (column_[blk] != qk) ++blk;
          value_[9 * blk + std::size_t(3 * (inner[k] % 3) + a)] = entry[k];
        }
      }
    }
  });
  if (!half) return true;
  // Each block left of the diagonal must be the transpose of its mirror to
  // the bit, an entry column c does not store a zero there: then every row
  // sums the values of its own column, in the same order.
  bool symmetric = true;
  parallel_chunks(block_rows_, 4096, [&](long p0, long p1) {
    bool ok = true;
    std::vector<double> own;  // own[9 (l - l0) + 3 a + b] = K(3 q + b, 3 p + a), q = lower_column_[l]
    for (long p = p0; p < p1 && ok; ++p) {
      const std::int64_t l0 = lower_ptr_[std::size_t(p)], l1 = lower_ptr_[std::size_t(p) + 1];
      own.assign(9 * std::size_t(l1 - l0), 0.0);
      for (int a = 0; a < 3; ++a) {
        const long c = 3 * p + a;
        std::int64_t l = l0;  // the rows of column c increase, so do their blocks
        for (int k = outer[c]; k < outer[c + 1] && inner[k] < 3 * p; ++k) {
          const std::int32_t q = std::int32_t(inner[k] / 3);
          while (lower_column_[std::size_t(l)] != q) ++l;
          own[std::size_t(9 * (l - l0) + 3 * a + inner[k] % 3)] = entry[k];
        }
      }
      for (std::int64_t l = l0; l < l1 && ok; ++l) {
        const std::int32_t q = lower_column_[std::size_t(l)];
        const auto row_begin = column_.begin() + ptr_[std::size_t(q)], row_end = column_.begin() + ptr_[std::size_t(q) + 1];
        const auto at = std::lower_bound(row_begin, row_end, std::int32_t(p));
        if (at == row_end || *at != std::int32_t(p)) {
          ok = false;
          break;
        }
        lower_source_[std::size_t(l)] = std::int64_t(at - column_.begin());
        const double* mirror = value_.data() + 9 * lower_source_[std::size_t(l)];
        for (int e = 0; e < 9; ++e) ok = ok && own[std::size_t(9 * (l - l0) + e)] == mirror[e];
      }
    }
    if (!ok) {
#pragma omp atomic write
      symmetric = false;
    }
  });
  return symmetric;
}

void SymmetricBlocks::multiply(const Eigen::VectorXd& x, Eigen::VectorXd& y) const {
  y.resize(3 * block_rows_);
  const bool half = !lower_ptr_.empty();
  parallel_chunks(block_rows_, 2048, [&](long p0, long p1) {
    block_rows_multiply(ptr_.data(), column_.data(), value_.data(), half ? lower_ptr_.data() : nullptr,
                        lower_column_.data(), lower_source_.data(), x.data(), y.data(), p0, p1);
  });
}

std::size_t SymmetricBlocks::bytes() const {
  return (ptr_.size() + lower_ptr_.size() + lower_source_.size()) * sizeof(std::int64_t) +
         (column_.size() + lower_column_.size()) * sizeof(std::int32_t) + value_.size() * sizeof(double);
}

CgResult crystal_cg(const SparseMatrix& K, const CrystalPreconditioner& P, const Eigen::VectorXd& b,
                    double tolerance, int max_iterations) {
  const Eigen::Index n = b.size(), np = n / 3;
  // Block-Jacobi smoothing: the inverse 3 x 3 diagonal block of every
  // particle (the DOF map is 3 per particle, in particle order).
  std::vector<Eigen::Matrix3d> block_inverse(np);
  parallel_chunks(np, 1024, [&](long q0, long q1) {
    for (long q = q0; q < q1; ++q) {
      Eigen::Matrix3d B;
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c) B(a, c) = K.coeff(3 * q + a, 3 * q + c);
      block_inverse[q] = B.inverse();
    }
  });
  const SymmetricBlocks Kb(K);
  auto smooth = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) {  // z += omega D^-1 r
    parallel_chunks(np, 4096, [&](long q0, long q1) {
      for (long q = q0; q < q1; ++q)
        z.segment<3>(3 * q) += crystal_cg_omega * (block_inverse[q] * r.segment<3>(3 * q));
    });
  };
  // The symmetric two-level application: smooth, correct with the crystal's
  // exact inverse, smooth again (docs/theory.md 5.1).
  Eigen::VectorXd work, rr;
  auto precondition = [&](const Eigen::VectorXd& r, Eigen::VectorXd& z) {
    z = Eigen::VectorXd::Zero(n);
    smooth(r, z);
    Kb.multiply(z, work);
    rr = r - work;
    P.apply(rr, work);
    z += work;
    Kb.multiply(z, work);
    rr = r - work;
    smooth(rr, z);
  };
  CgResult out;
  out.x = Eigen::VectorXd::Zero(n);
  const double bnorm = b.norm();
  if (bnorm == 0.0) {
    out.converged = true;
    return out;
  }
  Eigen::VectorXd r = b, z, d, kd;
  precondition(r, z);
  d = z;
  double rz = r.dot(z);
  const double target = tolerance * bnorm;
  for (int k = 0; k < max_iterations; ++k) {
    Kb.multiply(d, kd);
    const double curvature = d.dot(kd);
    if (!(curvature > 0)) {
      out.indefinite = true;
      break;
    }
    const double a = rz / curvature;
    out.x += a * d;
    r -= a * kd;
    out.iterations = k + 1;
    if (r.norm() <= target) break;
    precondition(r, z);
    const double rz_new = r.dot(z);
    d = z + (rz_new / rz) * d;
    rz = rz_new;
  }
  out.relative_residual = r.norm() / bnorm;
  out.converged = !out.indefinite && out.relative_residual <= tolerance;
  return out;
}

}  // namespace grainwave
