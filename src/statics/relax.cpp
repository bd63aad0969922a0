#include "grainwave/statics/relax.hpp"

#include <Eigen/CholmodSupport>
#include <algorithm>
#include <memory>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/statics/crystal_preconditioner.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/util/timer.hpp"

namespace grainwave {

std::string to_string(RelaxMethod m) {
  switch (m) {
    case RelaxMethod::newton: return "newton";
    case RelaxMethod::fire: return "fire";
    case RelaxMethod::none: return "none";
    default: return "auto";
  }
}

RelaxMethod relax_method_from_string(const std::string& s) {
  if (s == "auto") return RelaxMethod::automatic;
  if (s == "newton") return RelaxMethod::newton;
  if (s == "fire") return RelaxMethod::fire;
  if (s == "none") return RelaxMethod::none;
  throw std::invalid_argument("unknown relaxation method '" + s + "' (allowed: auto, newton, fire, none)");
}

std::string to_string(NewtonSolver s) {
  switch (s) {
    case NewtonSolver::cholmod: return "cholmod";
    case NewtonSolver::cg: return "cg";
    default: return "auto";
  }
}

NewtonSolver newton_solver_from_string(const std::string& s) {
  if (s == "auto") return NewtonSolver::automatic;
  if (s == "cholmod") return NewtonSolver::cholmod;
  if (s == "cg") return NewtonSolver::cg;
  throw std::invalid_argument("unknown Newton linear solver '" + s + "' (allowed: auto, cholmod, cg)");
}

namespace {

struct Residual {
  double max_force = 0.0, max_torque = 0.0, mean_force = 0.0, norm2 = 0.0;
};

Residual residual(const Packing& p, const ForceField& f) {
  Residual r;
  r.mean_force = f.mean_contact_force();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.fixed[i]) continue;
    r.max_force = std::max(r.max_force, f.force[i].norm());
    r.max_torque = std::max(r.max_torque, f.torque[i].norm());
    r.norm2 += f.force[i].squaredNorm();
  }
  return r;
}

bool is_converged(const Packing& p, const Residual& r, double tol) {
  const double scale = tol * r.mean_force;
  return r.max_force < scale && r.max_torque < scale * p.max_radius();
}

void fill_report(RelaxReport& rep, const Residual& r, const ForceField& f) {
  rep.max_force = r.max_force;
  rep.max_torque = r.max_torque;
  rep.mean_contact_force = r.mean_force;
  rep.relative_residual = r.mean_force > 0 ? r.max_force / r.mean_force : 0.0;
  rep.energy = f.energy;
}

/// The matrix of a Newton step, owned here: the Hessian with the prestress
/// term's sign flipped, k_n n n^T + (f_n/r) P, which is positive
/// semi-definite, so a tiny shift makes it factorisable where loose
/// particles would make the exact Hessian indefinite, and transverse steps
/// stay bounded by the physical scale f_n/r.  The difference to the exact
/// Hessian is 2 f_n/(r k_n) ~ 1e-3 of the stiffness, so Newton converges at
/// a linear rate of ~1e-3 per iteration near the minimum.  The pattern is
/// the assembler's, rebuilt with the contact list.
class NewtonHessian {
 public:
  explicit NewtonHessian(const DofMap& dofs) : dofs_(dofs) {}

  /// Assemble at the current state; true when the pattern is new (first
  /// call, or the contact list was rebuilt since the last one).
  bool assemble(const Packing& p, const ContactLaw& law, const ContactList& cl) {
    const bool new_pattern = !assembler_ || built_for_ != cl.builds();
    if (new_pattern) {
      assembler_.reset();  // the old pattern goes before the new one is built
      assembler_ = std::make_unique<StiffnessAssembler>(p, cl, dofs_);
      built_for_ = cl.builds();
    }
    const SparseMatrix& A = assembler_->assemble_scaled(p, law, cl, -1.0);
    if (new_pattern) {
      K_ = A;
      const Eigen::Index n = K_.rows();
      diag_pos_.resize(n);
      for (Eigen::Index r = 0; r < n; ++r) diag_pos_[r] = int(&K_.coeffRef(r, r) - K_.valuePtr());
    } else {
      std::copy_n(A.valuePtr(), A.nonZeros(), K_.valuePtr());
    }
    return new_pattern;
  }

  SparseMatrix& matrix() { return K_; }
  double mean_diagonal() const { return K_.diagonal().mean(); }
  void add_to_diagonal(double a) {
    for (int pos : diag_pos_) K_.valuePtr()[pos] += a;
  }

 private:
  const DofMap& dofs_;
  std::unique_ptr<StiffnessAssembler> assembler_;
  std::size_t built_for_ = 0;  // contact-list build the assembler and pattern belong to
  SparseMatrix K_;
  std::vector<int> diag_pos_;  // of each diagonal entry in K_'s value array
};

/// The factorisation behind the Newton steps and its Levenberg-Marquardt
/// shift (relative to the mean diagonal): keeps K + shift I positive
/// definite for particles that lose their contacts (rattlers) or meet
/// negative prestress stiffness; tiny against the contact stiffness.
struct NewtonFactor {
  static constexpr double min_shift = 1e-9;
  // Upper: CHOLMOD's supernodal factorisation reads the upper triangle
  // directly (with Lower it transposes the matrix at every factorisation).
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Upper> llt;
  double shift = min_shift;
  bool have_factor = false;
  std::vector<std::uint8_t> touching_at_factor;  // contacts of the factorised K
  NewtonFactor() { llt.cholmod().print = 0; }  // failures are handled here (larger shift), not printed
};

/// x with K x = rhs by CG preconditioned with the last factorisation, or an
/// empty vector when it does not reach 1e-10 |rhs| in 10 iterations or K is
/// indefinite along a search direction.
Eigen::VectorXd preconditioned_cg(const SparseMatrix& K, NewtonFactor& nf, const Eigen::VectorXd& rhs) {
  Eigen::VectorXd x = nf.llt.solve(rhs);
  Eigen::VectorXd r = rhs - K * x;
  Eigen::VectorXd z = nf.llt.solve(r), d = z;
  double rz = r.dot(z);
  const double target = 1e-10 * rhs.norm();
  for (int k = 0; k < 10 && r.norm() > target; ++k) {
    const Eigen::VectorXd kd = K * d;
    const double curvature = d.dot(kd);
    if (!(curvature > 0)) break;  // indefinite: refactorise
    const double a = rz / curvature;
    x += a * d;
    r -= a * kd;
    z = nf.llt.solve(r);
    const double rz_new = r.dot(z);
    d = z + (rz_new / rz) * d;
    rz = rz_new;
  }
  if (r.norm() <= target) return x;
  return {};
}

/// The Newton step K dx = F.  While the set of touching contacts is that of
/// the last factorisation, K differs from it only by the tiny change of
/// geometry, and CG preconditioned with that factorisation converges in a
/// few iterations, far cheaper than a new factorisation; otherwise (or when
/// CG fails) K + shift I is factorised, the shift raised tenfold after each
/// failure.  Returns an empty vector when every factorisation failed;
/// `used_cg` tells which way the step came.
Eigen::VectorXd solve_step(NewtonHessian& hessian, bool new_pattern, NewtonFactor& nf, const ContactList& cl,
                           const Eigen::VectorXd& rhs, RelaxReport& rep, bool& used_cg) {
  SparseMatrix& K = hessian.matrix();
  const Eigen::Index n = K.rows();
  if (new_pattern) {
    nf.have_factor = false;
    nf.llt.analyzePattern(K);
  }
  const double diag = hessian.mean_diagonal();
  hessian.add_to_diagonal(nf.shift * diag);
  Eigen::VectorXd step;
  used_cg = nf.have_factor && !new_pattern && cl.touching == nf.touching_at_factor;
  if (used_cg) {
    ++rep.krylov_solves;
    step = preconditioned_cg(K, nf, rhs);
  }
  double applied = nf.shift * diag;
  bool failed = false;
  for (int attempt = 0; step.size() != n && attempt < 12; ++attempt) {
    const double add = nf.shift * diag - applied;
    hessian.add_to_diagonal(add);
    applied += add;
    ++rep.factorizations;
    {
      const ScopedBoundedTeams bounded;  // CHOLMOD's team no larger than the library threads
      nf.llt.factorize(K);
    }
    if (nf.llt.info() == Eigen::Success) {
      nf.have_factor = true;
      nf.touching_at_factor = cl.touching;
      step = nf.llt.solve(rhs);
      break;
    }
    nf.have_factor = false;
    failed = true;
    nf.shift *= 10.0;
  }
  // Relax the shift only after a first-try success (a failed factorisation
  // costs as much as a successful one).
  if (!failed) nf.shift = std::max(NewtonFactor::min_shift, nf.shift * 0.5);
  return step;
}

/// The Newton step by CG preconditioned with the crystal (packings too large
/// to factorise).  The step is solved to newton_cg_tolerance of |F|: Newton
/// on the flipped-prestress matrix converges linearly at ~1e-3 per iteration
/// anyway, so a tighter inner solve buys nothing.  On an indefinite
/// direction or no convergence the shift is raised tenfold, as for the
/// factorisation.  Returns an empty vector when every attempt failed.
constexpr double newton_cg_tolerance = 1e-6;
constexpr int newton_cg_max_iterations = 5000;

struct CrystalStep {
  std::unique_ptr<CrystalPreconditioner> pc;
  double shift = -1.0;  // [N/m] the preconditioner was built with
};

Eigen::VectorXd solve_step_cg(NewtonHessian& hessian, const Packing& p, const ContactLaw& law, const DofMap& dofs,
                              NewtonFactor& nf, CrystalStep& cs, const Eigen::VectorXd& rhs, RelaxReport& rep) {
  const double diag = hessian.mean_diagonal();
  double applied = 0.0;
  bool failed = false;
  Eigen::VectorXd step;
  for (int attempt = 0; attempt < 12; ++attempt) {
    const double shift = nf.shift * diag;
    hessian.add_to_diagonal(shift - applied);
    applied = shift;
    if (!cs.pc || cs.shift != shift) {
      cs.pc = std::make_unique<CrystalPreconditioner>(p, law, dofs, -1.0, shift);
      cs.shift = shift;
    }
    ++rep.krylov_solves;
    const CgResult r = crystal_cg(hessian.matrix(), *cs.pc, rhs, newton_cg_tolerance, newton_cg_max_iterations);
    rep.krylov_iterations += r.iterations;
    if (r.converged) {
      step = r.x;
      break;
    }
    failed = true;
    nf.shift *= 10.0;
  }
  if (!failed) nf.shift = std::max(NewtonFactor::min_shift, nf.shift * 0.5);
  return step;
}

/// Backtracking along `step` from the current state: accept when the energy
/// drops or, once energy changes are below its round-off, when the force
/// norm drops.  Returns the accepted step length, or 0 after restoring the
/// state (p.u, f, res) when 30 halvings found none.
double line_search(Packing& p, const ContactLaw& law, ContactList& cl, const DofMap& dofs,
                   const Eigen::VectorXd& step, ForceField& f, Residual& res, RelaxReport& rep) {
  const Eigen::Index n = step.size();
  const double e_old = f.energy, norm_old = res.norm2;
  const std::vector<Vec3> u_old = p.u;
  double alpha = 1.0;
  for (int ls = 0; ls < 30; ++ls) {
    for (Eigen::Index r = 0; r < n; ++r)
      p.u[dofs.particle[r]][dofs.component[r]] = u_old[dofs.particle[r]][dofs.component[r]] + alpha * step[r];
    cl.update(p);
    compute_forces(p, law, cl, f);
    ++rep.force_evaluations;
    const Residual trial = residual(p, f);
    const double eps = 1e-13 * std::abs(e_old);
    if (f.energy < e_old - eps || (f.energy <= e_old + eps && trial.norm2 < norm_old)) {
      res = trial;
      return alpha;
    }
    alpha *= 0.5;
  }
  p.u = u_old;
  compute_forces(p, law, cl, f);
  res = residual(p, f);
  return 0.0;
}

RelaxReport relax_newton(Packing& p, const ContactLaw& law, ContactList& cl, const RelaxOptions& o) {
  if (law.tangential)
    throw std::invalid_argument("relax: Newton needs an energy; tangential springs require method = \"fire\"");
  // The relaxed positions must not depend on --threads: CHOLMOD's threaded
  // BLAS kernels round differently for each thread count.
  const ScopedLibraryThreads one(1);
  RelaxReport rep;
  rep.method = "newton";
  ForceField f;
  cl.update(p);
  compute_forces(p, law, cl, f);
  ++rep.force_evaluations;
  Residual res = residual(p, f);
  const DofMap dofs = make_dof_map(p, false);
  const Eigen::Index n = Eigen::Index(dofs.size());
  NewtonHessian hessian(dofs);
  NewtonFactor factor;
  CrystalStep crystal;
  bool cg = o.linear_solver == NewtonSolver::cg ||
                  (o.linear_solver == NewtonSolver::automatic && long(dofs.size()) > newton_cholmod_max_dofs);
  if (cg) {
    // The crystal preconditioner needs the lattice sites of an FCC packing
    // (a LAMMPS file may hold another packing): automatic falls back to
    // CHOLMOD there, an explicit "cg" is refused with the reason.
    try {
      const CrystalPreconditioner probe(p, law, dofs, -1.0, 0.0);
    } catch (const std::invalid_argument& e) {
      if (o.linear_solver == NewtonSolver::cg)
        throw std::invalid_argument(std::string("relax: linear_solver = \"cg\": ") + e.what());
      cg = false;
    }
  }
  rep.linear_solver = cg ? "cg" : "cholmod";
  const int max_iter = 200;
  for (int it = 0; it < max_iter && !is_converged(p, res, o.force_tolerance); ++it) {
    ++rep.steps;
    const bool new_pattern = hessian.assemble(p, law, cl);
    Eigen::VectorXd rhs(n);
    for (Eigen::Index r = 0; r < n; ++r) rhs[r] = f.force[dofs.particle[r]][dofs.component[r]];
    bool used_cg = false;
    const Eigen::VectorXd step = cg ? solve_step_cg(hessian, p, law, dofs, factor, crystal, rhs, rep)
                                    : solve_step(hessian, new_pattern, factor, cl, rhs, rep, used_cg);
    if (step.size() != n) break;
    const double alpha = line_search(p, law, cl, dofs, step, f, res, rep);
    if (alpha == 0.0) break;
    if (o.progress)
      std::fprintf(stderr, "relax newton %3d: max force %.3e N (%.2e of mean), energy %.9e J, step %.3g, shift %.0e, %s",
                   it + 1, res.max_force, res.max_force / res.mean_force, f.energy, alpha, factor.shift,
                   cg ? "crystal-preconditioned cg" : used_cg ? "cg" : "factorised");
    if (o.progress && cg) std::fprintf(stderr, " (%ld iterations so far)", rep.krylov_iterations);
    if (o.progress) std::fprintf(stderr, "\n");
  }
  rep.converged = is_converged(p, res, o.force_tolerance);
  fill_report(rep, res, f);
  return rep;
}

/// A FIRE progress line (util/progress.hpp): the fraction is the way
/// from the first max |F| to the tolerance on a log scale.
void report_fire(Progress& progress, long step, const Residual& res, double dt, double first_force, double tol,
                 bool done = false) {
  const double target = tol * res.mean_force;
  double fraction = 0.0;
  if (first_force > target && res.max_force > 0.0)
    fraction = std::log(first_force / res.max_force) / std::log(first_force / target);
  char detail[128];
  std::snprintf(detail, sizeof detail, "step %ld, max force %.3e N (%.2e of mean), dt %.2e s", step, res.max_force,
                res.max_force / std::max(res.mean_force, 1e-300), dt);
  progress.update(done ? 1.0 : std::clamp(fraction, 0.0, 0.99), detail);
}

RelaxReport relax_fire(Packing& p, const ContactLaw& law, ContactList& cl, const RelaxOptions& o) {
  // FIRE 2.0 (Guenole et al., Comput. Mater. Sci. 175, 109584 (2020)) with
  // semi-implicit Euler and the half-step correction on uphill moves.
  RelaxReport rep;
  rep.method = "fire";
  const std::size_t n = p.size();
  double m_mean = 0.0;
  for (auto m : p.mass) m_mean += m;
  m_mean /= std::max<std::size_t>(1, n);
  const double tc = law.contact_duration(m_mean, 1e-6 * p.max_radius());
  const double dt0 = o.fire_dt > 0 ? o.fire_dt : tc / 50.0;
  const double dt_max = 5.0 * dt0, dt_min = 0.02 * dt0;
  const double alpha0 = 0.25, f_inc = 1.1, f_dec = 0.5, f_alpha = 0.99;
  const int n_delay = 20;
  double dt = dt0, alpha = alpha0;
  long since_negative = 0;
  std::vector<Vec3> v(n, Vec3::Zero()), w(n, Vec3::Zero());
  ForceField f;
  cl.update(p);
  compute_forces(p, law, cl, f);
  ++rep.force_evaluations;
  Residual res = residual(p, f);
  const double first_force = res.max_force;
  rep.lowest_relative_residual = res.max_force / std::max(res.mean_force, 1e-300);
  Progress progress("relax fire", o.progress);
  const bool rot = law.tangential;
  for (long step = 0; step < o.max_steps && !is_converged(p, res, o.force_tolerance); ++step) {
    ++rep.steps;
    double power = 0.0, vnorm2 = 0.0, fnorm2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (p.fixed[i]) continue;
      power += f.force[i].dot(v[i]);
      vnorm2 += v[i].squaredNorm();
      fnorm2 += f.force[i].squaredNorm();
      if (rot) power += f.torque[i].dot(w[i]);
    }
    if (power > 0.0) {
      ++since_negative;
      if (since_negative > n_delay) {
        dt = std::min(dt * f_inc, dt_max);
        alpha *= f_alpha;
      }
    } else {
      since_negative = 0;
      dt = std::max(dt * f_dec, dt_min);
      alpha = alpha0;
      for (std::size_t i = 0; i < n; ++i) {
        if (p.fixed[i]) continue;
        p.u[i] -= 0.5 * dt * v[i];
        v[i].setZero();
        w[i].setZero();
      }
    }
    // Velocity update, mixing, position update (semi-implicit Euler).
    const double vn = std::sqrt(vnorm2), fn = std::sqrt(fnorm2);
    for (std::size_t i = 0; i < n; ++i) {
      if (p.fixed[i]) continue;
      v[i] += dt * f.force[i] / p.mass[i];
      if (rot) w[i] += dt * f.torque[i] / p.inertia[i];
    }
    if (power > 0.0 && fn > 0.0) {
      for (std::size_t i = 0; i < n; ++i) {
        if (p.fixed[i]) continue;
        v[i] = (1.0 - alpha) * v[i] + alpha * vn * f.force[i] / fn;
      }
    }
    for (std::size_t i = 0; i < n; ++i)
      if (!p.fixed[i]) p.u[i] += dt * v[i];
    cl.update(p);
    const SpringRates rates{v, w, dt};
    compute_forces(p, law, cl, f, rot ? &rates : nullptr);
    ++rep.force_evaluations;
    res = residual(p, f);
    if (!std::isfinite(res.max_force) || !std::isfinite(res.mean_force)) {
      rep.finite = false;
      break;
    }
    const double rel = res.max_force / std::max(res.mean_force, 1e-300);
    rep.lowest_relative_residual = std::min(rep.lowest_relative_residual, rel);
    if (rep.steps == o.max_steps / 2) rep.lowest_first_half = rep.lowest_relative_residual;
    if (o.progress) report_fire(progress, step, res, dt, first_force, o.force_tolerance);
  }
  rep.converged = is_converged(p, res, o.force_tolerance);
  if (o.progress && rep.converged) report_fire(progress, rep.steps, res, dt, first_force, o.force_tolerance, true);
  fill_report(rep, res, f);
  return rep;
}

}  // namespace

std::string RelaxReport::diagnosis(double force_tolerance, long max_steps) const {
  if (converged) return {};
  char s[512];
  if (!finite)
    std::snprintf(s, sizeof s,
                  "the forces became NaN or infinite after %ld steps: the overlaps or the stiffness are out of "
                  "range (check [packing] overlap_m and the contact law), or lower [relax] fire_dt",
                  steps);
  else if (!(mean_contact_force > 0.0))
    std::snprintf(s, sizeof s, "no particle touches another (mean contact force 0): check [packing] overlap_m");
  else if (steps >= max_steps && steps >= 1000 && lowest_relative_residual > 0.1 * lowest_first_half)
    std::snprintf(s, sizeof s,
                  "no progress in the second half of the %ld steps (lowest max force %.2e of the mean contact "
                  "force, %.2e in the first half; force_tolerance %.2e): the tolerance is below what round-off "
                  "allows for this packing; raise [relax] force_tolerance above %.1e",
                  steps, lowest_relative_residual, lowest_first_half, force_tolerance,
                  2.0 * lowest_relative_residual);
  else
    std::snprintf(s, sizeof s,
                  "still converging after %ld steps (max force %.2e of the mean contact force, force_tolerance "
                  "%.2e): raise [relax] max_steps",
                  steps, relative_residual, force_tolerance);
  return s;
}

RelaxReport relax(Packing& p, const ContactLaw& law, ContactList& cl, const RelaxOptions& o) {
  const Stopwatch clock;
  RelaxMethod m = o.method;
  if (m == RelaxMethod::automatic) m = law.tangential ? RelaxMethod::fire : RelaxMethod::newton;
  RelaxReport rep;
  if (m == RelaxMethod::none) {
    // the packing as it is: its forces once, for the report
    rep.method = "none";
    ForceField f;
    cl.update(p);
    compute_forces(p, law, cl, f);
    rep.force_evaluations = 1;
    fill_report(rep, residual(p, f), f);
    rep.converged = true;  // nothing asked of it
  } else if (m == RelaxMethod::newton) {
    rep = relax_newton(p, law, cl, o);
    if (!rep.converged) {
      // Newton can stall where contacts keep opening and closing; finish with FIRE.
      RelaxReport fire = relax_fire(p, law, cl, o);
      fire.method = "newton+fire";
      fire.steps += rep.steps;
      fire.force_evaluations += rep.force_evaluations;
      rep = fire;
    }
  } else {
    rep = relax_fire(p, law, cl, o);
  }
  rep.seconds = clock.seconds();
  return rep;
}

}  // namespace grainwave
