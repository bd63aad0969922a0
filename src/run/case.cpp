#include "grainwave/run/case.hpp"

#include "grainwave/io/lammps.hpp"
#include "grainwave/modes/bloch.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <toml++/toml.h>


namespace grainwave {

namespace {

std::string where(const std::string& file, const toml::node* node) {
  std::ostringstream s;
  s << file;
  if (node && node->source().begin.line > 0) s << ":" << node->source().begin.line;
  return s.str();
}

std::string show(const toml::node& node) {
  std::ostringstream s;
  if (node.is_string()) s << '"' << node.value<std::string>().value_or("") << '"';
  else if (node.is_table()) s << "a table";
  else if (node.is_array()) s << "an array";
  else if (node.is_integer()) s << node.value<std::int64_t>().value();
  else if (node.is_floating_point()) s << node.value<double>().value();
  else if (node.is_boolean()) s << (node.value<bool>().value() ? "true" : "false");
  else s << "a date/time";
  return s.str();
}

/// One [section] of the case: typed getters that remember which keys were
/// read, so that anything left over is reported as unknown.
class Section {
 public:
  Section(const toml::table* t, std::string name, std::string file)
      : table_(t), name_(std::move(name)), file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    const toml::node* node = table_ ? table_->get(key) : nullptr;
    std::string value = node ? " = " + show(*node) : "";
    throw CaseError(where(file_, node) + ": [" + name_ + "] " + key + value + ": " + what);
  }

  const toml::node* node(const std::string& key) {
    known_.insert(key);
    return table_ ? table_->get(key) : nullptr;
  }
  bool has(const std::string& key) const { return table_ && table_->contains(key); }

  double number(const std::string& key, double fallback, double lo, double hi, const std::string& range) {
    const toml::node* n = node(key);
    if (!n) return fallback;
    if (!n->is_number()) fail(key, "must be a number (" + range + ")");
    const double v = n->value<double>().value();
    if (!(v >= lo && v <= hi) || !std::isfinite(v)) fail(key, "out of range; allowed: " + range);
    return v;
  }
  double positive(const std::string& key, double fallback, const std::string& unit) {
    const double v = number(key, fallback, 0.0, std::numeric_limits<double>::max(), "> 0 " + unit);
    if (!(v > 0)) fail(key, "must be > 0 " + unit);
    return v;
  }
  long integer(const std::string& key, long fallback, long lo, long hi) {
    const toml::node* n = node(key);
    if (!n) return fallback;
    if (!n->is_integer()) fail(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    const long v = long(n->value<std::int64_t>().value());
    if (v < lo || v > hi) fail(key, "out of range; allowed: integers in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }
  bool boolean(const std::string& key, bool fallback) {
    const toml::node* n = node(key);
    if (!n) return fallback;
    if (!n->is_boolean()) fail(key, "must be true or false");
    return n->value<bool>().value();
  }
  std::string string(const std::string& key, const std::string& fallback, const std::vector<std::string>& allowed = {}) {
    const toml::node* n = node(key);
    if (!n) return fallback;
    if (!n->is_string()) fail(key, "must be a string");
    std::string v = n->value<std::string>().value();
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      std::string list;
      for (auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(key, "allowed: " + list);
    }
    return v;
  }
  /// An enum by its name in EnumNames<E> (run/case.hpp); refused values get
  /// the table's "allowed:" list.
  template <class E>
  E choice(const std::string& key, E fallback) {
    const toml::node* n = node(key);
    if (!n) return fallback;
    if (!n->is_string()) fail(key, "must be a string");
    if (const auto e = parse<E>(n->value<std::string>().value())) return *e;
    fail(key, "allowed: " + allowed_names<E>());
  }
  std::vector<std::uint64_t> seeds(const std::string& key) {
    const toml::node* n = node(key);
    std::vector<std::uint64_t> out;
    if (!n) return out;
    if (!n->is_array()) fail(key, "must be an array of non-negative integers");
    for (auto& e : *n->as_array()) {
      if (!e.is_integer() || e.value<std::int64_t>().value() < 0) fail(key, "must be an array of non-negative integers");
      out.push_back(std::uint64_t(e.value<std::int64_t>().value()));
    }
    if (out.empty()) fail(key, "must list at least one seed");
    std::vector<std::uint64_t> sorted = out;
    std::sort(sorted.begin(), sorted.end());
    if (auto d = std::adjacent_find(sorted.begin(), sorted.end()); d != sorted.end())
      fail(key, "seed " + std::to_string(*d) + " is listed twice; every realisation needs its own seed");
    return out;
  }
  /// Refuse keys that no getter asked for.
  void finish() const {
    if (!table_) return;
    for (auto&& [k, v] : *table_) {
      const std::string key(k.str());
      if (!known_.count(key)) {
        std::string list;
        for (auto& a : known_) list += (list.empty() ? "" : ", ") + a;
        throw CaseError(where(file_, &v) + ": [" + name_ + "] unknown key '" + key + "' (allowed: " + list + ")");
      }
    }
  }

 private:
  const toml::table* table_;
  std::string name_, file_;
  std::set<std::string> known_;
};

const toml::table* section_table(const toml::table& root, const std::string& name, const std::string& file) {
  const toml::node* n = root.get(name);
  if (!n) return nullptr;
  if (!n->is_table()) throw CaseError(where(file, n) + ": '" + name + "' must be a [" + name + "] section");
  return n->as_table();
}

Section open_section(const toml::table& root, const std::string& name, const std::string& file) {
  return Section(section_table(root, name, file), name, file);
}

/// [case]: name, description and the paper's values the report compares with.
void read_case_meta(const toml::table& root, Case& c) {
  Section meta = open_section(root, "case", c.path);
  c.name = meta.string("name", c.name);
  // The name titles figures and reports and names ensemble files: plain characters only.
  const bool plain = !c.name.empty() && c.name.size() <= 100 && c.name != "." && c.name != ".." &&
                     std::all_of(c.name.begin(), c.name.end(), [](char ch) {
                       return std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '_' || ch == '.' ||
                              ch == '+' || ch == ' ';
                     });
  if (meta.has("name") && !plain)
    meta.fail("name", "allowed: 1-100 letters, digits, spaces and - _ . + (no quotes, slashes or control characters)");
  c.description = meta.string("description", "");
  auto paper = [&](const std::string& key, PaperValue& v, double scale) {
    if (meta.has(key)) v.value = scale * meta.positive(key, 1.0, "(the paper's value)");
    else meta.node(key);
    // The report's verdict: |this run - paper| <= tolerance * |paper|.
    v.tolerance = meta.number(key + "_tolerance", v.tolerance, 1e-6, 10.0,
                              "a relative tolerance in [1e-6, 10] (0.05 = 5 %)");
  };
  paper("paper_coordination", c.paper.coordination, 1.0);
  paper("paper_highest_frequency_khz", c.paper.highest_frequency_hz, 1e3);
  paper("paper_wave_speed_m_s", c.paper.wave_speed_m_s, 1.0);
  paper("paper_band_edge_khz", c.paper.band_edge_hz, 1e3);
  paper("paper_clapping_contacts", c.paper.clapping, 1.0);
  meta.finish();
}

/// Da from radius_spread_overlaps (x overlap_m) or radius_spread_m; radii stay positive.
double read_radius_spread(Section& pk, const FccSpec& f) {
  if (pk.has("radius_spread_overlaps") && pk.has("radius_spread_m"))
    pk.fail("radius_spread_m", "give either radius_spread_overlaps or radius_spread_m, not both");
  const double da_over = pk.number("radius_spread_overlaps", 0.0, 0.0, 1e300, ">= 0 (Da in units of overlap_m)");
  const double da = pk.number("radius_spread_m", da_over * f.overlap, 0.0, 1e300, ">= 0 m");
  if (da > 0.25 * f.radius)
    pk.fail(pk.has("radius_spread_m") ? "radius_spread_m" : "radius_spread_overlaps",
            "the radius spread Da = " + std::to_string(da) + " m must be at most 0.25 radius_m (weak polydispersity: the "
            "particles must stay on their lattice sites)");
  return da;
}

/// lammps_data, relative to the case file's folder; the file must exist
/// (unless the case is one stored in a result file: the packing is there).
std::string read_lammps_path(Section& pk, const std::string& case_path, bool must_exist) {
  namespace fs = std::filesystem;
  const std::string given = pk.string("lammps_data", "");
  if (given.empty()) return given;
  fs::path lp(given);
  if (lp.is_relative()) lp = fs::path(case_path).parent_path() / lp;
  if (must_exist && !fs::exists(lp)) pk.fail("lammps_data", "file not found: " + lp.string());
  return lp.string();
}

/// [packing]: the fcc lattice, the radius spread, the seeds or a LAMMPS file.
void read_packing(const toml::table& root, Case& c, const std::string& case_file, bool files_must_exist) {
  Section pk = open_section(root, "packing", c.path);
  FccSpec& f = c.packing.fcc;
  f.nx = int(pk.integer("nx", f.nx, 3, 100000));
  f.ny = int(pk.integer("ny", f.ny, 3, 100000));
  f.nz = int(pk.integer("nz", f.nz, 1, 10000000));
  f.radius = pk.number("radius_m", f.radius, 1e-9, 10.0, "[1e-9, 10] m");
  f.density = pk.number("density_kg_m3", f.density, 1.0, 1e5, "[1, 1e5] kg/m^3");
  f.overlap = pk.number("overlap_m", f.overlap, 0.0, f.radius, "> 0 m and at most 0.1 radius_m");
  if (!(f.overlap > 0.0) || f.overlap > 0.1 * f.radius)
    pk.fail("overlap_m", "allowed: > 0 m and at most 0.1 radius_m = " + std::to_string(0.1 * f.radius) +
                             " m (the contacts of the crystal must be compressed, and only weakly)");
  c.packing.radius_spread = read_radius_spread(pk, f);
  if (pk.has("seed") && pk.has("seeds")) pk.fail("seeds", "give either seed or seeds, not both");
  if (pk.has("seeds")) c.packing.seeds = pk.seeds("seeds");
  else c.packing.seeds = {std::uint64_t(pk.integer("seed", 1, 0, std::numeric_limits<long>::max()))};
  c.packing.lammps_data = read_lammps_path(pk, case_file, files_must_exist);
  pk.finish();
}

/// [contact]: the normal law, its stiffness, friction.
void read_contact(const toml::table& root, Case& c) {
  Section ct = open_section(root, "contact", c.path);
  ContactLaw& law = c.contact;
  law.normal = ct.choice("model", NormalModel::linear);
  law.k = ct.number("k_N_m", law.k, 1e-6, 1e12, "[1e-6, 1e12] N/m");
  law.k_hertz = ct.number("k_hertz_N_m1_5", law.k_hertz, 1e-6, 1e18, "[1e-6, 1e18] N/m^1.5");
  law.tangential = ct.boolean("tangential", false);
  if (ct.has("kt_N_m") && ct.has("kt_over_k")) ct.fail("kt_over_k", "give either kt_N_m or kt_over_k, not both");
  const double ratio = ct.positive("kt_over_k", 0.2, "(ratio)");
  law.k_t = ct.number("kt_N_m", ratio * law.k, 1e-9, 1e12, "(0, 1e12] N/m");
  law.mu = ct.number("mu", law.mu, 0.0, 1e300, ">= 0");
  ct.finish();
}

/// [relax]: method, tolerance, steps and the Verlet skin.
void read_relax(const toml::table& root, Case& c) {
  Section rx = open_section(root, "relax", c.path);
  c.relax.method = rx.choice("method", RelaxMethod::automatic);
  if (c.relax.method == RelaxMethod::newton && c.contact.tangential)
    rx.fail("method", "Newton needs an energy; with tangential = true use \"fire\" or \"auto\"");
  c.relax.linear_solver = rx.choice("linear_solver", NewtonSolver::automatic);
  c.relax.force_tolerance = rx.number("force_tolerance", 1e-10, 1e-15, 1.0, "in [1e-15, 1] (relative to the mean contact force)");
  c.relax.max_steps = rx.integer("max_steps", c.relax.max_steps, 1, 1000000000);
  const double radius = c.packing.fcc.radius;
  c.skin = rx.number("skin_m", 0.05 * radius, 0.0, radius, "in [0, radius_m] m");
  rx.finish();
}

/// [pulse]: the source, the time span and step, contacts and sampling.
void read_pulse(const toml::table& root, Case& c) {
  Section pu = open_section(root, "pulse", c.path);
  PulseOptions& po = c.pulse;
  po.source.polarisation = pu.choice("polarisation", Polarisation::P);
  po.source.kind = pu.choice("source", SourceKind::velocity_pulse);
  po.source.velocity = pu.positive("velocity_m_s", po.source.velocity, "m/s");
  po.source.layer = int(pu.integer("source_layer", 1, 1, c.packing.fcc.nz));
  po.source.frequency = pu.positive("tone_frequency_hz", po.source.frequency, "Hz");
  po.source.amplitude = pu.positive("tone_amplitude_m", po.source.amplitude, "m");
  po.source.cycles = pu.positive("tone_cycles", po.source.cycles, "periods");
  po.duration = pu.positive("duration_s", po.duration, "s");
  po.record_interval = pu.positive("record_interval_s", po.record_interval, "s");
  if (po.record_interval > po.duration) pu.fail("record_interval_s", "must not exceed duration_s");
  po.dt = pu.number("dt_s", 0.0, 0.0, 1.0, ">= 0 s (0: tc / dt_divisor)");
  po.dt_divisor = pu.number("dt_divisor", po.dt_divisor, 2.0, 1e6, "in [2, 1e6] (dt = tc / dt_divisor)");
  po.energy_tolerance = pu.positive("energy_tolerance", po.energy_tolerance, "(fraction of the injected energy)");
  po.unilateral = pu.string("contacts", "unilateral", {"unilateral", "bonded"}) == "unilateral";
  if (!po.unilateral && c.contact.normal == NormalModel::hertz)
    pu.fail("contacts", "bonded contacts continue the linear law through zero overlap; Hertz has no such "
                        "continuation (use [contact] model = \"linear\")");
  po.sampling = pu.choice("sampling", Sampling::interpolate);
  po.snapshot_interval = pu.number("snapshot_interval_s", 0.0, 0.0, 1.0, "0 (no snapshots) or in [record_interval_s, duration_s]");
  if (po.snapshot_interval > 0.0 && (po.snapshot_interval < po.record_interval || po.snapshot_interval > po.duration))
    pu.fail("snapshot_interval_s", "must be 0 (no snapshots) or in [record_interval_s, duration_s]");
  po.skin = c.skin;
  pu.finish();
}

/// [analysis]: window, baseline, transforms, cut-off, speed range, layer and
/// quantity (by default the stress the source's polarisation drives).
void read_analysis(const toml::table& root, Case& c) {
  Section an = open_section(root, "analysis", c.path);
  AnalysisConfig& a = c.analysis;
  a.window = an.choice("window", Window::hann);
  a.baseline = an.choice("baseline", Baseline::given);
  a.space = an.choice("space_transform", SpaceTransform::sine);
  a.cutoff_factor = an.positive("cutoff_factor", a.cutoff_factor, "(the paper: 6)");
  a.cutoff_f_max = an.number("cutoff_f_max_hz", a.cutoff_f_max, 0.0, 1e12, ">= 0 Hz (0: up to Nyquist)");
  a.speed_f_min = an.number("speed_f_min_hz", a.speed_f_min, 0.0, 1e12, ">= 0 Hz");
  a.speed_f_max = an.positive("speed_f_max_hz", a.speed_f_max, "Hz");
  if (a.speed_f_max <= a.speed_f_min) an.fail("speed_f_max_hz", "must exceed speed_f_min_hz");
  const int nz = c.packing.fcc.nz;
  a.layer = int(an.integer("layer", std::min(10, nz), 1, nz));
  a.quantity = an.choice("quantity", *parse<Quantity>(stress_name(c.pulse.source.polarisation)));
  an.finish();
}

/// vtk_modes: indices into the window, each in [0, nev).
std::vector<int> read_vtk_modes(Section& md, int nev) {
  std::vector<int> out;
  const toml::node* n = md.node("vtk_modes");
  if (!n) return out;
  if (!n->is_array()) md.fail("vtk_modes", "must be an array of mode indices (0-based, in the window)");
  for (auto& e : *n->as_array()) {
    if (!e.is_integer() || e.value<std::int64_t>().value() < 0 || e.value<std::int64_t>().value() >= nev)
      md.fail("vtk_modes", "indices must be integers in [0, nev)");
    out.push_back(int(e.value<std::int64_t>().value()));
  }
  return out;
}

/// [modes] participation*: the PR per bin by spectrum slicing.  The other
/// participation_* keys need participation = "slices".
void read_participation(Section& md, ModesConfig& m) {
  m.participation = md.string("participation", m.participation, {"none", "slices"});
  const bool on = m.participation == "slices";
  for (const char* key : {"participation_f_min_khz", "participation_f_max_khz", "participation_bins",
                          "participation_modes_per_slice", "participation_modes_per_bin", "participation_bin_stride"})
    if (!on && md.has(key)) {
      md.node(key);
      md.fail(key, "needs participation = \"slices\"");
    }
  m.participation_f_min_hz = 1e3 * md.number("participation_f_min_khz", 0.0, 0.0, 1e9, ">= 0 kHz");
  m.participation_f_max_hz =
      1e3 * md.number("participation_f_max_khz", 0.0, 0.0, 1e9, ">= 0 kHz (0: the bins' f_max_khz)");
  if (m.participation_f_max_hz > 0.0 && m.participation_f_max_hz <= m.participation_f_min_hz)
    md.fail("participation_f_max_khz", "must exceed participation_f_min_khz (or be 0: the bins' f_max_khz)");
  if (m.f_max_hz > 0.0 && m.participation_f_max_hz == 0.0 && m.participation_f_min_hz >= m.f_max_hz)
    md.fail("participation_f_min_khz", "must be below f_max_khz, the top of the band");
  m.participation_bins = int(md.integer("participation_bins", m.participation_bins, 1, 100000));
  m.participation_modes_per_slice =
      int(md.integer("participation_modes_per_slice", m.participation_modes_per_slice, 1, 100000));
  m.participation_modes_per_bin = int(md.integer("participation_modes_per_bin", m.participation_modes_per_bin, 0, 100000));
  m.participation_bin_stride = int(md.integer("participation_bin_stride", m.participation_bin_stride, 1, 100000));
}

/// [modes]: the spectrum route and its solver, the window, the bins, KPM.
void read_modes(const toml::table& root, Case& c) {
  Section md = open_section(root, "modes", c.path);
  ModesConfig& m = c.modes;
  m.spectrum = md.string("spectrum", m.spectrum, {"kpm", "full"});
  m.solver = md.string("solver", m.solver, {"auto", "dense", "banded", "spectra", "arpack", "block", "slepc"});
  // "slepc": the distributed route (src/mpi, docs/scaling.md), KPM and the window on PETSc/SLEPc.
#ifndef GRAINWAVE_MPI
  if (m.solver == "slepc") md.fail("solver", "this grainwave was built without MPI (-DGRAINWAVE_MPI=ON)");
#endif
  if (m.solver == "slepc" && m.spectrum != "kpm")
    md.fail("solver", "solver = \"slepc\" needs spectrum = \"kpm\" (the distributed route has no full spectrum)");
  if (m.spectrum == "full" && (m.solver == "spectra" || m.solver == "arpack" || m.solver == "block"))
    md.fail("solver", "a full spectrum needs solver = \"auto\", \"dense\" or \"banded\"");
  if (m.spectrum == "kpm" && (m.solver == "dense" || m.solver == "banded"))
    md.fail("solver", "with spectrum = \"kpm\" the solver is the window's: \"auto\", \"spectra\", \"arpack\" or "
                      "\"block\" (dense and banded compute every mode: use spectrum = \"full\")");
  m.nev = int(md.integer("nev", m.nev, 0, 100000));
  m.target_hz = 1e3 * md.number("target_khz", m.target_hz / 1e3, 0.0, 1e9, ">= 0 kHz");
  m.lowest = md.boolean("lowest", m.lowest);
  m.prestress = md.boolean("prestress", m.prestress);
  m.f_max_hz = 1e3 * md.number("f_max_khz", 0.0, 0.0, 1e9, ">= 0 kHz (0: automatic)");
  m.bins = int(md.integer("bins", m.bins, 4, 100000));
  m.kpm_moments = int(md.integer("kpm_moments", m.kpm_moments, 16, 65536));
  m.kpm_vectors = int(md.integer("kpm_vectors", m.kpm_vectors, 1, 4096));
  m.typical_dos_sites = int(md.integer("typical_dos_sites", m.typical_dos_sites, 0, 100000));
  if (m.typical_dos_sites > 0 && m.spectrum != "kpm")
    md.fail("typical_dos_sites", "the typical DOS is computed by the kernel polynomial method: needs spectrum = \"kpm\"");
  m.kpm_k_stride = int(md.integer("kpm_k_stride", m.kpm_k_stride, 1, 100000));
  if (m.kpm_k_stride > 1 && m.spectrum != "kpm")
    md.fail("kpm_k_stride", "a full spectrum projects on every plane wave at no extra cost: the stride needs spectrum = \"kpm\"");
  m.gap_threshold = md.number("gap_threshold", m.gap_threshold, 0.0, 1.0, "in [0, 1]");
  m.vtk_modes = read_vtk_modes(md, m.nev);
  m.write_matrices = md.boolean("write_matrices", m.write_matrices);
  read_participation(md, m);
  md.finish();
}

/// [dispersion]: the q path by corner labels and the points per segment.
void read_dispersion(const toml::table& root, Case& c) {
  Section ds = open_section(root, "dispersion", c.path);
  DispersionConfig& d = c.dispersion;
  const std::vector<std::string>& labels = zone_corner_labels();
  std::string allowed;
  for (const std::string& l : labels) allowed += (allowed.empty() ? "" : ", ") + ("\"" + l + "\"");
  const std::string what = "must be an array of 2 to 64 corner labels, consecutive ones different (allowed labels: " +
                           allowed + ")";
  if (const toml::node* n = ds.node("path")) {
    if (!n->is_array()) ds.fail("path", what);
    std::string given;  // the array as written, for the messages
    for (auto& e : *n->as_array()) given += (given.empty() ? "" : ", ") + show(e);
    given = "[" + given + "]: ";
    d.path.clear();
    for (auto& e : *n->as_array()) {
      if (!e.is_string()) ds.fail("path", given + "labels are strings; " + what);
      const std::string l = e.value<std::string>().value();
      if (std::find(labels.begin(), labels.end(), l) == labels.end())
        ds.fail("path", given + "unknown corner \"" + l + "\"; " + what);
      if (!d.path.empty() && d.path.back() == l)
        ds.fail("path", given + "corner \"" + l + "\" twice in a row; " + what);
      d.path.push_back(l);
    }
    if (d.path.size() < 2 || d.path.size() > 64)
      ds.fail("path", given + std::to_string(d.path.size()) + " corner(s); " + what);
  }
  d.points_per_segment = int(ds.integer("points_per_segment", d.points_per_segment, 1, 10000));
  ds.finish();
}

/// The TOML tree, with syntax errors and unknown sections refused.
toml::table read_root(const std::string& text, const std::string& path) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << path << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw CaseError(s.str());
  }
  static const std::set<std::string> sections{"case", "packing", "contact", "relax", "pulse", "analysis", "modes",
                                               "dispersion"};
  for (auto&& [k, v] : root) {
    if (!sections.count(std::string(k.str())))
      throw CaseError(where(path, &v) + ": unknown section [" + std::string(k.str()) +
                      "] (allowed: case, packing, contact, relax, pulse, analysis, modes, dispersion)");
  }
  return root;
}

}  // namespace

// The order matters where a section's defaults or checks use another's
// values: the skin and the layers use [packing], [relax] and [pulse] use
// [contact], the default quantity uses the pulse's polarisation.
namespace {

/// `label`: the name in messages; `case_file`: the file the text came from
/// (its stem names the case, its folder anchors relative paths).
Case parse_case_text(const std::string& text, const std::string& label, const std::string& case_file,
                     bool files_must_exist) {
  const toml::table root = read_root(text, label);
  Case c;
  c.path = label;
  c.name = std::filesystem::path(case_file).stem().string();
  read_case_meta(root, c);
  read_packing(root, c, case_file, files_must_exist);
  read_contact(root, c);
  read_relax(root, c);
  read_pulse(root, c);
  read_analysis(root, c);
  read_modes(root, c);
  read_dispersion(root, c);
  c.text = text;
  return c;
}

}  // namespace

Case parse_case(const std::string& text, const std::string& path) { return parse_case_text(text, path, path, true); }

Case parse_stored_case(const std::string& text, const std::string& case_path, const std::string& where) {
  return parse_case_text(text, case_path + " (stored in " + where + ")", case_path, false);
}

Case load_case(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CaseError(path + ": cannot open case file");
  std::stringstream buf;
  buf << in.rdbuf();
  return parse_case(buf.str(), path);
}

std::string packing_parameters(const Case& c, std::uint64_t seed) {
  std::ostringstream s;
  s.precision(17);
  const FccSpec& f = c.packing.fcc;
  s << "fcc nx=" << f.nx << " ny=" << f.ny << " nz=" << f.nz << " radius_m=" << f.radius
    << " density_kg_m3=" << f.density << " overlap_m=" << f.overlap << "; radius_spread_m=" << c.packing.radius_spread
    << " seed=" << seed << " generator=" << Random::name << "; lammps_data=" << c.packing.lammps_data;
  // The data file's content, not only its name: a changed file is a new packing.
  if (!c.packing.lammps_data.empty())
    s << " fnv1a64=" << std::hex << file_content_hash(c.packing.lammps_data) << std::dec;
  s << "; contact model=" << name(c.contact.normal) << " k_N_m=" << c.contact.k
    << " k_hertz=" << c.contact.k_hertz << " tangential=" << c.contact.tangential << " kt_N_m=" << c.contact.k_t
    << " mu=" << c.contact.mu << "; relax method=" << name(c.relax.method)
    << " force_tolerance=" << c.relax.force_tolerance;
  // Only when set: the packings of earlier cases keep their parameters.
  if (c.relax.linear_solver != NewtonSolver::automatic) s << " linear_solver=" << name(c.relax.linear_solver);
  return s.str();
}
}  // namespace grainwave
