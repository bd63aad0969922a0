#include "grainwave/run/report.hpp"

#include "grainwave/util/escape.hpp"

#include <cmath>
#include <limits>
#include <utility>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "grainwave/fit/gaps.hpp"
#include "grainwave/io/atomic_file.hpp"
#include "grainwave/run/crystal_theory.hpp"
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

}  // namespace

namespace {

struct Row {
  std::string name, unit;
  PaperValue paper;
  double pulse, modes, scale;
};

/// What the report reads of a run's summary (absent parts give "-").
struct Measured {
  double coordination;
  const PulseSummary* pulse;
  const ModesSummary* modes;
};

Measured measured(const RunSummary& s) {
  return {s.packing ? s.packing->coordination : std::numeric_limits<double>::quiet_NaN(),
          s.pulse ? &*s.pulse : nullptr, s.modes ? &*s.modes : nullptr};
}

Measured measured(const EnsembleSummary& s) { return {s.coordination, &s.pulse, &s.modes}; }

/// A value of a sine fit, NaN when none was made (fewer than 3 ridge points).
double sine_value(const SineFitSummary& f, double SineFitSummary::*field) {
  return f.points >= 3 ? f.*field : std::numeric_limits<double>::quiet_NaN();
}

/// A row of the table of the crystal's theory beside the two routes.
struct TheoryRow {
  std::string name, unit;
  double theory, modes, pulse;
  PaperValue paper;
};

/// For each polarisation of the modes: f0 and V of the sine fit, its
/// residual, and the wave speed over the speed range; the theory of the
/// crystal (run/crystal_theory.hpp), the modes' and the pulse's (its own
/// polarisation only), in the units of the table.
std::vector<TheoryRow> theory_rows(const Case& c, const Measured& s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const PulseAnalysisSummary* an = s.pulse ? &s.pulse->analysis : nullptr;
  std::vector<TheoryRow> rows;
  for (const Polarisation pol : {Polarisation::P, Polarisation::S}) {
    const std::optional<ChainClosedForm> cf = crystal_closed_form(c, pol);
    const PolarisationSummary* mp = s.modes ? &s.modes->of(pol) : nullptr;
    const PulseAnalysisSummary* pa = an && pol == c.pulse.source.polarisation ? an : nullptr;
    const std::string p = name(pol);
    const double lo = c.analysis.speed_f_min, hi = c.analysis.speed_f_max;
    auto sine = [&](const PulseAnalysisSummary* a, const PolarisationSummary* m, double SineFitSummary::*field,
                    double scale) {
      return std::pair{a ? scale * sine_value(a->sine_fit, field) : nan,
                       m ? scale * sine_value(m->sine_fit, field) : nan};
    };
    const auto [f0_pulse, f0_modes] = sine(pa, mp, &SineFitSummary::f0_hz, 1e-3);
    const auto [v_pulse, v_modes] = sine(pa, mp, &SineFitSummary::speed_m_s, 1.0);
    const auto [r_pulse, r_modes] = sine(pa, mp, &SineFitSummary::residual, 1.0);
    rows.push_back({"sine fit f0, " + p, "kHz", cf ? 1e-3 * cf->f0 : nan, f0_modes, f0_pulse, PaperValue{}});
    rows.push_back({"sine fit V = w0 h / 2, " + p, "m/s", cf ? cf->speed : nan, v_modes, v_pulse, PaperValue{}});
    rows.push_back({"sine fit residual rms(w - fit) / w0, " + p, "", cf ? 0.0 : nan, r_modes, r_pulse, PaperValue{}});
    rows.push_back({"V_" + p + ", slope over " + fmt(lo / 1e3, "%g") + "-" + fmt(hi / 1e3, "%g") + " kHz", "m/s",
                    cf ? crystal_secant_speed(*cf, lo, hi) : nan,
                    mp ? fit::measured_speed(mp->wave_speed_m_s, mp->wave_speed_points) : nan,
                    pa ? fit::measured_speed(pa->wave_speed_m_s, pa->wave_speed_points) : nan,
                    pa ? c.paper.wave_speed_m_s : PaperValue{}});
  }
  return rows;
}

const char* const kTheoryTitle =
    "The crystal's closed forms (docs/theory.md section 9, for the case's radius, overlap, density and contact law) "
    "beside the modes (ridge of S(k, f)) and the pulse (ridge of the dispersion map), docs/theory.md section 13. "
    "The theory of the wave speed over a range is the secant slope of the sine law across it.";

/// The report's quantities of one run's summary, in the units of the table.
std::vector<Row> report_rows(const Case& c, const Measured& s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const PulseAnalysisSummary* an = s.pulse ? &s.pulse->analysis : nullptr;
  const PolarisationSummary* mp = s.modes ? &s.modes->of(c.pulse.source.polarisation) : nullptr;
  const double pulse_speed = an ? fit::measured_speed(an->wave_speed_m_s, an->wave_speed_points) : nan;
  const double pulse_edge = an ? fit::pulse_band_edge(an->gaps, c.analysis.cutoff_f_max) : nan;
  std::vector<Row> rows = {
      {"coordination number C", "", c.paper.coordination, s.coordination, nan, 1.0},
      {"highest transmitted frequency (layer spectrum, 1 % of peak)", "kHz", c.paper.highest_frequency_hz,
       an ? an->highest_frequency_hz : nan, nan, 1e-3},
      {std::string("V_") + name(c.pulse.source.polarisation) + ", slope of the mean wavenumber over " +
           fmt(c.analysis.speed_f_min / 1e3, "%g") + "-" + fmt(c.analysis.speed_f_max / 1e3, "%g") + " kHz",
       "m/s", c.paper.wave_speed_m_s, pulse_speed, mp ? mp->wave_speed_m_s : nan, 1.0},
      {"sine fit: V = w0 h / 2", "m/s", PaperValue{}, an ? an->sine_fit.speed_m_s : nan,
       mp ? sine_value(mp->sine_fit, &SineFitSummary::speed_m_s) : nan, 1.0},
      {"sine fit: f0", "kHz", PaperValue{}, an ? an->sine_fit.f0_hz : nan,
       mp ? sine_value(mp->sine_fit, &SineFitSummary::f0_hz) : nan, 1e-3},
      {"upper edge of the low-frequency transmission band", "kHz", c.paper.band_edge_hz, pulse_edge,
       mp ? 1e3 * mp->band_edge_khz : nan, 1e-3},
      {"clapping contacts", "", c.paper.clapping,
       s.pulse && s.pulse->run ? double(s.pulse->run->clapping_contacts) : nan, nan, 1.0},
  };
  for (Row& r : rows) {
    r.paper.value *= r.scale;
    r.pulse *= r.scale;
    r.modes *= r.scale;
  }
  return rows;
}

/// Difference and verdict of a measured value against the paper's.
std::pair<std::string, std::string> judge(const PaperValue& paper, double measured) {
  if (!paper.given() || std::isnan(measured)) return {"-", "no paper value"};
  const double rel = (measured - paper.value) / paper.value;
  const std::string tol = fmt(100 * paper.tolerance, "%g");
  return {fmt(100 * rel, "%+.1f %%"),
          std::abs(rel) <= paper.tolerance ? "agrees (within " + tol + " %)" : "differs (tolerance " + tol + " %)"};
}

std::string with_unit(double v, const std::string& unit) {
  return std::isnan(v) ? "-" : fmt(v) + (unit.empty() ? "" : " " + unit);
}

std::string with_spread(const Spread& s, const std::string& unit) {
  if (s.n == 0) return "-";
  // A spread at rounding level (realisations on one frequency grid) is zero.
  const double sd = s.sd <= 1e-12 * std::abs(s.mean) ? 0.0 : s.sd;
  return fmt(s.mean) + " ± " + fmt(sd, "%.2g") + (unit.empty() ? "" : " " + unit);
}

/// Markdown text (a case string, a table cell) as HTML: everything escaped
/// (util/escape.hpp), then `code` spans as <code>; nothing from the case or
/// the data can become markup.
std::string html_text(const std::string& markdown) {
  const std::string e = html_escape(markdown);
  std::string out;
  bool code = false;
  for (char ch : e) {
    if (ch == '`') {
      out += code ? "</code>" : "<code>";
      code = !code;
    } else {
      out += ch;
    }
  }
  if (code) out += "</code>";
  return out;
}

/// A second table of the report: a paragraph above it, its columns and cells.
struct ExtraTable {
  std::string title;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> cells;
};

/// `t` in Markdown and in HTML (every cell escaped).
void write_table(std::ostream& md, std::ostream& html, const ExtraTable& t) {
  md << t.title << "\n\n|";
  for (auto& col : t.columns) md << " " << col << " |";
  md << "\n|";
  for (std::size_t i = 0; i < t.columns.size(); ++i) md << " --- |";
  md << "\n";
  for (auto& row : t.cells) {
    md << "|";
    for (auto& cell : row) md << " " << cell << " |";
    md << "\n";
  }
  md << "\n";
  html << "<p>" << html_text(t.title) << "</p><table><tr>";
  for (auto& col : t.columns) html << "<th>" << html_text(col) << "</th>";
  html << "</tr>\n";
  for (auto& row : t.cells) {
    html << "<tr>";
    for (auto& cell : row) html << "<td>" << html_text(cell) << "</td>";
    html << "</tr>\n";
  }
  html << "</table>\n";
}

/// report.md and report.html from a header, a table of text cells, a second
/// table and the figures.
void write_documents(const Case& c, const fs::path& dir, const std::string& intro,
                     const std::vector<std::string>& columns, const std::vector<std::vector<std::string>>& cells,
                     const ExtraTable& extra, const std::string& footer, const std::vector<fs::path>& figures) {
  std::ostringstream md, html;
  md << "# " << c.name << "\n\n" << c.description << "\n\n" << intro << "\n\n|";
  for (auto& col : columns) md << " " << col << " |";
  md << "\n|";
  for (std::size_t i = 0; i < columns.size(); ++i) md << " --- |";
  md << "\n";
  for (auto& row : cells) {
    md << "|";
    for (auto& cell : row) md << " " << cell << " |";
    md << "\n";
  }
  md << "\n";
  html << "<!doctype html><html><head><meta charset='utf-8'><title>" << html_escape(c.name)
       << "</title><style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}"
          "td,th{border:1px solid #999;padding:4px 8px}img{max-width:100%}</style></head><body>\n"
       << "<h1>" << html_escape(c.name) << "</h1><p>" << html_text(c.description) << "</p><p>" << html_text(intro)
       << "</p><table><tr>";
  for (auto& col : columns) html << "<th>" << html_text(col) << "</th>";
  html << "</tr>\n";
  for (auto& row : cells) {
    html << "<tr>";
    for (auto& cell : row) html << "<td>" << html_text(cell) << "</td>";
    html << "</tr>\n";
  }
  html << "</table>\n";
  write_table(md, html, extra);
  md << footer << "\n";
  html << "<p>" << html_text(footer) << "</p>\n";
  md << "\n## Figures\n\n";
  for (const auto& f : figures) {
    const std::string rel = fs::relative(f, dir).string();
    md << "![" << f.stem().string() << "](" << rel << ")\n\n";
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    html << "<h3>" << html_escape(f.stem().string()) << "</h3><img src='data:image/png;base64," << base64(bytes) << "'>\n";
  }
  html << "</body></html>\n";
  write_text_atomically(dir / "report.md", md.str());
  write_text_atomically(dir / "report.html", html.str());
}

std::string settings(const Case& c) {
  std::ostringstream s;
  s << "Pulse: " << name(c.pulse.source.polarisation) << " velocity pulse v = " << c.pulse.source.velocity << " m/s on layer "
    << c.pulse.source.layer << ", T = " << c.pulse.duration << " s; analysis: " << to_string(c.analysis.window)
    << " window, " << to_string(c.analysis.space) << " transform in space, cut-off " << c.analysis.cutoff_factor
    << " x mean below " << c.analysis.cutoff_f_max / 1e3 << " kHz. Modes: " << c.modes.spectrum
    << " spectral function, band edge where the plane-wave dominance falls below " << c.modes.gap_threshold << ".";
  return s.str();
}

/// The gaps of a run as text: the pulse's (no coefficient above the cut-off,
/// below the cut-off's frequency range) and the modes' (plane-wave dominance
/// below the threshold), in kHz.
std::string gaps_text(const Case& c, const Measured& s) {
  auto list = [](const std::vector<fit::Interval>& gaps) {
    std::string t;
    for (const fit::Interval& g : gaps) {
      if (!t.empty()) t += ", ";
      t += fmt(fit::khz(g.lo_hz), "%.1f") + "-" + fmt(fit::khz(g.hi_hz), "%.1f");
    }
    return t.empty() ? std::string("none") : t;
  };
  const Polarisation pol = c.pulse.source.polarisation;
  std::string t;
  if (s.pulse)
    t += "Gaps of the pulse (no coefficient above the cut-off): " + list(s.pulse->analysis.gaps) + " kHz. ";
  if (s.modes)
    t += "Gaps of the modes (" + std::string(name(pol)) + " plane-wave dominance below " +
         fmt(c.modes.gap_threshold, "%g") + "): " + list(s.modes->of(pol).transmission_gaps) + " kHz.";
  return t;
}

json null_or(double v) { return std::isnan(v) ? json(nullptr) : json(v); }

}  // namespace

Spread spread(const std::vector<double>& v) {
  Spread s;
  double sum = 0;
  for (double x : v)
    if (std::isfinite(x)) sum += x, ++s.n;
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  double var = 0;
  for (double x : v)
    if (std::isfinite(x)) var += (x - s.mean) * (x - s.mean);
  s.sd = s.n > 1 ? std::sqrt(var / (s.n - 1)) : 0.0;
  return s;
}

namespace {

/// The theory table of an ensemble: mean ± sd over the realisations of the
/// modes and the pulse, and the values on the averages; its rows are added
/// to `table` (summary.json "report", "table": "theory").
ExtraTable ensemble_theory_table(const Case& c, const EnsembleSummary& s, const std::vector<RunSummary>& realisations,
                                 json& table) {
  std::vector<std::vector<TheoryRow>> per;
  for (const RunSummary& r : realisations) per.push_back(theory_rows(c, measured(r)));
  const std::vector<TheoryRow> average = theory_rows(c, measured(s));
  ExtraTable extra{kTheoryTitle,
                   {"quantity", "theory (crystal)", "modes (mean ± sd)", "pulse (mean ± sd)", "modes, averaged S(k, f)",
                    "pulse, coherent average", "paper"},
                   {}};
  for (std::size_t q = 0; q < average.size(); ++q) {
    std::vector<double> pu, mo;
    for (auto& rows : per) pu.push_back(rows[q].pulse), mo.push_back(rows[q].modes);
    const Spread sp = spread(pu), sm = spread(mo);
    const TheoryRow& a = average[q];
    extra.cells.push_back({a.name, with_unit(a.theory, a.unit), with_spread(sm, a.unit), with_spread(sp, a.unit),
                           with_unit(a.modes, a.unit), with_unit(a.pulse, a.unit),
                           a.paper.given() ? with_unit(a.paper.value, a.unit) : "-"});
    table.push_back({{"quantity", a.name}, {"unit", a.unit}, {"table", "theory"}, {"theory", null_or(a.theory)},
                     {"modes", null_or(sm.mean)}, {"modes_sd", sm.n ? json(sm.sd) : json(nullptr)}, {"modes_n", sm.n},
                     {"pulse", null_or(sp.mean)}, {"pulse_sd", sp.n ? json(sp.sd) : json(nullptr)}, {"pulse_n", sp.n},
                     {"modes_average_spectrum", null_or(a.modes)}, {"pulse_coherent_average", null_or(a.pulse)},
                     {"paper", a.paper.given() ? json(a.paper.value) : json(nullptr)}});
  }
  return extra;
}

}  // namespace

json write_report(const Case& c, const RunSummary& s, const fs::path& dir, const std::vector<fs::path>& figures) {
  json table = json::array();
  std::vector<std::vector<std::string>> cells;
  for (const Row& r : report_rows(c, measured(s))) {
    const double measured = std::isnan(r.pulse) ? r.modes : r.pulse;
    const auto [diff, verdict] = judge(r.paper, measured);
    cells.push_back({r.name, r.paper.given() ? with_unit(r.paper.value, r.unit) : "-", with_unit(r.pulse, r.unit),
                     with_unit(r.modes, r.unit), diff, verdict});
    table.push_back({{"quantity", r.name}, {"unit", r.unit}, {"paper", r.paper.given() ? json(r.paper.value) : json(nullptr)},
                     {"pulse", null_or(r.pulse)}, {"modes", null_or(r.modes)}, {"verdict", verdict}});
  }
  ExtraTable extra{kTheoryTitle, {"quantity", "theory (crystal)", "modes", "pulse", "paper"}, {}};
  for (const TheoryRow& r : theory_rows(c, measured(s))) {
    extra.cells.push_back({r.name, with_unit(r.theory, r.unit), with_unit(r.modes, r.unit), with_unit(r.pulse, r.unit),
                           r.paper.given() ? with_unit(r.paper.value, r.unit) : "-"});
    table.push_back({{"quantity", r.name}, {"unit", r.unit}, {"table", "theory"}, {"theory", null_or(r.theory)},
                     {"modes", null_or(r.modes)}, {"pulse", null_or(r.pulse)},
                     {"paper", r.paper.given() ? json(r.paper.value) : json(nullptr)}});
  }
  write_documents(c, dir,
                  "Case `" + c.path + "`, grainwave " + std::string(version) + ". Command: `" +
                      s.header.command +
                      "`.\n\nColumns: the paper's value; this run's from the pulse (or the packing) and from the modes; "
                      "the difference of the pulse's value (the modes' where the pulse has none) to the paper's.",
                  {"quantity", "paper", "pulse", "modes", "difference to the paper", "verdict"}, cells, extra,
                  gaps_text(c, measured(s)) + "\n\n" + settings(c),
                  figures);
  return table;
}

json write_ensemble_report(const Case& c, const EnsembleSummary& s, const std::vector<RunSummary>& realisations,
                           const fs::path& dir, const std::vector<fs::path>& figures) {
  std::vector<std::vector<Row>> per;
  for (const RunSummary& r : realisations) per.push_back(report_rows(c, measured(r)));
  const std::vector<Row> average = report_rows(c, measured(s));  // coherent pulse average, averaged spectral function
  json table = json::array();
  std::vector<std::vector<std::string>> cells;
  for (std::size_t q = 0; q < average.size(); ++q) {
    std::vector<double> pu, mo;
    for (auto& rows : per) pu.push_back(rows[q].pulse), mo.push_back(rows[q].modes);
    const Spread sp = spread(pu), sm = spread(mo);
    const Row& a = average[q];
    const double measured = sp.n > 0 ? sp.mean : sm.mean;
    const auto [diff, verdict] = judge(a.paper, measured);
    cells.push_back({a.name, a.paper.given() ? with_unit(a.paper.value, a.unit) : "-", with_spread(sp, a.unit),
                     with_spread(sm, a.unit), q == 0 ? "-" : with_unit(a.pulse, a.unit), with_unit(a.modes, a.unit), diff,
                     verdict});
    table.push_back({{"quantity", a.name}, {"unit", a.unit},
                     {"paper", a.paper.given() ? json(a.paper.value) : json(nullptr)},
                     {"pulse", null_or(sp.mean)}, {"pulse_sd", sp.n ? json(sp.sd) : json(nullptr)}, {"pulse_n", sp.n},
                     {"modes", null_or(sm.mean)}, {"modes_sd", sm.n ? json(sm.sd) : json(nullptr)}, {"modes_n", sm.n},
                     {"pulse_coherent_average", q == 0 ? json(nullptr) : null_or(a.pulse)},
                     {"modes_average_spectrum", null_or(a.modes)}, {"verdict", verdict}});
  }
  const ExtraTable extra = ensemble_theory_table(c, s, realisations, table);
  std::string seeds;
  for (auto seed : c.packing.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(seed);
  write_documents(
      c, dir,
      "Case `" + c.path + "`, grainwave " + std::string(version) + ". Command: `" + s.header.command +
          "`. Ensemble of " + std::to_string(realisations.size()) + " realisations (seeds " + seeds +
          "); each has its own report in seed-N/.\n\nColumns: the paper's value; the mean ± sample standard deviation "
          "over the realisations from the pulse (or the packing) and from the modes; the same quantity measured "
          "once on the ensemble average (the coherent average of the recorded signals, and the average of the "
          "spectral functions); the difference of the realisations' mean (pulse, else modes) to the paper's and "
          "the verdict on it.",
      {"quantity", "paper", "pulse (mean ± sd)", "modes (mean ± sd)", "pulse, coherent average",
       "modes, averaged S(k, f)", "difference to the paper", "verdict"},
      cells, extra,
      "On the ensemble averages: " + gaps_text(c, measured(s)) + "\n\n" + settings(c) +
          " The figures are drawn from the ensemble averages; each realisation's gaps are in its own report.",
      figures);
  return table;
}

}  // namespace grainwave
