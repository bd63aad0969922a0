// pulse/: run_pulse on a prepared packing with a case's [pulse] options, the
// recorded signals (PulseResult, through the field lists of
// pulse/record.hpp), and the analyses of run/pulse_stage.hpp.
#include <pybind11/stl.h>

#include <stdexcept>

#include "arrays.hpp"
#include "bindings.hpp"
#include "grainwave/pulse/run_pulse.hpp"
#include "grainwave/run/pulse_stage.hpp"
#include "grainwave/run/stages.hpp"

namespace grainwave::python {

namespace {

/// A recorded array of `self` (a PulseResult) by its name in for_each_signal.
py::object signal(py::object self, const std::string& wanted) {
  const auto& r = self.cast<const PulseResult&>();
  py::object out = py::none();
  for_each_signal(r, [&](const char* name, const char*, const PulseResult::Samples& a, SignalExtent e) {
    if (wanted != name) return;
    std::vector<py::ssize_t> shape{py::ssize_t(a.size())};
    if (e == SignalExtent::samples_layers) shape = {py::ssize_t(r.n_samples), py::ssize_t(r.n_layers)};
    out = view(a, self, shape);
  });
  for_each_count(r, [&](const char* name, const char*, const std::vector<std::int64_t>& a) {
    if (wanted == name) out = view(a, self);
  });
  return out;
}

std::string signal_doc(const char* unit, SignalExtent e) {
  const char* shape = e == SignalExtent::samples ? "(n_samples,)"
                      : e == SignalExtent::layers ? "(n_layers,)"
                                                  : "(n_samples, n_layers)";
  return std::string("[") + unit + "], shape " + shape + ", read-only view";
}

void bind_result(py::module_& m) {
  auto cls = py::class_<PulseResult>(
      m, "PulseResult",
      "Recorded signals of a pulse run (pulse/record.hpp). Layers 0 (bottom wall, source side) .. nz+1 (top wall); "
      "samples at t_s = s * record_interval. Arrays are read-only views of the C++ buffers.");
  const PulseResult names;
  for_each_signal(names, [&](const char* name, const char* unit, const PulseResult::Samples&, SignalExtent e) {
    const std::string n = name;
    cls.def_property_readonly(name, [n](py::object self) { return signal(self, n); }, signal_doc(unit, e).c_str());
  });
  for_each_count(names, [&](const char* name, const char* unit, const std::vector<std::int64_t>&) {
    const std::string n = name;
    cls.def_property_readonly(name, [n](py::object self) { return signal(self, n); },
                              (std::string("[") + unit + "], int64, shape (n_samples,)").c_str());
  });
  for_each_scalar(names, [&](const char* name, const char* unit, const auto& v) {
    using T = std::remove_cvref_t<decltype(v)>;
    const std::ptrdiff_t offset = reinterpret_cast<const char*>(&v) - reinterpret_cast<const char*>(&names);
    cls.def_property_readonly(
        name, [offset](const PulseResult& r) { return *reinterpret_cast<const T*>(reinterpret_cast<const char*>(&r) + offset); },
        (std::string("[") + unit + "]").c_str());
  });
  cls.def_readonly("n_samples", &PulseResult::n_samples)
      .def_readonly("n_layers", &PulseResult::n_layers, "nz + 2")
      .def_readonly("particles", &PulseResult::particles)
      .def_readonly("rebuilds", &PulseResult::rebuilds)
      .def_readonly("completed", &PulseResult::completed, "False: stopped early; message says why")
      .def_readonly("message", &PulseResult::message)
      .def_readonly("seconds", &PulseResult::seconds, "wall time of the integration [s]")
      .def(
          "signals",
          [](py::object self) {
            py::dict d;
            const auto& r = self.cast<const PulseResult&>();
            for_each_signal(r, [&](const char* name, const char*, const PulseResult::Samples&) { d[name] = signal(self, name); });
            for_each_count(r, [&](const char* name, const char*, const std::vector<std::int64_t>&) { d[name] = signal(self, name); });
            return d;
          },
          "every recorded array by its pulse.h5 name (views)")
      .def("layer_signal", [](const PulseResult& r, int l, const std::string& q) {
             const auto quantity = parse<Quantity>(q);
             if (!quantity) throw std::invalid_argument("quantity '" + q + "'; allowed: " + allowed_names<Quantity>());
             const LayerSignal s = layer_signal(r, *quantity);
             if (l < 0 || l >= s.n_layers) throw std::invalid_argument("layer " + std::to_string(l) + " outside [0, n_layers)");
             std::vector<double> x(s.n_samples);
             for (std::size_t i = 0; i < s.n_samples; ++i) x[i] = s.at(i, l);
             return own(std::move(x));
           },
           py::arg("layer"), py::arg("quantity") = "sigma_zz",
           "one layer's recorded quantity (sigma_zz, sigma_xz [Pa]; u_z, u_x [m]; v_z, v_x [m/s]), shape (n_samples,)");
}

void bind_analysis_parts(py::module_& m) {
  py::class_<Spectrum>(m, "Spectrum", "Spectrum of one layer (unnormalised |X|, the signal's unit).")
      .def_readonly("df", &Spectrum::df, "[Hz]")
      .def_property_readonly("frequency", [](py::object s) { return view(s.cast<const Spectrum&>().frequency, s); }, "[Hz], shape (n_freq,)")
      .def_property_readonly("amplitude", [](py::object s) { return view(s.cast<const Spectrum&>().amplitude, s); }, "|X|, shape (n_freq,)")
      .def_property_readonly("power", [](py::object s) { return view(s.cast<const Spectrum&>().power, s); }, "|X|^2, shape (n_freq,) (empty when read from a file)");
  py::class_<FrequencyMap>(m, "FrequencyMap", "Frequency-space map |X(l, f)|.")
      .def_readonly("df", &FrequencyMap::df, "[Hz]")
      .def_property_readonly("frequency", [](py::object s) { return view(s.cast<const FrequencyMap&>().frequency, s); }, "[Hz], shape (n_freq,)")
      .def_property_readonly("amplitude", [](py::object s) {
        const auto& f = s.cast<const FrequencyMap&>();
        return view(f.amplitude, s, {py::ssize_t(f.n_freq), py::ssize_t(f.n_layers)});
      }, "|X(l, f)|, shape (n_freq, n_layers)");
  py::class_<DispersionMap>(m, "DispersionMap", "Dispersion map |Y(k, f)|.")
      .def_readonly("df", &DispersionMap::df, "[Hz]")
      .def_readonly("dk", &DispersionMap::dk, "[rad/m]")
      .def_property_readonly("space", [](const DispersionMap& d) { return to_string(d.space); }, "'sine', 'fft' or 'zero_pad'")
      .def_property_readonly("frequency", [](py::object s) { return view(s.cast<const DispersionMap&>().frequency, s); }, "[Hz], shape (n_freq,)")
      .def_property_readonly("wavenumber", [](py::object s) { return view(s.cast<const DispersionMap&>().wavenumber, s); }, "[rad/m], shape (n_k,)")
      .def_property_readonly("amplitude", [](py::object s) {
        const auto& d = s.cast<const DispersionMap&>();
        return view(d.amplitude, s, {py::ssize_t(d.n_freq), py::ssize_t(d.n_k)});
      }, "|Y(k, f)|, shape (n_freq, n_k)");
  py::class_<MeanWavenumber>(m, "MeanWavenumber", "Cut-off weighted mean wavenumber per frequency.")
      .def_readonly("cutoff", &MeanWavenumber::cutoff, "the map's unit")
      .def_property_readonly("frequency", [](py::object s) { return view(s.cast<const MeanWavenumber&>().frequency, s); }, "[Hz], shape (n_freq,)")
      .def_property_readonly("k_mean", [](py::object s) { return view(s.cast<const MeanWavenumber&>().k_mean, s); }, "[rad/m], NaN in gaps, shape (n_freq,)");
  py::class_<DispersionPoints>(m, "DispersionPoints", "Ridge of a dispersion map.")
      .def_property_readonly("k", [](py::object s) { return view(s.cast<const DispersionPoints&>().k, s); }, "[rad/m], shape (n,)")
      .def_property_readonly("omega", [](py::object s) { return view(s.cast<const DispersionPoints&>().omega, s); }, "[rad/s], shape (n,)");
  py::class_<Transmission>(m, "Transmission", "Transmission with distance from the source.")
      .def_readonly("reference_layer", &Transmission::reference_layer)
      .def_property_readonly("frequency", [](py::object s) { return view(s.cast<const Transmission&>().frequency, s); }, "[Hz], shape (n_freq,)")
      .def_property_readonly("ratio", [](py::object s) {
        const auto& t = s.cast<const Transmission&>();
        return view(t.ratio, s, {py::ssize_t(t.ratio.empty() ? 0 : t.n_freq), py::ssize_t(t.ratio.empty() ? 0 : t.n_layers)});
      }, "|X(l, f)| / |X(ref, f)|, shape (n_freq, n_layers) (empty when read from a file)")
      .def_property_readonly("decay_per_layer", [](py::object s) { return view(s.cast<const Transmission&>().decay_per_layer, s); }, "[1/layer], shape (n_freq,)");
  py::class_<AnalysisFile>(m, "AnalysisFile", "The analyses of a pulse record, as analysis.h5 stores them.")
      .def_readonly("quantity", &AnalysisFile::quantity)
      .def_readonly("window", &AnalysisFile::window)
      .def_readonly("baseline", &AnalysisFile::baseline)
      .def_readonly("unit", &AnalysisFile::unit, "of the analysed quantity: Pa, m or m/s")
      .def_readonly("spectrum_layer", &AnalysisFile::spectrum_layer)
      .def_readonly("spectrum", &AnalysisFile::spectrum)
      .def_readonly("frequency_map", &AnalysisFile::frequency_map)
      .def_readonly("dispersion", &AnalysisFile::dispersion)
      .def_readonly("mean_wavenumber", &AnalysisFile::mean_wavenumber)
      .def_readonly("ridge", &AnalysisFile::ridge)
      .def_readonly("transmission", &AnalysisFile::transmission);
}

void bind_analysis(py::module_& m) {
  py::class_<WaveSpeedFit>(m, "WaveSpeedFit", "k = w / V + k0 through the mean wavenumbers")
      .def_readonly("speed", &WaveSpeedFit::speed, "V [m/s]")
      .def_readonly("intercept", &WaveSpeedFit::intercept, "k0 [rad/m]")
      .def_readonly("points", &WaveSpeedFit::points)
      .def_readonly("r2", &WaveSpeedFit::r2);
  py::class_<SineDispersionFit>(m, "SineDispersionFit", "w = w0 |sin(h k / 2)| through the ridge")
      .def_readonly("omega0", &SineDispersionFit::omega0, "[rad/s]")
      .def_readonly("h", &SineDispersionFit::h, "[m]")
      .def_readonly("residual", &SineDispersionFit::residual)
      .def_readonly("points", &SineDispersionFit::points)
      .def_readonly("converged", &SineDispersionFit::converged)
      .def_property_readonly("speed", &SineDispersionFit::speed, "V = w0 h / 2 [m/s]");
  py::class_<PulseAnalysis>(m, "PulseAnalysis", "What the analyses of docs/theory.md section 10 find in a record.")
      .def_readonly("file", &PulseAnalysis::file, "the maps and spectra (AnalysisFile)")
      .def_readonly("highest_frequency_hz", &PulseAnalysis::highest_frequency_hz, "[Hz]")
      .def_readonly("speed", &PulseAnalysis::speed)
      .def_readonly("sine", &PulseAnalysis::sine)
      .def_property_readonly("gaps", [](const PulseAnalysis& a) {
        std::vector<std::pair<double, double>> g;
        for (const fit::Interval& i : a.gaps) g.emplace_back(i.lo_hz, i.hi_hz);
        return g;
      }, "gaps of the mean wavenumber [(lo, hi)] in Hz");
  m.def(
      "run_pulse",
      [](const Case& c, const PreparedPacking& prep) {
        py::gil_scoped_release release;
        return run_pulse(prep.packing, c.contact, c.pulse, &prep.contacts);
      },
      py::arg("case"), py::arg("prepared"),
      "The case's pulse on the prepared packing (the command line's pulse stage without its files). Does not raise "
      "on a blow-up: check .completed. ValueError for a dt beyond the stability limit. Releases the GIL.");
  m.def("analyse_pulse", [](const Case& c, const PulseResult& r) { return analyse(c.analysis, r); },
        py::arg("case"), py::arg("result"), py::call_guard<py::gil_scoped_release>(),
        "The analyses with the case's [analysis] settings (spectrum, frequency-space map, dispersion map, mean "
        "wavenumber, speed, ridge, sine fit, transmission, gaps); writes nothing. Releases the GIL.");
}

}  // namespace

void bind_pulse(py::module_& m) {
  bind_result(m);
  bind_analysis_parts(m);
  bind_analysis(m);
}

}  // namespace grainwave::python
