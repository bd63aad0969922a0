#include "grainwave/io/pulse_file.hpp"

#include <cmath>
#include <stdexcept>
#include <type_traits>

#include "grainwave/io/h5.hpp"
#include "grainwave/util/errors.hpp"

namespace grainwave {

void write_pulse_h5(const std::string& path, const PulseResult& r, const std::map<std::string, std::string>& metadata) {
  H5File f = H5File::create(path);
  const std::size_t S = r.n_samples, L = std::size_t(r.n_layers);
  for_each_signal(r, [&](const char* name, const char* unit, const PulseResult::Samples& a, SignalExtent e) {
    const std::vector<std::size_t> shape = e == SignalExtent::samples          ? std::vector<std::size_t>{S}
                                           : e == SignalExtent::samples_layers ? std::vector<std::size_t>{S, L}
                                                                               : std::vector<std::size_t>{L};
    f.write(name, a, shape, unit);
  });
  for_each_count(r, [&](const char* name, const char* unit, const std::vector<std::int64_t>& a) {
    f.write(name, a, {S}, unit);
  });
  for_each_scalar(r, [&](const char* name, const char* unit, const auto& v) { f.write_scalar(name, double(v), unit); });
  f.set_attribute("completed", r.completed ? "true" : "false");
  f.set_attribute("message", r.message);
  f.set_attribute("layout", "arrays [n_samples][n_layers] row-major; layer 0 = bottom wall (source side)");
  for (const auto& [k, v] : metadata) f.set_attribute(k, v);
  f.commit();
}

PulseResult read_pulse_h5(const std::string& path) {
  const H5File f = H5File::open(path);
  PulseResult r;
  // n_samples and n_layers from sigma_zz; every other array is checked against them.
  const std::vector<std::size_t> shape = f.require_shape("sigma_zz", {H5File::any, H5File::any});
  r.n_samples = shape[0];
  if (shape[1] < 3 || shape[1] > (std::size_t(1) << 24))
    throw InputError("pulse file " + path + ": sigma_zz has " + std::to_string(shape[1]) +
                     " layers; a record needs the two walls and at least one mobile layer");
  r.n_layers = int(shape[1]);
  const std::size_t S = r.n_samples, L = shape[1];
  for_each_signal(r, [&](const char* name, const char*, PulseResult::Samples& a, SignalExtent e) {
    const std::vector<std::size_t> want = e == SignalExtent::samples          ? std::vector<std::size_t>{S}
                                          : e == SignalExtent::samples_layers ? std::vector<std::size_t>{S, L}
                                                                              : std::vector<std::size_t>{L};
    // Time and the static stresses are finite in every record; the signals
    // of a run stopped by a blow-up may hold what the blow-up produced.
    const bool finite = e != SignalExtent::samples_layers && std::string(name) != "kinetic" &&
                        std::string(name) != "potential" && std::string(name) != "source_work";
    const std::vector<double> v = f.read_doubles(name, want, finite);
    a.assign(v.begin(), v.end());
  });
  for_each_count(r, [&](const char* name, const char*, std::vector<std::int64_t>& a) { a = f.read_ints(name, {S}); });
  for_each_scalar(r, [&](const char* name, const char*, auto& v) {
    const double x = f.read_scalar(name);
    using T = decltype(+v);
    if constexpr (std::is_integral_v<T>) {
      if (!(std::abs(x) <= 9e15) || x != std::floor(x))
        throw InputError("pulse file " + path + ": " + name + " = " + std::to_string(x) + " is not a whole number");
    }
    v = T(x);
  });
  if (!(r.layer_spacing > 0) || !std::isfinite(r.layer_spacing) || !(r.record_interval > 0) ||
      !std::isfinite(r.record_interval))
    throw InputError("pulse file " + path + ": layer_spacing and record_interval must be finite and positive");
  const std::string completed = f.read_string_attribute("completed");
  if (completed != "true" && completed != "false")
    throw InputError("pulse file " + path + ": attribute completed = '" + completed + "' must be true or false");
  r.completed = completed == "true";
  r.message = f.read_string_attribute("message");
  return r;
}

}  // namespace grainwave
