#include "grainwave/io/pulse_file.hpp"

#include <stdexcept>

#include "grainwave/io/h5.hpp"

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
  H5File f = H5File::open(path);
  PulseResult r;
  std::vector<std::size_t> shape;
  auto read = [&f](PulseResult::Samples& dst, const char* name, std::vector<std::size_t>* shp = nullptr) {
    const std::vector<double> v = f.read_doubles(name, shp);
    dst.assign(v.begin(), v.end());
  };
  read(r.sigma_zz, "sigma_zz", &shape);
  if (shape.size() != 2) throw std::runtime_error(path + ": sigma_zz must be [n_samples][n_layers]");
  r.n_samples = shape[0];
  r.n_layers = int(shape[1]);
  for_each_signal(r, [&](const char* name, const char*, PulseResult::Samples& a) {
    if (&a != &r.sigma_zz) read(a, name);
  });
  for_each_count(r, [&](const char* name, const char*, std::vector<std::int64_t>& a) { a = f.read_ints(name); });
  for_each_scalar(r, [&](const char* name, const char*, auto& v) { v = decltype(+v)(f.read_scalar(name)); });
  r.completed = f.read_string_attribute("completed") == "true";
  r.message = f.read_string_attribute("message");
  return r;
}

}  // namespace grainwave
