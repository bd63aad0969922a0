#include "grainwave/run/figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "grainwave/core/polarisation.hpp"
#include "grainwave/io/atomic_file.hpp"
#include "grainwave/util/escape.hpp"
#include "grainwave/util/process.hpp"
#include "grainwave/io/analysis_file.hpp"
#include "grainwave/io/dispersion_file.hpp"
#include "grainwave/io/modes_file.hpp"
#include "grainwave/io/pulse_file.hpp"
#include "grainwave/util/errors.hpp"
#include "grainwave/run/case.hpp"

namespace fs = std::filesystem;

namespace grainwave {

namespace {

/// Top of the frequency axis of the pulse figures (the paper's Figs. 2-4).
constexpr double kPlotMaxHz = 70e3;

/// One PNG: a gnuplot script FIG/SCRIPT that draws FIG/PNG from data files
/// written beside it.  script() starts with the terminal and output lines;
/// draw() writes the script and runs gnuplot on it.
class GnuplotFigure {
 public:
  GnuplotFigure(const fs::path& fig, const std::string& script, const std::string& png, int width = 900,
                int height = 650)
      : fig_(fig), script_(fig / script), png_(fig / png), width_(width), height_(height) {}

  /// FIG/NAME (a data file of this or another figure).
  fs::path file(const std::string& name) const { return fig_ / name; }
  /// Writes FIG/NAME through `write` (atomically); returns its path.
  fs::path data(const std::string& name, const std::function<void(std::ostream&)>& write) const {
    write_file_atomically(file(name), write);
    return file(name);
  }
  std::ostream& script() { return text_; }

  /// Writes the script, runs gnuplot on it (its messages go to SCRIPT.log)
  /// and returns the PNG.
  fs::path draw() {
    // gnuplot draws into a temporary beside the PNG, moved into place when it
    // succeeded: a killed or failed run leaves no half-drawn figure.  The
    // script names its files relative to FIG, where gnuplot runs: no path
    // (which may hold any character) ever appears in the script.
    TemporaryFile png(png_);
    std::ostringstream head;
    head << "set terminal pngcairo size " << width_ << "," << height_ << " font 'Sans,11'\nset output '"
         << png.path().filename().string() << "'\n";
    write_text_atomically(script_, head.str() + text_.str());
    const fs::path log = script_.string() + ".log";
    fs::remove(log);
    if (!run_program({"gnuplot", script_.filename().string()}, fig_, log).ok()) {
      std::ifstream in(log);
      const std::string text((std::istreambuf_iterator<char>(in)), {});
      throw std::runtime_error("gnuplot failed on " + script_.string() +
                               (text.empty() ? " (is gnuplot installed? apt-get install gnuplot-nox)" : ": " + text));
    }
    png.commit();
    return png_;
  }

  /// Throws unless a gnuplot is on the PATH.
  static void require_gnuplot() {
    if (!program_available("gnuplot"))
      throw std::runtime_error("figures need gnuplot (Debian package gnuplot-nox; scripts/setup.sh installs it)");
  }

 private:
  fs::path fig_, script_, png_;
  int width_, height_;
  std::ostringstream text_;
};

/// Matrix data for `plot ... matrix nonuniform`: first row = x values,
/// first column = y values.  a is [ny][nx] row-major.
void write_matrix(const fs::path& path, const std::vector<double>& x, const std::vector<double>& y,
                  const std::vector<double>& a, double scale_y = 1.0, double scale_x = 1.0) {
  if (a.size() != x.size() * y.size())
    throw std::logic_error(path.string() + ": matrix of " + std::to_string(a.size()) + " values for " +
                           std::to_string(y.size()) + " x " + std::to_string(x.size()) + " axes");
  write_file_atomically(path, [&](std::ostream& out) {
    out << x.size();
    for (double v : x) out << " " << v * scale_x;
    out << "\n";
    for (std::size_t r = 0; r < y.size(); ++r) {
      out << y[r] * scale_y;
      for (std::size_t c = 0; c < x.size(); ++c) out << " " << a[r * x.size() + c];
      out << "\n";
    }
  });
}

/// Text for inside a gnuplot '...' string in enhanced mode: _ ^ @ & ~ { }
/// escaped (they would be markup), ' doubled and control characters made
/// spaces (gnuplot_string of util/escape.hpp without its quotes), so that
/// nothing from a case or a file can end the string or the command.
std::string gnuplot_text(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (ch == '_' || ch == '^' || ch == '@' || ch == '&' || ch == '~' || ch == '{' || ch == '}') out += '\\';
    out += ch;
  }
  const std::string quoted = gnuplot_string(out);
  return quoted.substr(1, quoted.size() - 2);
}

/// The grey image lines shared by the (k, w) and (layer, f) maps.
const char* const kGreyLogPalette = "set palette gray negative\nset logscale cb\nset format cb '10^{%L}'\n";

/// The crystal's Gamma-Z Bloch branches (dispersion.h5 gamma_z/) as thin
/// labelled lines over a (k [rad/m], w [rad/s]) image: writes
/// FIG/bloch_gamma_z.dat and returns the plot clauses to append (", ...");
/// empty without dispersion.h5.
std::string bloch_overlay(const GnuplotFigure& g, const std::optional<DispersionFile>& d) {
  if (!d) return "";
  const std::size_t B = d->branches, N = d->gz_q.size();
  const fs::path data = g.data("bloch_gamma_z.dat", [&](std::ostream& out) {
    for (std::size_t b = 0; b < B; ++b) {
      for (std::size_t i = 0; i < N; ++i) out << d->gz_q[i] << " " << 2 * M_PI * d->gz_frequency[i * B + b] << "\n";
      out << "\n\n";
    }
  });
  std::string clauses;
  bool titled[3] = {false, false, false};
  for (std::size_t b = 0; b < B; ++b) {
    const std::int64_t code = d->gz_polarisation[(N / 2) * B + b];  // the branch's polarisation half way to Z
    const char* colour = code == 0 ? "red" : code == 1 ? "blue" : "dark-green";
    clauses += ", '" + data.filename().string() + "' index " + std::to_string(b) + " w l lw 1 lc rgb '" + colour + "' " +
               (titled[code] ? std::string("notitle")
                             : std::string("title 'crystal ") + polarisation_code_name(code) + " (Bloch, Gamma-Z)'");
    titled[code] = true;
  }
  return clauses;
}

/// The crystal's branches along the q path (dispersion.h5), coloured by the
/// dominant motion of each band's eigenvector: P (u_z), S (u_x, u_y), R (rotations).
fs::path dispersion_bands(const DispersionFile& d, const fs::path& fig, const std::string& title) {
  const std::size_t Q = d.q_count, B = d.branches;
  GnuplotFigure g(fig, "dispersion_bands.gp", "dispersion_bands.png", 1100, 650);
  const fs::path data = g.data("dispersion_bands.dat", [&](std::ostream& out) {
    for (std::size_t b = 0; b < B; ++b) {
      for (std::size_t i = 0; i < Q; ++i)
        out << d.distance[i] << " " << d.frequency[i * B + b] / 1e3 << " " << d.polarisation[i * B + b] << "\n";
      out << "\n";
    }
  });
  std::string tics;
  for (std::size_t c = 0; c < d.corners.size(); ++c) {
    const std::string& l = d.corner_labels[c];
    tics += (c ? ", '" : "'") + (l == "G" ? std::string("{/Symbol G}") : gnuplot_text(l)) + "' " +
            std::to_string(d.distance[std::size_t(d.corners[c])]);
  }
  const std::string f = data.filename().string();
  g.script() << "set title '" << title << ": Bloch branches of the crystal'\n"
             << "set label 1 '" << gnuplot_text(d.law) << "' at screen 0.01, screen 0.03 font 'Sans,9'\n"
             << "set bmargin 5\n"
             << "set xlabel 'wavevector along the path (corners of the Brillouin zone)'\nset ylabel 'frequency f [kHz]'\n"
             << "set xtics (" << tics << ")\nset grid xtics lt 1 lc rgb 'gray50'\nset xrange [0:"
             << d.distance.back() << "]\nset yrange [0:*]\nset key outside right top\n"
             << "plot '" << f << "' u 1:2 w l lw 1 lc rgb 'gray70' title 'branch', "
             << "'" << f << "' u 1:($3 == 0 ? $2 : 1/0) w p pt 7 ps 0.35 lc rgb 'red' title 'P (u_z dominant)', "
             << "'" << f << "' u 1:($3 == 1 ? $2 : 1/0) w p pt 7 ps 0.35 lc rgb 'blue' title 'S (u_x, u_y dominant)', "
             << "'" << f << "' u 1:($3 == 2 ? $2 : 1/0) w p pt 7 ps 0.35 lc rgb 'dark-green' title 'R (rotations dominant)'\n";
  return g.draw();
}

/// Fig. 2: the stress at one layer against time, and its power spectrum.
fs::path fig2_stress_spectrum(const fs::path& dir, const PulseResult& pulse, const AnalysisFile& an, const fs::path& fig,
                              const std::string& title) {
  const auto& time = pulse.time;
  const std::string& quantity = an.quantity;
  // The stress shown is sigma_xz when that is the analysed quantity, else sigma_zz.
  const bool xz = parse<Quantity>(quantity) == Quantity::sigma_xz;
  const auto& sig = xz ? pulse.sigma_xz : pulse.sigma_zz;
  const auto& stat = xz ? pulse.sigma_xz_static : pulse.sigma_zz_static;
  const std::size_t L = std::size_t(pulse.n_layers);
  const int layer = an.spectrum_layer;  // in [0, layers of analysis.h5), checked by read_analysis_h5
  if (layer >= pulse.n_layers)
    throw InputError((dir / "analysis.h5").string() + ": attribute layer = " + std::to_string(layer) + " of /spectrum is outside the " +
                     std::to_string(L) + " layers of " + (dir / "pulse.h5").string());
  const double ref = stat[std::size_t(layer)] != 0 ? stat[std::size_t(layer)] : 1.0;
  GnuplotFigure g(fig, "fig2.gp", "fig2_stress_and_spectrum.png", 1200, 500);
  const fs::path st = g.data("stress_time.dat", [&](std::ostream& d) {
    for (std::size_t s = 0; s < time.size(); ++s) d << time[s] * 1e3 << " " << sig[s * L + std::size_t(layer)] / ref << "\n";
  });
  const auto& f = an.spectrum.frequency;
  const auto& a = an.spectrum.amplitude;
  const fs::path sp = g.data("spectrum.dat", [&](std::ostream& d) {
    for (std::size_t k = 0; k < f.size(); ++k) d << f[k] / 1e3 << " " << a[k] * a[k] << "\n";
  });
  g.script() << "set multiplot layout 1,2 title '" << title << ": layer " << layer << "'\n"
             << "set xlabel 'time t [ms]'\nset ylabel '" << gnuplot_text(quantity) << " / " << gnuplot_text(quantity)
             << "^0'\nset grid\n"
             << "plot '" << st.filename().string() << "' w l lw 1 lc rgb 'black' notitle\n"
             << "set xlabel 'frequency f [kHz]'\nset ylabel 'power |FFT|^2 (unnormalised) ["
             << gnuplot_text(an.unit) << "^2]'\nset logscale y\nset xrange [0:" << kPlotMaxHz / 1e3 << "]\n"
             << "plot '" << sp.filename().string() << "' w l lw 1 lc rgb 'black' notitle\nunset multiplot\n";
  return g.draw();
}

/// Fig. 3: the frequency-space diagram (darkness = amplitude).
fs::path fig3_frequency_space(const AnalysisFile& an, const fs::path& fig, const std::string& title) {
  const auto& f = an.frequency_map.frequency;
  const auto& a = an.frequency_map.amplitude;
  const std::vector<std::size_t> shape = {an.frequency_map.n_freq, std::size_t(an.frequency_map.n_layers)};
  std::vector<double> layers(shape[1]);
  for (std::size_t l = 0; l < layers.size(); ++l) layers[l] = double(l);
  GnuplotFigure g(fig, "fig3.gp", "fig3_frequency_space.png");
  write_matrix(g.file("frequency_map.dat"), layers, f, a, 1e-3);
  g.script() << "set title '" << title << ": frequency-space diagram (darker = larger |FFT|)'\n"
             << "set xlabel 'layer'\nset ylabel 'frequency f [kHz]'\nset yrange [0:" << kPlotMaxHz / 1e3
             << "]\nset xrange [0:" << shape[1] - 1 << "]\n"
             << kGreyLogPalette << "set cblabel '|FFT| (unnormalised) [" << gnuplot_text(an.unit) << "]'\n"
             << "plot '" << g.file("frequency_map.dat").filename().string() << "' matrix nonuniform with image notitle\n";
  return g.draw();
}

/// Fig. 4: the dispersion map, the mean wavenumbers (white dots).  Its data
/// files are also the left half of compare_dispersion.
fs::path fig4_dispersion(const AnalysisFile& an, const fs::path& fig, const std::string& title,
                         const std::optional<DispersionFile>& bloch) {
  const auto& f = an.dispersion.frequency;
  const auto& k = an.dispersion.wavenumber;
  const auto& a = an.dispersion.amplitude;
  GnuplotFigure g(fig, "fig4.gp", "fig4_dispersion.png");
  write_matrix(g.file("dispersion.dat"), k, f, a, 2 * M_PI);
  const auto& mf = an.mean_wavenumber.frequency;
  const auto& mk = an.mean_wavenumber.k_mean;
  const fs::path mean_k = g.data("mean_k.dat", [&](std::ostream& d) {
    for (std::size_t m = 0; m < mf.size(); ++m)
      if (!std::isnan(mk[m])) d << mk[m] << " " << 2 * M_PI * mf[m] << "\n";
  });
  g.script() << "set title '" << title << ": dispersion (darker = larger |2D FFT|; dots: cut-off mean k)'\n"
             << "set xlabel 'wavenumber k [rad/m]'\nset ylabel 'angular frequency {/Symbol w} [rad/s]'\n"
             << "set yrange [0:" << 2 * M_PI * kPlotMaxHz << "]\nset xrange [0:" << k.back() << "]\n"
             << kGreyLogPalette << "set cblabel '|2D FFT| (unnormalised) [" << gnuplot_text(an.unit) << "]'\n"
             << "plot '" << g.file("dispersion.dat").filename().string() << "' matrix nonuniform with image notitle, '"
             << mean_k.filename().string() << "' w p pt 7 ps 0.6 lc rgb 'white' title 'mean k (cut-off)'"
             << bloch_overlay(g, bloch) << "\n";
  return g.draw();
}

/// What the modes figures share: the bins, the k values, and the
/// polarisation of the pulse analysed beside them.
struct ModesData {
  std::vector<double> f, dos, k;
  std::string pol;             ///< "P" or "S"
  std::vector<double> S;       ///< S(k, f) of `pol`, [nk][nbins]
  std::vector<std::size_t> shape;
};

/// S when the pulse beside the modes analysed an x component (sigma_xz,
/// u_x, v_x), else P.
Polarisation analysed_polarisation(const std::optional<AnalysisFile>& an) {
  if (!an) return Polarisation::P;
  const auto q = parse<Quantity>(an->quantity);
  const bool x = q == Quantity::sigma_xz || q == Quantity::u_x || q == Quantity::v_x;
  return x ? Polarisation::S : Polarisation::P;
}

/// modes.h5 read and checked (read_modes_spectra): S is [nk][nbins].
ModesData read_modes_data(const fs::path& modes, const std::optional<AnalysisFile>& an) {
  ModesSpectra s = read_modes_spectra(modes.string());
  ModesData m;
  const Polarisation pol = analysed_polarisation(an);
  m.pol = name(pol);
  m.shape = {s.k.size(), s.frequency.size()};
  m.S = pol == Polarisation::P ? std::move(s.S_P) : std::move(s.S_S);
  m.f = std::move(s.frequency);
  m.dos = std::move(s.dos);
  m.k = std::move(s.k);
  return m;
}

/// The DOS above the plane-wave dominance, with the gaps shaded: red where
/// the dominance is below the threshold (no transmission), blue where the
/// DOS is zero (no modes).
fs::path modes_dos(const fs::path& modes, const ModesData& m, const fs::path& fig, const std::string& title) {
  const auto& f = m.f;
  const std::optional<ModesDominance> dominance_read = read_modes_dominance(modes.string(), *parse_polarisation(m.pol));
  const bool have_dominance = dominance_read.has_value();
  const std::vector<double> r = have_dominance ? dominance_read->dominance : std::vector<double>{};
  const double threshold = have_dominance ? dominance_read->threshold : 0.1;
  const std::size_t n_dominance = have_dominance ? f.size() : 0;  // empty files without a dominance
  GnuplotFigure g(fig, "dos.gp", "modes_dos.png", 1000, 650);
  const fs::path dos = g.data("dos.dat", [&](std::ostream& d) {
    for (std::size_t b = 0; b < f.size(); ++b) d << f[b] / 1e3 << " " << m.dos[b] * 1e3 << "\n";
  });
  const fs::path dominance = g.data("dominance.dat", [&](std::ostream& d) {
    for (std::size_t b = 0; b < n_dominance; ++b) d << f[b] / 1e3 << " " << r[b] << "\n";
  });
  const fs::path gaps = g.data("gaps.dat", [&](std::ostream& d) {
    for (std::size_t b = 0; b < n_dominance; ++b)
      d << f[b] / 1e3 << " " << (r[b] < threshold ? 1 : 0) << " " << (m.dos[b] <= 0 ? 1 : 0) << "\n";
  });
  const double width = f.size() > 1 ? (f[1] - f[0]) / 1e3 : 1.0;
  g.script() << "set multiplot layout 2,1 title '" << title << ": modes'\n"
             << "set xlabel 'frequency f [kHz]'\nset ylabel 'DOS [modes/kHz]'\nset grid\nset xrange [0:" << f.back() / 1e3 << "]\n"
             << "set style fill transparent solid 0.25 noborder\nset boxwidth " << width << " absolute\n"
             << "stats '" << dos.filename().string() << "' u 2 nooutput\nymax = STATS_max * 1.05\nset yrange [0:ymax]\n"
             << "plot '" << gaps.filename().string() << "' u 1:($2 * ymax) w boxes lc rgb 'red' title 'no plane-wave transmission (dominance < " << threshold << ")', "
             << "'" << gaps.filename().string() << "' u 1:($3 * ymax) w boxes lc rgb 'blue' title 'no modes (DOS = 0)', "
             << "'" << dos.filename().string() << "' w l lc rgb 'black' title 'DOS'\n"
             << "set ylabel '" << m.pol << " plane-wave dominance'\nset yrange [0:1.05]\n"
             << "plot '" << gaps.filename().string() << "' u 1:($2 * 1.05) w boxes lc rgb 'red' notitle, "
             << "'" << dominance.filename().string() << "' w l lc rgb 'black' title 'max_k S / sum_k S', " << threshold << " w l dt 2 lc rgb 'red' title 'threshold'\n"
             << "unset multiplot\n";
  return g.draw();
}

/// The spectral function S(k, f) of the modes as a (k, w) image.
fs::path modes_spectral_function(const ModesData& m, const fs::path& fig, const std::string& title,
                                 const std::optional<DispersionFile>& bloch) {
  // S(k, f): rows k, columns f -> transpose to rows f for the image.
  const auto& shape = m.shape;
  std::vector<double> t(shape[0] * shape[1]);
  for (std::size_t r = 0; r < shape[0]; ++r)
    for (std::size_t c = 0; c < shape[1]; ++c) t[c * shape[0] + r] = std::max(m.S[r * shape[1] + c], 1e-12);
  GnuplotFigure g(fig, "spectral.gp", "modes_spectral_function.png");
  const fs::path data = g.file("spectral_" + m.pol + ".dat");
  write_matrix(data, m.k, m.f, t, 2 * M_PI);
  g.script() << "set title '" << title << ": spectral function S(k, f), " << m.pol << " (darker = larger)'\n"
             << "set xlabel 'wavenumber k [rad/m]'\nset ylabel 'angular frequency {/Symbol w} [rad/s]'\n"
             << "set yrange [0:" << 2 * M_PI * m.f.back() << "]\nset xrange [0:" << m.k.back() << "]\n"
             << kGreyLogPalette << "set cbrange [" << 1e-9 << ":*]\nset cblabel 'S [1/Hz]'\n"
             << "plot '" << data.filename().string() << "' matrix nonuniform with image notitle" << bloch_overlay(g, bloch)
             << "\n";
  return g.draw();
}

/// Participation ratio against frequency of the modes that were computed:
/// all of them for a full spectrum, else the window; nothing without either.
std::optional<fs::path> participation(const fs::path& modes, const fs::path& fig, const std::string& title) {
  bool full = false;
  if (const std::optional<ModeList> list = read_mode_list(modes.string(), &full)) {
    const std::string group = full ? "full" : "window";
    const auto& mf = list->frequency;
    const auto& pr = list->participation_ratio;
    GnuplotFigure g(fig, "participation.gp", "modes_participation_ratio.png", 900, 500);
    const fs::path data = g.data("participation.dat", [&](std::ostream& d) {
      for (std::size_t i = 0; i < mf.size(); ++i) d << mf[i] / 1e3 << " " << pr[i] << "\n";
    });
    g.script() << "set title '" << title << ": participation ratio of the " << (group == "full" ? "modes" : "window modes") << "'\n"
               << "set xlabel 'frequency f [kHz]'\nset ylabel 'participation ratio (sum_i A_i)^2 / (N sum_i A_i^2)'\nset yrange [0:1]\nset grid\n"
               << "plot '" << data.filename().string() << "' w p pt 7 ps 0.5 lc rgb 'black' notitle\n";
    return g.draw();
  }
  return std::nullopt;
}

/// The participation ratio per frequency bin by spectrum slicing
/// (participation/* of modes.h5): each bin's mean PR with its standard
/// error over the PR of every mode found; nothing without the group.
std::optional<fs::path> participation_per_bin(const fs::path& modes, const fs::path& fig, const std::string& title) {
  const std::optional<ModesParticipation> p = read_modes_participation(modes.string());
  if (!p) return std::nullopt;
  GnuplotFigure g(fig, "participation_bins.gp", "modes_participation_bins.png", 900, 500);
  const fs::path dots = g.data("participation_modes.dat", [&](std::ostream& d) {
    for (std::size_t i = 0; i < p->frequency_hz.size(); ++i) d << p->frequency_hz[i] / 1e3 << " " << p->pr[i] << "\n";
  });
  const fs::path bins = g.data("participation_bins.dat", [&](std::ostream& d) {
    for (std::size_t b = 0; b < p->mean_pr.size(); ++b)
      if (std::isfinite(p->mean_pr[b]))
        d << 0.5 * (p->edges_hz[b] + p->edges_hz[b + 1]) / 1e3 << " " << p->mean_pr[b] << " "
          << (std::isfinite(p->stderr_pr[b]) ? p->stderr_pr[b] : 0.0) << "\n";
  });
  g.script() << "set title '" << title << ": participation ratio per bin (" << gnuplot_text(p->estimator) << ")'\n"
             << "set xlabel 'frequency f [kHz]'\nset ylabel 'participation ratio'\nset yrange [0:1]\nset grid\n"
             << "set xrange [" << p->edges_hz.front() / 1e3 << ":" << p->edges_hz.back() / 1e3 << "]\n"
             << "plot '" << dots.filename().string() << "' w p pt 7 ps 0.3 lc rgb 'gray60' title 'modes', '"
             << bins.filename().string() << "' u 1:2:3 w yerrorlines pt 7 ps 0.8 lc rgb 'black' "
             << "title 'mean per bin +- standard error'\n";
  return g.draw();
}

/// The pulse's dispersion map (fig4's data) beside the modes' S(k, f)
/// (modes_spectral_function's data), on the same axes.
fs::path compare_dispersion(const AnalysisFile& an, const ModesData& m, const fs::path& fig, const std::string& title) {
  GnuplotFigure g(fig, "compare.gp", "compare_dispersion.png", 1400, 600);
  const double wmax = 2 * M_PI * std::min(kPlotMaxHz, m.f.back());
  g.script() << "set multiplot layout 1,2 title '" << title << ": pulse (left) and modes (right)'\n"
             << "set xlabel 'wavenumber k [rad/m]'\nset ylabel 'angular frequency {/Symbol w} [rad/s]'\n"
             << "set yrange [0:" << wmax << "]\nset xrange [0:" << m.k.back() << "]\n"
             << kGreyLogPalette
             << "set title 'pulse: |2D FFT| of the layer signals; dots: cut-off mean k'\nset cblabel '|2D FFT| (unnormalised) [" << gnuplot_text(an.unit) << "]'\n"
             << "plot '" << g.file("dispersion.dat").filename().string() << "' matrix nonuniform with image notitle, '"
             << g.file("mean_k.dat").filename().string() << "' w p pt 7 ps 0.5 lc rgb 'white' notitle\n"
             << "set title 'modes: spectral function S(k, f), " << m.pol << "'\nset cblabel 'S [1/Hz]'\nset cbrange [1e-9:*]\n"
             << "plot '" << g.file("spectral_" + m.pol + ".dat").filename().string() << "' matrix nonuniform with image notitle\n"
             << "unset multiplot\n";
  return g.draw();
}

/// One velocity curve of the group-velocity figure: the ridge's group
/// velocity (with its error) and the crystal's closed form beside it.
struct VelocityCurve {
  std::string label;  ///< "modes P", "pulse S", ...
  RidgeVelocity v;
  double crystal_f0_hz, crystal_speed_m_s;  ///< NaN when the file has none
};

/// The curves the files of DIR hold: the modes' P and S, the pulse's.
std::vector<VelocityCurve> velocity_curves(const fs::path& dir, const std::optional<AnalysisFile>& an) {
  std::vector<VelocityCurve> curves;
  if (fs::exists(dir / "modes.h5"))
    for (const Polarisation p : {Polarisation::P, Polarisation::S})
      if (auto m = read_modes_velocity((dir / "modes.h5").string(), p))
        curves.push_back({std::string("modes ") + name(p), std::move(m->velocity), m->crystal_f0_hz,
                          m->crystal_speed_m_s});
  if (an && !an->velocity.k.empty())
    curves.push_back({std::string("pulse ") + name(analysed_polarisation(an)), an->velocity, an->crystal_f0_hz,
                      an->crystal_speed_m_s});
  return curves;
}

/// Group velocity dw/dk against frequency along the ridges (docs/theory.md
/// section 13), points with their error bars, beside the crystal's
/// (w0 h / 2) cos(k h / 2) = V sqrt(1 - (f / f0)^2); nothing without a ridge.
std::optional<fs::path> group_velocity_figure(const fs::path& dir, const std::optional<AnalysisFile>& an,
                                              const fs::path& fig, const std::string& title) {
  const std::vector<VelocityCurve> curves = velocity_curves(dir, an);
  if (curves.empty()) return std::nullopt;
  GnuplotFigure g(fig, "group_velocity.gp", "group_velocity.png", 1000, 650);
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c"};
  std::string plot;
  double v_max = 0.0, f_max = 0.0;
  std::string drawn;  // polarisations whose crystal curve is drawn
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const VelocityCurve& c = curves[i];
    std::string file = c.label;
    std::replace(file.begin(), file.end(), ' ', '_');
    const fs::path data = g.data("group_velocity_" + file + ".dat", [&](std::ostream& d) {
      d << "# frequency_khz group_velocity_m_s group_error_m_s phase_velocity_m_s\n";
      for (std::size_t j = 0; j < c.v.k.size(); ++j)
        if (std::isfinite(c.v.group[j]))
          d << c.v.frequency[j] / 1e3 << " " << c.v.group[j] << " " << c.v.group_error[j] << " " << c.v.phase[j] << "\n";
    });
    const std::string colour = colours[i % 3];
    plot += std::string(plot.empty() ? "" : ", ") + "'" + data.filename().string() + "' u 1:2:3 w yerrorbars pt 7 ps 0.5 lc rgb '" +
            colour + "' title '" + c.label + ": dw/dk of the ridge'";
    const char pol = c.label.back();
    if (!std::isfinite(c.crystal_f0_hz) || !std::isfinite(c.crystal_speed_m_s) || drawn.find(pol) != std::string::npos)
      continue;
    drawn += pol;
    v_max = std::max(v_max, c.crystal_speed_m_s);
    f_max = std::max(f_max, c.crystal_f0_hz);
    const fs::path theory = g.data("group_velocity_crystal_" + file + ".dat", [&](std::ostream& d) {
      d << "# frequency_khz group_velocity_m_s (crystal closed form)\n";
      for (int j = 0; j <= 400; ++j) {
        const double x = j / 400.0;
        d << x * c.crystal_f0_hz / 1e3 << " " << c.crystal_speed_m_s * std::sqrt(1.0 - x * x) << "\n";
      }
    });
    plot += ", '" + theory.filename().string() + "' w l lw 2 lc rgb '" + colour + "' title 'crystal " + pol +
            ": (w0 h / 2) cos(k h / 2)'";
  }
  g.script() << "set title '" << title << ": group velocity along the dispersion ridge'\n"
             << "set xlabel 'frequency f [kHz]'\nset ylabel 'group velocity d{/Symbol w}/dk [m/s]'\nset grid\n"
             << "set key top right\n";
  if (v_max > 0) g.script() << "set yrange [0:" << 1.4 * v_max << "]\nset xrange [0:" << 1.1 * f_max / 1e3 << "]\n";
  g.script() << "plot " << plot << "\n";
  return g.draw();
}

}  // namespace

std::vector<fs::path> write_figures(const fs::path& dir, const std::string& name) {
  const std::string title = gnuplot_text(name);
  const fs::path fig = dir / "figures";
  fs::create_directories(fig);
  remove_stale_temporaries(fig);  // what a killed earlier drawing left
  GnuplotFigure::require_gnuplot();
  std::vector<fs::path> made;
  // Every file is read through its checked reader (io/): shapes, indices and numbers.
  std::optional<AnalysisFile> an;
  if (fs::exists(dir / "analysis.h5")) an = read_analysis_h5((dir / "analysis.h5").string());
  std::optional<DispersionFile> bloch;  // the crystal's branches, drawn over the (k, w) maps too
  if (fs::exists(dir / "dispersion.h5")) bloch = read_dispersion_h5((dir / "dispersion.h5").string());
  if (fs::exists(dir / "pulse.h5") && an) {
    made.push_back(fig2_stress_spectrum(dir, read_pulse_h5((dir / "pulse.h5").string()), *an, fig, title));
    made.push_back(fig3_frequency_space(*an, fig, title));
    made.push_back(fig4_dispersion(*an, fig, title, bloch));
  }
  if (fs::exists(dir / "modes.h5")) {
    const fs::path modes = dir / "modes.h5";
    const ModesData m = read_modes_data(modes, an);
    made.push_back(modes_dos(modes, m, fig, title));
    made.push_back(modes_spectral_function(m, fig, title, bloch));
    if (auto png = participation(modes, fig, title)) made.push_back(*png);
    if (auto png = participation_per_bin(modes, fig, title)) made.push_back(*png);
    if (fs::exists(fig / "dispersion.dat") && an) made.push_back(compare_dispersion(*an, m, fig, title));
  }
  if (bloch) made.push_back(dispersion_bands(*bloch, fig, title));
  if (auto png = group_velocity_figure(dir, an, fig, title)) made.push_back(*png);
  return made;
}

}  // namespace grainwave
