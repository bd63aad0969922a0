#include "grainwave/report.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "grainwave/version.hpp"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace grainwave {

namespace {

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8 | (unsigned char)in[i + 2];
    out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], t[v & 63]};
  }
  if (i + 1 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16;
    out += {t[v >> 18], t[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8;
    out += {t[v >> 18], t[(v >> 12) & 63], t[(v >> 6) & 63], '='};
  }
  return out;
}

std::string fmt(double v, const char* f = "%.4g") {
  if (std::isnan(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
  }
  fs::rename(tmp, path);
}

}  // namespace

json write_report(const Case& c, const json& s, const fs::path& dir, const std::vector<fs::path>& figures) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto get = [&](std::initializer_list<const char*> path) {
    const json* j = &s;
    for (auto k : path) {
      if (!j->is_object() || !j->contains(k)) return nan;
      j = &(*j)[k];
    }
    return j->is_number() ? j->get<double>() : nan;
  };
  const bool P = c.pulse.source.polarisation == Polarisation::P;
  // A slope through fewer than 3 mean-wavenumber points is no measurement.
  const double pulse_speed =
      get({"pulse", "analysis", "wave_speed_points"}) >= 3 ? get({"pulse", "analysis", "wave_speed_m_s"}) : nan;
  double pulse_edge = nan;
  if (s.contains("pulse") && s["pulse"].contains("analysis")) {
    pulse_edge = c.analysis.cutoff_f_max;
    for (auto& g : s["pulse"]["analysis"]["gaps"])
      if (g["lo_khz"].get<double>() > 1.0) { pulse_edge = 1e3 * g["lo_khz"].get<double>(); break; }
  }
  struct Row { std::string name, unit; PaperValue paper; double pulse, modes, scale; };
  const std::vector<Row> rows = {
      {"coordination number C", "", c.paper.coordination, get({"packing", "coordination"}), nan, 1.0},
      {"highest transmitted frequency (layer spectrum, 1 % of peak)", "kHz", c.paper.highest_frequency_hz,
       get({"pulse", "analysis", "highest_frequency_hz"}), nan, 1e-3},
      {std::string(P ? "V_P" : "V_S") + ", slope of the mean wavenumber over " + fmt(c.analysis.speed_f_min / 1e3, "%g") +
           "-" + fmt(c.analysis.speed_f_max / 1e3, "%g") + " kHz",
       "m/s", c.paper.wave_speed_m_s, pulse_speed,
       get({"modes", P ? "P" : "S", "wave_speed_m_s"}), 1.0},
      {"sine fit: V = w0 h / 2", "m/s", PaperValue{}, get({"pulse", "analysis", "sine_fit", "speed_m_s"}), nan, 1.0},
      {"sine fit: f0", "kHz", PaperValue{}, get({"pulse", "analysis", "sine_fit", "f0_hz"}), nan, 1e-3},
      {"upper edge of the low-frequency transmission band", "kHz", c.paper.band_edge_hz, pulse_edge,
       1e3 * get({"modes", P ? "P" : "S", "band_edge_khz"}), 1e-3},
      {"clapping contacts", "", c.paper.clapping, get({"pulse", "clapping_contacts"}), nan, 1.0},
  };
  json table = json::array();
  std::ostringstream md;
  md << "# " << c.name << "\n\n" << c.description << "\n\n"
     << "Case `" << c.path << "`, grainwave " << version << ". Command: `" << s.value("command", std::string()) << "`.\n\n"
     << "Columns: the paper's value; this run's from the pulse (or the packing) and from the modes; the "
        "difference of the pulse's value (the modes' where the pulse has none) to the paper's.\n\n"
     << "| quantity | paper | pulse | modes | difference to the paper | verdict |\n| --- | --- | --- | --- | --- | --- |\n";
  for (const Row& r : rows) {
    const double pv = r.paper.value * r.scale, pu = r.pulse * r.scale, mo = r.modes * r.scale;
    const double measured = std::isnan(pu) ? mo : pu;
    std::string diff = "-", verdict = "no paper value";
    if (r.paper.given() && !std::isnan(measured)) {
      const double rel = (measured - pv) / pv;
      diff = fmt(100 * rel, "%+.1f %%");
      verdict = std::abs(rel) <= r.paper.tolerance ? "agrees (within " + fmt(100 * r.paper.tolerance, "%g") + " %)"
                                                   : "differs (tolerance " + fmt(100 * r.paper.tolerance, "%g") + " %)";
    }
    const std::string unit = r.unit.empty() ? "" : " " + r.unit;
    md << "| " << r.name << " | " << (r.paper.given() ? fmt(pv) + unit : "-") << " | "
       << (std::isnan(pu) ? "-" : fmt(pu) + unit) << " | " << (std::isnan(mo) ? "-" : fmt(mo) + unit) << " | " << diff
       << " | " << verdict << " |\n";
    table.push_back({{"quantity", r.name}, {"unit", r.unit}, {"paper", r.paper.given() ? json(pv) : json(nullptr)},
                     {"pulse", std::isnan(pu) ? json(nullptr) : json(pu)},
                     {"modes", std::isnan(mo) ? json(nullptr) : json(mo)}, {"verdict", verdict}});
  }
  md << "\nPulse: " << (P ? "P" : "S") << " velocity pulse v = " << c.pulse.source.velocity << " m/s on layer "
     << c.pulse.source.layer << ", T = " << c.pulse.duration << " s; analysis: " << to_string(c.analysis.window)
     << " window, " << to_string(c.analysis.space) << " transform in space, cut-off " << c.analysis.cutoff_factor
     << " x mean below " << c.analysis.cutoff_f_max / 1e3 << " kHz. Modes: " << c.modes.spectrum
     << " spectral function, band edge where the plane-wave dominance falls below " << c.modes.gap_threshold << ".\n";
  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset='utf-8'><title>" << c.name
       << "</title><style>body{font-family:sans-serif;max-width:1000px;margin:auto}table{border-collapse:collapse}"
          "td,th{border:1px solid #999;padding:4px 8px}img{max-width:100%}</style></head><body>\n";
  html << "<h1>" << c.name << "</h1><p>" << c.description << "</p><table><tr><th>quantity</th><th>paper</th><th>pulse"
       << "</th><th>modes</th><th>verdict</th></tr>\n";
  for (auto& r : table) {
    auto cell = [&](const json& v) { return v.is_null() ? std::string("-") : fmt(v.get<double>()); };
    html << "<tr><td>" << r["quantity"].get<std::string>() << "</td><td>" << cell(r["paper"]) << "</td><td>"
         << cell(r["pulse"]) << "</td><td>" << cell(r["modes"]) << "</td><td>" << r["verdict"].get<std::string>()
         << "</td></tr>\n";
  }
  html << "</table>\n";
  md << "\n## Figures\n\n";
  for (const auto& f : figures) {
    const std::string rel = fs::relative(f, dir).string();
    md << "![" << f.stem().string() << "](" << rel << ")\n\n";
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    html << "<h3>" << f.stem().string() << "</h3><img src='data:image/png;base64," << base64(bytes) << "'>\n";
  }
  html << "</body></html>\n";
  write_atomically(dir / "report.md", md.str());
  write_atomically(dir / "report.html", html.str());
  return table;
}

}  // namespace grainwave
