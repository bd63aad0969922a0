// The modes stage of a run: dynamical matrix of the relaxed packing, DOS and
// spectral function (full spectrum or kernel polynomial method), band gaps,
// a window of modes; modes.h5 (io/modes_file.hpp), dos.csv, mode-N.vtk.
#include "grainwave/run/modes_stage.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <optional>
#include <ostream>

#include "grainwave/fit/gaps.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/io/atomic_file.hpp"
#include "grainwave/io/matrix_file.hpp"
#include "grainwave/io/vtk.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/run/crystal_theory.hpp"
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
    const RidgeAnalysis ra = ridge_analysis(s, c.analysis.cutoff_factor);
    const auto cf = crystal_closed_form(c, pol);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.ridge(pol, ra, cf ? cf->f0 : nan, cf ? cf->speed : nan);
    j.sine_fit = to_summary(ra.sine);
    j.velocity = to_summary(ra.velocity, c.analysis.speed_f_min, c.analysis.speed_f_max);
  }
}

namespace {

/// The system the modes stage works on: K, M and the grids.
struct ModesSystem {
  const Packing& p;
  DofMap dofs;
  SparseMatrix K;
  Eigen::VectorXd m;
  FrequencyBins bins;
  Eigen::VectorXd k;  ///< wavenumbers of the plane waves
};

/// The DOS and the P and S spectral functions on the bins.
struct Densities {
  Eigen::VectorXd dos;
  SpectralFunction sp, ss;
  std::optional<TypicalDos> typical;  ///< KPM with [modes] typical_dos_sites > 0
  std::vector<std::uint32_t> typical_particles;
};

/// All modes with vectors (dense or banded): the DOS as a histogram, S(k, f)
/// from the plane-wave weights; full/* of modes.h5.
Densities full_spectrum(const ModesConfig& mc, const ModesSystem& sys, ModesFileWriter& out, ModesSummary& s,
                        bool progress) {
  ModeRequest rq;
  rq.solver = mc.solver == "auto" ? (sys.dofs.size() <= 4000 ? ModeSolver::dense : ModeSolver::banded)
                                  : mode_solver_from_string(mc.solver);
  rq.vectors = true;
  Progress line("modes: full spectrum of " + std::to_string(sys.dofs.size()) + " DOFs (" +
                    std::string(to_string(rq.solver)) + ")",
                progress);
  line.update(0.0);
  rq.progress = line.callback();
  const Modes md = solve_modes(sys.K, sys.m, rq);
  md.throw_if_failed();
  const Eigen::MatrixXd wP = plane_wave_weights(sys.p, sys.dofs, sys.m, md.vectors, Polarisation::P);
  const Eigen::MatrixXd wS = plane_wave_weights(sys.p, sys.dofs, sys.m, md.vectors, Polarisation::S);
  Densities d;
  d.sp = spectral_function(sys.k, wP, md.frequency, sys.bins);
  d.ss = spectral_function(sys.k, wS, md.frequency, sys.bins);
  d.dos = dos_histogram(md.frequency, sys.bins);
  out.full(md.frequency, participation_ratio(sys.dofs, sys.m, md.vectors), md.residual);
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
  ko.ldos_particles = typical_dos_particles(sys.dofs, mc.typical_dos_sites);
  if (progress)
    std::fprintf(stderr, "modes: kernel polynomial method, %d moments on %zu DOFs\n", ko.moments, sys.dofs.size());
  Progress line("modes: KPM, DOS and P, S spectral functions", progress);
  ko.progress = line.callback();
  const KpmSpectrumResult r = kpm_spectrum_moments(sys.p, sys.dofs, sys.K, sys.m, ko);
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
  rq.solver = mc.solver == "auto" || mc.spectrum == "full" ? ModeSolver::block : mode_solver_from_string(mc.solver);
  rq.nev = std::min<int>(mc.nev, int(sys.dofs.size()) - 2);
  rq.target_hz = mc.target_hz;
  rq.lowest = mc.lowest;
  rq.dof_block = dof_layers(sys.p, sys.dofs);
  char label[96];
  if (mc.lowest) std::snprintf(label, sizeof label, "modes: window of the %d lowest modes", rq.nev);
  else std::snprintf(label, sizeof label, "modes: window of %d modes near %.1f kHz", rq.nev, mc.target_hz / 1e3);
  Progress line(label, progress);
  rq.progress = line.callback();
  const Modes w = solve_modes(sys.K, sys.m, rq);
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
  const ModesSystem sys{p, std::move(dofs), std::move(K), std::move(m), bins, wavenumbers(p)};
  ModesSummary s = system_summary(mc, sys, prep.structure.rattlers, f_bound);

  ModesFileWriter out((dir / "modes.h5").string(), version, c.text);
  out.dofs(sys.dofs);
  if (mc.write_matrices) {
    out.matrices(sys.K, sys.m, sys.dofs);
    write_matrix_files(dir, sys.K, sys.m, sys.dofs);
  }
  out.grid(std::vector<double>(sys.k.data(), sys.k.data() + sys.k.size()), bins.centres());

  const Densities d = mc.spectrum == "full" ? full_spectrum(mc, sys, out, s, progress) : kpm_spectrum(mc, sys, s, progress);
  out.spectra(d.dos, d.sp.S, d.ss.S);
  if (d.typical) out.typical_dos(d.typical->typical, d.typical->mean, d.typical_particles, d.typical->floor);
  analyse_spectral_functions(c, d.sp, d.ss, bins, out, s);
  write_dos_csv(dir / "dos.csv", mc, sys, d.dos);
  if (mc.nev > 0) window_modes(mc, sys, dir, out, s, progress);
  out.commit();
  return s;
}

}  // namespace grainwave
