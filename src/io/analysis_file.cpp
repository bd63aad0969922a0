#include "grainwave/io/analysis_file.hpp"

#include "grainwave/io/h5.hpp"

namespace grainwave {

std::string unit_of(Quantity q) {
  return q == Quantity::sigma_zz || q == Quantity::sigma_xz ? "Pa"
         : q == Quantity::u_z || q == Quantity::u_x         ? "m"
                                                            : "m/s";
}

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
  f.write("transmission/frequency", a.transmission.frequency, {a.transmission.n_freq}, "Hz");
  f.write("transmission/decay_per_layer", a.transmission.decay_per_layer, {a.transmission.n_freq}, "1/layer");
  f.set_attribute("quantity", a.quantity);
  f.set_attribute("window", a.window);
  f.set_attribute("baseline", a.baseline);
  f.set_attribute("grainwave_version", version);
  f.set_attribute("case", case_text);
  f.commit();
}

AnalysisFile read_analysis_h5(const std::string& path) {
  const H5File f = H5File::open(path);
  AnalysisFile a;
  a.quantity = f.read_string_attribute("quantity");
  a.window = f.read_string_attribute("window");
  a.baseline = f.read_string_attribute("baseline");
  a.unit = f.unit("dispersion/amplitude");
  a.spectrum_layer = int(f.read_double_attribute("layer", "/spectrum"));
  a.spectrum.frequency = f.read_doubles("spectrum/frequency");
  a.spectrum.amplitude = f.read_doubles("spectrum/amplitude");
  std::vector<std::size_t> shape;
  a.frequency_map.frequency = f.read_doubles("frequency_map/frequency");
  a.frequency_map.amplitude = f.read_doubles("frequency_map/amplitude", &shape);
  a.frequency_map.n_freq = shape.size() == 2 ? shape[0] : 0;
  a.frequency_map.n_layers = shape.size() == 2 ? int(shape[1]) : 0;
  a.dispersion.frequency = f.read_doubles("dispersion/frequency");
  a.dispersion.wavenumber = f.read_doubles("dispersion/wavenumber");
  a.dispersion.amplitude = f.read_doubles("dispersion/amplitude");
  a.dispersion.n_freq = a.dispersion.frequency.size();
  a.dispersion.n_k = a.dispersion.wavenumber.size();
  a.dispersion.space = space_transform_from_string(f.read_string_attribute("space_transform", "/dispersion"));
  a.mean_wavenumber.frequency = f.read_doubles("mean_wavenumber/frequency");
  a.mean_wavenumber.k_mean = f.read_doubles("mean_wavenumber/k_mean");
  a.mean_wavenumber.cutoff = f.read_scalar("mean_wavenumber/cutoff");
  a.ridge.k = f.read_doubles("ridge/k");
  a.ridge.omega = f.read_doubles("ridge/omega");
  a.transmission.frequency = f.read_doubles("transmission/frequency");
  a.transmission.decay_per_layer = f.read_doubles("transmission/decay_per_layer");
  a.transmission.n_freq = a.transmission.frequency.size();
  return a;
}

}  // namespace grainwave
