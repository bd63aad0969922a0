// The distributed system: the packing broadcast from rank 0, each rank's
// slab of layers, K and M assembled in parallel (docs/scaling.md).
#include "system.hpp"

#include <mpi.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <type_traits>

#include "grainwave/mpi/modes.hpp"
#include "grainwave/mpi/session.hpp"

namespace grainwave::mpi::detail {

namespace {

/// MPI_Bcast of a vector of plain values from rank 0 (size first), in
/// pieces of at most 1 GiB (MPI counts are int).
template <class T>
void broadcast(std::vector<T>& v) {
  static_assert(std::is_trivially_copyable_v<T> || std::is_same_v<T, Vec3>);  // Vec3: three doubles
  unsigned long long n = v.size();
  MPI_Bcast(&n, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  v.resize(n);
  auto* bytes = reinterpret_cast<char*>(v.data());
  const std::size_t total = n * sizeof(T), piece = std::size_t(1) << 30;
  for (std::size_t at = 0; at < total; at += piece)
    MPI_Bcast(bytes + at, int(std::min(piece, total - at)), MPI_BYTE, 0, MPI_COMM_WORLD);
}

template <class T>
void broadcast_value(T& x) {
  static_assert(std::is_trivially_copyable_v<T>);
  MPI_Bcast(&x, int(sizeof(T)), MPI_BYTE, 0, MPI_COMM_WORLD);
}

void broadcast_packing(Packing& p) {
  broadcast_value(p.box);
  broadcast(p.ref);
  broadcast(p.u);
  broadcast(p.radius);
  broadcast(p.mass);
  broadcast(p.inertia);
  broadcast(p.fixed);
  broadcast(p.layer);
  broadcast_value(p.nz);
  broadcast_value(p.layer_spacing);
  broadcast_value(p.density);
}

/// The rank owning lattice layer `l`: mobile layers 1..nz in `size` slabs of
/// consecutive layers, the bottom wall with the first, the top with the last.
int owner_of_layer(int l, int nz, int size) {
  const int k = std::clamp(l, 1, std::max(nz, 1)) - 1;
  return int((long long)k * size / std::max(nz, 1));
}

/// Per owned row: the stored entries in the owned columns (d) and elsewhere (o).
void preallocation(const System& s, int me, int size, std::vector<PetscInt>& d, std::vector<PetscInt>& o) {
  const int q = s.dofs.dofs_per_particle;
  d.assign(std::size_t(s.hi - s.lo), q);  // the particle's own block
  o.assign(std::size_t(s.hi - s.lo), 0);
  auto count = [&](std::uint32_t a, std::uint32_t b) {
    const int fa = s.dofs.first_dof[a], fb = s.dofs.first_dof[b];
    if (fa < 0 || fb < 0 || fa < s.lo || fa >= s.hi) return;
    const bool local = owner_of_layer(s.p.layer[b], s.p.nz, size) == me;
    for (int r = 0; r < q; ++r) (local ? d : o)[std::size_t(fa + r - s.lo)] += q;
  };
  for (const Pair& pr : s.pairs) {
    count(pr.i, pr.j);
    count(pr.j, pr.i);
  }
}

/// Adds the contacts whose lower particle (pair.i) this rank owns: the
/// 12 x 12 local matrix of ContactBlocks, reduced to the translations when
/// there are 3 DOFs per particle; rows of particles without DOFs are -1,
/// which MatSetValues skips.  Off-rank rows go to their owner at assembly.
void add_contacts(System& s, int me, int size) {
  const int q = s.dofs.dofs_per_particle, w = 2 * q;
  const double prestress = s.prestress ? 1.0 : 0.0;
  ContactBlocks blk;
  std::vector<PetscInt> idx(static_cast<std::size_t>(w));
  std::vector<PetscScalar> val(static_cast<std::size_t>(w * w));
  for (const Pair& pr : s.pairs) {
    if (owner_of_layer(s.p.layer[pr.i], s.p.nz, size) != me) continue;
    if (!contact_blocks(s.p, s.law, pr, prestress, blk)) continue;
    const Eigen::Matrix<double, 12, 12> L = blk.local(s.p.radius[pr.i], s.p.radius[pr.j]);
    const std::uint32_t part[2] = {pr.i, pr.j};
    for (int x = 0; x < 2; ++x)
      for (int r = 0; r < q; ++r) {
        const int f = s.dofs.first_dof[part[x]];
        idx[std::size_t(x * q + r)] = f < 0 ? -1 : f + r;
      }
    for (int a = 0; a < w; ++a)
      for (int b = 0; b < w; ++b) val[std::size_t(a * w + b)] = L(6 * (a / q) + a % q, 6 * (b / q) + b % q);
    check(MatSetValues(s.K, w, idx.data(), w, idx.data(), val.data(), ADD_VALUES), "MatSetValues(K)");
  }
  for (PetscInt r = s.lo; r < s.hi; ++r) check(MatSetValue(s.K, r, r, 0.0, ADD_VALUES), "MatSetValue(K)");
}

void assemble(System& s) {
  const int me = rank(), size = mpi::size();
  s.dofs = make_dof_map(s.p, s.rotations, s.exclude);
  s.m = mass_diagonal(s.p, s.dofs);
  const PetscInt n = PetscInt(s.dofs.size());
  // Rows in DOF order are in particle order, i.e. layer by layer: each rank's slab is one range.
  s.lo = n, s.hi = n;
  for (PetscInt r = 0; r < n; ++r) {
    const int owner = owner_of_layer(s.p.layer[s.dofs.particle[std::size_t(r)]], s.p.nz, size);
    if (owner == me && s.lo == n) s.lo = r;
    if (owner > me) { s.hi = r; break; }
  }
  if (s.lo > s.hi) s.lo = s.hi;
  std::vector<PetscInt> d, o;
  preallocation(s, me, size, d, o);
  const PetscInt local = s.hi - s.lo;
  check(MatCreateAIJ(PETSC_COMM_WORLD, local, local, n, n, 0, d.data(), 0, o.data(), &s.K), "MatCreateAIJ(K)");
  check(MatSetOption(s.K, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE), "MatSetOption");
  add_contacts(s, me, size);
  check(MatAssemblyBegin(s.K, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin(K)");
  check(MatAssemblyEnd(s.K, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd(K)");
  check(MatSetOption(s.K, MAT_SYMMETRIC, PETSC_TRUE), "MatSetOption(K)");
  check(MatCreateAIJ(PETSC_COMM_WORLD, local, local, n, n, 1, nullptr, 0, nullptr, &s.M), "MatCreateAIJ(M)");
  for (PetscInt r = s.lo; r < s.hi; ++r) check(MatSetValue(s.M, r, r, s.m[r], INSERT_VALUES), "MatSetValue(M)");
  check(MatAssemblyBegin(s.M, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin(M)");
  check(MatAssemblyEnd(s.M, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd(M)");
  check(MatSetOption(s.M, MAT_SYMMETRIC, PETSC_TRUE), "MatSetOption(M)");
}

}  // namespace

void check(PetscErrorCode e, const char* what) {
  if (e == 0) return;
  std::fprintf(stderr, "grainwave: failed: PETSc error %d in %s (rank %d)\n", int(e), what, rank());
  mpi::abort(1);
}

void send(Command c) {
  int v = int(c);
  MPI_Bcast(&v, 1, MPI_INT, 0, MPI_COMM_WORLD);
}

void System::release() {
  if (K) MatDestroy(&K);
  if (M) MatDestroy(&M);
  K = M = nullptr;
}

System::~System() {
  if (!PetscFinalizeCalled) release();
}

System& shared_system() {
  static System s;
  return s;
}

void share(System& s) {
  broadcast_packing(s.p);
  broadcast(s.pairs);
  broadcast(s.exclude);
  broadcast_value(s.rotations);
  broadcast_value(s.prestress);
  s.release();
  assemble(s);
}

void krylov_schur_shift_invert(EPS eps, const System& s) {
  check(EPSSetOperators(eps, s.K, s.M), "EPSSetOperators");
  check(EPSSetProblemType(eps, EPS_GHEP), "EPSSetProblemType");
  check(EPSSetType(eps, EPSKRYLOVSCHUR), "EPSSetType");
  ST st;
  check(EPSGetST(eps, &st), "EPSGetST");
  check(STSetType(st, STSINVERT), "STSetType");
}

void mumps_cholesky(PC pc) {
  check(PCSetType(pc, PCCHOLESKY), "PCSetType");
  check(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS), "PCFactorSetMatSolverType");
}

}  // namespace grainwave::mpi::detail
