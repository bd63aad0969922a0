#include "grainwave/run/figures.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "grainwave/io/h5.hpp"

namespace fs = std::filesystem;

namespace grainwave {

namespace {

void run_gnuplot(const fs::path& script) {
  const std::string cmd = "gnuplot " + script.string() + " 2> " + script.string() + ".log";
  if (std::system(cmd.c_str()) != 0) {
    std::ifstream log(script.string() + ".log");
    const std::string text((std::istreambuf_iterator<char>(log)), {});
    throw std::runtime_error("gnuplot failed on " + script.string() +
                             (text.empty() ? " (is gnuplot installed? apt-get install gnuplot-nox)" : ": " + text));
  }
}

/// Matrix data for `plot ... matrix nonuniform`: first row = x values,
/// first column = y values.  a is [ny][nx] row-major.
void write_matrix(const fs::path& path, const std::vector<double>& x, const std::vector<double>& y,
                  const std::vector<double>& a, double scale_y = 1.0, double scale_x = 1.0) {
  std::ofstream out(path);
  out << x.size();
  for (double v : x) out << " " << v * scale_x;
  out << "\n";
  for (std::size_t r = 0; r < y.size(); ++r) {
    out << y[r] * scale_y;
    for (std::size_t c = 0; c < x.size(); ++c) out << " " << a[r * x.size() + c];
    out << "\n";
  }
}

std::string header(const fs::path& png, int w = 900, int h = 650) {
  return "set terminal pngcairo size " + std::to_string(w) + "," + std::to_string(h) + " font 'Sans,11'\nset output '" +
         png.string() + "'\n";
}

/// Text for a gnuplot '...' string in enhanced mode: _ ^ @ & ~ escaped (they
/// would be sub/superscripts), ' doubled.
std::string gnuplot_text(const std::string& text) {
  std::string out;
  for (char ch : text) {
    if (ch == '_' || ch == '^' || ch == '@' || ch == '&' || ch == '~') out += '\\';
    if (ch == '\'') out += '\'';
    out += ch;
  }
  return out;
}

}  // namespace

std::vector<fs::path> write_figures(const fs::path& dir, const std::string& name) {
  const std::string title = gnuplot_text(name);
  const fs::path fig = dir / "figures";
  fs::create_directories(fig);
  std::vector<fs::path> made;
  if (std::system("command -v gnuplot > /dev/null 2>&1") != 0)
    throw std::runtime_error("figures need gnuplot (Debian package gnuplot-nox; scripts/setup.sh installs it)");

  if (fs::exists(dir / "pulse.h5") && fs::exists(dir / "analysis.h5")) {
    H5File pulse = H5File::open((dir / "pulse.h5").string());
    H5File an = H5File::open((dir / "analysis.h5").string());
    std::vector<std::size_t> shape;
    const auto time = pulse.read_doubles("time");
    const std::string quantity = an.read_string_attribute("quantity");
    const auto sig = pulse.read_doubles(quantity == "sigma_xz" ? "sigma_xz" : "sigma_zz", &shape);
    const auto stat = pulse.read_doubles(quantity == "sigma_xz" ? "sigma_xz_static" : "sigma_zz_static");
    const std::size_t L = shape[1];
    const int layer = int(an.read_double_attribute("layer", "/spectrum"));
    const double ref = stat[layer] != 0 ? stat[layer] : 1.0;
    // Fig. 2: stress at one layer against time, and its spectrum.
    {
      std::ofstream d(fig / "stress_time.dat");
      for (std::size_t s = 0; s < time.size(); ++s) d << time[s] * 1e3 << " " << sig[s * L + layer] / ref << "\n";
      const auto f = an.read_doubles("spectrum/frequency"), a = an.read_doubles("spectrum/amplitude");
      std::ofstream sp(fig / "spectrum.dat");
      for (std::size_t k = 0; k < f.size(); ++k) sp << f[k] / 1e3 << " " << a[k] * a[k] << "\n";
      d.close();
      sp.close();
      const fs::path png = fig / "fig2_stress_and_spectrum.png";
      std::ofstream g(fig / "fig2.gp");
      g << header(png, 1200, 500) << "set multiplot layout 1,2 title '" << title << ": layer " << layer << "'\n"
        << "set xlabel 'time t [ms]'\nset ylabel '" << gnuplot_text(quantity) << " / " << gnuplot_text(quantity) << "^0'\nset grid\n"
        << "plot '" << (fig / "stress_time.dat").string() << "' w l lw 1 lc rgb 'black' notitle\n"
        << "set xlabel 'frequency f [kHz]'\nset ylabel 'power |FFT|^2 (unnormalised) [" << an.unit("spectrum/amplitude") << "^2]'\nset logscale y\nset xrange [0:70]\n"
        << "plot '" << (fig / "spectrum.dat").string() << "' w l lw 1 lc rgb 'black' notitle\nunset multiplot\n";
      g.close();
      run_gnuplot(fig / "fig2.gp");
      made.push_back(png);
    }
    // Fig. 3: frequency-space diagram (darkness = amplitude).
    {
      const auto f = an.read_doubles("frequency_map/frequency");
      const auto a = an.read_doubles("frequency_map/amplitude", &shape);
      std::vector<double> layers(shape[1]);
      for (std::size_t l = 0; l < layers.size(); ++l) layers[l] = double(l);
      write_matrix(fig / "frequency_map.dat", layers, f, a, 1e-3);
      const fs::path png = fig / "fig3_frequency_space.png";
      std::ofstream g(fig / "fig3.gp");
      g << header(png) << "set title '" << title << ": frequency-space diagram (darker = larger |FFT|)'\n"
        << "set xlabel 'layer'\nset ylabel 'frequency f [kHz]'\nset yrange [0:70]\nset xrange [0:" << shape[1] - 1 << "]\n"
        << "set palette gray negative\nset logscale cb\nset format cb '10^{%L}'\nset cblabel '|FFT| (unnormalised) [" << an.unit("frequency_map/amplitude") << "]'\n"
        << "plot '" << (fig / "frequency_map.dat").string() << "' matrix nonuniform with image notitle\n";
      g.close();
      run_gnuplot(fig / "fig3.gp");
      made.push_back(png);
    }
    // Fig. 4: dispersion map, mean wavenumbers (white dots), fitted sine.
    {
      const auto f = an.read_doubles("dispersion/frequency");
      const auto k = an.read_doubles("dispersion/wavenumber");
      const auto a = an.read_doubles("dispersion/amplitude");
      write_matrix(fig / "dispersion.dat", k, f, a, 2 * M_PI);
      const auto mf = an.read_doubles("mean_wavenumber/frequency"), mk = an.read_doubles("mean_wavenumber/k_mean");
      std::ofstream d(fig / "mean_k.dat");
      for (std::size_t m = 0; m < mf.size(); ++m)
        if (!std::isnan(mk[m])) d << mk[m] << " " << 2 * M_PI * mf[m] << "\n";
      d.close();
      const fs::path png = fig / "fig4_dispersion.png";
      std::ofstream g(fig / "fig4.gp");
      g << header(png) << "set title '" << title << ": dispersion (darker = larger |2D FFT|; dots: cut-off mean k)'\n"
        << "set xlabel 'wavenumber k [rad/m]'\nset ylabel 'angular frequency {/Symbol w} [rad/s]'\n"
        << "set yrange [0:" << 2 * M_PI * 70e3 << "]\nset xrange [0:" << k.back() << "]\n"
        << "set palette gray negative\nset logscale cb\nset format cb '10^{%L}'\nset cblabel '|2D FFT| (unnormalised) [" << an.unit("dispersion/amplitude") << "]'\n"
        << "plot '" << (fig / "dispersion.dat").string() << "' matrix nonuniform with image notitle, '"
        << (fig / "mean_k.dat").string() << "' w p pt 7 ps 0.6 lc rgb 'white' title 'mean k (cut-off)'\n";
      g.close();
      run_gnuplot(fig / "fig4.gp");
      made.push_back(png);
    }
  }

  if (fs::exists(dir / "modes.h5")) {
    H5File md = H5File::open((dir / "modes.h5").string());
    const auto f = md.read_doubles("spectral/frequency");
    const auto dos = md.read_doubles("dos");
    const auto k = md.read_doubles("spectral/k");
    std::vector<std::size_t> shape;
    // The polarisation of the pulse analysed beside it (S for sigma_xz, u_x,
    // v_x), else P.
    std::string pol = "P";
    if (fs::exists(dir / "analysis.h5")) {
      const std::string q = H5File::open((dir / "analysis.h5").string()).read_string_attribute("quantity");
      if (!q.empty() && q.back() == 'x') pol = "S";
    }
    const auto S = md.read_doubles("spectral/S_" + pol, &shape);  // [nk][nbins]
    {
      std::ofstream d(fig / "dos.dat");
      for (std::size_t b = 0; b < f.size(); ++b) d << f[b] / 1e3 << " " << dos[b] * 1e3 << "\n";
      d.close();
      std::ofstream dm(fig / "dominance.dat");
      if (md.exists("spectral/dominance_" + pol)) {
        const auto r = md.read_doubles("spectral/dominance_" + pol);
        for (std::size_t b = 0; b < f.size(); ++b) dm << f[b] / 1e3 << " " << r[b] << "\n";
      }
      dm.close();
      // Shade the bins that do not transmit (plane-wave dominance below the
      // threshold) and those without any mode (DOS zero).
      double threshold = 0.1;
      std::ofstream gp_gaps(fig / "gaps.dat");
      if (md.exists("spectral/dominance_" + pol)) {
        threshold = md.read_double_attribute("threshold", "spectral/dominance_" + pol);
        const auto r = md.read_doubles("spectral/dominance_" + pol);
        for (std::size_t b = 0; b < f.size(); ++b) gp_gaps << f[b] / 1e3 << " " << (r[b] < threshold ? 1 : 0) << " " << (dos[b] <= 0 ? 1 : 0) << "\n";
      }
      gp_gaps.close();
      const double width = f.size() > 1 ? (f[1] - f[0]) / 1e3 : 1.0;
      const fs::path png = fig / "modes_dos.png";
      std::ofstream g(fig / "dos.gp");
      g << header(png, 1000, 650) << "set multiplot layout 2,1 title '" << title << ": modes'\n"
        << "set xlabel 'frequency f [kHz]'\nset ylabel 'DOS [modes/kHz]'\nset grid\nset xrange [0:" << f.back() / 1e3 << "]\n"
        << "set style fill transparent solid 0.25 noborder\nset boxwidth " << width << " absolute\n"
        << "stats '" << (fig / "dos.dat").string() << "' u 2 nooutput\nymax = STATS_max * 1.05\nset yrange [0:ymax]\n"
        << "plot '" << (fig / "gaps.dat").string() << "' u 1:($2 * ymax) w boxes lc rgb 'red' title 'no plane-wave transmission (dominance < " << threshold << ")', "
        << "'" << (fig / "gaps.dat").string() << "' u 1:($3 * ymax) w boxes lc rgb 'blue' title 'no modes (DOS = 0)', "
        << "'" << (fig / "dos.dat").string() << "' w l lc rgb 'black' title 'DOS'\n"
        << "set ylabel '" << pol << " plane-wave dominance'\nset yrange [0:1.05]\n"
        << "plot '" << (fig / "gaps.dat").string() << "' u 1:($2 * 1.05) w boxes lc rgb 'red' notitle, "
        << "'" << (fig / "dominance.dat").string() << "' w l lc rgb 'black' title 'max_k S / sum_k S', " << threshold << " w l dt 2 lc rgb 'red' title 'threshold'\n"
        << "unset multiplot\n";
      g.close();
      run_gnuplot(fig / "dos.gp");
      made.push_back(png);
    }
    {
      // S(k, f): rows k, columns f -> transpose to rows f for the image.
      std::vector<double> t(shape[0] * shape[1]);
      for (std::size_t r = 0; r < shape[0]; ++r)
        for (std::size_t c = 0; c < shape[1]; ++c) t[c * shape[0] + r] = std::max(S[r * shape[1] + c], 1e-12);
      write_matrix(fig / ("spectral_" + pol + ".dat"), k, f, t, 2 * M_PI);
      const fs::path png = fig / "modes_spectral_function.png";
      std::ofstream g(fig / "spectral.gp");
      g << header(png) << "set title '" << title << ": spectral function S(k, f), " << pol << " (darker = larger)'\n"
        << "set xlabel 'wavenumber k [rad/m]'\nset ylabel 'angular frequency {/Symbol w} [rad/s]'\n"
        << "set yrange [0:" << 2 * M_PI * f.back() << "]\nset xrange [0:" << k.back() << "]\n"
        << "set palette gray negative\nset logscale cb\nset format cb '10^{%L}'\nset cbrange [" << 1e-9 << ":*]\nset cblabel 'S [1/Hz]'\n"
        << "plot '" << (fig / ("spectral_" + pol + ".dat")).string() << "' matrix nonuniform with image notitle\n";
      g.close();
      run_gnuplot(fig / "spectral.gp");
      made.push_back(png);
    }
    // Participation ratio against frequency (the modes that were computed:
    // all of them for a full spectrum, else the window).
    for (const char* group : {"full", "window"}) {
      const std::string fk = std::string(group) + "/frequency", pk = std::string(group) + "/participation_ratio";
      if (!md.exists(fk) || !md.exists(pk)) continue;
      const auto mf = md.read_doubles(fk), pr = md.read_doubles(pk);
      std::ofstream d(fig / "participation.dat");
      for (std::size_t i = 0; i < mf.size(); ++i) d << mf[i] / 1e3 << " " << pr[i] << "\n";
      d.close();
      const fs::path png = fig / "modes_participation_ratio.png";
      std::ofstream g(fig / "participation.gp");
      g << header(png, 900, 500) << "set title '" << title << ": participation ratio of the " << (group == std::string("full") ? "modes" : "window modes") << "'\n"
        << "set xlabel 'frequency f [kHz]'\nset ylabel 'participation ratio (sum_i A_i)^2 / (N sum_i A_i^2)'\nset yrange [0:1]\nset grid\n"
        << "plot '" << (fig / "participation.dat").string() << "' w p pt 7 ps 0.5 lc rgb 'black' notitle\n";
      g.close();
      run_gnuplot(fig / "participation.gp");
      made.push_back(png);
      break;
    }
    // The modes' S(k, f) beside the pulse's dispersion map, same axes.
    if (fs::exists(fig / "dispersion.dat") && fs::exists(dir / "analysis.h5")) {
      const fs::path png = fig / "compare_dispersion.png";
      const H5File an = H5File::open((dir / "analysis.h5").string());
      std::ofstream g(fig / "compare.gp");
      const double wmax = 2 * M_PI * std::min(70e3, f.back());
      g << header(png, 1400, 600) << "set multiplot layout 1,2 title '" << title << ": pulse (left) and modes (right)'\n"
        << "set xlabel 'wavenumber k [rad/m]'\nset ylabel 'angular frequency {/Symbol w} [rad/s]'\n"
        << "set yrange [0:" << wmax << "]\nset xrange [0:" << k.back() << "]\n"
        << "set palette gray negative\nset logscale cb\nset format cb '10^{%L}'\n"
        << "set title 'pulse: |2D FFT| of the layer signals; dots: cut-off mean k'\nset cblabel '|2D FFT| (unnormalised) [" << an.unit("dispersion/amplitude") << "]'\n"
        << "plot '" << (fig / "dispersion.dat").string() << "' matrix nonuniform with image notitle, '"
        << (fig / "mean_k.dat").string() << "' w p pt 7 ps 0.5 lc rgb 'white' notitle\n"
        << "set title 'modes: spectral function S(k, f), " << pol << "'\nset cblabel 'S [1/Hz]'\nset cbrange [1e-9:*]\n"
        << "plot '" << (fig / ("spectral_" + pol + ".dat")).string() << "' matrix nonuniform with image notitle\n"
        << "unset multiplot\n";
      g.close();
      run_gnuplot(fig / "compare.gp");
      made.push_back(png);
    }
  }
  return made;
}

}  // namespace grainwave
