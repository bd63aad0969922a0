#pragma once
// The stages of a run, shared by the CLI verbs: a packing made once and
// reused while its parameters are unchanged, the pulse run, and the analyses
// of recorded signals.  Each stage writes its files atomically into the
// output directory and returns a JSON summary.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "grainwave/run/case.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/pulse/integrator.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"

namespace grainwave {

struct PreparedPacking {
  Packing packing;
  ContactList contacts;
  Structure structure;
  RelaxReport relax;
  bool reused = false;      ///< loaded from DIR/packing.h5 (same parameters)
  nlohmann::json summary;   ///< N, C, rattlers, residual, sigma_zz0 per layer, relaxation
};

/// DIR/packing.h5 when it exists and was made with the same parameters
/// (packing_parameters); otherwise generate, relax and save it (packing.h5,
/// packing.data).  Throws std::runtime_error when the relaxation does not
/// converge (the message says what to change).
PreparedPacking prepare_packing(const Case& c, std::uint64_t seed, const std::filesystem::path& dir, bool progress);

/// Run the case's pulse on the packing, write DIR/pulse.h5 (with the case
/// text and the tool's version), analyse it (analyse_pulse) and return the
/// summary.  A blow-up keeps what was recorded and throws afterwards.
nlohmann::json run_pulse_stage(const Case& c, const PreparedPacking& prepared, const std::filesystem::path& dir,
                               bool progress);

/// Read a pulse.h5 written by write_pulse_h5.
PulseResult read_pulse_h5(const std::string& path);

/// Analyses of PHYSICS.md section 6 with the case's [analysis] settings:
/// writes DIR/analysis.h5 (layer spectrum, frequency-space map, dispersion
/// map, mean wavenumbers, fits, transmission) and returns the figures.
nlohmann::json analyse_pulse(const Case& c, const PulseResult& r, const std::filesystem::path& dir);

/// Harmonic analysis of the prepared packing with the case's [modes]
/// settings: K and M (rattlers excluded, rotations with tangential springs),
/// DOS and spectral function S(k, f) for P and S (kernel polynomial method,
/// or the full spectrum), band gaps and wave speed by the cut-off criterion,
/// a window of modes with participation ratios; writes DIR/modes.h5,
/// DIR/dos.csv and DIR/mode-N.vtk; returns the figures.
nlohmann::json run_modes_stage(const Case& c, const PreparedPacking& prepared, const std::filesystem::path& dir,
                               bool progress);

/// Ensemble average of the modes of several realisations (their
/// DIR_i/modes.h5): DOS and S(k, f) averaged on the first one's frequency
/// grid, then the same analyses as one realisation (mean wavenumbers, wave
/// speed, band edge, gaps); writes DIR/modes.h5 and returns the figures.
nlohmann::json average_modes(const Case& c, const std::vector<std::filesystem::path>& modes_files,
                             const std::filesystem::path& dir);

/// Coherent ensemble average of pulse runs: the mean of every recorded
/// signal over the realisations (same sample times and layers; throws
/// std::runtime_error otherwise).  Counts (clapping, steps) are summed.
PulseResult average_pulses(const std::vector<PulseResult>& runs);

/// The cross-check: the pulse measured by the integrator against the modes'
/// predictions (V_P, band edge, gaps from the spectral function), and, when
/// `modal` is set, the integrator's layer signals against the modal
/// superposition (relative L2 difference per layer; needs all modes, i.e. a
/// dense or banded full spectrum with vectors).  Expects DIR/summary.json of
/// the pulse and modes stages in `pulse` and `modes`; writes
/// DIR/crosscheck.h5 when modal.
nlohmann::json run_crosscheck_stage(const Case& c, const PreparedPacking& prepared, const nlohmann::json& pulse,
                                    const nlohmann::json& modes, const std::filesystem::path& dir, bool modal,
                                    bool progress);

/// Write JSON to PATH.tmp and rename.
void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& j);

}  // namespace grainwave
