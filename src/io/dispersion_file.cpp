#include "grainwave/io/dispersion_file.hpp"

#include <iomanip>
#include <ostream>
#include <sstream>

#include "grainwave/io/atomic_file.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/util/errors.hpp"

namespace grainwave {

namespace {

constexpr const char* kCodes = "0 = P (u_z dominant), 1 = S (u_x, u_y dominant), 2 = R (rotations dominant)";

void write_closed_form(H5File& f, const std::string& group, const DispersionClosedForm& c) {
  f.write_scalar(group + "/f0_hz", c.f0_hz, "Hz");
  f.write_scalar(group + "/omega0_rad_s", c.omega0_rad_s, "rad/s");
  f.write_scalar(group + "/speed_m_s", c.speed_m_s, "m/s");
}

std::optional<DispersionClosedForm> read_closed_form(const H5File& f, const std::string& group) {
  if (!f.exists("closed_form") || !f.exists(group)) return std::nullopt;
  DispersionClosedForm c;
  c.f0_hz = f.read_finite_scalar(group + "/f0_hz");
  c.omega0_rad_s = f.read_finite_scalar(group + "/omega0_rad_s");
  c.speed_m_s = f.read_finite_scalar(group + "/speed_m_s");
  return c;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

std::vector<std::string> split(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

}  // namespace

const char* polarisation_code_name(std::int64_t code) { return code == 0 ? "P" : code == 1 ? "S" : "R"; }

void write_dispersion_h5(const std::string& path, const DispersionFile& d, const std::string& version,
                         const std::string& case_text) {
  H5File f = H5File::create(path);
  f.set_attribute("grainwave_version", version);
  f.set_attribute("case", case_text);
  f.set_attribute("case_name", d.case_name);
  f.set_attribute("law", d.law);
  const std::size_t Q = d.q_count, B = d.branches, N = d.gz_q.size();
  f.write("q", d.q, {Q, 3}, "rad/m");
  f.write("distance", d.distance, {Q}, "rad/m");
  f.write("frequency", d.frequency, {Q, B}, "Hz");
  f.write("group_velocity", d.group_velocity, {Q, B}, "m/s");
  f.write("polarisation", d.polarisation, {Q, B}, "1");
  f.set_attribute("codes", kCodes, "/polarisation");
  f.write("corners", d.corners, {d.corners.size()}, "1");
  f.set_attribute("labels", join(d.corner_labels), "/corners");
  f.write("gamma_z/q", d.gz_q, {N}, "rad/m");
  f.write("gamma_z/frequency", d.gz_frequency, {N, B}, "Hz");
  f.write("gamma_z/polarisation", d.gz_polarisation, {N, B}, "1");
  f.set_attribute("codes", kCodes, "/gamma_z/polarisation");
  if (d.P) write_closed_form(f, "closed_form/P", *d.P);
  if (d.S) write_closed_form(f, "closed_form/S", *d.S);
  if (!d.S) f.set_attribute("S_absent", d.s_absent, "/closed_form");
  f.commit();
}

void write_dispersion_csv(const std::string& path, const DispersionFile& d) {
  write_file_atomically(path, [&](std::ostream& out) {
    out << "distance_rad_m,qx_rad_m,qy_rad_m,qz_rad_m";
    for (std::size_t b = 0; b < d.branches; ++b) out << ",f" << b + 1 << "_hz";
    out << "\n" << std::setprecision(17);
    for (std::size_t i = 0; i < d.q_count; ++i) {
      out << d.distance[i] << "," << d.q[3 * i] << "," << d.q[3 * i + 1] << "," << d.q[3 * i + 2];
      for (std::size_t b = 0; b < d.branches; ++b) out << "," << d.frequency[i * d.branches + b];
      out << "\n";
    }
  });
}

DispersionFile read_dispersion_h5(const std::string& path) {
  const H5File f = H5File::open(path);
  auto refuse = [&](const std::string& what) { throw InputError(path + ": " + what); };
  DispersionFile d;
  d.case_name = f.read_string_attribute("case_name");
  d.law = f.read_string_attribute("law");
  std::vector<std::size_t> shape = f.require_shape("frequency", {H5File::any, H5File::any});
  d.q_count = shape[0];
  d.branches = shape[1];
  const std::size_t Q = d.q_count, B = d.branches;
  if (Q < 2 || (B != 3 && B != 6)) refuse("frequency: shape [Q, B] needs Q >= 2 and B = 3 or 6");
  d.q = f.read_doubles("q", {Q, 3}, true);
  d.distance = f.read_doubles("distance", {Q}, true);
  d.frequency = f.read_doubles("frequency", {Q, B}, true);
  d.group_velocity = f.read_doubles("group_velocity", {Q, B}, true);
  d.polarisation = f.read_ints("polarisation", {Q, B});
  d.corners = f.read_ints("corners", {H5File::any});
  d.corner_labels = split(f.read_string_attribute("labels", "/corners"));
  const std::size_t N = f.require_shape("gamma_z/q", {H5File::any})[0];
  d.gz_q = f.read_doubles("gamma_z/q", {N}, true);
  d.gz_frequency = f.read_doubles("gamma_z/frequency", {N, B}, true);
  d.gz_polarisation = f.read_ints("gamma_z/polarisation", {N, B});
  for (double v : d.frequency)
    if (v < 0) refuse("frequency: negative value " + std::to_string(v) + " Hz");
  for (const auto* codes : {&d.polarisation, &d.gz_polarisation})
    for (std::int64_t c : *codes)
      if (c < 0 || c > 2) refuse("polarisation: code " + std::to_string(c) + " (allowed: " + kCodes + ")");
  if (d.corners.size() < 2 || d.corner_labels.size() != d.corners.size())
    refuse("corners: " + std::to_string(d.corners.size()) + " corners and " + std::to_string(d.corner_labels.size()) +
           " labels (need at least 2, one label each)");
  for (std::size_t c = 0; c < d.corners.size(); ++c)
    if (d.corners[c] < 0 || d.corners[c] >= std::int64_t(Q) || (c > 0 && d.corners[c] <= d.corners[c - 1]))
      refuse("corners: index " + std::to_string(d.corners[c]) + " at position " + std::to_string(c) +
             " (indices must increase within [0, " + std::to_string(Q) + "))");
  d.P = read_closed_form(f, "closed_form/P");
  d.S = read_closed_form(f, "closed_form/S");
  if (!d.S && f.exists("closed_form")) d.s_absent = f.read_string_attribute("S_absent", "/closed_form");
  return d;
}

}  // namespace grainwave
