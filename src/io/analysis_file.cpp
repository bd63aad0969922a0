#include "grainwave/io/analysis_file.hpp"

#include <cmath>
#include <stdexcept>

#include "grainwave/io/h5.hpp"
#include "grainwave/util/errors.hpp"

namespace grainwave {

std::string unit_of(Quantity q) {
  return q == Quantity::sigma_zz || q == Quantity::sigma_xz ? "Pa"
         : q == Quantity::u_z || q == Quantity::u_x         ? "m"
                                                            : "m/s";
}

namespace {

/// velocity/: the phase and group velocity along the ridge, and the crystal's closed form.
void write_velocity(H5File& f, const AnalysisFile& a) {
  const RidgeVelocity& v = a.velocity;
  const std::size_t n = v.k.size();
  f.write("velocity/frequency", v.frequency, {n}, "Hz");
  f.write("velocity/k", v.k, {n}, "rad/m");
  f.write("velocity/phase", v.phase, {n}, "m/s");
  f.write("velocity/group", v.group, {n}, "m/s");
  f.write("velocity/group_error", v.group_error, {n}, "m/s");
  f.set_attribute("half_width", double(v.half_width), "/velocity");
  if (std::isfinite(a.crystal_f0_hz)) f.write_scalar("velocity/crystal_f0", a.crystal_f0_hz, "Hz");
  if (std::isfinite(a.crystal_speed_m_s)) f.write_scalar("velocity/crystal_speed", a.crystal_speed_m_s, "m/s");
}

}  // namespace

void write_analysis_h5(const std::string& path, const AnalysisFile& a, const std::string& version,
                       const std::string& case_text) {
  H5File f = H5File::create(path);
  const std::string& unit = a.unit;
  const Spectrum& spec = a.spectrum;
  const FrequencyMap& fmap = a.frequency_map;
  const DispersionMap& dmap = a.dispersion;
  const MeanWavenumber& mk = a.mean_wavenumber;
  f.write("spectrum/frequency", spec.frequency, {spec.frequency.size()}, "Hz");
  f.write("spectrum/amplitude", spec.amplitude, {spec.amplitude.size()}, unit);
  f.set_attribute("layer", double(a.spectrum_layer), "/spectrum");
  f.write("frequency_map/frequency", fmap.frequency, {fmap.n_freq}, "Hz");
  f.write("frequency_map/amplitude", fmap.amplitude, {fmap.n_freq, std::size_t(fmap.n_layers)}, unit);
  f.write("dispersion/frequency", dmap.frequency, {dmap.n_freq}, "Hz");
  f.write("dispersion/wavenumber", dmap.wavenumber, {dmap.n_k}, "rad/m");
  f.write("dispersion/amplitude", dmap.amplitude, {dmap.n_freq, dmap.n_k}, unit);
  f.set_attribute("space_transform", to_string(dmap.space), "/dispersion");
  f.write("mean_wavenumber/frequency", mk.frequency, {mk.frequency.size()}, "Hz");
  f.write("mean_wavenumber/k_mean", mk.k_mean, {mk.k_mean.size()}, "rad/m");
  f.write_scalar("mean_wavenumber/cutoff", mk.cutoff, unit);
  f.write("ridge/k", a.ridge.k, {a.ridge.k.size()}, "rad/m");
  f.write("ridge/omega", a.ridge.omega, {a.ridge.omega.size()}, "rad/s");
  write_velocity(f, a);
  f.write("transmission/frequency", a.transmission.frequency, {a.transmission.n_freq}, "Hz");
  f.write("transmission/decay_per_layer", a.transmission.decay_per_layer, {a.transmission.n_freq}, "1/layer");
  f.set_attribute("quantity", a.quantity);
  f.set_attribute("window", a.window);
  f.set_attribute("baseline", a.baseline);
  f.set_attribute("grainwave_version", version);
  f.set_attribute("case", case_text);
  f.commit();
}

namespace {

[[noreturn]] void refuse(const std::string& path, const std::string& what) {
  throw InputError("analysis file " + path + ": " + what);
}

/// The (layer, f) map: frequency [n_freq], amplitude [n_freq][n_layers], finite, and the
/// spectrum's layer (attribute "layer" of /spectrum) a whole number in [0, n_layers).
void read_frequency_space(const H5File& f, AnalysisFile& a) {
  FrequencyMap& m = a.frequency_map;
  m.frequency = f.read_finite_doubles("frequency_map/frequency");
  m.n_freq = m.frequency.size();
  const auto shape = f.require_shape("frequency_map/amplitude", {m.n_freq, H5File::any});
  if (shape[1] == 0 || shape[1] > (std::size_t(1) << 24)) refuse(f.path(), "frequency_map/amplitude has no layers");
  m.n_layers = int(shape[1]);
  m.amplitude = f.read_doubles("frequency_map/amplitude", shape, true);
  const double layer = f.read_double_attribute("layer", "/spectrum");
  if (!(layer >= 0 && layer < double(m.n_layers)) || layer != std::floor(layer))
    refuse(f.path(), "attribute layer = " + std::to_string(layer) + " of /spectrum must be a layer in [0, " +
                         std::to_string(m.n_layers - 1) + "]");
  a.spectrum_layer = int(layer);
  a.spectrum.frequency = f.read_finite_doubles("spectrum/frequency");
  a.spectrum.amplitude = f.read_doubles("spectrum/amplitude", {a.spectrum.frequency.size()}, true);
}

/// The (k, f) map: frequency [n_freq], wavenumber [n_k], amplitude [n_freq][n_k], finite,
/// with the mean wavenumbers and the ridge in pairs of equal length.
void read_dispersion(const H5File& f, AnalysisFile& a) {
  DispersionMap& d = a.dispersion;
  d.frequency = f.read_finite_doubles("dispersion/frequency");
  d.wavenumber = f.read_finite_doubles("dispersion/wavenumber");
  d.n_freq = d.frequency.size();
  d.n_k = d.wavenumber.size();
  if (d.n_k == 0) refuse(f.path(), "dispersion/wavenumber is empty");
  d.amplitude = f.read_doubles("dispersion/amplitude", {d.n_freq, d.n_k}, true);
  d.space = space_transform_from_string(f.read_string_attribute("space_transform", "/dispersion"));
  MeanWavenumber& mk = a.mean_wavenumber;
  mk.frequency = f.read_finite_doubles("mean_wavenumber/frequency");
  mk.k_mean = f.read_doubles("mean_wavenumber/k_mean", {mk.frequency.size()}, false);  // NaN: below the cut-off
  mk.cutoff = f.read_scalar("mean_wavenumber/cutoff");
  a.ridge.k = f.read_finite_doubles("ridge/k");
  a.ridge.omega = f.read_doubles("ridge/omega", {a.ridge.k.size()}, true);
}

/// velocity/ of files that have it: the ridge's velocities (NaN allowed in the
/// group velocity and its error: too few points), the crystal's closed form if stored.
void read_velocity(const H5File& f, AnalysisFile& a) {
  if (!f.exists("velocity/k")) return;
  RidgeVelocity& v = a.velocity;
  v.k = f.read_finite_doubles("velocity/k");
  const std::size_t n = v.k.size();
  v.frequency = f.read_doubles("velocity/frequency", {n}, true);
  v.phase = f.read_doubles("velocity/phase", {n}, true);
  v.group = f.read_doubles("velocity/group", {n}, false);
  v.group_error = f.read_doubles("velocity/group_error", {n}, false);
  if (f.exists("velocity/crystal_f0")) a.crystal_f0_hz = f.read_finite_scalar("velocity/crystal_f0");
  if (f.exists("velocity/crystal_speed")) a.crystal_speed_m_s = f.read_finite_scalar("velocity/crystal_speed");
}

bool known_quantity(const std::string& text) {
  for (Quantity q : {Quantity::sigma_zz, Quantity::sigma_xz, Quantity::u_z, Quantity::u_x, Quantity::v_z, Quantity::v_x})
    if (to_string(q) == text) return true;
  return false;
}

}  // namespace

AnalysisFile read_analysis_h5(const std::string& path) {
  const H5File f = H5File::open(path);
  AnalysisFile a;
  a.quantity = f.read_string_attribute("quantity");
  if (!known_quantity(a.quantity)) refuse(path, "attribute quantity = '" + a.quantity + "' is not a recorded quantity");
  a.window = f.read_string_attribute("window");
  a.baseline = f.read_string_attribute("baseline");
  a.unit = f.unit("dispersion/amplitude");
  try {
    read_frequency_space(f, a);
    read_dispersion(f, a);
    read_velocity(f, a);
  } catch (const std::invalid_argument& e) {
    refuse(path, e.what());
  }
  a.transmission.frequency = f.read_finite_doubles("transmission/frequency");
  a.transmission.n_freq = a.transmission.frequency.size();
  a.transmission.decay_per_layer = f.read_doubles("transmission/decay_per_layer", {a.transmission.n_freq}, false);
  return a;
}

}  // namespace grainwave
