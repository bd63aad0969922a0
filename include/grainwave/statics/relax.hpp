#pragma once
// Relaxation to static equilibrium at fixed volume (box and walls fixed).
//
// Frictionless contacts have an energy, so the equilibrium is a minimum of
// E(u) = sum_c U(delta_c): Newton's method with the exact Hessian (the
// translational dynamical matrix, assembled by contact/stiffness.hpp) and a sparse Cholesky
// factorisation converges in a few iterations.  Tangential springs carry
// history and have no energy landscape, so frictional packings are relaxed
// by FIRE 2.0 dynamics (translations and rotations, springs advanced by the
// velocities, Coulomb sliding allowed), as a damped DEM relaxation would.
#include <string>

#include "grainwave/contact/list.hpp"

namespace grainwave {

/// none: the packing as it is (one force evaluation, its residual reported; e.g.
/// a LAMMPS packing already in equilibrium, started from as LAMMPS does).
enum class RelaxMethod { automatic, newton, fire, none };
std::string to_string(RelaxMethod m);
RelaxMethod relax_method_from_string(const std::string& s);

/// How a Newton step K dx = F is solved: a sparse Cholesky factorisation
/// (CHOLMOD; memory grows with the cross-section times the DOFs), or
/// conjugate gradients preconditioned with the exact inverse of the crystal
/// (statics/crystal_preconditioner.hpp; memory O(N)).  automatic: cholmod up
/// to newton_cholmod_max_dofs translational DOFs, cg above.
enum class NewtonSolver { automatic, cholmod, cg };
std::string to_string(NewtonSolver s);
NewtonSolver newton_solver_from_string(const std::string& s);
inline constexpr long newton_cholmod_max_dofs = 50'000;

struct RelaxOptions {
  RelaxMethod method = RelaxMethod::automatic;  ///< automatic: newton if frictionless, else fire
  NewtonSolver linear_solver = NewtonSolver::automatic;  ///< Newton steps: cholmod or cg
  double force_tolerance = 1e-10;  ///< stop when max |F_i| (and |T_i|/a_i) < this x mean contact force
  long max_steps = 2'000'000;      ///< FIRE steps (Newton: iterations are capped at 200)
  double fire_dt = 0.0;            ///< FIRE initial step [s]; 0 -> tc/50 of the mean particle
  bool progress = false;           ///< print a progress line now and then (stderr)
};

struct RelaxReport {
  std::string method;          ///< "newton", "fire", "newton+fire" or "none"
  bool converged = false;
  long steps = 0;              ///< Newton iterations or FIRE steps
  long force_evaluations = 0;
  long factorizations = 0;     ///< Newton: sparse Cholesky factorisations
  long krylov_solves = 0;      ///< Newton: steps tried by CG (preconditioned with an earlier factorisation or the crystal)
  long krylov_iterations = 0;  ///< Newton with linear_solver cg: CG iterations of all steps
  std::string linear_solver;   ///< Newton: "cholmod" or "cg"
  double max_force = 0.0;      ///< largest |F| on a mobile particle at the end [N]
  double max_torque = 0.0;     ///< largest |T| on a mobile particle [N m]
  double mean_contact_force = 0.0;  ///< [N]
  double relative_residual = 0.0;   ///< max_force / mean_contact_force
  double energy = 0.0;         ///< elastic energy at the end [J]
  double lowest_relative_residual = 0.0;  ///< FIRE: the lowest max_force / mean_contact_force reached
  double lowest_first_half = 0.0;  ///< FIRE: the lowest reached in the first max_steps / 2 steps
                                   ///< (a run with no decade of progress after it has stagnated)
  bool finite = true;          ///< false when the forces became NaN or infinite (the run stopped there)
  /// Why an unconverged relaxation stopped and what to change (empty when converged).
  std::string diagnosis(double force_tolerance, long max_steps) const;
  double seconds = 0.0;        ///< wall time
};

/// Relax in place (updates p.u and the springs in `contacts`).  Does not throw
/// on non-convergence: check report.converged.
RelaxReport relax(Packing& p, const ContactLaw& law, ContactList& contacts, const RelaxOptions& options);

}  // namespace grainwave
