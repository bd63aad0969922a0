// The cross-check stage: the pulse's measurements beside the modes'
// predictions, and optionally the integrator's layer signals against the
// modal superposition (crosscheck/modal.hpp); crosscheck.h5.
#include <algorithm>
#include <stdexcept>

#include "grainwave/fit/gaps.hpp"
#include "grainwave/contact/stiffness.hpp"
#include "grainwave/crosscheck/compare.hpp"
#include "grainwave/crosscheck/modal.hpp"
#include "grainwave/util/errors.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/io/pulse_file.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/run/limits.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;

namespace grainwave {

namespace {

CrosscheckRow row(const std::string& what, double measured, double predicted, const std::string& unit) {
  return {what, measured, predicted, unit, predicted != 0 ? (measured - predicted) / predicted : 0.0};
}

/// All modes of the frictionless packing (dense), their superposition for
/// the case's pulse, and its relative L2 difference to DIR/pulse.h5 per layer.
ModalSummary modal_comparison(const Case& c, const PreparedPacking& prep, const PulseSummary& pulse,
                              const fs::path& dir, bool progress) {
  if (c.contact.tangential) throw std::runtime_error("crosscheck: the modal superposition needs frictionless contacts");
  const Packing& p = prep.packing;
  const DofMap dofs = make_dof_map(p, false, prep.structure.rattler);
  const SparseMatrix K = assemble_stiffness(p, c.contact, prep.contacts, dofs, true);
  // The dense solver, its tridiagonal method by the rule of solver = "auto"
  // (divide and conquer when its workspace fits, else MRRR).
  const FullSpectrumPlan plan = plan_full_spectrum(dofs.size(), dofs.size(), true, 0.9 * double(available_memory_bytes()));
  ModeRequest rq;
  rq.solver = ModeSolver::dense;
  rq.dense_method = plan.method;
  rq.vectors = true;
  SpectrumProgress lines("crosscheck: all " + std::to_string(dofs.size()) + " modes with vectors (dense, " +
                             std::string(to_string(plan.method)) + ")",
                         plan.cpu_seconds, progress);
  rq.stage_progress = lines.callback();
  const Modes md = solve_modes(K, mass_diagonal(p, dofs), rq);
  md.throw_if_failed();
  Progress superposition("crosscheck: modal superposition of " + std::to_string(dofs.size()) + " modes", progress);
  superposition.update(0.0);
  const ModalResponse m = modal_pulse_response(p, c.contact, prep.contacts, dofs, md, c.pulse.source,
                                               c.pulse.duration, c.pulse.record_interval);
  superposition.update(1.0);
  const PulseResult r = read_pulse_h5((dir / "pulse.h5").string());
  if (r.n_samples != m.n_samples || r.n_layers != m.n_layers)
    throw InputError("crosscheck: " + (dir / "pulse.h5").string() + " has " + std::to_string(r.n_samples) + " samples x " +
                     std::to_string(r.n_layers) + " layers, the modal response of the case " + std::to_string(m.n_samples) +
                     " x " + std::to_string(m.n_layers) + ": the file is not this case's pulse");
  const bool zz = c.analysis.quantity != Quantity::sigma_xz;
  std::vector<double> diff(std::size_t(m.n_layers), 0.0);
  for (int l = 1; l + 1 < m.n_layers; ++l)
    diff[l] = relative_l2_difference(zz ? r.sigma_zz : r.sigma_xz, zz ? m.sigma_zz : m.sigma_xz, m.n_samples,
                                     m.n_layers, l, zz ? r.sigma_zz_static[l] : r.sigma_xz_static[l]);
  H5File f = H5File::create((dir / "crosscheck.h5").string());
  f.write("modal/sigma_zz", m.sigma_zz, {m.n_samples, std::size_t(m.n_layers)}, "Pa");
  f.write("modal/sigma_xz", m.sigma_xz, {m.n_samples, std::size_t(m.n_layers)}, "Pa");
  f.write("modal/u_z", m.u_z, {m.n_samples, std::size_t(m.n_layers)}, "m");
  f.write("modal/u_x", m.u_x, {m.n_samples, std::size_t(m.n_layers)}, "m");
  f.write("relative_l2_difference", diff, {diff.size()}, "1");
  // The frequencies of the modes the superposition used (the dense stage's), ascending.
  f.write("modal/frequency", std::span<const double>(md.frequency.data(), std::size_t(md.frequency.size())),
          {std::size_t(md.frequency.size())}, "Hz");
  f.set_attribute("quantity", zz ? "sigma_zz" : "sigma_xz");
  f.set_attribute("grainwave_version", version);
  f.set_attribute("case", c.text);
  f.commit();
  const int layer = std::min(c.analysis.layer, m.n_layers - 2);
  return {long(md.frequency.size()),
          md.seconds,
          zz ? "sigma_zz" : "sigma_xz",
          layer,
          diff[layer],
          *std::max_element(diff.begin() + 1, diff.end() - 1),
          pulse.run ? pulse.run->clapping_contacts : 0};
}

}  // namespace

CrosscheckSummary run_crosscheck_stage(const Case& c, const PreparedPacking& prep, const PulseSummary& pulse,
                                       const ModesSummary& modes, const fs::path& dir, bool modal, bool progress) {
  CrosscheckSummary j;
  const PulseAnalysisSummary& an = pulse.analysis;
  const PolarisationSummary& mp = modes.of(c.pulse.source.polarisation);
  j.table.push_back(row("wave speed, slope of the mean wavenumber over " +
                            std::to_string(int(c.analysis.speed_f_min / 1e3)) + "-" +
                            std::to_string(int(c.analysis.speed_f_max / 1e3)) + " kHz",
                        fit::measured_speed(an.wave_speed_m_s, an.wave_speed_points),
                        fit::measured_speed(mp.wave_speed_m_s, mp.wave_speed_points), "m/s"));
  j.table.push_back(row("upper edge of the low-frequency transmission band",
                        fit::khz(fit::pulse_band_edge(an.gaps, c.analysis.cutoff_f_max)), mp.band_edge_khz, "kHz"));
  j.pulse_gaps = an.gaps;
  j.modes_transmission_gaps = mp.transmission_gaps;
  if (modal) j.modal = modal_comparison(c, prep, pulse, dir, progress);
  return j;
}

}  // namespace grainwave
