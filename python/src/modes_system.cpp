// The modes stage's computations without its files (run/modes_stage.cpp
// run_modes_stage, full_spectrum, kpm_spectrum, window_modes): the same
// library calls with the same arguments in the same order.
#include "modes_system.hpp"

#include <algorithm>

#include "grainwave/modes/kpm.hpp"
#include "grainwave/util/timer.hpp"

namespace grainwave::python {

ModesSystem make_modes_system(const Case& c, const PreparedPacking& prep) {
  ModesSystem s;
  s.config = c.modes;
  s.analysis = c.analysis;
  s.packing = prep.packing;
  s.dofs = make_dof_map(s.packing, c.contact.tangential, prep.structure.rattler);
  s.K = assemble_stiffness(s.packing, c.contact, prep.contacts, s.dofs, c.modes.prestress);
  s.m = mass_diagonal(s.packing, s.dofs);
  s.f_bound_hz = frequency_bound_hz(s.K, s.m);
  s.bins = make_bins(c.modes.f_max_hz > 0 ? c.modes.f_max_hz : 1.02 * s.f_bound_hz, c.modes.bins);
  s.k = wavenumbers(s.packing);
  s.rattlers = prep.structure.rattlers;
  return s;
}

namespace {

void full_spectrum(const ModesSystem& sys, Spectra& out, SpectralFunction& sp, SpectralFunction& ss) {
  const ModesConfig& mc = sys.config;
  ModeRequest rq;
  rq.solver = mc.solver == "auto" ? (sys.dofs.size() <= 4000 ? ModeSolver::dense : ModeSolver::banded)
                                  : mode_solver_from_string(mc.solver);
  rq.vectors = true;
  const Modes md = solve_modes(sys.K, sys.m, rq);
  md.throw_if_failed();
  const Eigen::MatrixXd wP = plane_wave_weights(sys.packing, sys.dofs, sys.m, md.vectors, Polarisation::P);
  const Eigen::MatrixXd wS = plane_wave_weights(sys.packing, sys.dofs, sys.m, md.vectors, Polarisation::S);
  sp = spectral_function(sys.k, wP, md.frequency, sys.bins);
  ss = spectral_function(sys.k, wS, md.frequency, sys.bins);
  out.dos = dos_histogram(md.frequency, sys.bins);
  out.full_frequency = md.frequency;
  out.full_participation = participation_ratio(sys.dofs, sys.m, md.vectors);
  out.full_residual = md.residual;
}

void kpm_spectrum(const ModesSystem& sys, Spectra& out, SpectralFunction& sp, SpectralFunction& ss) {
  // The DOS's random vectors and the P and S plane waves in one block
  // recursion, as the stage runs it (without the typical DOS's unit vectors:
  // each vector's moments do not depend on the others, modes/kpm.hpp).
  KpmSpectrumOptions ko;
  ko.moments = sys.config.kpm_moments;
  ko.random_vectors = sys.config.kpm_vectors;
  const KpmSpectrumResult r = kpm_spectrum_moments(sys.packing, sys.dofs, sys.K, sys.m, ko);
  const KpmResult rp = r.polarisation(Polarisation::P), rs = r.polarisation(Polarisation::S);
  out.dos = kpm_dos(rp, sys.bins);
  sp = kpm_spectral_function(rp, sys.k, sys.bins);
  ss = kpm_spectral_function(rs, sys.k, sys.bins);
}

}  // namespace

Spectra compute_spectra(const ModesSystem& sys) {
  const Stopwatch clock;
  Spectra out;
  out.method = sys.config.spectrum;
  SpectralFunction sp, ss;
  if (sys.config.spectrum == "full") full_spectrum(sys, out, sp, ss);
  else kpm_spectrum(sys, out, sp, ss);
  const std::vector<double> centres = sys.bins.centres();
  out.frequency = Eigen::Map<const Eigen::VectorXd>(centres.data(), Eigen::Index(centres.size()));
  out.k = sys.k;
  const AnalysisConfig& a = sys.analysis;
  out.mean_k_P = mean_wavenumber(sp, a.cutoff_factor, a.cutoff_f_max);
  out.mean_k_S = mean_wavenumber(ss, a.cutoff_factor, a.cutoff_f_max);
  out.speed_P = wave_speed(sp, out.mean_k_P, a.speed_f_min, a.speed_f_max);
  out.speed_S = wave_speed(ss, out.mean_k_S, a.speed_f_min, a.speed_f_max);
  out.S_P = std::move(sp.S);
  out.S_S = std::move(ss.S);
  out.seconds = clock.seconds();
  return out;
}

ModeWindow compute_window(const ModesSystem& sys, int nev, double target_hz, bool lowest, const std::string& solver) {
  ModeRequest rq;
  // Empty: the stage's rule (block unless the case names a window solver and
  // asks for KPM spectra); else "auto" (block) or a solver's name.
  if (solver.empty())
    rq.solver = sys.config.solver == "auto" || sys.config.spectrum == "full" ? ModeSolver::block
                                                                             : mode_solver_from_string(sys.config.solver);
  else rq.solver = solver == "auto" ? ModeSolver::block : mode_solver_from_string(solver);
  rq.nev = std::min<int>(nev, int(sys.dofs.size()) - 2);
  rq.target_hz = target_hz;
  rq.lowest = lowest;
  rq.dof_block = dof_layers(sys.packing, sys.dofs);
  ModeWindow w;
  w.modes = solve_modes(sys.K, sys.m, rq);
  w.modes.throw_if_failed();
  w.participation_ratio = participation_ratio(sys.dofs, sys.m, w.modes.vectors);
  w.layer_amplitude = layer_amplitude(sys.packing, sys.dofs, sys.m, w.modes.vectors);
  return w;
}

}  // namespace grainwave::python
