// The modes stage of a run: dynamical matrix of the relaxed packing, DOS and
// spectral function (full spectrum or kernel polynomial method), band gaps,
// a window of modes; modes.h5 (io/modes_file.hpp), dos.csv, mode-N.vtk.
#include "grainwave/run/modes_stage.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <limits>
#include <optional>
#include <ostream>
#include <tuple>
#include <utility>

#include "grainwave/fit/gaps.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/io/atomic_file.hpp"
#include "grainwave/io/matrix_file.hpp"
#include "grainwave/io/vtk.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/slicing.hpp"
#include "grainwave/run/crystal_theory.hpp"
#include "grainwave/run/limits.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;

namespace grainwave {

BinsSummary to_summary(const FrequencyBins& bins) { return {bins.f_max, bins.nbins, bins.width()}; }

void analyse_spectral_functions(const Case& c, const SpectralFunction& sp, const SpectralFunction& ss,
                                const FrequencyBins& bins, ModesFileWriter& out, ModesSummary& summary) {
  const ModesConfig& mc = c.modes;
  const std::vector<double> centres = bins.centres();
  for (const Polarisation pol : {Polarisation::P, Polarisation::S}) {
    const SpectralFunction& s = pol == Polarisation::P ? sp : ss;
    const Eigen::VectorXd mk = mean_wavenumber(s, c.analysis.cutoff_factor, c.analysis.cutoff_f_max);
    const auto speed = wave_speed(s, mk, c.analysis.speed_f_min, c.analysis.speed_f_max);
    out.mean_wavenumber(pol, mk);
    Eigen::VectorXd dominance;
    const auto tgaps = fit::dominance_gaps(kf_map(s, centres), bins, mc.gap_threshold, 1e3, &dominance);
    out.dominance(pol, dominance, mc.gap_threshold);
    PolarisationSummary& j = pol == Polarisation::P ? summary.P : summary.S;
    j.wave_speed_m_s = speed.speed;
    j.wave_speed_points = speed.points;
    j.band_edge_khz = fit::khz(fit::dominance_band_edge(tgaps, bins));
    j.transmission_gaps = tgaps;
    j.dominance_threshold = mc.gap_threshold;
    j.cutoff_gaps = fit::cutoff_gaps(std::span<const double>(mk.data(), std::size_t(mk.size())), bins);
    // The ridge, its sine fit and velocities: the pulse route's code (fit/) on S(k, f).
    const RidgeAnalysis ra = ridge_analysis(s, c.analysis.cutoff_factor, c.packing.fcc.nz);
    const auto cf = crystal_closed_form(c, pol);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.ridge(pol, ra, cf ? cf->f0 : nan, cf ? cf->speed : nan);
    j.sine_fit = to_summary(ra.sine);
    j.velocity = to_summary(ra.velocity, c.analysis.speed_f_min, c.analysis.speed_f_max);
  }
}

namespace {

DistributedModesRoute& distributed() {
  static DistributedModesRoute r;
  return r;
}

/// The system the modes stage works on: K, M and the grids.
struct ModesSystem {
  const Packing& p;
  DofMap dofs;
  SparseMatrix K;
  Eigen::VectorXd m;
  FrequencyBins bins;
  Eigen::VectorXd k;  ///< wavenumbers of the plane waves
};

/// The k_n of S(k, f): every plane wave, or with spectrum = "kpm" every
/// kpm_k_stride-th from n = 1 (the plane waves of kpm_spectrum_moments).
Eigen::VectorXd spectral_wavenumbers(const ModesConfig& mc, const Packing& p) {
  const Eigen::VectorXd k = wavenumbers(p);
  const int s = mc.spectrum == "kpm" ? mc.kpm_k_stride : 1;
  Eigen::VectorXd out(kpm_strided_count(int(k.size()), s));
  for (long i = 0; i < out.size(); ++i) out[i] = k[i * s];
  return out;
}

/// The DOS and the P and S spectral functions on the bins.
struct Densities {
  Eigen::VectorXd dos;
  SpectralFunction sp, ss;
  std::optional<TypicalDos> typical;  ///< KPM with [modes] typical_dos_sites > 0
  std::vector<std::uint32_t> typical_particles;
};

/// The full spectrum's solver: the rule of solver = "auto" (plan_full_spectrum,
/// with vectors and the memory the machine has now), or the one the case names.
ModeRequest full_spectrum_request(const ModesConfig& mc, const ModesSystem& sys, FullSpectrumPlan& plan) {
  const std::size_t n = sys.dofs.size(), kd = std::size_t(std::max(1, half_bandwidth(sys.K)));
  plan = plan_full_spectrum(n, kd, true, 0.9 * double(available_memory_bytes()));
  ModeRequest rq;
  rq.solver = mc.solver == "auto" ? plan.solver : mode_solver_from_string(mc.solver);
  rq.dense_method = plan.method;
  rq.vectors = true;
  if (rq.solver != plan.solver) {
    plan.solver = rq.solver;
    plan.cpu_seconds = full_spectrum_seconds(n, kd, rq.solver, true, plan.method);
  }
  return rq;
}

/// The participation ratios and the P and S plane-wave weights of all modes,
/// 512 modes at a time (no second n x n array beside the vectors).
void weights_by_blocks(const ModesSystem& sys, const Eigen::MatrixXd& v, Eigen::VectorXd& pr, Eigen::MatrixXd& wP,
                       Eigen::MatrixXd& wS) {
  const long n = v.cols(), block = 512;
  pr.resize(n);
  for (long j = 0; j < n; j += block) {
    const long w = std::min(block, n - j);
    const Eigen::MatrixXd vb = v.middleCols(j, w);
    const Eigen::MatrixXd bp = plane_wave_weights(sys.p, sys.dofs, sys.m, vb, Polarisation::P);
    const Eigen::MatrixXd bs = plane_wave_weights(sys.p, sys.dofs, sys.m, vb, Polarisation::S);
    if (j == 0) {
      wP.resize(bp.rows(), n);
      wS.resize(bs.rows(), n);
    }
    wP.middleCols(j, w) = bp;
    wS.middleCols(j, w) = bs;
    pr.segment(j, w) = participation_ratio(sys.dofs, sys.m, vb);
  }
}

/// All modes with vectors (dense or banded): the DOS as a histogram, S(k, f)
/// from the plane-wave weights; full/* of modes.h5.
Densities full_spectrum(const ModesConfig& mc, const ModesSystem& sys, ModesFileWriter& out, ModesSummary& s,
                        bool progress) {
  FullSpectrumPlan plan;
  ModeRequest rq = full_spectrum_request(mc, sys, plan);
  std::string label = "modes: full spectrum of " + std::to_string(sys.dofs.size()) + " DOFs (" +
                      std::string(to_string(rq.solver));
  if (rq.solver == ModeSolver::dense) label += ", " + std::string(to_string(rq.dense_method));
  SpectrumProgress lines(label + ")", plan.cpu_seconds, progress);
  rq.stage_progress = lines.callback();
  const Modes md = solve_modes(sys.K, sys.m, rq);
  md.throw_if_failed();
  Eigen::VectorXd pr;
  Eigen::MatrixXd wP, wS;
  weights_by_blocks(sys, md.vectors, pr, wP, wS);
  Densities d;
  d.sp = spectral_function(sys.k, wP, md.frequency, sys.bins);
  d.ss = spectral_function(sys.k, wS, md.frequency, sys.bins);
  d.dos = dos_histogram(md.frequency, sys.bins);
  out.full(md.frequency, pr, md.residual);
  const auto tg = fit::transmission_gaps(wP, md.frequency, sys.bins, mc.gap_threshold);
  s.full = FullSpectrumSummary{md.solver,
                               long(md.frequency.size()),
                               md.seconds,
                               md.max_residual(),
                               md.frequency.minCoeff(),
                               md.frequency.maxCoeff(),
                               tg,
                               fit::khz(fit::transmission_band_edge(tg, sys.bins)),
                               fit::dos_gaps(md.frequency, sys.bins)};
  return d;
}

/// The kernel polynomial method: DOS and S(k, f) from Chebyshev moments, no
/// eigenvectors; the DOS's random vectors, the P and S plane waves and the
/// typical DOS's unit vectors in one block recursion.
Densities kpm_spectrum(const ModesConfig& mc, const ModesSystem& sys, ModesSummary& s, bool progress) {
  KpmSpectrumOptions ko;
  ko.moments = mc.kpm_moments;
  ko.random_vectors = mc.kpm_vectors;
  ko.k_stride = mc.kpm_k_stride;
  ko.ldos_particles = typical_dos_particles(sys.dofs, mc.typical_dos_sites);
  if (progress)
    std::fprintf(stderr, "modes: kernel polynomial method, %d moments on %zu DOFs\n", ko.moments, sys.dofs.size());
  Progress line("modes: KPM, DOS and P, S spectral functions", progress);
  ko.progress = line.callback();
  KpmSpectrumResult r;
  if (mc.solver == "slepc") {
    // The same moments on the distributed K (src/mpi), a = b as
    // kpm_spectrum_moments sets them.
    r = distributed().kpm(ko, 0.5 * (1.0 + 1e-3) * gershgorin_bound(sys.K, sys.m));
  } else {
    r = kpm_spectrum_moments(sys.p, sys.dofs, sys.K, sys.m, ko);
  }
  Densities d;
  const KpmResult rp = r.polarisation(Polarisation::P), rs = r.polarisation(Polarisation::S);
  d.dos = kpm_dos(rp, sys.bins);
  d.sp = kpm_spectral_function(rp, sys.k, sys.bins);
  d.ss = kpm_spectral_function(rs, sys.k, sys.bins);
  s.kpm = KpmSummary{ko.moments, ko.random_vectors, r.seconds};
  if (!ko.ldos_particles.empty()) {
    d.typical = kpm_typical_dos(r, sys.bins);
    d.typical_particles = ko.ldos_particles;
    s.kpm->typical_dos_sites = int(ko.ldos_particles.size());
    s.kpm->typical_to_mean = d.typical->typical.sum() / d.typical->mean.sum();
  }
  return d;
}

/// A window of modes near the target (or the lowest), with participation
/// ratios and layer amplitudes; window/* of modes.h5 and the requested mode-N.vtk.
void window_modes(const ModesConfig& mc, const ModesSystem& sys, const fs::path& dir, ModesFileWriter& out,
                  ModesSummary& s, bool progress) {
  ModeRequest rq;
  const bool mpi = mc.solver == "slepc";
  rq.solver = mc.solver == "auto" || mc.spectrum == "full" || mpi ? ModeSolver::block : mode_solver_from_string(mc.solver);
  rq.nev = std::min<int>(mc.nev, int(sys.dofs.size()) - 2);
  rq.target_hz = mc.target_hz;
  rq.lowest = mc.lowest;
  rq.dof_block = dof_layers(sys.p, sys.dofs);
  char label[96];
  if (mc.lowest) std::snprintf(label, sizeof label, "modes: window of the %d lowest modes", rq.nev);
  else std::snprintf(label, sizeof label, "modes: window of %d modes near %.1f kHz", rq.nev, mc.target_hz / 1e3);
  Progress line(label, progress);
  rq.progress = line.callback();
  Modes w;
  if (mpi) {  // SLEPc on the distributed K (src/mpi) at the serial solvers' shift; residuals as theirs
    const double sigma = mc.lowest ? -1e-8 * gershgorin_bound(sys.K, sys.m)
                                   : std::pow(2.0 * std::numbers::pi * mc.target_hz, 2);
    line.update(0.0);
    w = distributed().window(rq, sigma);
    w.throw_if_failed();
    w.residual = mode_residuals(sys.K, sys.m, w.omega2, w.vectors);
    line.update(1.0);
  } else {
    w = solve_modes(sys.K, sys.m, rq);
  }
  w.throw_if_failed();
  out.window(w.frequency, w.residual, participation_ratio(sys.dofs, sys.m, w.vectors),
             layer_amplitude(sys.p, sys.dofs, sys.m, w.vectors), w.vectors);
  s.window = WindowSummary{w.solver,  long(w.frequency.size()), mc.target_hz,           mc.lowest,
                           w.seconds, w.max_residual(),         w.frequency.minCoeff(), w.frequency.maxCoeff()};
  for (int idx : mc.vtk_modes)
    if (idx < w.vectors.cols())
    {
      write_vtk(dir / ("mode-" + std::to_string(idx) + ".vtk"), sys.p, sys.dofs, w.vectors.col(idx), w.frequency[idx]);
      write_mode_vtu(dir, idx, sys.p, sys.dofs, w.vectors.col(idx), w.frequency[idx]);
    }
}

/// The band of the PR per bin ([modes] participation_f_*; f_max 0: the bins'
/// top), refused before any work when empty.
std::pair<double, double> participation_band(const Case& c, const FrequencyBins& bins) {
  const ModesConfig& mc = c.modes;
  const double hi = mc.participation_f_max_hz > 0 ? mc.participation_f_max_hz : bins.f_max;
  if (!(mc.participation_f_min_hz < hi))
    throw CaseError(c.path + ": [modes] participation_f_min_khz = " + std::to_string(mc.participation_f_min_hz / 1e3) +
                    ": must be below the top of the band, " + std::to_string(hi / 1e3) +
                    " kHz (participation_f_max_khz, or f_max_khz / 1.02 x the highest mode estimate)");
  return {mc.participation_f_min_hz, hi};
}

/// The participation ratio per bin by spectrum slicing (modes/slicing.hpp);
/// participation/* of modes.h5.
void participation_slices(const Case& c, const ModesSystem& sys, ModesFileWriter& out, ModesSummary& s,
                          bool progress) {
  const ModesConfig& mc = c.modes;
  SliceOptions o;
  std::tie(o.f_lo_hz, o.f_hi_hz) = participation_band(c, sys.bins);
  o.bins = mc.participation_bins;
  o.modes_per_slice = mc.participation_modes_per_slice;
  o.modes_per_bin = mc.participation_modes_per_bin;
  o.bin_stride = mc.participation_bin_stride;
  o.window.dof_block = dof_layers(sys.p, sys.dofs);
  char label[128];
  std::snprintf(label, sizeof label, "modes: participation ratio by spectrum slicing%s, %.1f-%.1f kHz",
                mc.solver == "slepc" ? " (SLEPc)" : "", o.f_lo_hz / 1e3, o.f_hi_hz / 1e3);
  Progress line(label, progress);
  o.progress = line.callback();
  // solver = "slepc": SLEPc's spectrum slicing on the distributed K (src/mpi), the same bins and statistics.
  const ParticipationBins r =
      mc.solver == "slepc" ? distributed().slices(o) : participation_by_slices(sys.dofs, sys.K, sys.m, o);
  out.participation(r);
  double mean = 0.0;
  for (double v : r.pr) mean += v;
  s.participation = ParticipationSummary{r.estimator, o.f_lo_hz, o.f_hi_hz, o.bins, r.modes_per_slice,
                                         r.band_modes, long(r.pr.size()), r.slices, r.inertia_counts, r.solves,
                                         r.pr.empty() ? 0.0 : mean / double(r.pr.size()), r.max_residual, r.seconds};
}

/// dos.csv: frequency, DOS.
void write_dos_csv(const fs::path& path, const ModesConfig& mc, const ModesSystem& sys, const Eigen::VectorXd& dos) {
  write_file_atomically(path, [&](std::ostream& csv) {
    csv << "# frequency_hz,dos_per_hz ("
        << (mc.spectrum == "full" ? "histogram of all modes" : "kernel polynomial method")
        << "; integrates to the number of DOFs, " << sys.dofs.size() << ")\n";
    csv.precision(10);
    for (int b = 0; b < sys.bins.nbins; ++b) csv << sys.bins.centre(b) << "," << dos[b] << "\n";
  });
}

/// The system's part of the summary.
ModesSummary system_summary(const ModesConfig& mc, const ModesSystem& sys, std::size_t rattlers, double f_bound) {
  ModesSummary s;
  s.system = ModesSystemSummary{sys.dofs.size(), sys.dofs.dofs_per_particle, rattlers, mc.prestress, f_bound};
  s.bins = to_summary(sys.bins);
  return s;
}

}  // namespace

ModesSummary run_modes_stage(const Case& c, const PreparedPacking& prep, const fs::path& dir, bool progress) {
  const ModesConfig& mc = c.modes;
  const Packing& p = prep.packing;
  DofMap dofs = make_dof_map(p, c.contact.tangential, prep.structure.rattler);
  SparseMatrix K = assemble_stiffness(p, c.contact, prep.contacts, dofs, mc.prestress);
  Eigen::VectorXd m = mass_diagonal(p, dofs);
  const double f_bound = frequency_bound_hz(K, m);
  FrequencyBins bins = make_bins(mc.f_max_hz > 0 ? mc.f_max_hz : 1.02 * f_bound, mc.bins);
  const ModesSystem sys{p, std::move(dofs), std::move(K), std::move(m), bins, spectral_wavenumbers(mc, p)};
  ModesSummary s = system_summary(mc, sys, prep.structure.rattlers, f_bound);
  if (mc.participation == "slices") participation_band(c, bins);  // refused before any work

  ModesFileWriter out((dir / "modes.h5").string(), version, c.text);
  out.dofs(sys.dofs);
  if (mc.write_matrices) {
    out.matrices(sys.K, sys.m, sys.dofs);
    write_matrix_files(dir, sys.K, sys.m, sys.dofs);
  }
  out.grid(std::vector<double>(sys.k.data(), sys.k.data() + sys.k.size()), bins.centres());
  if (mc.solver == "slepc") {
    if (!distributed().share)
      throw std::invalid_argument("[modes] solver = \"slepc\" runs through the grainwave program "
                                  "(mpirun -np N grainwave modes CASE -o DIR), not the library alone");
    distributed().share(p, c.contact, prep.contacts.pairs, prep.structure.rattler, c.contact.tangential, mc.prestress);
  }

  const Densities d = mc.spectrum == "full" ? full_spectrum(mc, sys, out, s, progress) : kpm_spectrum(mc, sys, s, progress);
  out.spectra(d.dos, d.sp.S, d.ss.S);
  if (d.typical) out.typical_dos(d.typical->typical, d.typical->mean, d.typical_particles, d.typical->floor);
  analyse_spectral_functions(c, d.sp, d.ss, bins, out, s);
  write_dos_csv(dir / "dos.csv", mc, sys, d.dos);
  if (mc.nev > 0) window_modes(mc, sys, dir, out, s, progress);
  if (mc.participation == "slices") participation_slices(c, sys, out, s, progress);
  out.commit();
  return s;
}

void set_distributed_modes_route(DistributedModesRoute route) { distributed() = std::move(route); }

}  // namespace grainwave
