#pragma once
// The typed summaries of a run: what each stage measured, as the report,
// the cross-check and the command line read it.  Each struct has one
// to_json, which writes its part of DIR/summary.json (docs/output-files.md);
// nothing reads summary.json back by key path.  Gaps are fit::Interval in
// Hz (fit/gaps.hpp), written in kHz (fit::khz); the scalar band edges are
// kept in kHz, as the file has them.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "grainwave/core/polarisation.hpp"
#include "grainwave/fit/gaps.hpp"

namespace grainwave {

namespace fit {
struct SineDispersionFit;
struct RidgeVelocity;
}  // namespace fit

/// grainwave_version, command, case (absolute path), name.
struct RunHeader {
  std::string grainwave_version, command, case_path, name;
};

struct RelaxSummary {
  std::string method;
  long steps = 0, force_evaluations = 0;
  double energy_J = 0.0, wall_time_s = 0.0;
};

/// The packing stage: statics of the relaxed packing (statics/structure.hpp).
struct PackingSummary {
  std::size_t particles = 0, mobile_particles = 0, contacts = 0;
  double coordination = 0.0, coordination_backbone = 0.0;
  std::size_t rattlers = 0;
  int rattler_rule_min_contacts = 0;
  double mean_contact_force_N = 0.0, max_force_N = 0.0, relative_residual = 0.0;
  std::vector<double> sigma_zz0_Pa;  ///< mobile layers 1..nz
  std::uint64_t seed = 0;
  bool reused_packing = false;
  std::optional<RelaxSummary> relax;  ///< absent when packing.h5 was reused
  std::string directory;              ///< seed-N of an ensemble; empty otherwise (not written)
};

/// The integrator's run (absent for a coherent ensemble average).
struct PulseRunSummary {
  bool completed = false;
  std::string message;
  double dt_s = 0.0, tc_s = 0.0, dt_limit_s = 0.0;
  long steps = 0;
  std::size_t samples = 0;
  double wall_time_s = 0.0, particle_steps_per_s = 0.0, max_energy_error = 0.0;
  std::int64_t clapping_contacts = 0, contacts_initial = 0, contacts_final = 0;
};

/// The fit of w = w0 |sin(h k / 2)| to a ridge (fit/sine.hpp), either route;
/// k_min_rad_m..k_max_rad_m is the range of the ridge's k that it used.
struct SineFitSummary {
  double f0_hz = 0.0, h_m = 0.0, speed_m_s = 0.0, residual = 0.0;
  int points = 0;
  bool converged = false;
  double k_min_rad_m = 0.0, k_max_rad_m = 0.0;
};
SineFitSummary to_summary(const fit::SineDispersionFit& f);

/// The velocities along a ridge (fit/velocity.hpp): how many ridge points,
/// and the mean group velocity over the wave-speed range (NaN when no point
/// lies in it; written null).
struct VelocitySummary {
  int ridge_points = 0, half_width = 0;
  std::array<double, 2> range_hz{};
  double mean_group_velocity_m_s = 0.0;
  int mean_points = 0;
};
VelocitySummary to_summary(const fit::RidgeVelocity& v, double f_lo_hz, double f_hi_hz);

/// The signal analysis of the recorded pulse (docs/theory.md section 10).
struct PulseAnalysisSummary {
  std::string quantity, window, baseline, space_transform;
  double dk_rad_m = 0.0, df_hz = 0.0;
  int spectrum_layer = 0;
  double highest_frequency_hz = 0.0, cutoff_factor = 0.0, cutoff_f_max_hz = 0.0;
  double wave_speed_m_s = 0.0;
  std::array<double, 2> wave_speed_range_hz{};
  int wave_speed_points = 0;
  double wave_speed_r2 = 0.0;
  SineFitSummary sine_fit;
  VelocitySummary velocity;         ///< of the ridge (analysis.h5 velocity/)
  std::vector<fit::Interval> gaps;  ///< runs without a coefficient above the cut-off
};

struct PulseSummary {
  std::optional<PulseRunSummary> run;  ///< its fields sit beside "analysis" in the file
  std::size_t coherent_average_of = 0;  ///< realisations of an ensemble average; 0: one run
  PulseAnalysisSummary analysis;
};

/// The system of the modes stage (absent for an ensemble average).
struct ModesSystemSummary {
  std::size_t dofs = 0;
  int dofs_per_particle = 0;
  std::size_t rattlers_excluded = 0;
  bool prestress = false;
  double frequency_bound_hz = 0.0;
};

struct BinsSummary {
  double f_max_hz = 0.0;
  int count = 0;
  double width_hz = 0.0;
};

struct FullSpectrumSummary {
  std::string solver;
  long modes = 0;
  double seconds = 0.0, max_residual = 0.0, lowest_hz = 0.0, highest_hz = 0.0;
  std::vector<fit::Interval> p_transmission_gaps;
  double p_band_edge_khz = 0.0;
  std::vector<fit::Interval> dos_gaps;
};

struct KpmSummary {
  int moments = 0, random_vectors = 0;
  double seconds = 0.0;
  int typical_dos_sites = 0;     ///< particles of the typical DOS (0: none)
  double typical_to_mean = 0.0;  ///< sum_b typical(b) / sum_b mean(b) (1: all sites alike)
};

struct WindowSummary {
  std::string solver;
  long modes = 0;
  double target_hz = 0.0;
  bool lowest = false;
  double seconds = 0.0, max_residual = 0.0, lowest_hz = 0.0, highest_hz = 0.0;
};

/// The PR per bin by spectrum slicing ([modes] participation = "slices"; modes.h5 participation/*).
struct ParticipationSummary {
  std::string estimator;
  double f_min_hz = 0.0, f_max_hz = 0.0;
  int bins = 0, modes_per_slice = 0;
  long band_modes = 0, modes_found = 0, slices = 0, inertia_counts = 0, solves = 0;
  double mean_pr = 0.0;  ///< of all modes found
  double max_residual = 0.0, seconds = 0.0;
};

/// The analyses of one polarisation's spectral function (docs/theory.md section 8).
struct PolarisationSummary {
  double wave_speed_m_s = 0.0;
  int wave_speed_points = 0;
  double band_edge_khz = 0.0;
  std::vector<fit::Interval> transmission_gaps;  ///< plane-wave dominance below the threshold
  double dominance_threshold = 0.0;
  std::vector<fit::Interval> cutoff_gaps;  ///< mean wavenumber undefined
  SineFitSummary sine_fit;                 ///< of the ridge of S(k, f) (modes.h5 sine_fit/P|S)
  VelocitySummary velocity;                ///< of the ridge (modes.h5 velocity/P|S)
};

struct ModesSummary {
  std::optional<ModesSystemSummary> system;
  BinsSummary bins;
  std::optional<FullSpectrumSummary> full;
  std::optional<KpmSummary> kpm;
  std::optional<WindowSummary> window;
  std::optional<ParticipationSummary> participation;
  PolarisationSummary P, S;
  std::size_t realisations = 0;  ///< of an ensemble average; 0: one realisation
  const PolarisationSummary& of(Polarisation p) const { return p == Polarisation::P ? P : S; }
};

struct CrosscheckRow {
  std::string quantity;
  double pulse = 0.0, modes = 0.0;
  std::string unit;
  double relative_difference = 0.0;
};

struct ModalSummary {
  long modes = 0;
  double diagonalisation_s = 0.0;
  std::string quantity;
  int layer = 0;
  double relative_l2_difference_layer = 0.0, relative_l2_difference_max = 0.0;
  std::int64_t clapping_contacts = 0;
};

struct CrosscheckSummary {
  std::vector<CrosscheckRow> table;
  std::vector<fit::Interval> pulse_gaps, modes_transmission_gaps;
  std::optional<ModalSummary> modal;
};

/// One Gamma-Z branch of the crystal's Bloch dispersion (docs/theory.md section 9).
struct DispersionBranchSummary {
  double f0_hz = 0.0;      ///< the branch's frequency at the zone boundary Z = (0, 0, pi/h)
  double speed_m_s = 0.0;  ///< its long-wavelength slope dw/dq at Gamma
  std::string zone_boundary_polarisation;  ///< dominant motion of the band at Z: "P", "S" or "R"
  std::optional<double> closed_form_f0_hz, closed_form_speed_m_s;  ///< the chain's closed form, where one exists
  std::string closed_form_note;  ///< why there is none (when absent)
};

/// The dispersion stage: the crystal's branches along the case's q path.
struct DispersionSummary {
  std::vector<std::string> path;
  int points_per_segment = 0;
  std::size_t q_points = 0;
  int branches = 0;
  bool rotations = false, prestress = false;
  std::string law;
  DispersionBranchSummary P, S;
};

/// What one stage of `grainwave run` took: wall time and peak resident
/// memory.  The peak is the stage's own when the kernel allows resetting it
/// (util/memory.hpp) and the realisation runs alone; otherwise it is the
/// process's since it started (peak_of_stage false).
struct StageUsage {
  std::string stage;
  double wall_s = 0.0;
  double peak_resident_bytes = 0.0;
  bool peak_of_stage = true;
};

/// One realisation; the stages a verb did not run are absent.
struct RunSummary {
  RunHeader header;
  std::optional<PackingSummary> packing;
  std::optional<PulseSummary> pulse;
  std::optional<ModesSummary> modes;
  std::optional<CrosscheckSummary> crosscheck;
  std::optional<DispersionSummary> dispersion;
  nlohmann::json report;  ///< the report's table (run/report.hpp); null when none
  std::vector<StageUsage> stages;  ///< `grainwave run`: per stage, in order; empty for the other verbs
  double wall_time_s = 0.0;
  std::string directory;  ///< seed-N of an ensemble; empty otherwise (not written)
};

/// An ensemble: the averages' analyses beside every realisation.
struct EnsembleSummary {
  RunHeader header;
  double coordination = 0.0;  ///< mean over the realisations
  PulseSummary pulse;         ///< the coherent average's analysis
  ModesSummary modes;         ///< of the averaged spectral functions
  std::optional<DispersionSummary> dispersion;  ///< the crystal's (the same for every seed)
  nlohmann::json report;
  std::vector<RunSummary> realisations;
  double wall_time_s = 0.0;
};

/// {"lo_khz", "hi_khz"}.
nlohmann::json to_json(const fit::Interval& g);
nlohmann::json to_json(const std::vector<fit::Interval>& gaps);
nlohmann::json to_json(const RunHeader& h);
nlohmann::json to_json(const PackingSummary& s);
nlohmann::json to_json(const PulseAnalysisSummary& s);
nlohmann::json to_json(const PulseSummary& s);
nlohmann::json to_json(const ModesSummary& s);
nlohmann::json to_json(const CrosscheckSummary& s);
nlohmann::json to_json(const DispersionSummary& s);
nlohmann::json to_json(const RunSummary& s);
nlohmann::json to_json(const EnsembleSummary& s);

}  // namespace grainwave
