// The modes stage of a run: dynamical matrix of the relaxed packing, modes,
// DOS, spectral function, band gaps; modes.h5, dos.csv, VTK files.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/run/stages.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/version.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace grainwave {

namespace {

std::vector<double> to_std(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

/// Row-major copy of a column-major Eigen matrix, shape (rows, cols).
std::vector<double> to_rows(const Eigen::MatrixXd& a) {
  std::vector<double> out(std::size_t(a.rows() * a.cols()));
  for (Eigen::Index r = 0; r < a.rows(); ++r)
    for (Eigen::Index c = 0; c < a.cols(); ++c) out[std::size_t(r * a.cols() + c)] = a(r, c);
  return out;
}

/// Gershgorin bound of the highest frequency of M^-1/2 K M^-1/2 [Hz].
double frequency_bound(const SparseMatrix& K, const Eigen::VectorXd& m) {
  Eigen::VectorXd row = Eigen::VectorXd::Zero(K.rows());
  for (int c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it)
      row[it.row()] += std::abs(it.value()) / std::sqrt(m[it.row()] * m[it.col()]);
  return std::sqrt(row.maxCoeff()) / (2 * std::numbers::pi);
}

json gaps_json(const std::vector<Interval>& gaps) {
  json j = json::array();
  for (auto& g : gaps) j.push_back({{"lo_khz", g.lo_khz}, {"hi_khz", g.hi_khz}});
  return j;
}

/// Intervals of bins where the mean wavenumber is NaN (no S above the cut-off).
std::vector<Interval> cutoff_gaps(const Eigen::VectorXd& mean_k, const FrequencyBins& bins) {
  std::vector<Interval> out;
  for (int b = 0; b < bins.nbins; ++b) {
    if (!std::isnan(mean_k[b])) continue;
    int e = b;
    while (e + 1 < bins.nbins && std::isnan(mean_k[e + 1])) ++e;
    out.push_back({b * bins.width() / 1e3, (e + 1) * bins.width() / 1e3});
    b = e;
  }
  return out;
}

/// Plane-wave dominance per bin: R(f) = max_n S(k_n, f) / sum_n S(k_n, f).
/// A crystal's modes each carry one wavenumber (R ~ 1); modes localised
/// along z spread over many (R ~ a few / nz).  Bins with R < threshold (and
/// spectral weight) do not transmit; the band edge is the start of the
/// first such run at least min_width wide.
std::vector<Interval> dominance_gaps(const SpectralFunction& s, const FrequencyBins& bins, double threshold,
                                     double min_width_hz, Eigen::VectorXd* dominance) {
  Eigen::VectorXd R = Eigen::VectorXd::Zero(bins.nbins);
  for (int b = 0; b < bins.nbins; ++b) {
    const double total = s.S.col(b).cwiseMax(0.0).sum();
    R[b] = total > 0 ? s.S.col(b).maxCoeff() / total : 0.0;
  }
  // Bins below the lowest mode carry no weight at all: they are not a gap of
  // the band (the band starts at the lowest mode).
  int first = 0;
  while (first < bins.nbins && s.S.col(first).cwiseMax(0.0).sum() <= 0) ++first;
  std::vector<Interval> out;
  for (int b = first; b < bins.nbins; ++b) {
    if (R[b] >= threshold) continue;
    int e = b;
    while (e + 1 < bins.nbins && R[e + 1] < threshold) ++e;
    if ((e + 1 - b) * bins.width() >= min_width_hz) out.push_back({b * bins.width() / 1e3, (e + 1) * bins.width() / 1e3});
    b = e;
  }
  if (dominance) *dominance = R;
  return out;
}

/// Mean wavenumbers, wave speed and gaps (cut-off and plane-wave dominance)
/// of the P and S spectral functions; writes spectral/mean_k_* and
/// spectral/dominance_* to `out`; returns {"P": {...}, "S": {...}}.
json analyse_spectral_functions(const Case& c, const SpectralFunction& sp, const SpectralFunction& ss,
                                const FrequencyBins& bins, H5File& out) {
  const ModesConfig& mc = c.modes;
  json j;
  for (int pol = 0; pol < 2; ++pol) {
    const SpectralFunction& s = pol == 0 ? sp : ss;
    const Eigen::VectorXd mk = mean_wavenumber(s, c.analysis.cutoff_factor, c.analysis.cutoff_f_max);
    const auto fit = wave_speed(s, mk, c.analysis.speed_f_min, c.analysis.speed_f_max);
    const auto gaps = cutoff_gaps(mk, bins);
    out.write(pol == 0 ? "spectral/mean_k_P" : "spectral/mean_k_S", to_std(mk), {std::size_t(mk.size())}, "rad/m");
    Eigen::VectorXd dominance;
    const auto tgaps = dominance_gaps(s, bins, mc.gap_threshold, 1e3, &dominance);
    const std::string name = pol == 0 ? "spectral/dominance_P" : "spectral/dominance_S";
    out.write(name, to_std(dominance), {std::size_t(dominance.size())}, "1");
    out.set_attribute("threshold", mc.gap_threshold, name);
    const double edge = tgaps.empty() ? bins.f_max / 1e3 : tgaps.front().lo_khz;
    j[pol == 0 ? "P" : "S"] = {{"wave_speed_m_s", fit.speed}, {"wave_speed_points", fit.points},
                               {"band_edge_khz", edge}, {"transmission_gaps", gaps_json(tgaps)},
                               {"dominance_threshold", mc.gap_threshold}, {"cutoff_gaps", gaps_json(gaps)}};
  }
  return j;
}

void write_vtk(const fs::path& path, const Packing& p, const DofMap& dofs, const Eigen::VectorXd& phi, double f_hz) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out.precision(10);
    out << "# vtk DataFile Version 3.0\ngrainwave mode f = " << f_hz << " Hz (M-normalised shape)\nASCII\n"
        << "DATASET POLYDATA\nPOINTS " << p.size() << " double\n";
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Vec3 r = p.position(i);
      out << r.x() << " " << r.y() << " " << r.z() << "\n";
    }
    out << "POINT_DATA " << p.size() << "\nSCALARS radius double 1\nLOOKUP_TABLE default\n";
    for (double a : p.radius) out << a << "\n";
    out << "SCALARS layer int 1\nLOOKUP_TABLE default\n";
    for (int l : p.layer) out << l << "\n";
    for (int part = 0; part < (dofs.dofs_per_particle == 6 ? 2 : 1); ++part) {
      out << "VECTORS " << (part == 0 ? "displacement" : "rotation") << " double\n";
      for (std::size_t i = 0; i < p.size(); ++i) {
        const int d = dofs.first_dof[i];
        if (d < 0) {
          out << "0 0 0\n";
        } else {
          const int o = d + 3 * part;
          out << phi[o] << " " << phi[o + 1] << " " << phi[o + 2] << "\n";
        }
      }
    }
  }
  fs::rename(tmp, path);
}

}  // namespace

json run_modes_stage(const Case& c, const PreparedPacking& prep, const fs::path& dir, bool progress) {
  const ModesConfig& mc = c.modes;
  const Packing& p = prep.packing;
  const bool rotations = c.contact.tangential;
  const DofMap dofs = make_dof_map(p, rotations, prep.structure.rattler);
  const SparseMatrix K = assemble_stiffness(p, c.contact, prep.contacts, dofs, mc.prestress);
  const Eigen::VectorXd m = mass_diagonal(p, dofs);
  const double f_bound = frequency_bound(K, m);
  FrequencyBins bins = make_bins(mc.f_max_hz > 0 ? mc.f_max_hz : 1.02 * f_bound, mc.bins);
  const Eigen::VectorXd k = wavenumbers(p);
  json j;
  j["dofs"] = dofs.size();
  j["dofs_per_particle"] = dofs.dofs_per_particle;
  j["rattlers_excluded"] = prep.structure.rattlers;
  j["prestress"] = mc.prestress;
  j["frequency_bound_hz"] = f_bound;
  j["bins"] = {{"f_max_hz", bins.f_max}, {"count", bins.nbins}, {"width_hz", bins.width()}};

  H5File out = H5File::create((dir / "modes.h5").string());
  out.set_attribute("grainwave_version", version);
  out.set_attribute("case", c.text);
  std::vector<std::int64_t> particle(dofs.particle.begin(), dofs.particle.end());
  std::vector<std::int64_t> component(dofs.component.begin(), dofs.component.end());
  out.write("dofs/particle", particle, {particle.size()});
  out.write("dofs/component", component, {component.size()});
  out.set_attribute("components", "0..2 = u_x, u_y, u_z [m]; 3..5 = th_x, th_y, th_z [rad]", "/dofs");
  out.write("spectral/k", to_std(k), {std::size_t(k.size())}, "rad/m");
  std::vector<double> centres(bins.nbins);
  for (int b = 0; b < bins.nbins; ++b) centres[b] = bins.centre(b);
  out.write("spectral/frequency", centres, {centres.size()}, "Hz");

  Eigen::VectorXd dos;
  SpectralFunction sp, ss;
  if (mc.spectrum == "full") {
    ModeRequest rq;
    rq.solver = mc.solver == "auto" ? (dofs.size() <= 4000 ? ModeSolver::dense : ModeSolver::banded)
                                    : mode_solver_from_string(mc.solver);
    rq.vectors = true;
    Progress line("modes: full spectrum of " + std::to_string(dofs.size()) + " DOFs (" +
                      std::string(to_string(rq.solver)) + ")",
                  progress);
    line.update(0.0);
    rq.progress = line.callback();
    const Modes md = solve_modes(K, m, rq);
    md.throw_if_failed();
    const Eigen::MatrixXd wP = plane_wave_weights(p, dofs, m, md.vectors, Polarisation::P);
    const Eigen::MatrixXd wS = plane_wave_weights(p, dofs, m, md.vectors, Polarisation::S);
    sp = spectral_function(k, wP, md.frequency, bins);
    ss = spectral_function(k, wS, md.frequency, bins);
    dos = dos_histogram(md.frequency, bins);
    const Eigen::VectorXd pr = participation_ratio(dofs, m, md.vectors);
    out.write("full/frequency", to_std(md.frequency), {std::size_t(md.frequency.size())}, "Hz");
    out.write("full/participation_ratio", to_std(pr), {std::size_t(pr.size())}, "1");
    out.write("full/residual", to_std(md.residual), {std::size_t(md.residual.size())}, "1");
    const auto tg = transmission_gaps(wP, md.frequency, bins, mc.gap_threshold);
    j["full"] = {{"solver", md.solver}, {"modes", md.frequency.size()}, {"seconds", md.seconds},
                 {"max_residual", md.max_residual()}, {"lowest_hz", md.frequency.minCoeff()},
                 {"highest_hz", md.frequency.maxCoeff()},
                 {"p_transmission_gaps", gaps_json(tg)},
                 {"p_band_edge_khz", transmission_band_edge(tg, bins)},
                 {"dos_gaps", gaps_json(dos_gaps(md.frequency, bins))}};
  } else {
    KpmOptions ko;
    ko.moments = mc.kpm_moments;
    ko.random_vectors = mc.kpm_vectors;
    if (progress) std::fprintf(stderr, "modes: kernel polynomial method, %d moments on %zu DOFs\n", ko.moments, dofs.size());
    ko.polarisation = Polarisation::P;
    Progress line_p("modes: KPM, DOS and P spectral function", progress);
    ko.progress = line_p.callback();
    const KpmResult rp = kpm_moments(p, dofs, K, m, ko);
    ko.dos = false;
    ko.polarisation = Polarisation::S;
    Progress line_s("modes: KPM, S spectral function", progress);
    ko.progress = line_s.callback();
    const KpmResult rs = kpm_moments(p, dofs, K, m, ko);
    dos = kpm_dos(rp, bins);
    sp = kpm_spectral_function(rp, k, bins);
    ss = kpm_spectral_function(rs, k, bins);
    j["kpm"] = {{"moments", ko.moments}, {"random_vectors", ko.random_vectors}, {"seconds", rp.seconds + rs.seconds}};
  }
  out.write("dos", to_std(dos), {std::size_t(dos.size())}, "1/Hz");
  out.write("spectral/S_P", to_rows(sp.S), {std::size_t(sp.S.rows()), std::size_t(sp.S.cols())}, "1/Hz");
  out.write("spectral/S_S", to_rows(ss.S), {std::size_t(ss.S.rows()), std::size_t(ss.S.cols())}, "1/Hz");
  j.update(analyse_spectral_functions(c, sp, ss, bins, out));

  // dos.csv: frequency, DOS.
  {
    const fs::path tmp = dir / "dos.csv.tmp";
    std::ofstream csv(tmp);
    csv << "# frequency_hz,dos_per_hz (" << (mc.spectrum == "full" ? "histogram of all modes" : "kernel polynomial method")
        << "; integrates to the number of DOFs, " << dofs.size() << ")\n";
    csv.precision(10);
    for (int b = 0; b < bins.nbins; ++b) csv << bins.centre(b) << "," << dos[b] << "\n";
    csv.close();
    fs::rename(tmp, dir / "dos.csv");
  }

  if (mc.nev > 0) {
    ModeRequest rq;
    rq.solver = mc.solver == "auto" || mc.spectrum == "full" ? ModeSolver::block : mode_solver_from_string(mc.solver);
    rq.nev = std::min<int>(mc.nev, int(dofs.size()) - 2);
    rq.target_hz = mc.target_hz;
    rq.lowest = mc.lowest;
    rq.dof_block = dof_layers(p, dofs);
    char label[96];
    if (mc.lowest) std::snprintf(label, sizeof label, "modes: window of the %d lowest modes", rq.nev);
    else std::snprintf(label, sizeof label, "modes: window of %d modes near %.1f kHz", rq.nev, mc.target_hz / 1e3);
    Progress line(label, progress);
    rq.progress = line.callback();
    const Modes w = solve_modes(K, m, rq);
    w.throw_if_failed();
    const Eigen::VectorXd pr = participation_ratio(dofs, m, w.vectors);
    const Eigen::MatrixXd la = layer_amplitude(p, dofs, m, w.vectors);
    out.write("window/frequency", to_std(w.frequency), {std::size_t(w.frequency.size())}, "Hz");
    out.write("window/residual", to_std(w.residual), {std::size_t(w.residual.size())}, "1");
    out.write("window/participation_ratio", to_std(pr), {std::size_t(pr.size())}, "1");
    out.write("window/layer_amplitude", to_rows(la), {std::size_t(la.rows()), std::size_t(la.cols())}, "1");
    out.write("window/vectors", to_rows(w.vectors), {std::size_t(w.vectors.rows()), std::size_t(w.vectors.cols())},
              "kg^-1/2");
    j["window"] = {{"solver", w.solver}, {"modes", w.frequency.size()}, {"target_hz", mc.target_hz},
                   {"lowest", mc.lowest}, {"seconds", w.seconds}, {"max_residual", w.max_residual()},
                   {"lowest_hz", w.frequency.minCoeff()}, {"highest_hz", w.frequency.maxCoeff()}};
    for (int idx : mc.vtk_modes)
      if (idx < w.vectors.cols())
        write_vtk(dir / ("mode-" + std::to_string(idx) + ".vtk"), p, dofs, w.vectors.col(idx), w.frequency[idx]);
  }
  out.commit();
  return j;
}

json average_modes(const Case& c, const std::vector<fs::path>& files, const fs::path& dir) {
  if (files.empty()) throw std::invalid_argument("average_modes: no modes.h5 files");
  // The first realisation's grid; the others' densities are interpolated
  // linearly onto it (their f_max differ by the disorder; zero beyond it).
  H5File first = H5File::open(files.front().string());
  const std::vector<double> f = first.read_doubles("spectral/frequency");
  const std::vector<double> kv = first.read_doubles("spectral/k");
  if (f.size() < 2) throw std::runtime_error(files.front().string() + ": spectral/frequency has fewer than 2 bins");
  FrequencyBins bins = make_bins(f.size() * (f[1] - f[0]), int(f.size()));
  const std::size_t nb = f.size(), nk = kv.size();
  std::vector<double> dos(nb, 0.0), SP(nk * nb, 0.0), SS(nk * nb, 0.0);
  auto resample = [&](const std::vector<double>& fr, const std::vector<double>& v, std::size_t rows,
                      std::vector<double>& acc) {
    const std::size_t n = fr.size();
    const double w = fr[1] - fr[0];
    for (std::size_t b = 0; b < nb; ++b) {
      const double x = (f[b] - fr[0]) / w;  // fractional source bin
      if (x < -0.5 || x > double(n) - 0.5) continue;
      const std::size_t i0 = x <= 0 ? 0 : std::min<std::size_t>(std::size_t(x), n - 1);
      const std::size_t i1 = std::min(i0 + 1, n - 1);
      const double t = std::clamp(x - double(i0), 0.0, 1.0);
      for (std::size_t r = 0; r < rows; ++r) acc[r * nb + b] += (1 - t) * v[r * n + i0] + t * v[r * n + i1];
    }
  };
  for (const auto& path : files) {
    H5File in = H5File::open(path.string());
    const auto fr = in.read_doubles("spectral/frequency");
    if (in.read_doubles("spectral/k").size() != nk)
      throw std::runtime_error(path.string() + ": spectral/k differs from " + files.front().string() +
                               " (realisations of an ensemble share the lattice)");
    resample(fr, in.read_doubles("dos"), 1, dos);
    resample(fr, in.read_doubles("spectral/S_P"), nk, SP);
    resample(fr, in.read_doubles("spectral/S_S"), nk, SS);
  }
  const double inv = 1.0 / double(files.size());
  for (auto* v : {&dos, &SP, &SS})
    for (double& x : *v) x *= inv;
  SpectralFunction sp, ss;
  sp.k = ss.k = Eigen::Map<const Eigen::VectorXd>(kv.data(), Eigen::Index(nk));
  sp.bins = ss.bins = bins;
  sp.S = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(SP.data(), nk, nb);
  ss.S = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(SS.data(), nk, nb);

  H5File out = H5File::create((dir / "modes.h5").string());
  out.set_attribute("grainwave_version", version);
  out.set_attribute("case", c.text);
  out.set_attribute("ensemble", "average of the DOS and spectral functions of " + std::to_string(files.size()) +
                                    " realisations, on the first one's frequency grid");
  out.write("spectral/k", kv, {nk}, "rad/m");
  out.write("spectral/frequency", f, {nb}, "Hz");
  out.write("dos", dos, {nb}, "1/Hz");
  out.write("spectral/S_P", SP, {nk, nb}, "1/Hz");
  out.write("spectral/S_S", SS, {nk, nb}, "1/Hz");
  json j = analyse_spectral_functions(c, sp, ss, bins, out);
  out.commit();
  j["realisations"] = files.size();
  j["bins"] = {{"f_max_hz", bins.f_max}, {"count", bins.nbins}, {"width_hz", bins.width()}};
  return j;
}

}  // namespace grainwave

#include "grainwave/crosscheck/modal.hpp"

namespace grainwave {

json run_crosscheck_stage(const Case& c, const PreparedPacking& prep, const json& pulse, const json& modes,
                          const fs::path& dir, bool modal, bool progress) {
  json j;
  const json& an = pulse["analysis"];
  const std::string pol = c.pulse.source.polarisation == Polarisation::P ? "P" : "S";
  const json& mp = modes[pol];
  auto row = [](const std::string& what, double measured, double predicted, const std::string& unit) {
    return json{{"quantity", what},
                {"pulse", measured},
                {"modes", predicted},
                {"unit", unit},
                {"relative_difference", predicted != 0 ? (measured - predicted) / predicted : 0.0}};
  };
  j["table"] = json::array();
  // A slope through fewer than 3 mean-wavenumber points is no measurement (as in the report).
  auto speed = [](const json& fit) {
    return fit.value("wave_speed_points", 0) >= 3 ? fit["wave_speed_m_s"].get<double>()
                                                  : std::numeric_limits<double>::quiet_NaN();
  };
  j["table"].push_back(row("wave speed, slope of the mean wavenumber over " +
                               std::to_string(int(c.analysis.speed_f_min / 1e3)) + "-" +
                               std::to_string(int(c.analysis.speed_f_max / 1e3)) + " kHz",
                           speed(an), speed(mp), "m/s"));
  double pulse_edge = c.analysis.cutoff_f_max / 1e3;
  for (auto& g : an["gaps"])
    if (g["lo_khz"].get<double>() > 1.0) { pulse_edge = g["lo_khz"].get<double>(); break; }
  j["table"].push_back(row("upper edge of the low-frequency transmission band", pulse_edge,
                           mp["band_edge_khz"].get<double>(), "kHz"));
  j["pulse_gaps"] = an["gaps"];
  j["modes_transmission_gaps"] = mp["transmission_gaps"];

  if (modal) {
    if (c.contact.tangential) throw std::runtime_error("crosscheck: the modal superposition needs frictionless contacts");
    const Packing& p = prep.packing;
    const DofMap dofs = make_dof_map(p, false, prep.structure.rattler);
    const SparseMatrix K = assemble_stiffness(p, c.contact, prep.contacts, dofs, true);
    ModeRequest rq;
    rq.solver = ModeSolver::dense;
    rq.vectors = true;
    Progress line("crosscheck: all " + std::to_string(dofs.size()) + " modes with vectors (dense)", progress);
    line.update(0.0);
    rq.progress = line.callback();
    const Modes md = solve_modes(K, mass_diagonal(p, dofs), rq);
    md.throw_if_failed();
    const ModalResponse m = modal_pulse_response(p, c.contact, prep.contacts, dofs, md, c.pulse.source,
                                                 c.pulse.duration, c.pulse.record_interval);
    const PulseResult r = read_pulse_h5((dir / "pulse.h5").string());
    if (r.n_samples != m.n_samples) throw std::runtime_error("crosscheck: pulse.h5 and the modal response have different samples");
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
    f.set_attribute("quantity", zz ? "sigma_zz" : "sigma_xz");
    f.set_attribute("grainwave_version", version);
    f.set_attribute("case", c.text);
    f.commit();
    const int layer = std::min(c.analysis.layer, m.n_layers - 2);
    j["modal"] = {{"modes", md.frequency.size()},
                  {"diagonalisation_s", md.seconds},
                  {"quantity", zz ? "sigma_zz" : "sigma_xz"},
                  {"layer", layer},
                  {"relative_l2_difference_layer", diff[layer]},
                  {"relative_l2_difference_max", *std::max_element(diff.begin() + 1, diff.end() - 1)},
                  {"clapping_contacts", pulse["clapping_contacts"]}};
  }
  return j;
}

}  // namespace grainwave
