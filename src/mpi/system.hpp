#pragma once
// The distributed system every rank holds (private to src/mpi): the
// broadcast packing, the DOF map, the owned rows and the PETSc matrices.
#include <slepceps.h>

#include <cstdint>
#include <vector>

#include "grainwave/contact/law.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/slicing.hpp"

namespace grainwave::mpi::detail {

/// The commands rank 0 broadcasts to the ranks waiting in serve().
enum class Command : int { stop = 0, share = 1, kpm = 2, window = 3, slices = 4 };
void send(Command c);  ///< rank 0: MPI_Bcast of the command

/// Aborts every rank on a PETSc error (inside collective calls).
void check(PetscErrorCode e, const char* what);

struct System {
  Packing p;
  std::vector<Pair> pairs;
  std::vector<std::uint8_t> exclude;
  ContactLaw law;
  bool rotations = false, prestress = true;
  DofMap dofs;
  Eigen::VectorXd m;            ///< mass diagonal, every row (as mass_diagonal)
  PetscInt lo = 0, hi = 0;      ///< rows [lo, hi) of this rank
  Mat K = nullptr, M = nullptr; ///< MPIAIJ
  void release();  ///< destroys K and M (before PetscFinalize)
  ~System();
};

/// The eigensolver both distributed routes start from: Krylov-Schur on
/// K x = w^2 M x (generalised Hermitian) with a shift-and-invert
/// spectral transformation; the caller sets the target or interval and
/// the inner solver.
void krylov_schur_shift_invert(EPS eps, const System& s);

/// pc as a MUMPS Cholesky factorisation (the inner solve of shift-invert).
void mumps_cholesky(PC pc);

/// The one system of this process (made by share_system / serve).
System& shared_system();

/// Receives (ranks > 0) or sends (rank 0) the system and assembles K and M.
void share(System& s);

/// The command bodies, the same on every rank; results on rank 0.
/// KPM: every start vector of `o` (the DOS, the P and S plane waves, the
/// local DOS) in one block recursion, scaled by a = b = ab (src/mpi/kpm.cpp).
KpmSpectrumResult run_kpm(System& s, const KpmSpectrumOptions& o, double ab);
/// residuals: Modes::residual filled on every rank (|K x - w^2 M x| / |K x|,
/// distributed); otherwise left empty.
Modes run_window(System& s, const ModeRequest& r, double sigma, bool residuals = false);
/// The PR per bin by SLEPc's spectrum slicing (src/mpi/slicing.cpp); options
/// validated by rank 0 before; throws on rank 0 only, after the collective calls.
ParticipationBins run_slicing(System& s, const SliceOptions& o);

/// Column j of `out` on rank 0 from the distributed x (x^T M x = 1 first;
/// collective).
void gather(const System& s, Vec x, Eigen::MatrixXd& out, long j);

/// |K x - w^2 M x| / |K x| of the distributed x (collective).
double residual(const System& s, Vec x, double omega2);

}  // namespace grainwave::mpi::detail
