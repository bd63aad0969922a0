#pragma once
// Time-domain route: discrete element integration of a packing with a wave
// source and a recorder (PHYSICS.md sections 2 and 5).
//
// Integrator.  Velocity Verlet for translations and rotations of spheres
// (I omega' = torque), no damping.  One step of length tau from time t:
//   v   += F/m tau/2,  w += T/I tau/2        (half kick, forces at t)
//   u   += v tau                              (drift; driven wall set to u_wall(t + tau))
//   F, T = forces at t + tau; the tangential springs advance by the half-step
//          relative velocity, xi += P v_rel(t + tau/2) tau, which is exactly
//          the central difference of the contact-point displacement
//   v   += F/m tau/2,  w += T/I tau/2        (half kick, forces at t + tau)
// Contact forces come from ContactLaw (normal_response, tangential_response,
// rotate_spring), evaluated over the pairs of a Verlet list with skin
// (ContactList::build when a particle moved more than skin/2), so contacts
// may open and close (clapping: a touching flag per pair; every change
// between two force evaluations counts as one opening or closing).  The force
// loops are specialised copies of compute_forces: structure of arrays, the
// constant minimum-image reference separation of each pair precomputed (the
// same split r_j - r_i = (ref_j - ref_i) + (u_j - u_i) as
// Packing::separation), the contact model a template parameter.
// - Frictionless (the paper's runs): two passes without write conflicts, over
//   blocks of 64 particles so that the pair results are still in cache.
//   Pass 1, over the pairs (i, j) with i in the block: separation, overlap,
//   normal force, stored per pair as one 32-byte record (f_x, f_z, f_y, r_z)
//   with no store to a particle.  Pass 2, over the particles of the block:
//   the force is the sum over the pairs with j = p (a list per particle)
//   minus the sum over those with i = p (a contiguous run, pairs being sorted
//   by i); the virials of the layer stress and the second half kick are
//   formed there.  The passes exist as a generic loop (x86-64 baseline,
//   vectorised by the compiler) and as versions chosen at run time: pass 1
//   with AVX2 (four pairs at a time) and AVX-512 (eight), the displacements
//   read as one row (u_x, u_y, u_z, 0) per particle and the records
//   transposed in registers; pass 2 with AVX2, one whole record per load.
//   All do the same floating-point operations in the same order without FMA,
//   so forces, velocities and the recorded signals are the same bit for bit
//   (only the potential energy is summed in another order); set_dem_simd
//   selects a narrower set.
//   Touching flags are kept as 0.0/1.0 per pair; only an evaluation in which
//   some pair opened or closed updates the counters pair by pair.
// - Tangential springs: one loop over the pairs with the inline ContactLaw
//   kernels (normal_response, tangential_response, rotate_spring), the force
//   on particle i summed over its pairs in registers.
// `dem_forces` exposes the loops so a test can compare them with
// compute_forces; Dem(..., reference_forces = true) runs the integrator on
// compute_forces itself.
//
// Sampling at exact times.  Samples are taken at t_s = s * record_interval
// (s = 0, 1, ...) whatever dt is.  Two ways (PulseOptions::sampling):
//
// - Sampling::interpolate (default).  The integrator runs on the regular grid
//   t_n = n dt only; every recorded quantity (layer stress, mean displacement
//   and velocity, energies, source work) is evaluated at the grid times and
//   the sample at t_s is the Lagrange interpolant through the 6 grid values
//   t_{n-2} .. t_{n+3} around it (n = floor(t_s / dt); one-sided near t = 0;
//   the run continues up to 3 regular steps past T so that the last samples
//   are centred too).  A sample that falls on a grid time (|t_s - t_n| <=
//   1e-9 dt) is that grid value, uninterpolated.  Error bound: for a signal
//   component of angular frequency w and amplitude A the interpolation errs by
//   at most |prod_q (x - q)| / 6! (w dt)^6 A, i.e. 4.9e-3 (w dt)^6 A for the
//   centred stencil and 2.1e-2 (w dt)^6 A for the one-sided ones; at the band
//   edge of the paper's packing (49.2 kHz) and dt = tc/50 (w dt = 0.126) that
//   is 2e-8 A (8e-8 A near t = 0), against the integrator's own phase error of
//   (w dt)^2/24 = 6.6e-4 per radian of phase.  Quadratic quantities (energies)
//   carry 2 w: 1.2e-6.  Clapping counts are integers: a sample counts the
//   openings and closings detected at the grid evaluations up to t_s.  The
//   signals are those of the regular-step trajectory; tests/test_dem.cpp
//   compares them with the closed-form Verlet trajectory of a harmonic layer
//   and with the split-step route below.
// - Sampling::split (the earlier scheme, kept as an independent route for
//   tests).  A step of the regular grid that contains a sample time is split
//   there into two Verlet steps (t_n -> t_s -> t_n+1), so every sample is a
//   true integrator state (positions, velocities, forces, springs, energy all
//   consistent at t_s).  Cost: one extra force evaluation per sample that does
//   not fall on a grid time (+41 % evaluations at dt = tc/50 and samples every
//   1e-6 s), and the split steps change the trajectory (a different O(dt^2)
//   phase error from the regular grid's).  When dt exceeds the interval every
//   step is split, i.e. the effective step is at most the interval.
// With record = false the run takes ceil(T/dt) regular steps, the last one
// shortened to end at T.
//
// Bonded contacts (PulseOptions::unilateral = false).  The contact network of
// the packing at t = 0 is frozen: the pairs touching at t = 0 stay in contact
// whatever their overlap, no other pair ever exerts a force, and the linear
// normal law f_n = k delta continues through delta <= 0 (tension).  This is
// the linear(ised) system the modal superposition solves, i.e. an ablation
// that removes clapping; opened/closed counts stay zero.  Hertz contacts are
// refused (std::invalid_argument): their law has no continuation through zero
// overlap.  Tangential springs behave as with unilateral contacts (the Coulomb
// cap mu max(f_n, 0) releases them under tension).  The Verlet list is not
// rebuilt (no new contact can form).
//
// Units SI throughout.  Layer arrays have n_layers = nz + 2 entries (layer 0 =
// bottom wall, the source side; 1..nz mobile; nz+1 top wall).
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "grainwave/contact/list.hpp"
#include "grainwave/util/memory.hpp"
#include "grainwave/core/polarisation.hpp"

namespace grainwave {

// Direction of the source motion: Polarisation::P = along z (compressional),
// Polarisation::S = along x (shear).
std::string to_string(Polarisation p);
Polarisation polarisation_from_string(const std::string& s);  ///< "p" or "s"; throws std::invalid_argument

enum class SourceKind {
  velocity_pulse,  ///< the paper's source: every particle of `layer` gets velocity v at t = 0
  tone_burst,      ///< the fixed bottom layer (layer 0) moves as A w(t) sin(2 pi f t), w = Hann window over `cycles` periods
};
std::string to_string(SourceKind k);
SourceKind source_kind_from_string(const std::string& s);  ///< "pulse" or "tone"; throws std::invalid_argument

struct SourceOptions {
  SourceKind kind = SourceKind::velocity_pulse;
  Polarisation polarisation = Polarisation::P;
  double velocity = 0.01;    ///< pulse velocity [m/s] (paper: 0.01)
  int layer = 1;             ///< pulse: the layer that gets the velocity (paper: 1, next to the bottom wall)
  double frequency = 10e3;   ///< tone burst frequency f [Hz], > 0
  double amplitude = 1e-8;   ///< tone burst displacement amplitude A [m] (keep << delta_bar)
  double cycles = 5.0;       ///< tone burst length in periods (Hann window length cycles / f), > 0
};

/// How samples at t_s = s * record_interval are obtained (see the header comment).
enum class Sampling {
  interpolate,  ///< regular steps only; 6-point Lagrange interpolation of the grid values (default)
  split,        ///< the step containing t_s is split there (one extra force evaluation per sample)
};

struct PulseOptions {
  SourceOptions source;
  double dt = 0.0;              ///< time step [s]; 0 -> tc / dt_divisor (tc = pi sqrt(m/(2 k_n)), mean mobile mass and mean overlap)
  double dt_divisor = 50.0;     ///< default dt = tc / dt_divisor (paper: 50)
  double duration = 1.5e-3;     ///< simulated time T [s] (paper: 1.5e-3)
  double record_interval = 1e-6;  ///< sampling interval [s] (paper: 1e-6); samples at s * interval, s = 0..floor(T/interval)
  bool record = true;           ///< false: no samples (benchmarks); blow-up still checked every check_steps steps
  long check_steps = 1000;      ///< energy/NaN check every this many steps without recording, or between recorded steps
  double skin = 0.05e-3;        ///< Verlet-list skin [m] (rebuild when a particle moved more than skin/2)
  double stability_margin = 0.9;  ///< refuse dt >= margin * 2 / w_max_estimate; in (0, 1]
  bool check_stability = true;  ///< false: skip the refusal (only for tests that provoke a blow-up)
  /// Stop when |E - E0 - W_source| > tolerance x (injected energy); with
  /// tangential springs, whose sliding dissipates, only a gain E - E0 - W > tolerance x injected stops the run.
  double energy_tolerance = 0.2;
  bool reference_forces = false;  ///< use compute_forces instead of the specialised loop (tests; slower)
  Sampling sampling = Sampling::interpolate;  ///< how samples between grid times are obtained
  /// true: contacts open and close (the paper's model).  false: bonded, the
  /// contacts of t = 0 are frozen and the linear law continues through zero
  /// overlap (no clapping; linear law only, see the header comment).
  bool unilateral = true;
  /// Called with (simulated time done, T) [s] from the integration loop about
  /// every 2 % of T (at most 50 times) and once at the end (t_done = T, also
  /// when the run stops early, then with the time reached).  Empty: not called.
  /// Runs on the integrating thread; keep it cheap.
  std::function<void(double t_done_s, double t_total_s)> progress;
};

/// Recorded signals.  Row-major arrays: [n_samples][n_layers] means
/// value(s, l) = array[s * n_layers + l].
struct PulseResult {
  /// Recorded arrays: std::vector on huge pages (see memory.hpp), so that
  /// filling the ~15 MB of a long run does not cost a page fault per 4 KB.
  using Samples = HugeVector<double>;
  std::size_t n_samples = 0;
  int n_layers = 0;                  ///< nz + 2
  double record_interval = 0.0;      ///< [s]
  double layer_spacing = 0.0;        ///< h [m]
  Samples time;  ///< sample times s * interval [s], [n_samples]
  Samples sigma_zz;  ///< layer stress [Pa], compression > 0, [n_samples][n_layers]
  Samples sigma_xz;  ///< [Pa], [n_samples][n_layers]
  Samples u_z, u_x;  ///< mean displacement of the layer [m], [n_samples][n_layers]
  Samples v_z, v_x;  ///< mean velocity of the layer [m/s], [n_samples][n_layers]
  Samples sigma_zz_static, sigma_xz_static;  ///< stress before the source acts [Pa], [n_layers]
  Samples kinetic;  ///< translational + rotational kinetic energy of mobile particles [J], [n_samples]
  Samples potential;  ///< elastic energy of all contacts [J], [n_samples]
  Samples source_work;  ///< work done by the driven wall since t = 0 [J], [n_samples]
  std::vector<std::int64_t> opened;  ///< contacts that opened since the previous sample, [n_samples]
  std::vector<std::int64_t> closed;  ///< contacts that closed since the previous sample, [n_samples]
  std::int64_t clapping_contacts = 0;  ///< distinct pairs that opened or closed at least once
  std::int64_t contacts_initial = 0;   ///< touching pairs at t = 0
  std::int64_t contacts_final = 0;     ///< touching pairs at the end (initial + closed - opened)

  double dt = 0.0;              ///< regular time step [s]
  double tc = 0.0;              ///< contact duration used for the default dt [s]
  double dt_limit = 0.0;        ///< largest accepted dt, margin * 2 / w_max_estimate [s]
  double omega_max_estimate = 0.0;  ///< Gershgorin upper bound of the highest angular frequency [rad/s]
  double injected_energy = 0.0; ///< kinetic energy given by the pulse, or the largest |source work| [J]
  double max_energy_error = 0.0;  ///< max over samples of |E - E0 - W| / injected energy
  long steps = 0;               ///< regular steps of length dt (Sampling::interpolate: up to 3 past T for the last stencils)
  long force_evaluations = 0;   ///< including split steps at sample times (Sampling::split)
  long rebuilds = 0;            ///< Verlet-list rebuilds during the run
  std::size_t particles = 0;
  bool completed = false;       ///< false: stopped early (blow-up); `message` says why, arrays hold what was recorded
  std::string message;
  double seconds = 0.0;         ///< wall time of the integration

  double at(const Samples& a, std::size_t s, int l) const { return a[s * n_layers + l]; }
};

/// Run the source on a copy of the packing (the packing should be in static
/// equilibrium) and record.  `contacts`, if given, supplies the tangential
/// springs of the relaxed state (frictional packings); otherwise springs start
/// at zero.  Throws std::invalid_argument for bad options, including a dt
/// beyond the stability limit (the message states the limit).  Does not throw
/// on a blow-up: result.completed is false and result.message says why.
PulseResult run_pulse(const Packing& packing, const ContactLaw& law, const PulseOptions& options,
                      const ContactList* contacts = nullptr);

/// Write every array of `result` (datasets named as the members, with units)
/// plus string `metadata` as root attributes to an HDF5 file (atomic).
void write_pulse_h5(const std::string& path, const PulseResult& result,
                    const std::map<std::string, std::string>& metadata = {});

/// Upper bound of the highest angular frequency of the linearised packing
/// [rad/s]: Gershgorin bound max_r sum_c |K_rc| / sqrt(M_r M_c) of the
/// mass-normalised dynamical matrix of the touching contacts (translations,
/// and rotations when law.tangential; prestress term included by modulus;
/// fixed particles removed).  Verlet is stable for dt < 2 / w_max.
double omega_max_estimate(const Packing& p, const ContactLaw& law, const ContactList& contacts);

/// Contact duration tc = pi sqrt(m/(2 k_n)) of the mean mobile particle at the
/// mean overlap of the touching contacts [s].
double contact_duration(const Packing& p, const ContactLaw& law, const ContactList& contacts);

/// Same result as compute_forces(p, law, contacts, out, rates) (forces,
/// torques, energy, contacts, sliding, normal_force_sum; springs and touching
/// flags updated), computed by the DEM's specialised force loop.
void dem_forces(const Packing& p, const ContactLaw& law, ContactList& contacts, ForceField& out,
                const SpringRates* rates = nullptr);

/// The integrator on its own (run_pulse uses it).  Holds a copy of the
/// packing; positions, velocities and springs live in arrays inside.
/// Instruction sets of the frictionless force loops (see above).
enum class DemSimd { generic = 0, avx2 = 1, avx512 = 2 };
/// The widest set the loops may use (default avx512: the best this CPU has);
/// returns the previous setting.  For tests and benchmarks: the results are
/// the same whichever runs.
DemSimd set_dem_simd(DemSimd allowed);
/// The set the loops use now: the allowed one or, if this CPU lacks it, the
/// best it has.
DemSimd dem_simd();

class Dem {
 public:
  /// dt [s] > 0.  Builds the contact list (skin [m]) and the initial forces
  /// (springs as stored in `contacts`, if given, else zero).
  Dem(const Packing& packing, const ContactLaw& law, double dt, double skin,
      bool reference_forces = false, const ContactList* contacts = nullptr);
  ~Dem();
  Dem(const Dem&) = delete;
  Dem& operator=(const Dem&) = delete;

  double dt() const { return dt_; }
  double time() const { return t_; }
  std::size_t size() const;

  void set_velocity(std::size_t i, const Vec3& v);
  void set_angular_velocity(std::size_t i, const Vec3& w);
  /// Prescribed displacement u(t) [m] of the given fixed particles (the
  /// others stay put); the function is called once per step.
  void drive(std::vector<std::uint32_t> particles, std::function<Vec3(double)> displacement);

  /// Freeze the contact network (bonded contacts, PulseOptions::unilateral =
  /// false): the pairs touching now stay in contact at any overlap, with the
  /// linear law continued through zero overlap; no other pair exerts a force.
  /// Throws std::invalid_argument for Hertz contacts or with reference_forces.
  void bond_contacts();
  bool bonded() const;

  /// One Verlet step of length tau (0 < tau <= dt).  With record, the force
  /// evaluation at the end also accumulates energy and layer stress.
  void advance(double tau, bool record = false);
  /// Advance to time t_end with regular steps of dt (the last one shortened).
  void run_to(double t_end);

  Vec3 displacement(std::size_t i) const;
  Vec3 velocity(std::size_t i) const;
  Vec3 angular_velocity(std::size_t i) const;
  Vec3 force(std::size_t i) const;
  Vec3 torque(std::size_t i) const;
  /// Evaluated at the end of the last advance(..., record = true) (or at construction).
  double potential_energy() const;
  double kinetic_energy() const;   ///< mobile particles, translation + rotation [J]
  double source_work() const;      ///< work done by the driven particles since t = 0 [J]
  /// Layer stress of the last recorded evaluation [Pa], [n_layers] (analyse_structure convention).
  const std::vector<double>& sigma_zz() const;
  const std::vector<double>& sigma_xz() const;
  std::int64_t opened() const;     ///< contact openings since construction
  std::int64_t closed() const;     ///< contact closings since construction
  std::int64_t clapping_contacts() const;
  std::int64_t touching() const;   ///< touching pairs at the last evaluation
  long force_evaluations() const;
  long rebuilds() const;
  /// Copy of the packing with the current displacements (springs in `contacts` if given).
  Packing packing(ContactList* contacts = nullptr) const;

 private:
  friend PulseResult run_pulse(const Packing&, const ContactLaw&, const PulseOptions&, const ContactList*);
  friend void dem_forces(const Packing&, const ContactLaw&, ContactList&, ForceField&, const SpringRates*);
  struct Impl;
  Impl* impl_;
  double dt_, t_ = 0.0;
};

}  // namespace grainwave
