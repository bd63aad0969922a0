#pragma once
// The stages of a run, shared by the CLI verbs (run/realisation.hpp strings
// them together): a packing made once and reused while its parameters are
// unchanged (run/prepare_packing.cpp), the modes (run/modes_stage.cpp), the
// pulse run and its analysis (run/pulse_stage.cpp), and the cross-check of
// the two routes (run/crosscheck_stage.cpp).  Each stage writes its files
// atomically into the output directory and returns its typed summary
// (run/summary.hpp).
#include <filesystem>
#include <stdexcept>
#include <nlohmann/json.hpp>
#include <vector>

#include "grainwave/contact/list.hpp"
#include "grainwave/pulse/record.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/run/summary.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"

namespace grainwave {

struct PreparedPacking {
  Packing packing;
  ContactList contacts;
  Structure structure;
  RelaxReport relax;
  bool reused = false;     ///< loaded from DIR/packing.h5 (same parameters)
  PackingSummary summary;  ///< N, C, rattlers, residual, sigma_zz0 per layer, relaxation
};

/// DIR/packing.h5 when it exists and was made with the same parameters
/// (packing_parameters); otherwise generate, relax and save it (packing.h5,
/// packing.data).  Throws std::runtime_error when the relaxation does not
/// converge (the message says what to change).
PreparedPacking prepare_packing(const Case& c, std::uint64_t seed, const std::filesystem::path& dir, bool progress);

/// The unrelaxed packing of one seed: the FCC lattice with its radii
/// randomised, or the particles of the case's LAMMPS data file.
Packing make_packing(const Case& c, std::uint64_t seed);

/// A pulse whose run stopped early or is not physical (PulseResult::completed
/// false): the stage's summary with completed = false and the reason, so that
/// the caller writes summary.json before it fails (exit code 1).
class PulseFailed : public std::runtime_error {
 public:
  PulseFailed(const std::string& what, PulseSummary s) : std::runtime_error(what), summary(std::move(s)) {}
  PulseSummary summary;
};

/// Run the case's pulse on the packing, write DIR/pulse.h5 (with the case
/// text and the tool's version), analyse it (analyse_pulse) and return the
/// summary.  A blow-up keeps what was recorded and throws afterwards.
PulseSummary run_pulse_stage(const Case& c, const PreparedPacking& prepared, const std::filesystem::path& dir,
                             bool progress);

/// Analyses of docs/theory.md section 10 with the case's [analysis]
/// settings: writes DIR/analysis.h5 (layer spectrum, frequency-space map,
/// dispersion map, mean wavenumbers, fits, transmission) and returns the
/// figures (run/pulse_stage.hpp has the steps).
PulseAnalysisSummary analyse_pulse(const Case& c, const PulseResult& r, const std::filesystem::path& dir);

/// Harmonic analysis of the prepared packing with the case's [modes]
/// settings: K and M (rattlers excluded, rotations with tangential springs),
/// DOS and spectral function S(k, f) for P and S (kernel polynomial method,
/// or the full spectrum), band gaps and wave speed by the cut-off criterion,
/// a window of modes with participation ratios; writes DIR/modes.h5,
/// DIR/dos.csv and DIR/mode-N.vtk; returns the figures.
ModesSummary run_modes_stage(const Case& c, const PreparedPacking& prepared, const std::filesystem::path& dir,
                             bool progress);

/// The cross-check: the pulse measured by the integrator against the modes'
/// predictions (V_P, band edge, gaps from the spectral function), and, when
/// `modal` is set, the integrator's layer signals against the modal
/// superposition (relative L2 difference per layer; needs all modes, i.e. a
/// dense or banded full spectrum with vectors).  Takes the summaries of the
/// pulse and modes stages; reads DIR/pulse.h5 and writes DIR/crosscheck.h5
/// when modal.
CrosscheckSummary run_crosscheck_stage(const Case& c, const PreparedPacking& prepared, const PulseSummary& pulse,
                                       const ModesSummary& modes, const std::filesystem::path& dir, bool modal,
                                       bool progress);

/// Write JSON (indented by 2, one final newline) to PATH atomically (io/atomic_file.hpp).
void write_json_atomically(const std::filesystem::path& path, const nlohmann::json& j);

}  // namespace grainwave
