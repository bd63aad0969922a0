#include "grainwave/run/limits.hpp"

#include "grainwave/contact/list.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/io/lammps.hpp"
#include "grainwave/io/snapshot_file.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/pulse/stability.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/util/timer.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>

namespace grainwave {

namespace {

constexpr double kDouble = 8.0;
/// Contacts per particle of the FCC packing of square layers (12 neighbours,
/// each pair counted once, plus the candidates within the skin).
constexpr double kPairsPerParticle = 8.0;
/// Bytes per candidate pair in the contact list and the integrator's pair table.
constexpr double kPairBytes = 160.0;
/// Bytes per particle of the packing and the integrator's particle arrays.
constexpr double kParticleBytes = 400.0;
/// Most seeds a case may list (each is a whole realisation, run one after another).
constexpr std::size_t kMaxSeeds = 10000;
/// Most snapshots of one pulse run ([pulse] snapshot_interval_s).
constexpr double kMaxSnapshots = 100000.0;
/// Bytes per particle of one snapshot in memory (state copy, contacts, stress).
constexpr double kSnapshotMemoryPerParticle = 1000.0;

double particles_of(const Case& c) {
  const FccSpec& f = c.packing.fcc;
  return double(f.nx) * double(f.ny) * (double(f.nz) + 2.0);
}

/// Stored entries of K: a DOF couples with its own particle and 12 neighbours.
double stiffness_entries(double dofs, int per_particle) { return dofs * 13.0 * per_particle; }

/// Half bandwidth of K in particle order: particles of one layer couple with
/// the two layers above (square-layer FCC), nx ny particles per layer.
double half_bandwidth(const Case& c, int per_particle) {
  return 2.0 * double(c.packing.fcc.nx) * double(c.packing.fcc.ny) * per_particle;
}

// Calibration of the time estimates (docs/performance.md, "Estimates of
// grainwave check"): cases/default.toml (4 x 4 x 200, 9600 DOFs) run on this
// machine (2-core AMD EPYC, 2 threads), and bench/full_spectrum.cpp (one core).
constexpr double kRelaxSeconds = 0.63;         // Newton relaxation, 3232 particles (4 x 4 per layer)
constexpr double kPulseStepsPerSecond = 3.0e7; // particle-steps/s of the pulse
// 50 GFLOP/s per thread by the count below (2 moments x entries of K x
// vectors): measured with 2 threads on 16 x 16 x 200 (1.59e11 in 1.55 s,
// 32 moments) and 32 x 32 x 1000 (5.01e13 in 413 s), docs/performance.md.
constexpr double kKpmSecondsPerFlop = 2e-11;
constexpr double kFiguresSeconds = 3.0;        // gnuplot, the default case's nine figures
// The serial window on the layer factor (shift_factor): the windows of
// 100 modes at 20 kHz of cases/scale, 4 x 4, 8 x 8, 16 x 16 and 32 x 32 x 200
// (0.31, 1.40, 17.5, 479 s; 16 x 16 with nev = 1: 14.5 s; 32 x 32: ~360 s
// before the first solve), docs/performance.md.  dgetrf + dgetri on one
// library thread run at 8e-11 s per flop for layers of b = 768 DOFs and
// 3.1e-11 for 3072 (larger BLAS-3 blocks), log-linear between.
double layer_seconds_per_flop(double b) {
  const double x = std::clamp(std::log(b / 768.0) / std::log(4.0), 0.0, 1.0);
  return 8e-11 * std::pow(3.1e-11 / 8e-11, x);
}
constexpr double kLayerSecondsPerModeEntry = 8e-10;    // the solves, per mode and stored entry
constexpr double kLayerSecondsPerDofVector2 = 2.3e-10; // orthogonalisation, per DOF x basis^2
// The slicing's windows cost more than a window of as many modes: bins of
// unequal counts cut into more windows, and ~6 solves per mode. The whole
// band of 4 x 4 x 200 (50 bins, windows of <= 64 modes): 107 s CPU measured
// (bench_slicing, docs/performance.md) against 25 s by the window model.
constexpr double kSlicingSolves = 4.3;
// Nested-dissection factors (solver = "slepc"), see shift_factor.
constexpr double kNdFill = 19.0;   // entries per q^2 P sqrt(nx ny), above the measured 8.8-18.1
constexpr double kNdFlops = 34.0;  // flops per q^3 P (nx ny)^1.5, above the measured 29-33
// The MUMPS window of 16 x 16 x 200 (153,600 DOFs) at 20 kHz, one process
// (docs/performance.md, "Sparse direct factors of wide columns"): 9.8 s for
// 1 mode, 79.1 s for 100: the factorisation by the flops of the model above,
// the rest per mode and factor entry (SLEPc's solves, each streaming the
// factor twice).  On 32 x 32 x 200 they give 850 s for the 759 s measured.
constexpr double kMumpsSecondsPerFlop = 4.7e-11;
constexpr double kMumpsSecondsPerModeEntry = 5.0e-9;

StageEstimate relax_stage(const Case& c, double n, double dofs) {
  // Newton: K (values + indices), its sparse Cholesky factor (fill within the band).
  // Newton with linear_solver "cg" (statics/relax.hpp; auto above
  // newton_cholmod_max_dofs): no factor, but the Hessian's copy, the
  // assembler's index (36 per pair), the crystal preconditioner's 3 x 3
  // inverses (144 B per lattice site) and its buffer, the CG's copy of K in
  // 3 x 3 blocks (of a particle's 13, the 7 on and right of the diagonal,
  // 76 B each, and the 6 left of it as 12 B references to their mirrors),
  // and the CG vectors.
  const double k = stiffness_entries(3.0 * n, 3) * 12.0;
  const bool fire = c.relax.method == RelaxMethod::fire ||
                    (c.relax.method == RelaxMethod::automatic && c.contact.tangential);
  const bool cg = !fire && (c.relax.linear_solver == NewtonSolver::cg ||
                   (c.relax.linear_solver == NewtonSolver::automatic && c.packing.lammps_data.empty() &&
                    3.0 * n > double(newton_cholmod_max_dofs)));
  const double factor = cg ? k + n * kPairsPerParticle * 36.0 * 4.0 + n * 144.0 + 3.0 * n * 16.0 + n * (7.0 * 76.0 + 6.0 * 12.0) +
                                 12.0 * 3.0 * n * kDouble
                           : 3.0 * n * half_bandwidth(c, 3) * 12.0;
  (void)dofs;
  StageEstimate e{"relax", n * kParticleBytes + n * kPairsPerParticle * kPairBytes + k + factor,
                  double(c.relax.max_steps) * n, "particle-steps (FIRE, at most)", "[packing] nx, ny, nz"};
  const double per_layer = double(c.packing.fcc.nx) * double(c.packing.fcc.ny);
  e.seconds = kRelaxSeconds * (n / 3232.0) * (per_layer / 16.0);
  e.basis = "Newton relaxation of cases/default.toml, 0.63 s for 3232 particles, x particles x particles per layer";
  if (cg) {
    // 64.5 s user + 2.2 s system, 2 threads, huge pages, AVX-512 machine
    // (docs/performance.md, "Huge pages"); an AVX2 machine took ~2x that.
    e.seconds = 67.0 * n / 206848.0;
    e.basis = "Newton with crystal-preconditioned CG, 67 s CPU for 32 x 32 x 200 (206,848 particles), x particles";
  }
  if (c.relax.method == RelaxMethod::none) {  // one force evaluation: the packing and its contact list
    e.bytes = n * kParticleBytes + n * kPairsPerParticle * kPairBytes;
    e.work = n;
    e.work_unit = "particles";
    e.seconds = 5e-4 * n / 3232.0;
    e.basis = "one force evaluation ([relax] method = \"none\"), 0.5 ms for 3232 particles, x particles";
  }
  return e;
}

StageEstimate pulse_stage(const Case& c, double n) {
  const PulseOptions& po = c.pulse;
  const double layers = double(c.packing.fcc.nz) + 2.0;
  const double samples = po.record ? std::floor(po.duration / po.record_interval) + 1.0 : 0.0;
  // 6 per-layer signals (sigma_zz, sigma_xz, u_z, u_x, v_z, v_x) and a few per-sample scalars.
  const double recorded = samples * (6.0 * layers + 8.0) * kDouble;
  // The analysis: FFTs of one signal per layer (complex) and the (k, f) maps.
  const double analysis = 4.0 * samples * layers * 2.0 * kDouble;
  // Time step: the default tc / divisor of the crystal's contact (an explicit dt as given).
  const double a = c.packing.fcc.radius;
  const double m = c.packing.fcc.density * 4.0 / 3.0 * std::numbers::pi * a * a * a;
  double dt = po.dt;
  if (!(dt > 0.0)) {
    const double k = c.contact.normal_stiffness(c.packing.fcc.overlap);
    dt = k > 0.0 ? std::numbers::pi * std::sqrt(m / (2.0 * k)) / po.dt_divisor : 0.0;
  }
  const double steps = dt > 0.0 ? std::ceil(po.duration / dt) : 0.0;
  const double snapshot = po.snapshot_interval > 0.0 ? n * kSnapshotMemoryPerParticle : 0.0;
  StageEstimate e{"pulse", n * kParticleBytes + n * kPairsPerParticle * kPairBytes + recorded + analysis + snapshot,
                  steps * n, "particle-steps", "[pulse] duration_s, record_interval_s; [packing] nz"};
  e.seconds = steps * n / kPulseStepsPerSecond;
  e.basis = "3.0e7 particle-steps/s, the pulse of cases/default.toml on 2 threads";
  return e;
}

/// The full spectrum with vectors by the rule of solver = "auto" (or the
/// case's solver): the solver's arrays, K, the plane-wave weights, the grids.
StageEstimate full_spectrum_estimate(const std::string& stage, double dofs, double kd, const std::string& solver,
                                     double extra_bytes, const std::string& lower) {
  const std::size_t n = std::size_t(dofs), band = std::size_t(std::max(1.0, kd));
  FullSpectrumPlan plan = plan_full_spectrum(n, band, true, 0.9 * memory_limit_bytes());
  if (solver == "banded") {
    plan.solver = ModeSolver::banded;
    plan.bytes = double(full_spectrum_bytes(n, band, plan.solver, true));
    plan.cpu_seconds = full_spectrum_seconds(n, band, plan.solver, true, plan.method);
  }
  StageEstimate e{stage, plan.bytes + extra_bytes, dofs * dofs * dofs, "flops (~n^3)", lower};
  e.seconds = plan.cpu_seconds;
  e.basis = std::string(plan.solver == ModeSolver::dense ? "dense, " + std::string(to_string(plan.method)) : "banded") +
            ": bench_full_spectrum on one core of the 2-core EPYC (dsytrd ~12 GFLOP/s, dormtr ~29 GFLOP/s)";
  return e;
}

/// The factor of K - sigma M that a window and the spectrum slicing are
/// solved on, and what one factorisation and one solve through it cost.
struct ShiftFactorEstimate {
  double bytes = 0.0;          ///< the factor
  double work = 0.0;           ///< its dominant operation count
  std::string work_unit;
  double count_seconds = 0.0;  ///< one factorisation (an inertia count)
  std::string basis;
  /// A window of nev modes: its factorisation and the Krylov solves.
  std::function<double(double)> window_seconds;
};

/// Serial route (solver auto, block): the layer factor of modes/layer_factor.cpp,
/// ~q nx ny / 2 entries per DOF.  solver = "slepc": MUMPS's multifrontal LDL^T in a
/// nested-dissection ordering, whose fill grows as q^2 P sqrt(nx ny) (q DOFs
/// per particle, P mobile particles: the column is cut into cubes, each of
/// fill ~ its side^4), not as the band: bench/factor_fill.cpp measured
/// CHOLMOD's METIS analysis of these columns (docs/performance.md, "Sparse
/// direct factors of wide columns"): 8.8 (4 x 4), 15.7 (16 x 16), 16.8
/// (32 x 32 x 200) and 18.1 (32 x 32 x 1000) q^2 P sqrt(nx ny) entries, and
/// 29-33 q^3 P (nx ny)^1.5 flops; the time from the MUMPS windows of
/// 16 x 16 x 200 on this machine (kMumps* above).
double nested_dissection_entries(const Case& c, double dofs, int per_particle) {
  const double q = double(per_particle), particles = dofs / q;
  const double section = double(c.packing.fcc.nx) * double(c.packing.fcc.ny);
  return kNdFill * q * q * particles * std::sqrt(section);
}

ShiftFactorEstimate shift_factor(const Case& c, double dofs, int per_particle) {
  ShiftFactorEstimate f;
  if (c.modes.solver == "slepc") {
    const double q = double(per_particle), particles = dofs / q;
    const double section = double(c.packing.fcc.nx) * double(c.packing.fcc.ny);
    const double entries = nested_dissection_entries(c, dofs, per_particle);
    f.bytes = entries * kDouble;
    f.work = kNdFlops * q * q * q * particles * std::pow(section, 1.5);
    f.work_unit = "flops (factor)";
    f.count_seconds = f.work * kMumpsSecondsPerFlop;
    const double factorise = f.count_seconds, per_mode = entries * kMumpsSecondsPerModeEntry;
    f.window_seconds = [factorise, per_mode](double nev) { return factorise + nev * per_mode; };
    f.basis = "MUMPS LDL^T in nested dissection: fill of bench_factor_fill, time of the 16 x 16 x 200 window";
    return f;
  }
  // The layer factor (modes/layer_factor.cpp): per mobile layer the packed
  // lower triangle of its inverted Schur complement, b (b + 1) / 2 doubles
  // for b = q nx ny DOFs per layer, beside a few full b x b scratch blocks;
  // dgetrf + dgetri of each, ~2 b^3 flops per layer.
  const double b = double(per_particle) * double(c.packing.fcc.nx) * double(c.packing.fcc.ny);
  const double layers = dofs / b, entries = layers * b * (b + 1.0) / 2.0;
  f.bytes = entries * kDouble + 3.0 * b * b * kDouble;
  f.work = 2.0 * b * b * b * layers;
  f.work_unit = "flops (factor)";
  f.count_seconds = f.work * layer_seconds_per_flop(b);
  const double factorise = f.count_seconds, per_mode = entries * kLayerSecondsPerModeEntry;
  f.window_seconds = [factorise, per_mode, dofs](double nev) {
    const double basis = 3.0 * nev + 64.0;  // the block Krylov basis, orthogonalised against itself
    return factorise + nev * per_mode + kLayerSecondsPerDofVector2 * dofs * basis * basis;
  };
  f.basis = "layer factor: the block windows of 4 x 4 to 32 x 32 x 200 at 20 kHz (docs/performance.md)";
  return f;
}

/// What a refusal of a window or of the slicing suggests: the factor does
/// not shrink with nev or the bins, but with the cross-section, or (MPI
/// builds) with the nested-dissection factor of solver = "slepc".
std::string factor_keys(const Case& c, double dofs, int per_particle, const std::string& first) {
  std::string keys = first + ", or [packing] nx, ny (the factor of K - sigma M";
#ifdef GRAINWAVE_MPI
  const double nested = nested_dissection_entries(c, dofs, per_particle) * kDouble;
  if (c.modes.solver != "slepc" && nested < shift_factor(c, dofs, per_particle).bytes)
    keys += "; [modes] solver = \"slepc\" factors it by nested dissection in about " + format_bytes(nested);
#else
  (void)c;
  (void)dofs;
  (void)per_particle;
#endif
  return keys + ")";
}

/// The participation ratio per bin by spectrum slicing (modes/slicing.hpp,
/// src/mpi/slicing.cpp): an inertia count (one factorisation) at every bin
/// edge, then per sliced bin either one window of N + max(4, N / 8) modes
/// and its inertia check (sampled: participation_modes_per_bin = N) or the
/// bin's modes in windows of participation_modes_per_slice, each found by a
/// bisection (one more count).  The modes per bin are not known before K:
/// an equal share of the DOFs per bin of the band, the band taken as the
/// whole spectrum unless both of its ends are given (an upper bound).
StageEstimate slices_stage(const Case& c, double dofs, int per_particle, double held) {
  const ModesConfig& mc = c.modes;
  const ShiftFactorEstimate f = shift_factor(c, dofs, per_particle);
  const double bins = double(mc.participation_bins);
  const double sliced = std::ceil(bins / double(std::max(1, mc.participation_bin_stride)));
  double share = 1.0;
  const double top = mc.participation_f_max_hz > 0.0 ? mc.participation_f_max_hz : mc.f_max_hz;
  if (top > 0.0) share = std::min(1.0, (top - mc.participation_f_min_hz) / top);
  const double per_bin = dofs * share / bins;
  const double sample = double(mc.participation_modes_per_bin);
  const bool sampled = sample > 0.0 && per_bin > sample;
  const double window = sampled ? sample + std::max(4.0, std::floor(sample / 8.0))
                                : std::min(double(mc.participation_modes_per_slice), dofs / 4.0);
  const double windows = sampled ? sliced : sliced * std::max(1.0, std::ceil(per_bin / window));
  // the edges' counts, one more count per window (bisection or check), the windows
  const double factorisations = (bins + 1.0) + windows * 2.0;
  StageEstimate e{"modes: participation (slices)", held + f.bytes + (3.0 * window + 64.0) * dofs * kDouble,
                  factorisations * f.work, "flops (factors)",
                  factor_keys(c, dofs, per_particle,
                              "[modes] participation = \"none\" (typical_dos_sites measures localisation without a "
                              "factor)")};
  // Every factorisation, then the windows' solves and orthogonalisation:
  // kSlicingSolves x those of a window of the same size.
  e.seconds = factorisations * f.count_seconds +
              kSlicingSolves * windows * (f.window_seconds(window) - f.count_seconds);
  e.basis = f.basis + "; " + std::to_string(long(factorisations)) + " factorisations, " +
            std::to_string(long(windows)) + " windows of " + std::to_string(long(window)) + " modes";
  return e;
}

void modes_stages(const Case& c, double dofs, int per_particle, std::vector<StageEstimate>& out) {
  const ModesConfig& mc = c.modes;
  const double k = stiffness_entries(dofs, per_particle) * 12.0;
  // What every modes stage holds besides its own arrays: the packing and
  // its contact list, and the stiffness assembler's index ((2q)^2 value
  // positions per pair within the skin).
  const double particles = dofs / double(per_particle);
  const double held = particles * kParticleBytes +
                      particles * kPairsPerParticle * (kPairBytes + 4.0 * 4.0 * per_particle * per_particle);
  const double layers = double(c.packing.fcc.nz);
  const double grid = double(mc.bins) * layers * kDouble * 4.0;  // DOS, S_P, S_S, weights
  if (mc.spectrum == "full") {
    out.push_back(full_spectrum_estimate("modes: full spectrum", dofs, half_bandwidth(c, per_particle), mc.solver,
                                         k + dofs * layers * kDouble * 2.0 + grid,
                                         "[modes] spectrum = \"kpm\" (DOS and S(k, f) without eigenvectors), a window "
                                         "(nev, target_hz) or participation ratios per bin from windows (slices); or "
                                         "[packing] nx, ny, nz"));
  } else {
    // One block recursion (modes/kpm.hpp kpm_spectrum_moments) on q = 2 nz
    // plane waves (P and S) + the random vectors + the local-DOS unit
    // vectors, in panels of kpm_default_panel columns one after another: the
    // BSR operator (values + block indices), two panels per thread and the
    // q x moments moments.
    const double q = 2.0 * double(kpm_strided_count(c.packing.fcc.nz, mc.kpm_k_stride)) + double(mc.kpm_vectors) + double(per_particle) * double(mc.typical_dos_sites);
    const double panels = 2.0 * double(kpm_default_panel) * dofs * kDouble * double(std::max(1, threads()));
    StageEstimate e{"modes: kpm", held + k * 2.0 + panels + q * double(mc.kpm_moments) * kDouble + grid,
                    2.0 * double(mc.kpm_moments) * stiffness_entries(dofs, per_particle) * q, "flops",
                    "[modes] kpm_moments, kpm_vectors, typical_dos_sites, kpm_k_stride, bins"};
    e.seconds = e.work * kKpmSecondsPerFlop / double(std::max(1, threads()));
    e.basis = "50 GFLOP/s per thread, block KPM with 2 threads on 16 x 16 x 200 and 32 x 32 x 1000";
    out.push_back(e);
  }
  if (mc.nev > 0) {
    // Shift-invert: the factor, a Krylov basis of ~3 nev + block vectors.
    const ShiftFactorEstimate f = shift_factor(c, dofs, per_particle);
    const double basis = (3.0 * mc.nev + 64.0) * dofs * kDouble;
    StageEstimate e{"modes: window", held + k + f.bytes + basis, f.work, f.work_unit,
                    factor_keys(c, dofs, per_particle, "[modes] nev (0: no window)")};
    e.seconds = f.window_seconds(double(mc.nev));
    e.basis = f.basis;
    out.push_back(e);
  }
  if (mc.participation == "slices") out.push_back(slices_stage(c, dofs, per_particle, held + k));
}

/// Dispersion (Bloch matrices of the crystal's cell), the cross-check's tables and
/// its modal superposition (all modes with vectors), the figures.
void other_stages(const Case& c, double dofs, double layers, bool dense_crosscheck, std::vector<StageEstimate>& out) {
  double points = 0.0;
  for (std::size_t i = 1; i < c.dispersion.path.size(); ++i) points += c.dispersion.points_per_segment;
  StageEstimate d{"dispersion", (points + 1.0) * 64.0 * kDouble, (points + 1.0) * 2.0, "Bloch matrices (6 x 6)",
                  "[dispersion] points_per_segment"};
  d.seconds = 1e-5 * (points + 1.0);
  d.basis = "one small Hermitian eigenproblem per q point (~10 us)";
  out.push_back(d);
  StageEstimate t{"crosscheck (tables)", 1e4, 4.0, "comparisons", "-"};
  t.seconds = 0.01;
  t.basis = "compares the pulse's and the modes' summaries";
  out.push_back(t);
  const double samples = c.pulse.record ? std::floor(c.pulse.duration / c.pulse.record_interval) + 1.0 : 0.0;
  // Dense (frictionless: 3 DOFs per particle), then the maps J Phi (4 L x n) and 4 L n per sample.
  const double n3 = c.contact.tangential ? dofs / 2.0 : dofs;
  StageEstimate m = full_spectrum_estimate("crosscheck: all modes with vectors", n3, n3, "dense",
                                           4.0 * (layers + 2.0) * n3 * 2.0 * kDouble,
                                           "[packing] nx, ny, nz (or run crosscheck without --modal)");
  const double superposition = 4.0 * (layers + 2.0) * n3 * (n3 + samples);
  m.seconds += superposition * 2e-10;
  m.basis += "; the superposition 4 L n (n + samples) flops at ~5 GFLOP/s";
  m.checked = dense_crosscheck;
  out.push_back(m);
  StageEstimate f{"figures", double(c.modes.bins) * (layers + 2.0) * kDouble * 8.0, 9.0, "gnuplot runs", "-"};
  f.seconds = kFiguresSeconds;
  f.basis = "gnuplot, the nine figures of cases/default.toml";
  out.push_back(f);
}

double cgroup_limit() {
  std::ifstream f("/sys/fs/cgroup/memory.max");
  std::string s;
  if (f >> s && s != "max") {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (end && *end == '\0' && v > 0) return v;
  }
  return INFINITY;
}

}  // namespace

const StageEstimate* ResourceEstimate::peak() const {
  if (stages.empty()) return nullptr;
  return &*std::max_element(stages.begin(), stages.end(), [](const StageEstimate& a, const StageEstimate& b) {
    return (a.checked ? a.bytes : 0.0) < (b.checked ? b.bytes : 0.0);
  });
}

namespace {

/// The case with the packing's size as it will be: for a LAMMPS data file the
/// counts of the file (read and validated here, before any work), not those
/// of [packing] nx, ny, nz.  The estimates use nx ny only as a product.
Case sized_case(const Case& c) {
  if (c.packing.lammps_data.empty()) return c;
  const Packing p = read_lammps_data(c.packing.lammps_data, c.packing.fcc);
  Case sized = c;
  sized.packing.fcc.nz = p.nz;
  sized.packing.fcc.nx = p.nz > 0 ? int(p.mobile_count() / std::size_t(p.nz)) : 0;
  sized.packing.fcc.ny = 1;
  return sized;
}

}  // namespace

ResourceEstimate estimate_resources(const Case& given, bool dense_crosscheck) {
  const Case c = sized_case(given);
  ResourceEstimate e;
  e.particles = particles_of(c);
  const int per_particle = c.contact.tangential ? 6 : 3;
  const double mobile = double(c.packing.fcc.nx) * double(c.packing.fcc.ny) * double(c.packing.fcc.nz);
  e.dofs = mobile * per_particle;
  e.stages.push_back(relax_stage(c, e.particles, e.dofs));
  e.stages.push_back(pulse_stage(c, e.particles));
  modes_stages(c, e.dofs, per_particle, e.stages);
  other_stages(c, e.dofs, double(c.packing.fcc.nz), dense_crosscheck, e.stages);
  return e;
}

double nested_dissection_factor_entries(const Case& given) {
  const Case c = sized_case(given);
  const int per_particle = c.contact.tangential ? 6 : 3;
  const double mobile = double(c.packing.fcc.nx) * double(c.packing.fcc.ny) * double(c.packing.fcc.nz);
  return nested_dissection_entries(c, mobile * per_particle, per_particle);
}

double memory_limit_bytes() {
  if (const char* v = std::getenv("GRAINWAVE_MEMORY_BYTES")) {
    char* end = nullptr;
    const double b = std::strtod(v, &end);
    if (end && *end == '\0' && b > 0) return b;
  }
  const double physical = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
  return 0.8 * std::min(physical, cgroup_limit());
}

std::string format_bytes(double b) {
  const char* unit[] = {"B", "kB", "MB", "GB", "TB", "PB", "EB"};
  int u = 0;
  while (b >= 1000.0 && u < 6) {
    b /= 1000.0;
    ++u;
  }
  char s[64];
  std::snprintf(s, sizeof s, b < 10 ? "%.1f %s" : "%.0f %s", b, unit[u]);
  return s;
}

std::string format_seconds(double t) {
  if (!(t >= 0.0) || !std::isfinite(t)) return "unknown";
  const char* unit = "s";
  if (t >= 3.0 * 86400.0) t /= 86400.0, unit = "days";
  else if (t >= 7200.0) t /= 3600.0, unit = "h";
  else if (t >= 120.0) t /= 60.0, unit = "min";
  // two significant digits, no exponent
  const int decimals = t > 0.0 ? std::max(0, 1 - int(std::floor(std::log10(t)))) : 0;
  char s[64];
  std::snprintf(s, sizeof s, "~%.*f %s", std::min(decimals, 9), t, unit);
  return s;
}

SpectrumProgress::SpectrumProgress(std::string label, double expected, bool enabled)
    : label_(std::move(label)), expected_(expected), enabled_(enabled) {}

SpectrumProgress::~SpectrumProgress() = default;

std::function<void(int, int, const char*, double)> SpectrumProgress::callback() {
  if (!enabled_) return {};
  return [this](int stage, int stages, const char* name, double f) {
    if (stage != stage_) {
      stage_ = stage;
      line_ = std::make_unique<Progress>(label_ + ": stage " + std::to_string(stage + 1) + "/" +
                                             std::to_string(stages) + " " + name,
                                         true);
    }
    char detail[160];
    std::snprintf(detail, sizeof detail, "%.1f s into the solve; expected total %s CPU on one core, cost model of "
                  "docs/performance.md", clock_.seconds(), format_seconds(expected_).c_str());
    line_->update(f, detail);
  };
}

/// An explicit time step checked on the crystal before any work: the same
/// bound the pulse stage applies to the relaxed packing (pulse/stability.hpp),
/// with 10 % allowance for what the relaxation and the radius spread change.
void check_time_step(const Case& c) {
  const PulseOptions& po = c.pulse;
  if (!(po.dt > 0.0) || !po.check_stability || !c.packing.lammps_data.empty()) return;
  const Packing crystal = make_fcc(c.packing.fcc);
  ContactList contacts(c.skin);
  contacts.build(crystal);
  const double w = omega_max_estimate(crystal, c.contact, contacts);
  const double limit = po.stability_margin * 2.0 / w;
  if (!(po.dt < 1.1 * limit)) {
    char text[320];
    std::snprintf(text, sizeof text, "dt_s = %.4g s is beyond the stability limit, about %.4g s for this packing "
                  "(%.2g x 2 / w_max, w_max ~ %.4g rad/s); use a smaller dt_s or 0 (tc / dt_divisor)",
                  po.dt, limit, po.stability_margin, w);
    throw CaseError(c.path + ": [pulse] " + text);
  }
}

double snapshot_count(const Case& c) {
  const PulseOptions& po = c.pulse;
  return po.snapshot_interval > 0.0 ? std::floor(po.duration / po.snapshot_interval + 1e-9) + 1.0 : 0.0;
}

double snapshot_disk_bytes(const Case& c) {
  return snapshot_count(c) * particles_of(c) * kSnapshotBytesPerParticle;
}

double disk_limit_bytes() {
  if (const char* v = std::getenv("GRAINWAVE_DISK_BYTES")) {
    char* end = nullptr;
    const double b = std::strtod(v, &end);
    if (end && *end == '\0' && b > 0) return b;
  }
  std::error_code ec;
  const std::filesystem::space_info s = std::filesystem::space(".", ec);
  return ec ? INFINITY : 0.8 * double(s.available);
}

/// The snapshots of a pulse run: at most kMaxSnapshots, and their files within the disk limit.
void check_snapshots(const Case& c) {
  const double count = snapshot_count(c);
  if (count == 0.0) return;
  char text[400];
  if (count > kMaxSnapshots) {
    std::snprintf(text, sizeof text, "[pulse] snapshot_interval_s = %.4g s gives %.0f snapshots over duration_s = "
                  "%.4g s; allowed: at most %.0f (raise snapshot_interval_s)",
                  c.pulse.snapshot_interval, count, c.pulse.duration, kMaxSnapshots);
    throw CaseError(c.path + ": " + text);
  }
  const double bytes = snapshot_disk_bytes(c), limit = disk_limit_bytes();
  if (!(bytes <= limit)) {
    std::snprintf(text, sizeof text, "[pulse] snapshot_interval_s = %.4g s: %.0f snapshots of %.0f particles need "
                  "about %s on disk, more than the %s allowed (80 %% of the free space, or GRAINWAVE_DISK_BYTES); "
                  "raise snapshot_interval_s",
                  c.pulse.snapshot_interval, count, particles_of(c), format_bytes(bytes).c_str(),
                  format_bytes(limit).c_str());
    throw CaseError(c.path + ": " + text);
  }
}

void check_resources(const Case& c, bool dense_crosscheck) {
  if (c.packing.seeds.size() > kMaxSeeds)
    throw CaseError(c.path + ": [packing] seeds: " + std::to_string(c.packing.seeds.size()) +
                    " realisations; allowed: at most " + std::to_string(kMaxSeeds));
  const ResourceEstimate e = estimate_resources(c, dense_crosscheck);
  const double limit = memory_limit_bytes();
  for (const StageEstimate& s : e.stages) {
    if (s.checked && !(s.bytes <= limit))
      throw CaseError(c.path + ": stage '" + s.stage + "' needs about " + format_bytes(s.bytes) + " of memory, more than the " +
                      format_bytes(limit) + " this machine allows; lower " + s.lower +
                      " (or set GRAINWAVE_MEMORY_BYTES to raise the limit)");
  }
  check_time_step(c);
  check_snapshots(c);
}

}  // namespace grainwave
