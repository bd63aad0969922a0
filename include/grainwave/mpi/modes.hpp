#pragma once
// The distributed modes route of [modes] solver = "slepc" (docs/scaling.md):
// K and M as PETSc MPIAIJ matrices, each rank assembling the contacts of its
// slab of layers from the blocks of contact/stiffness.hpp (ContactBlocks);
// the window of modes by SLEPc's Krylov-Schur with shift-invert on a MUMPS
// factorisation; the kernel polynomial method by the serial block kernels
// on each rank's rows, the halos exchanged by PETSc.
//
// Rank 0 drives (run/modes_stage.cpp, through the route the CLI installs):
// each call below is one command broadcast to the other ranks, which wait in
// serve() until stop().  Results come back on rank 0.  No PETSc header here.
#include <cstdint>
#include <vector>

#include "grainwave/contact/law.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/slicing.hpp"

namespace grainwave::mpi {

/// Rank 0: hands the system to every rank (broadcast: the packing, its
/// candidate pairs, the particles without DOFs); each rank then makes the
/// DofMap (make_dof_map) and assembles its rows of K and M.  `law` is rank
/// 0's; the others use the one they passed to serve() (all read the same case).
void share_system(const Packing& p, const ContactLaw& law, const std::vector<Pair>& pairs, const std::vector<std::uint8_t>& exclude,
                  bool rotations, bool prestress);

/// Rank 0: the moments of modes/kpm.hpp kpm_spectrum_moments on the
/// distributed K and M (the DOS, the P and S plane waves of every k_stride-th
/// k, the local DOS of options.ldos_particles, in the serial panels), with
/// the scaling a = b = ab given (0.5 (1 + 1e-3) lambda_G of the serial K);
/// each rank's sums over its rows are added in rank order, so one rank gives
/// the serial bits and N ranks differ from them in the last bits
/// (docs/scaling.md).  The progress callback runs on rank 0.
KpmSpectrumResult kpm_spectrum_moments(const KpmSpectrumOptions& options, double ab);

/// Rank 0: the window of `request` (nev, tolerance, max_iterations, ncv) at
/// the shift sigma [rad^2/s^2] (the serial solvers' shift: (2 pi target)^2,
/// or -1e-8 lambda_G for the lowest): omega2 and frequency ascending,
/// M-normalised vectors gathered on rank 0; residual left empty (the caller
/// has K: modes/eigensolver.hpp mode_residuals).
Modes window(const ModeRequest& request, double sigma);

/// Rank 0: the participation ratio per bin by SLEPc's spectrum slicing
/// (as modes/slicing.hpp participation_by_slices, the same edges and
/// statistics): the counts per bin by the inertia of MUMPS LDL^T factors of
/// K - sigma M at the edges; every mode of the runs of sliced bins
/// (bin_stride kept) by Krylov-Schur on EPSSetInterval, with
/// modes_per_slice eigenvalues per shift (EPSKrylovSchurSetDimensions) and
/// the window's tolerance and max_iterations; a bin of more than
/// modes_per_bin > 0 modes by the window (as window()) of
/// modes_per_bin + max(4, modes_per_bin / 8) modes at its midpoint in w^2,
/// its modes_per_bin nearest checked by the inertia; PR from the M-normalised
/// vectors gathered on rank 0 a block at a time; max_residual
/// |K x - w^2 M x| / |K x|.  slices: the shifts SLEPc factored; inertia_counts:
/// those, the bin edges' and the sampled bins' checks; solves: the shift-invert
/// applications of the intervals (the sampled bins' windows not counted).
/// Throws std::invalid_argument on bad options (before any collective
/// call), std::runtime_error when the modes found differ from the inertia.
ParticipationBins participation_by_slices(const SliceOptions& options);

/// Rank 0: ends serve() on the other ranks.
void stop();

/// Ranks > 0: answer rank 0's commands until stop(); returns 0.
int serve(const ContactLaw& law);

}  // namespace grainwave::mpi
