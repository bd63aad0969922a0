#pragma once
// The case file (TOML): everything a run needs, parsed and validated once
// into a typed struct.  The rest of grainwave never sees TOML.
//
// Errors name the file, line, key, the value found and what is allowed, and
// are raised before any work starts (CaseError).  Unknown sections and keys
// are refused, so a misspelt key never silently falls back to a default.
// See docs/case-file.md for every key, unit, default and range.
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "grainwave/contact/law.hpp"
#include "grainwave/util/errors.hpp"
#include "grainwave/core/enum_names.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/pulse/analysis.hpp"
#include "grainwave/pulse/options.hpp"
#include "grainwave/statics/relax.hpp"

namespace grainwave {

// The case file's spelling of each enum it sets (core/enum_names.hpp); the
// table's order is the order of the "allowed:" list in error messages.  The
// same names go into analysis.h5, summary.json and packing_parameters().
template <>
struct EnumNames<NormalModel> {
  static constexpr std::array<EnumName<NormalModel>, 2> table{
      {{NormalModel::linear, "linear"}, {NormalModel::hertz, "hertz"}}};
};
template <>
struct EnumNames<RelaxMethod> {
  static constexpr std::array<EnumName<RelaxMethod>, 4> table{{{RelaxMethod::automatic, "auto"},
                                                                {RelaxMethod::newton, "newton"},
                                                                {RelaxMethod::fire, "fire"},
                                                                {RelaxMethod::none, "none"}}};
};
template <>
struct EnumNames<NewtonSolver> {
  static constexpr std::array<EnumName<NewtonSolver>, 3> table{
      {{NewtonSolver::automatic, "auto"}, {NewtonSolver::cholmod, "cholmod"}, {NewtonSolver::cg, "cg"}}};
};
template <>
struct EnumNames<SourceKind> {
  static constexpr std::array<EnumName<SourceKind>, 2> table{
      {{SourceKind::velocity_pulse, "pulse"}, {SourceKind::tone_burst, "tone"}}};
};
template <>
struct EnumNames<Sampling> {
  static constexpr std::array<EnumName<Sampling>, 2> table{
      {{Sampling::interpolate, "interpolate"}, {Sampling::split, "split"}}};
};
template <>
struct EnumNames<Window> {
  static constexpr std::array<EnumName<Window>, 2> table{{{Window::hann, "hann"}, {Window::none, "none"}}};
};
/// Baseline::given is spelt "static": the given baseline is the static stress.
template <>
struct EnumNames<Baseline> {
  static constexpr std::array<EnumName<Baseline>, 4> table{{{Baseline::given, "static"},
                                                            {Baseline::none, "none"},
                                                            {Baseline::first_sample, "first_sample"},
                                                            {Baseline::time_mean, "time_mean"}}};
};
template <>
struct EnumNames<SpaceTransform> {
  static constexpr std::array<EnumName<SpaceTransform>, 3> table{
      {{SpaceTransform::sine, "sine"}, {SpaceTransform::fft, "fft"}, {SpaceTransform::zero_pad, "zero_pad"}}};
};
template <>
struct EnumNames<Quantity> {
  static constexpr std::array<EnumName<Quantity>, 6> table{{{Quantity::sigma_zz, "sigma_zz"},
                                                            {Quantity::sigma_xz, "sigma_xz"},
                                                            {Quantity::u_z, "u_z"},
                                                            {Quantity::u_x, "u_x"},
                                                            {Quantity::v_z, "v_z"},
                                                            {Quantity::v_x, "v_x"}}};
};
static_assert(distinct_names<NormalModel>() && distinct_names<RelaxMethod>() && distinct_names<NewtonSolver>() && distinct_names<SourceKind>() &&
              distinct_names<Sampling>() && distinct_names<Window>() && distinct_names<Baseline>() &&
              distinct_names<SpaceTransform>() && distinct_names<Quantity>());

/// A refused case file (an InputError: exit code 2).
class CaseError : public InputError {
 public:
  using InputError::InputError;
};

struct PackingConfig {
  FccSpec fcc;                       ///< lattice, radius, density, overlap
  double radius_spread = 0.0;        ///< Da [m] (given as radius_spread_overlaps x overlap or radius_spread_m)
  std::vector<std::uint64_t> seeds{1};  ///< one packing per seed (an ensemble when several)
  std::string lammps_data;           ///< if set: read the packing from this LAMMPS data file instead
};

/// Signal analysis of a pulse run (docs/theory.md section 10); every pitfall
/// there is a setting here.
struct AnalysisConfig {
  Window window = Window::hann;                ///< time window before the FFT
  Baseline baseline = Baseline::given;         ///< subtract the static stress first
  SpaceTransform space = SpaceTransform::sine; ///< sine: k step pi/L_z (lambda_max = 2 L_z)
  double cutoff_factor = 6.0;                  ///< cut-off = factor x mean |coefficient|
  double cutoff_f_max = 60e3;                  ///< [Hz] the mean behind the cut-off is taken below this; 0 = up to Nyquist
  double speed_f_min = 2e3, speed_f_max = 8e3; ///< [Hz] range of the wave-speed slope
  int layer = 10;                              ///< layer of the stress-time signal and its spectrum (paper: 10)
  Quantity quantity = Quantity::sigma_zz;      ///< signal analysed (P: sigma_zz; S: sigma_xz by default)
};

/// Harmonic analysis ([modes] section).
struct ModesConfig {
  std::string spectrum = "kpm";   ///< how the DOS and S(k, f) are computed: "kpm" (no eigenvectors) or "full" (all modes)
  std::string solver = "auto";    ///< full: auto|dense|banded; window: auto|spectra|arpack|block
  int nev = 40;                   ///< modes in the window (0: no window)
  double target_hz = 20e3;        ///< window centre [Hz]
  bool lowest = false;            ///< window of the lowest modes instead
  bool prestress = true;          ///< include the -f_n/r term in K
  double f_max_hz = 0.0;          ///< top of the frequency bins [Hz]; 0 -> 1.02 x the highest mode estimate
  int bins = 300;                 ///< frequency bins of the DOS and S(k, f)
  int kpm_moments = 1024;         ///< Chebyshev moments (resolution ~ f_max / moments)
  int kpm_vectors = 16;           ///< random vectors for the KPM DOS
  int typical_dos_sites = 0;      ///< KPM: particles sampled for the typical (geometric-mean) local DOS; 0 = none
  int kpm_k_stride = 1;           ///< KPM: S(k, f) at every kpm_k_stride-th wavenumber k_n, n = 1, 1 + s, ...
  double gap_threshold = 0.1;     ///< full spectrum: a mode is plane-wave-like when one k carries this share
  std::vector<int> vtk_modes;     ///< window mode indices written as VTK files
  bool write_matrices = false;    ///< K and M in modes.h5 (CSR) and as K.mtx, M.mtx
  /// Participation ratio per bin by spectrum slicing (modes/slicing.hpp):
  /// "none" or "slices"; its band [Hz] (f_max 0: the bins' f_max), bins,
  /// modes per window, sampling (modes per bin, 0 = all; every k-th bin).
  std::string participation = "none";
  double participation_f_min_hz = 0.0, participation_f_max_hz = 0.0;
  int participation_bins = 50;
  int participation_modes_per_slice = 64;
  int participation_modes_per_bin = 0;
  int participation_bin_stride = 1;
};

/// The Bloch dispersion of the crystal ([dispersion] section; docs/theory.md section 9).
struct DispersionConfig {
  /// Corners of the q path by label (modes/bloch.hpp zone_corner_labels): Gamma-Z first, then in-plane.
  std::vector<std::string> path{"G", "Z", "U", "L", "G", "K", "W", "X", "G"};
  int points_per_segment = 100;  ///< q points per straight segment (the last corner added once)
};

/// The paper's values a case reproduces ([case] paper_* keys; NaN = not
/// given) with the relative tolerance the report judges them by.
struct PaperValue {
  double value = std::numeric_limits<double>::quiet_NaN();
  double tolerance = 0.05;
  bool given() const { return !std::isnan(value); }
};
struct PaperValues {
  PaperValue coordination{std::numeric_limits<double>::quiet_NaN(), 0.01};
  PaperValue highest_frequency_hz{std::numeric_limits<double>::quiet_NaN(), 0.03};
  PaperValue wave_speed_m_s{std::numeric_limits<double>::quiet_NaN(), 0.05};
  PaperValue band_edge_hz{std::numeric_limits<double>::quiet_NaN(), 0.3};
  PaperValue clapping{std::numeric_limits<double>::quiet_NaN(), 1.0};
};

struct Case {
  std::string path;     ///< the case file
  std::string name;     ///< file stem, or [case] name
  std::string description;
  PaperValues paper;    ///< what the report compares with
  PackingConfig packing;
  ContactLaw contact;
  RelaxOptions relax;
  double skin = 0.0;    ///< Verlet skin [m]; default 0.05 a0
  PulseOptions pulse;   ///< [pulse]
  AnalysisConfig analysis;  ///< [analysis]
  ModesConfig modes;    ///< [modes]
  DispersionConfig dispersion;  ///< [dispersion]
  std::string text;     ///< the case file itself (stored in result files)
};

/// Parse and validate; throws CaseError with file, line, key, value, allowed.
Case load_case(const std::string& path);
/// Same, from a string (path is used in messages only).
Case parse_case(const std::string& text, const std::string& path);
/// The case stored in a result file `where` (its text and the case_path it
/// was run from): named after case_path, messages say where it is stored,
/// and a lammps_data file need not exist any more (the packing is stored).
Case parse_stored_case(const std::string& text, const std::string& case_path, const std::string& where);

/// Canonical text of every key that determines the relaxed packing (lattice,
/// radii, seed, contact law, relaxation); two runs with the same text make
/// the same packing, so a saved packing can be reused.
std::string packing_parameters(const Case& c, std::uint64_t seed);
}  // namespace grainwave
