#include "grainwave/io/modes_file.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

#include "grainwave/io/matrix_file.hpp"
#include "grainwave/util/errors.hpp"

namespace grainwave {

namespace {

// The dataset names of modes.h5.
constexpr const char* kK = "spectral/k";
constexpr const char* kFrequency = "spectral/frequency";
constexpr const char* kDos = "dos";
std::string spectral_name(Polarisation p) { return std::string("spectral/S_") + name(p); }
std::string mean_k_name(Polarisation p) { return std::string("spectral/mean_k_") + name(p); }
std::string dominance_name(Polarisation p) { return std::string("spectral/dominance_") + name(p); }

std::vector<double> to_std(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

/// Row-major copy of a column-major Eigen matrix, shape (rows, cols).
std::vector<double> to_rows(const Eigen::MatrixXd& a) {
  std::vector<double> out(std::size_t(a.rows() * a.cols()));
  for (Eigen::Index r = 0; r < a.rows(); ++r)
    for (Eigen::Index c = 0; c < a.cols(); ++c) out[std::size_t(r * a.cols() + c)] = a(r, c);
  return out;
}

std::vector<std::size_t> shape_of(const Eigen::MatrixXd& a) { return {std::size_t(a.rows()), std::size_t(a.cols())}; }

}  // namespace

ModesFileWriter::ModesFileWriter(const std::string& path, const std::string& version, const std::string& case_text)
    : file_(H5File::create(path)) {
  file_.set_attribute("grainwave_version", version);
  file_.set_attribute("case", case_text);
}

void ModesFileWriter::dofs(const DofMap& dofs) {
  std::vector<std::int64_t> particle(dofs.particle.begin(), dofs.particle.end());
  std::vector<std::int64_t> component(dofs.component.begin(), dofs.component.end());
  file_.write("dofs/particle", particle, {particle.size()});
  file_.write("dofs/component", component, {component.size()});
  file_.set_attribute("components", "0..2 = u_x, u_y, u_z [m]; 3..5 = th_x, th_y, th_z [rad]", "/dofs");
}

void ModesFileWriter::grid(const std::vector<double>& k, const std::vector<double>& frequency) {
  file_.write(kK, k, {k.size()}, "rad/m");
  file_.write(kFrequency, frequency, {frequency.size()}, "Hz");
}

void ModesFileWriter::spectra(const std::vector<double>& dos, const std::vector<double>& S_P,
                              const std::vector<double>& S_S, std::size_t nk, std::size_t nb) {
  file_.write(kDos, dos, {nb}, "1/Hz");
  file_.write(spectral_name(Polarisation::P), S_P, {nk, nb}, "1/Hz");
  file_.write(spectral_name(Polarisation::S), S_S, {nk, nb}, "1/Hz");
}

void ModesFileWriter::spectra(const Eigen::VectorXd& dos, const Eigen::MatrixXd& S_P, const Eigen::MatrixXd& S_S) {
  file_.write(kDos, to_std(dos), {std::size_t(dos.size())}, "1/Hz");
  file_.write(spectral_name(Polarisation::P), to_rows(S_P), shape_of(S_P), "1/Hz");
  file_.write(spectral_name(Polarisation::S), to_rows(S_S), shape_of(S_S), "1/Hz");
}

void ModesFileWriter::mean_wavenumber(Polarisation p, const Eigen::VectorXd& k_mean) {
  file_.write(mean_k_name(p), to_std(k_mean), {std::size_t(k_mean.size())}, "rad/m");
}

void ModesFileWriter::dominance(Polarisation p, const Eigen::VectorXd& dominance, double threshold) {
  const std::string n = dominance_name(p);
  file_.write(n, to_std(dominance), {std::size_t(dominance.size())}, "1");
  file_.set_attribute("threshold", threshold, n);
}

void ModesFileWriter::typical_dos(const Eigen::VectorXd& typical, const Eigen::VectorXd& mean,
                                  const std::vector<std::uint32_t>& particles, double floor) {
  file_.write("typical_dos/typical", to_std(typical), {std::size_t(typical.size())}, "1/Hz");
  file_.write("typical_dos/mean", to_std(mean), {std::size_t(mean.size())}, "1/Hz");
  const std::vector<std::int64_t> idx(particles.begin(), particles.end());
  file_.write("typical_dos/particles", idx, {idx.size()});
  file_.set_attribute("floor", floor, "typical_dos/typical");
}

void ModesFileWriter::full(const Eigen::VectorXd& frequency, const Eigen::VectorXd& participation,
                           const Eigen::VectorXd& residual) {
  file_.write("full/frequency", to_std(frequency), {std::size_t(frequency.size())}, "Hz");
  file_.write("full/participation_ratio", to_std(participation), {std::size_t(participation.size())}, "1");
  file_.write("full/residual", to_std(residual), {std::size_t(residual.size())}, "1");
}

void ModesFileWriter::window(const Eigen::VectorXd& frequency, const Eigen::VectorXd& residual,
                             const Eigen::VectorXd& participation, const Eigen::MatrixXd& layer_amplitude,
                             const Eigen::MatrixXd& vectors) {
  file_.write("window/frequency", to_std(frequency), {std::size_t(frequency.size())}, "Hz");
  file_.write("window/residual", to_std(residual), {std::size_t(residual.size())}, "1");
  file_.write("window/participation_ratio", to_std(participation), {std::size_t(participation.size())}, "1");
  file_.write("window/layer_amplitude", to_rows(layer_amplitude), shape_of(layer_amplitude), "1");
  file_.write("window/vectors", to_rows(vectors), shape_of(vectors), "kg^-1/2");
}

void ModesFileWriter::matrices(const SparseMatrix& K, const Eigen::VectorXd& m, const DofMap& dofs) {
  write_csr(file_, "matrices/K", K, stiffness_unit(dofs));
  write_csr(file_, "matrices/M", diagonal_matrix(m), mass_unit(dofs));
  file_.set_attribute("note",
                      "K u = w^2 M u, f = w / (2 pi) [Hz]; rows and columns are the DOFs of /dofs (particle, "
                      "component); CSR: scipy.sparse.csr_matrix((data, indices, indptr), shape=shape)",
                      "/matrices");
}

void ModesFileWriter::ridge(Polarisation p, const RidgeAnalysis& r, double crystal_f0_hz, double crystal_speed_m_s) {
  const std::string pol = name(p);
  const std::size_t n = r.ridge.k.size();
  file_.write("ridge/" + pol + "/k", r.ridge.k, {n}, "rad/m");
  file_.write("ridge/" + pol + "/omega", r.ridge.omega, {n}, "rad/s");
  const std::string g = "sine_fit/" + pol + "/";
  const fit::SineDispersionFit& s = r.sine;
  file_.write_scalar(g + "f0", s.omega0 / (2.0 * M_PI), "Hz");
  file_.write_scalar(g + "h", s.h, "m");
  file_.write_scalar(g + "speed", s.speed(), "m/s");
  file_.write_scalar(g + "residual", s.residual, "1");
  file_.write_scalar(g + "points", double(s.points), "1");
  file_.write_scalar(g + "k_min", s.k_min, "rad/m");
  file_.write_scalar(g + "k_max", s.k_max, "rad/m");
  file_.write_scalar(g + "converged", s.converged ? 1.0 : 0.0, "1");
  const std::string v = "velocity/" + pol;
  const fit::RidgeVelocity& rv = r.velocity;
  file_.write(v + "/frequency", rv.frequency, {rv.frequency.size()}, "Hz");
  file_.write(v + "/k", rv.k, {rv.k.size()}, "rad/m");
  file_.write(v + "/phase", rv.phase, {rv.phase.size()}, "m/s");
  file_.write(v + "/group", rv.group, {rv.group.size()}, "m/s");
  file_.write(v + "/group_error", rv.group_error, {rv.group_error.size()}, "m/s");
  file_.set_attribute("half_width", double(rv.half_width), v);
  if (std::isfinite(crystal_f0_hz)) file_.write_scalar(v + "/crystal_f0", crystal_f0_hz, "Hz");
  if (std::isfinite(crystal_speed_m_s)) file_.write_scalar(v + "/crystal_speed", crystal_speed_m_s, "m/s");
}

void ModesFileWriter::participation(const ParticipationBins& p) {
  const std::size_t nb = p.count.size(), nm = p.frequency_hz.size();
  const auto ints = [](const std::vector<long>& v) { return std::vector<std::int64_t>(v.begin(), v.end()); };
  file_.write("participation/edges", p.edges_hz, {nb + 1}, "Hz");
  file_.write("participation/count", ints(p.count), {nb}, "1");
  file_.write("participation/found", ints(p.found), {nb}, "1");
  file_.write("participation/mean_pr", p.mean_pr, {nb}, "1");
  file_.write("participation/std_pr", p.std_pr, {nb}, "1");
  file_.write("participation/stderr_pr", p.stderr_pr, {nb}, "1");
  file_.write("participation/histogram", ints(p.histogram), {nb, std::size_t(p.histogram_bins)}, "1");
  file_.write("participation/frequency", p.frequency_hz, {nm}, "Hz");
  file_.write("participation/pr", p.pr, {nm}, "1");
  file_.set_attribute("estimator", p.estimator, "/participation");
  file_.set_attribute("band_modes", double(p.band_modes), "/participation");
  file_.set_attribute("note",
                      "count: modes per bin [edges_k, edges_k+1) by Sylvester inertia (exact); found: modes computed; "
                      "mean_pr, std_pr: of the modes found; stderr_pr: standard error of mean_pr as the bin's mean "
                      "(0 when found = count); histogram: modes found per PR bin on [0, 1]",
                      "/participation");
}

void ModesFileWriter::ensemble_note(const std::string& text) { file_.set_attribute("ensemble", text); }

ModesSpectra read_modes_spectra(const std::string& path) {
  const H5File in = H5File::open(path);
  ModesSpectra s;
  s.k = in.read_finite_doubles(kK);
  s.frequency = in.read_finite_doubles(kFrequency);
  const std::size_t nk = s.k.size(), nb = s.frequency.size();
  if (nk == 0 || nb < 2)
    throw InputError("modes file " + path + ": spectral/k must not be empty and spectral/frequency needs 2 bins or more");
  for (std::size_t b = 1; b < nb; ++b)
    if (!(s.frequency[b] > s.frequency[b - 1]))
      throw InputError("modes file " + path + ": spectral/frequency is not increasing at bin " + std::to_string(b));
  s.dos = in.read_doubles(kDos, {nb}, true);
  s.S_P = in.read_doubles(spectral_name(Polarisation::P), {nk, nb}, true);
  s.S_S = in.read_doubles(spectral_name(Polarisation::S), {nk, nb}, true);
  return s;
}

std::optional<ModesDominance> read_modes_dominance(const std::string& path, Polarisation p) {
  const H5File in = H5File::open(path);
  const std::string n = dominance_name(p);
  if (!in.exists(n)) return std::nullopt;
  const std::size_t nb = in.require_shape(kFrequency, {H5File::any})[0];
  // NaN where no mode falls in a bin (0 / 0): not checked finite.
  ModesDominance d{in.read_doubles(n, {nb}, false), in.read_double_attribute("threshold", n)};
  if (!std::isfinite(d.threshold)) throw InputError("modes file " + path + ": threshold of " + n + " is not finite");
  return d;
}

std::optional<ModesVelocity> read_modes_velocity(const std::string& path, Polarisation p) {
  const H5File in = H5File::open(path);
  const std::string v = std::string("velocity/") + name(p);
  if (!in.exists(v + "/k")) return std::nullopt;
  ModesVelocity m;
  fit::RidgeVelocity& rv = m.velocity;
  rv.k = in.read_finite_doubles(v + "/k");
  const std::size_t n = rv.k.size();
  rv.frequency = in.read_doubles(v + "/frequency", {n}, true);
  rv.phase = in.read_doubles(v + "/phase", {n}, true);
  rv.group = in.read_doubles(v + "/group", {n}, false);  // NaN: too few points
  rv.group_error = in.read_doubles(v + "/group_error", {n}, false);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.crystal_f0_hz = in.exists(v + "/crystal_f0") ? in.read_finite_scalar(v + "/crystal_f0") : nan;
  m.crystal_speed_m_s = in.exists(v + "/crystal_speed") ? in.read_finite_scalar(v + "/crystal_speed") : nan;
  return m;
}

std::optional<ModeList> read_mode_list(const std::string& path, bool* full) {
  const H5File in = H5File::open(path);
  for (const char* group : {"full", "window"}) {
    const std::string fk = std::string(group) + "/frequency", pk = std::string(group) + "/participation_ratio";
    if (!in.exists(fk) || !in.exists(pk)) continue;
    if (full) *full = group == std::string("full");
    ModeList m;
    m.frequency = in.read_finite_doubles(fk);
    m.participation_ratio = in.read_doubles(pk, {m.frequency.size()}, true);
    return m;
  }
  return std::nullopt;
}

std::optional<ModesParticipation> read_modes_participation(const std::string& path) {
  const H5File in = H5File::open(path);
  if (!in.exists("participation/edges")) return std::nullopt;
  ModesParticipation p;
  p.edges_hz = in.read_finite_doubles("participation/edges");
  if (p.edges_hz.size() < 2)
    throw InputError("modes file " + path + ": participation/edges needs 2 edges or more");
  for (std::size_t b = 1; b < p.edges_hz.size(); ++b)
    if (!(p.edges_hz[b] > p.edges_hz[b - 1]))
      throw InputError("modes file " + path + ": participation/edges is not increasing at edge " + std::to_string(b));
  const std::size_t nb = p.edges_hz.size() - 1;
  p.count = in.read_ints("participation/count", {nb});
  p.found = in.read_ints("participation/found", {nb});
  p.mean_pr = in.read_doubles("participation/mean_pr", {nb}, false);  // NaN: no mode found
  p.stderr_pr = in.read_doubles("participation/stderr_pr", {nb}, false);
  p.frequency_hz = in.read_finite_doubles("participation/frequency");
  p.pr = in.read_doubles("participation/pr", {p.frequency_hz.size()}, true);
  p.estimator = in.read_string_attribute("estimator", "/participation");
  return p;
}

std::optional<ModesWindow> read_modes_window(const std::string& path) {
  const H5File in = H5File::open(path);
  if (!in.exists("window/frequency")) return std::nullopt;
  ModesWindow w;
  w.frequency = in.read_finite_doubles("window/frequency");
  const std::size_t nw = w.frequency.size();
  w.dofs = in.require_shape("dofs/particle", {H5File::any})[0];
  w.residual = in.read_doubles("window/residual", {nw}, true);
  w.participation_ratio = in.read_doubles("window/participation_ratio", {nw}, true);
  w.layers = in.require_shape("window/layer_amplitude", {H5File::any, nw})[0];
  w.layer_amplitude = in.read_doubles("window/layer_amplitude", {w.layers, nw}, true);
  w.vectors = in.read_doubles("window/vectors", {w.dofs, nw}, true);
  return w;
}

}  // namespace grainwave
