// The kernel polynomial method on the distributed K (modes/kpm.hpp has the
// serial one and the definitions).  Each rank holds its rows of
// A~ = (M^-1/2 K M^-1/2 - b I) / a in the block-sparse form of the serial
// recursion (modes/bsr.hpp), over its own particles and the ghost particles
// its rows reach, numbered in global order; the start vectors are the
// serial ones (modes/kpm_start.hpp: the same columns, the same entries on
// each row), processed in the same panels of W vectors.  Per Chebyshev step
// of a panel: one halo exchange (a PETSc VecScatter of the ghost rows of
// the interleaved panel), then the serial step kernel on the rank's rows,
// its dot products summed per row chunk of the serial grid
// (kpm_chunk_particles block rows from particle 0, cut at the slab
// boundaries) and the chunks in order.  At the end of a panel one
// MPI_Allgather of every step's local sums; each rank adds the ranks' sums
// in rank order.  So one rank count gives one result, on every rank and for
// any thread count; one rank gives the serial moments to the bit when K
// holds the serial values.
#include <mpi.h>
#include <petscvec.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "grainwave/modes/bsr.hpp"
#include "grainwave/modes/kpm_start.hpp"
#include "grainwave/mpi/session.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/util/threads.hpp"
#include "system.hpp"

namespace grainwave::mpi::detail {

namespace {

/// A rank's rows of A~ with its ghost particles: block rows of the
/// extended numbering (the ghost particles below the slab, the slab's own,
/// the ghosts above, i.e. global order), of which only the slab's have
/// blocks; the ghost rows are filled by the halo exchange.
struct LocalOperator {
  BsrMatrix A;
  long below = 0, own = 0;             ///< ghost block rows before the slab; the slab's block rows
  long first_block = 0;                ///< global block row of the slab's first
  std::vector<PetscInt> ghost_rows;    ///< global DOF rows of the ghosts, increasing
  std::vector<PetscInt> ghost_slots;   ///< their rows in the extended numbering
  /// Where the slab's rows start in an extended panel of W interleaved vectors.
  std::size_t own_offset(int W) const { return std::size_t(below * A.block) * std::size_t(W); }
};

LocalOperator local_operator(const System& s, double a, double b) {
  const int B = s.dofs.dofs_per_particle;
  if (s.lo % B != 0 || s.hi % B != 0) throw std::logic_error("KPM over MPI: a slab boundary splits a particle's DOFs");
  LocalOperator L;
  L.first_block = s.lo / B;
  L.own = (s.hi - s.lo) / B;
  const long last_block = L.first_block + L.own;
  // the rows of K this rank holds (global columns, increasing)
  std::vector<std::vector<PetscInt>> cols(std::size_t(s.hi - s.lo));
  std::vector<std::vector<double>> vals(std::size_t(s.hi - s.lo));
  std::vector<long> ghosts;
  for (PetscInt i = s.lo; i < s.hi; ++i) {
    PetscInt nc;
    const PetscInt* c;
    const PetscScalar* v;
    check(MatGetRow(s.K, i, &nc, &c, &v), "MatGetRow");
    cols[std::size_t(i - s.lo)].assign(c, c + nc);
    vals[std::size_t(i - s.lo)].assign(v, v + nc);
    check(MatRestoreRow(s.K, i, &nc, &c, &v), "MatRestoreRow");  // (sets nc to 0)
    for (const PetscInt col : cols[std::size_t(i - s.lo)]) {
      const long J = long(col) / B;
      if (J < L.first_block || J >= last_block) ghosts.push_back(J);
    }
  }
  std::sort(ghosts.begin(), ghosts.end());
  ghosts.erase(std::unique(ghosts.begin(), ghosts.end()), ghosts.end());
  L.below = long(std::lower_bound(ghosts.begin(), ghosts.end(), L.first_block) - ghosts.begin());
  const long ext = long(ghosts.size()) + L.own;
  auto slot_of = [&](long J) {  // global block -> extended block
    if (J >= L.first_block && J < last_block) return L.below + (J - L.first_block);
    const long g = long(std::lower_bound(ghosts.begin(), ghosts.end(), J) - ghosts.begin());
    return g < L.below ? g : g + L.own;
  };
  for (long G : ghosts)
    for (int r = 0; r < B; ++r) {
      L.ghost_rows.push_back(PetscInt(G * B + r));
      L.ghost_slots.push_back(PetscInt(slot_of(G) * B + r));
    }
  // the blocks, with the entries of modes/bsr.hpp scaled_bsr, in the extended numbering
  const Eigen::VectorXd sc = s.m.cwiseSqrt().cwiseInverse();
  Eigen::VectorXd se(ext * B);
  for (long X = 0; X < ext; ++X) {
    const long G = X < L.below ? ghosts[std::size_t(X)]
                   : X < L.below + L.own ? L.first_block + (X - L.below)
                                         : ghosts[std::size_t(X - L.own)];
    for (int r = 0; r < B; ++r) se[X * B + r] = sc[G * B + r];
  }
  L.A = scaled_bsr_rows(
      ext, B, se, a, b, [&](long X) { return X >= L.below && X < L.below + L.own; },
      [&](long e, std::vector<long>& c, std::vector<double>& v) {
        const std::size_t i = std::size_t(e - L.below * B);  // the rank's row
        c.clear();
        for (const PetscInt j : cols[i]) c.push_back(slot_of(long(j) / B) * B + long(j) % B);
        v = vals[i];
      });
  return L;
}

/// The halo exchange of a panel of W interleaved vectors in the extended
/// numbering: the ghost rows from the ranks that own them.
class Halo {
 public:
  Halo(const LocalOperator& L, PetscInt ndof, int W) : own_offset_(L.own_offset(W)) {
    if (std::int64_t(ndof) * W > std::int64_t(std::numeric_limits<PetscInt>::max()))
      throw std::runtime_error("KPM over MPI: " + std::to_string(ndof) + " DOFs x a panel of " + std::to_string(W) +
                               " vectors exceed PETSc's index range (use the 64-bit-index PETSc build)");
    const PetscInt own = PetscInt(L.own * L.A.block), ext = PetscInt(L.A.rows());
    check(VecCreateMPIWithArray(PETSC_COMM_WORLD, W, own * W, ndof * W, nullptr, &global_), "VecCreateMPIWithArray");
    check(VecCreateSeqWithArray(PETSC_COMM_SELF, W, ext * W, nullptr, &local_), "VecCreateSeqWithArray");
    IS from, to;
    check(ISCreateBlock(PETSC_COMM_SELF, W, PetscInt(L.ghost_rows.size()), L.ghost_rows.data(), PETSC_COPY_VALUES, &from),
          "ISCreateBlock");
    check(ISCreateBlock(PETSC_COMM_SELF, W, PetscInt(L.ghost_slots.size()), L.ghost_slots.data(), PETSC_COPY_VALUES, &to),
          "ISCreateBlock");
    check(VecScatterCreate(global_, from, local_, to, &scatter_), "VecScatterCreate");
    ISDestroy(&from);
    ISDestroy(&to);
  }
  ~Halo() {
    VecScatterDestroy(&scatter_);
    VecDestroy(&local_);
    VecDestroy(&global_);
  }
  Halo(const Halo&) = delete;
  Halo& operator=(const Halo&) = delete;
  /// The ghost rows of the extended panel X from the owners' rows (collective).
  void operator()(double* X) {
    check(VecPlaceArray(global_, X + own_offset_), "VecPlaceArray");
    check(VecPlaceArray(local_, X), "VecPlaceArray");
    check(VecScatterBegin(scatter_, global_, local_, INSERT_VALUES, SCATTER_FORWARD), "VecScatterBegin");
    check(VecScatterEnd(scatter_, global_, local_, INSERT_VALUES, SCATTER_FORWARD), "VecScatterEnd");
    check(VecResetArray(local_), "VecResetArray");
    check(VecResetArray(global_), "VecResetArray");
  }

 private:
  std::size_t own_offset_;  // the slab's first row in the extended panel
  Vec global_ = nullptr, local_ = nullptr;
  VecScatter scatter_ = nullptr;
};

/// The chunks of the serial grid (kpm_chunk_particles block rows from global
/// block 0) cut at the slab's boundaries, as extended block rows [first, second).
std::vector<std::pair<long, long>> local_chunks(const LocalOperator& L) {
  std::vector<std::pair<long, long>> c;
  const long g = kpm_chunk_particles, end = L.first_block + L.own;
  for (long I = L.first_block; I < end;) {
    const long next = std::min(end, (I / g + 1) * g);
    c.emplace_back(L.below + (I - L.first_block), L.below + (next - L.first_block));
    I = next;
  }
  return c;
}

/// out[k] = sum over the ranks, in rank order, of every rank's local[k].
std::vector<double> rank_sums(const std::vector<double>& local) {
  const int ranks = mpi::size();
  const std::size_t n = local.size();
  std::vector<double> all(n * std::size_t(ranks));
  MPI_Allgather(local.data(), int(n), MPI_DOUBLE, all.data(), int(n), MPI_DOUBLE, MPI_COMM_WORLD);
  std::vector<double> out(all.begin(), all.begin() + long(n));
  for (int r = 1; r < ranks; ++r)
    for (std::size_t k = 0; k < n; ++k) out[k] += all[std::size_t(r) * n + k];
  return out;
}

}  // namespace

KpmSpectrumResult run_kpm(System& s, const KpmSpectrumOptions& o, double ab) {
  const int W = kpm_panel_width(o);
  const auto t0 = std::chrono::steady_clock::now();
  KpmSpectrumResult r;
  r.a = r.b = ab;
  const std::vector<StartColumn> cols = kpm_start_columns(s.p, s.dofs, o);
  const StartVectors sv(s.p, s.dofs, s.m, o.random_vectors, o.seed);
  const LocalOperator L = local_operator(s, r.a, r.b);
  Halo halo(L, PetscInt(s.dofs.size()), W);
  const std::vector<std::pair<long, long>> chunks = local_chunks(L);
  const int M = o.moments;
  const long ext_rows = L.A.rows();
  const std::size_t own_offset = L.own_offset(W);
  const int last = (M - 2) / 2;  // steps j = 1 .. last after the first
  const long panels = (long(cols.size()) + W - 1) / W;
  Eigen::MatrixXd mu = Eigen::MatrixXd::Zero(long(cols.size()), M);
  std::vector<double> Xb(std::size_t(ext_rows) * std::size_t(W)), Zb(Xb.size());
  std::vector<double> part(chunks.size() * 3 * std::size_t(W));
  std::vector<double> sums(std::size_t(last + 1) * 3 * std::size_t(W));  // per step: zx, zz, xx (first step)
  ProgressThrottle tick(rank() == 0 ? o.progress : std::function<void(double)>());
  for (long pnl = 0; pnl < panels; ++pnl) {
    const long c0 = pnl * W;
    const int used = int(std::min<long>(W, long(cols.size()) - c0));
    std::fill(Xb.begin(), Xb.end(), 0.0);
    std::fill(Zb.begin(), Zb.end(), 0.0);
    for (int cc = 0; cc < used; ++cc) sv.fill(cols[std::size_t(c0 + cc)], Xb.data() + own_offset, W, cc, s.lo, s.hi);
    double* X = Xb.data();
    double* Z = Zb.data();
    for (int t = 0; t <= last; ++t) {
      const bool first = t == 0;
      halo(X);
      parallel_chunks(long(chunks.size()), 1, [&](long k0, long) {
        double* q = part.data() + std::size_t(k0) * 3 * std::size_t(W);
        chebyshev_step(L.A, chunks[std::size_t(k0)].first, chunks[std::size_t(k0)].second, X, Z, W, first, q, q + W,
                       first ? q + 2 * W : nullptr);
      });
      double* st = sums.data() + std::size_t(t) * 3 * std::size_t(W);
      std::fill(st, st + 3 * W, 0.0);
      for (std::size_t k = 0; k < chunks.size(); ++k)
        for (int j = 0; j < (first ? 3 : 2) * W; ++j) st[j] += part[k * 3 * std::size_t(W) + std::size_t(j)];
      std::swap(X, Z);
      tick(double(pnl * (last + 1) + t + 1) / double(panels * (last + 1)));
    }
    // the moments of the panel's columns, step by step as the serial recursion
    const std::vector<double> g = rank_sums(sums);
    for (int j = 0; j <= last; ++j) {
      const double* st = g.data() + std::size_t(j) * 3 * std::size_t(W);
      for (int c = 0; c < used; ++c) kpm_step_moments(mu, c0 + c, j, st[c], st[W + c], st[2 * W + c]);
    }
  }
  tick.done();
  kpm_collect(mu, s.p, s.dofs, o, r);
  r.panel = W;
  r.vectors = long(cols.size());
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace grainwave::mpi::detail
