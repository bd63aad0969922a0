// Every HDF5 reader checks what it reads: a valid file written by the
// project's writer reads back as written; the same file damaged with the
// HDF5 C API (a NaN, an index out of range, a short dataset, an attribute
// out of range) is refused with InputError naming the file; a
// variable-length string attribute (what h5py writes) is read as written.
#include <catch2/catch.hpp>

#include "support/cli.hpp"

#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "grainwave/contact/list.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/io/analysis_file.hpp"
#include "grainwave/io/h5.hpp"
#include "grainwave/io/lammps.hpp"
#include "grainwave/io/modes_file.hpp"
#include "grainwave/io/packing_file.hpp"
#include "grainwave/io/pulse_file.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/util/errors.hpp"
#include "grainwave/util/process.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

/// A fresh, empty scratch directory for one test.
fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("grainwave-h5r-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// Replace dataset `name` of an existing file by `data` with extents `dims`.
template <class T>
void replace_dataset(const fs::path& file, const std::string& name, const std::vector<T>& data,
                     const std::vector<hsize_t>& dims) {
  const hid_t type = std::is_integral_v<T> ? H5T_NATIVE_INT64 : H5T_NATIVE_DOUBLE;
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  REQUIRE(H5Ldelete(f, name.c_str(), H5P_DEFAULT) >= 0);
  const hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  const hid_t set = H5Dcreate2(f, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(set >= 0);
  if (!data.empty()) REQUIRE(H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()) >= 0);
  H5Dclose(set);
  H5Sclose(space);
  H5Fclose(f);
}

/// Change value `index` of a dataset of doubles, keeping its shape.
void poke(const fs::path& file, const std::string& name, std::size_t index, double value) {
  std::vector<std::size_t> shape;
  std::vector<double> v = H5File::open(file.string()).read_doubles(name, &shape);
  REQUIRE(index < v.size());
  v[index] = value;
  replace_dataset(file, name, v, std::vector<hsize_t>(shape.begin(), shape.end()));
}

/// Keep only the first `keep` values of a dataset of doubles (rank 1).
void shorten(const fs::path& file, const std::string& name, std::size_t keep) {
  std::vector<double> v = H5File::open(file.string()).read_doubles(name);
  REQUIRE(keep < v.size());
  v.resize(keep);
  replace_dataset(file, name, v, {hsize_t(keep)});
}

/// A numeric attribute, written with the C API.
void set_double_attribute(const fs::path& file, const std::string& object, const std::string& key, double value) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t obj = H5Oopen(f, object.c_str(), H5P_DEFAULT);
  REQUIRE(obj >= 0);
  if (H5Aexists(obj, key.c_str()) > 0) H5Adelete(obj, key.c_str());
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(obj, key.c_str(), H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value) >= 0);
  H5Aclose(attr);
  H5Sclose(space);
  H5Oclose(obj);
  H5Fclose(f);
}

/// A variable-length UTF-8 string attribute, as h5py writes `attrs[key] = "..."`.
void set_vlen_string_attribute(const fs::path& file, const std::string& object, const std::string& key,
                               const std::string& value) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t obj = H5Oopen(f, object.c_str(), H5P_DEFAULT);
  REQUIRE(obj >= 0);
  if (H5Aexists(obj, key.c_str()) > 0) H5Adelete(obj, key.c_str());
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(obj, key.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* text = value.c_str();
  REQUIRE(H5Awrite(attr, type, &text) >= 0);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
  H5Oclose(obj);
  H5Fclose(f);
}

/// The message of the InputError that `read` throws (fails when it throws none).
template <class F>
std::string refusal(F&& read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  FAIL("the damaged file was read without an InputError");
  return {};
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

// ----- small valid files of every format -----

Packing small_packing(ContactList& cl) {
  FccSpec spec;
  spec.nx = spec.ny = 3;
  spec.nz = 2;
  Packing p = make_fcc(spec);
  cl = ContactList(5e-5);
  cl.build(p);
  return p;
}

PulseResult small_pulse(std::size_t S = 6, int L = 4) {
  PulseResult r;
  r.n_samples = S;
  r.n_layers = L;
  r.record_interval = 1e-6;
  r.layer_spacing = 1.4e-3;
  r.completed = true;
  r.message = "done";
  std::size_t k = 0;
  for_each_signal(r, [&](const char*, const char*, PulseResult::Samples& a, SignalExtent e) {
    const std::size_t n = e == SignalExtent::samples ? S : e == SignalExtent::layers ? std::size_t(L) : S * std::size_t(L);
    a.resize(n);
    for (std::size_t i = 0; i < n; ++i) a[i] = 0.25 * double(i) + double(++k) * 1e-3;
  });
  for_each_count(r, [&](const char*, const char*, std::vector<std::int64_t>& a) { a.assign(S, 1); });
  r.dt = 1e-8;
  r.steps = 600;
  return r;
}

AnalysisFile small_analysis() {
  AnalysisFile a;
  a.quantity = "sigma_zz";
  a.window = "hann";
  a.baseline = "static";
  a.unit = "Pa";
  a.spectrum_layer = 2;
  a.spectrum.frequency = {0, 1e3, 2e3, 3e3};
  a.spectrum.amplitude = {4, 3, 2, 1};
  a.frequency_map.n_freq = 4;
  a.frequency_map.n_layers = 3;
  a.frequency_map.frequency = a.spectrum.frequency;
  for (int i = 0; i < 12; ++i) a.frequency_map.amplitude.push_back(1.0 + i);
  a.dispersion.n_freq = 4;
  a.dispersion.n_k = 2;
  a.dispersion.frequency = a.spectrum.frequency;
  a.dispersion.wavenumber = {100, 200};
  for (int i = 0; i < 8; ++i) a.dispersion.amplitude.push_back(0.5 * i);
  a.mean_wavenumber.frequency = a.spectrum.frequency;
  a.mean_wavenumber.k_mean = {NAN, 120, 150, NAN};
  a.mean_wavenumber.cutoff = 0.1;
  a.ridge.k = {120, 150};
  a.ridge.omega = {6e3, 1.2e4};
  a.transmission.n_freq = 4;
  a.transmission.frequency = a.spectrum.frequency;
  a.transmission.decay_per_layer = {0.1, 0.2, 0.3, 0.4};
  return a;
}

void write_small_modes(const fs::path& file) {
  const std::size_t nk = 3, nb = 5;
  ModesFileWriter w(file.string(), "test", "");
  w.grid({100, 200, 300}, {1e3, 2e3, 3e3, 4e3, 5e3});
  std::vector<double> S(nk * nb);
  for (std::size_t i = 0; i < S.size(); ++i) S[i] = 1e-4 * double(i + 1);
  w.spectra(std::vector<double>(nb, 2e-4), S, S, nk, nb);
  Eigen::VectorXd dominance(nb);
  dominance << 0.5, 0.6, NAN, 0.8, 0.9;
  w.dominance(Polarisation::P, dominance, 0.1);
  w.full(Eigen::VectorXd::LinSpaced(4, 1e3, 4e3), Eigen::VectorXd::Constant(4, 0.5), Eigen::VectorXd::Zero(4));
  w.commit();
}

}  // namespace

TEST_CASE("H5File reads strings of fixed and variable length", "[unit][io]") {
  const fs::path dir = scratch("strings");
  const fs::path file = dir / "s.h5";
  {
    H5File f = H5File::create(file.string());
    f.write("x", std::vector<double>{1, 2, 3}, {3}, "m");
    f.set_attribute("fixed", "plain text");
    f.set_attribute("number", 2.5);
    f.commit();
  }
  const std::string case_text = "name = \"from h5py\"\n[pulse]\nduration_s = 1e-3\n";
  set_vlen_string_attribute(file, "/", "case", case_text);
  set_vlen_string_attribute(file, "x", "note", "");
  const H5File f = H5File::open(file.string());
  CHECK(f.read_string_attribute("fixed") == "plain text");
  CHECK(f.read_string_attribute("case") == case_text);
  CHECK(f.read_string_attribute("note", "x").empty());
  CHECK(f.unit("x") == "m");
  CHECK(f.read_double_attribute("number") == 2.5);
  const std::string not_string = refusal([&] { f.read_string_attribute("number"); });
  CHECK(has(not_string, file.string()));
  CHECK(has(not_string, "number"));
  CHECK(has(refusal([&] { f.read_double_attribute("fixed"); }), "is not a number"));
  CHECK(has(refusal([&] { f.read_string_attribute("absent"); }), "absent"));
  fs::remove_all(dir);
}

TEST_CASE("H5File checks presence, shape and finiteness", "[unit][io]") {
  const fs::path dir = scratch("shape");
  const fs::path file = dir / "d.h5";
  {
    H5File f = H5File::create(file.string());
    f.write("g/a", std::vector<double>{1, 2, 3, 4, 5, 6}, {2, 3}, "m");
    f.write("g/n", std::vector<std::int64_t>{1, 2}, {2});
    f.write("g/bad", std::vector<double>{1, NAN}, {2}, "m");
    f.commit();
  }
  const H5File f = H5File::open(file.string());
  CHECK(f.require_shape("g/a", {2, H5File::any}) == std::vector<std::size_t>{2, 3});
  CHECK(f.read_doubles("g/a", {2, 3}, true).size() == 6);
  const std::string wrong = refusal([&] { f.require_shape("g/a", {3, 2}); });
  CHECK(has(wrong, file.string()));
  CHECK(has(wrong, "g/a has shape [2, 3], expected [3, 2]"));
  CHECK(has(refusal([&] { f.read_doubles("g/a", {6}, false); }), "expected [6]"));
  CHECK(has(refusal([&] { f.read_finite_doubles("g/bad"); }), "g/bad: value [1] is not finite (nan)"));
  CHECK(std::isnan(f.read_doubles("g/bad")[1]));  // unchecked reads keep what is there
  const std::string missing = refusal([&] { f.read_doubles("g/missing"); });
  CHECK(has(missing, file.string()));
  CHECK(has(missing, "no dataset 'g/missing'"));
  CHECK(has(refusal([&] { f.read_doubles("nothing/here"); }), "nothing/here"));
  CHECK(has(refusal([&] { f.read_ints("g/a"); }), "does not hold integers"));
  CHECK(has(refusal([&] { f.read_scalar("g/n"); }), "not a scalar"));
  CHECK(has(refusal([] { H5File::open("/nonexistent/grainwave.h5"); }), "does not exist"));
  std::ofstream(dir / "text.h5") << "not HDF5\n";
  CHECK(has(refusal([&] { H5File::open((dir / "text.h5").string()); }), "not a readable HDF5 file"));
  fs::remove_all(dir);
}

TEST_CASE("packing.h5: a damaged file is refused, a valid one reads as written", "[unit][io]") {
  const fs::path dir = scratch("packing");
  const fs::path file = dir / "packing.h5";
  ContactList cl;
  const Packing p = small_packing(cl);
  REQUIRE(cl.size() > 0);
  auto fresh = [&] { save_packing(file.string(), p, cl, "params", 7); };
  fresh();
  const SavedPacking s = load_packing(file.string(), 5e-5);
  CHECK(s.packing.ref == p.ref);
  CHECK(s.packing.layer == p.layer);
  CHECK(s.packing.nz == p.nz);
  CHECK(s.contacts.size() == cl.size());
  CHECK(s.seed == 7);
  CHECK(read_packing_parameters(file.string()) == "params");

  auto refused = [&](const std::string& what) {
    const std::string msg = refusal([&] { load_packing(file.string(), 5e-5); });
    CHECK(has(msg, file.string()));
    CHECK(has(msg, what));
    fresh();
  };
  poke(file, "packing/u", 4, NAN);
  refused("packing/u: value [1, 1] is not finite");
  poke(file, "packing/ref", 0, INFINITY);
  refused("packing/ref");
  {
    std::vector<std::int64_t> layer(p.layer.begin(), p.layer.end());
    layer[3] = p.nz + 2;
    replace_dataset(file, "packing/layer", layer, {hsize_t(layer.size())});
    refused("packing/layer[3]");
    layer[3] = -1;
    replace_dataset(file, "packing/layer", layer, {hsize_t(layer.size())});
    refused("packing/layer[3]");
  }
  shorten(file, "packing/radius", p.size() - 1);
  refused("packing/radius");
  poke(file, "packing/radius", 1, -1e-3);
  refused("packing/radius[1]");
  replace_dataset(file, "packing/nz", std::vector<double>{1e9}, {1});
  refused("packing/nz");
  poke(file, "packing/box_lx", 0, 0.0);
  refused("packing/box_lx");
  {
    std::vector<std::int64_t> pairs = H5File::open(file.string()).read_ints("contacts/pairs");
    pairs[1] = std::int64_t(p.size()) + 5;
    replace_dataset(file, "contacts/pairs", pairs, {hsize_t(pairs.size() / 2), 2});
    refused("contacts/pairs[0]");
  }
  replace_dataset(file, "contacts/xi", std::vector<double>{0, 0, 0}, {1, 3});
  refused("contacts/xi");
  fs::remove_all(dir);
}

TEST_CASE("pulse.h5: a damaged file is refused, a valid one reads as written", "[unit][io]") {
  const fs::path dir = scratch("pulse");
  const fs::path file = dir / "pulse.h5";
  const PulseResult r = small_pulse();
  auto fresh = [&] { write_pulse_h5(file.string(), r, {{"case", "x"}}); };
  fresh();
  const PulseResult back = read_pulse_h5(file.string());
  CHECK(back.n_samples == r.n_samples);
  CHECK(back.n_layers == r.n_layers);
  CHECK(back.sigma_xz == r.sigma_xz);
  CHECK(back.sigma_zz_static == r.sigma_zz_static);
  CHECK(back.opened == r.opened);
  CHECK(back.steps == r.steps);
  CHECK(back.message == "done");

  auto refused = [&](const std::string& what) {
    const std::string msg = refusal([&] { read_pulse_h5(file.string()); });
    CHECK(has(msg, file.string()));
    CHECK(has(msg, what));
    fresh();
  };
  shorten(file, "sigma_xz", 5);
  refused("sigma_xz");
  shorten(file, "time", 5);
  refused("time");
  shorten(file, "sigma_zz_static", 3);
  refused("sigma_zz_static");
  poke(file, "time", 2, NAN);
  refused("time");
  replace_dataset(file, "opened", std::vector<std::int64_t>{1, 2}, {2});
  refused("opened");
  replace_dataset(file, "steps", std::vector<double>{0.5}, {});
  refused("steps");
  replace_dataset(file, "sigma_zz", std::vector<double>(6), {6, 1});
  refused("sigma_zz");
  fs::remove_all(dir);
}

TEST_CASE("analysis.h5: a damaged file is refused, a valid one reads as written", "[unit][io]") {
  const fs::path dir = scratch("analysis");
  const fs::path file = dir / "analysis.h5";
  const AnalysisFile a = small_analysis();
  auto fresh = [&] { write_analysis_h5(file.string(), a, "test", "case text"); };
  fresh();
  const AnalysisFile back = read_analysis_h5(file.string());
  CHECK(back.spectrum_layer == 2);
  CHECK(back.frequency_map.n_layers == 3);
  CHECK(back.frequency_map.amplitude == a.frequency_map.amplitude);
  CHECK(back.dispersion.amplitude == a.dispersion.amplitude);
  CHECK(std::isnan(back.mean_wavenumber.k_mean[0]));
  CHECK(back.mean_wavenumber.k_mean[2] == 150);
  CHECK(back.ridge.omega == a.ridge.omega);
  CHECK(back.unit == "Pa");

  auto refused = [&](const std::string& what) {
    const std::string msg = refusal([&] { read_analysis_h5(file.string()); });
    CHECK(has(msg, file.string()));
    CHECK(has(msg, what));
    fresh();
  };
  set_double_attribute(file, "/spectrum", "layer", 3);
  refused("attribute layer = 3");
  set_double_attribute(file, "/spectrum", "layer", -1);
  refused("attribute layer");
  set_double_attribute(file, "/spectrum", "layer", NAN);
  refused("attribute layer");
  shorten(file, "dispersion/amplitude", 7);
  refused("dispersion/amplitude");
  shorten(file, "dispersion/wavenumber", 1);
  refused("dispersion/amplitude");
  shorten(file, "frequency_map/frequency", 3);
  refused("frequency_map/amplitude");
  shorten(file, "spectrum/amplitude", 2);
  refused("spectrum/amplitude");
  shorten(file, "mean_wavenumber/k_mean", 2);
  refused("mean_wavenumber/k_mean");
  poke(file, "frequency_map/amplitude", 5, NAN);
  refused("frequency_map/amplitude");
  set_vlen_string_attribute(file, "/", "quantity", "sigma_yy");
  refused("quantity");
  set_vlen_string_attribute(file, "/", "quantity", "sigma_xz");  // h5py's strings are read
  CHECK(read_analysis_h5(file.string()).quantity == "sigma_xz");
  fs::remove_all(dir);
}

TEST_CASE("modes.h5: a damaged file is refused, a valid one reads as written", "[unit][io]") {
  const fs::path dir = scratch("modes");
  const fs::path file = dir / "modes.h5";
  write_small_modes(file);
  const ModesSpectra s = read_modes_spectra(file.string());
  CHECK(s.k.size() == 3);
  CHECK(s.frequency.size() == 5);
  CHECK(s.S_P.size() == 15);
  const auto dom = read_modes_dominance(file.string(), Polarisation::P);
  REQUIRE(dom);
  CHECK(std::isnan(dom->dominance[2]));
  CHECK(dom->threshold == 0.1);
  CHECK_FALSE(read_modes_dominance(file.string(), Polarisation::S));
  bool full = false;
  REQUIRE(read_mode_list(file.string(), &full));
  CHECK(full);

  auto refused = [&](auto read, const std::string& what) {
    const std::string msg = refusal(read);
    CHECK(has(msg, file.string()));
    CHECK(has(msg, what));
    write_small_modes(file);
  };
  auto spectra = [&] { read_modes_spectra(file.string()); };
  shorten(file, "dos", 4);
  refused(spectra, "dos");
  shorten(file, "spectral/k", 2);
  refused(spectra, "spectral/S_P");
  replace_dataset(file, "spectral/S_S", std::vector<double>(15), {5, 3});
  refused(spectra, "spectral/S_S");
  poke(file, "spectral/frequency", 1, NAN);
  refused(spectra, "spectral/frequency");
  poke(file, "spectral/frequency", 1, 1e3);
  refused(spectra, "spectral/frequency is not increasing at bin 1");
  shorten(file, "spectral/dominance_P", 4);
  refused([&] { read_modes_dominance(file.string(), Polarisation::P); }, "spectral/dominance_P");
  shorten(file, "full/participation_ratio", 3);
  refused([&] { read_mode_list(file.string()); }, "full/participation_ratio");
  fs::remove_all(dir);
}

TEST_CASE("a changed LAMMPS data file changes the packing's reuse key", "[unit][io]") {
  const fs::path dir = scratch("lammps-key");
  const fs::path data = dir / "p.data";
  std::ofstream(data) << "grainwave packing\n1 atoms\n";
  Case c;
  c.packing.lammps_data = data.string();
  const std::string before = packing_parameters(c, 1);
  CHECK(has(before, "fnv1a64="));
  CHECK(packing_parameters(c, 1) == before);
  std::ofstream(data) << "grainwave packing\n2 atoms\n";  // same path, same size, other content
  CHECK(packing_parameters(c, 1) != before);
  CHECK(file_content_hash(data.string()) != 0);
  c.packing.lammps_data.clear();
  CHECK_FALSE(has(packing_parameters(c, 1), "fnv1a64="));
  fs::remove_all(dir);
}

namespace {


/// `grainwave VERB DIR`: exit code 2, a message naming `file`, no signal.
void expect_refusal(const std::string& verb, const fs::path& dir, const std::string& file) {
  const fs::path log = dir.parent_path() / (dir.filename().string() + "-" + verb + ".log");
  const ProgramResult r = run_program({"timeout", "120", GRAINWAVE_CLI, verb, dir.string()}, dir.parent_path(), log);
  const std::string msg = grainwave::test::read_text(log);
  INFO(verb << " " << dir.string() << " -> exit " << r.exit_code << " signal " << r.signal << "\n" << msg);
  CHECK(r.started);
  CHECK(r.signal == 0);
  CHECK(r.exit_code == 2);
  CHECK(has(msg, file));
  fs::remove(log);
}

}  // namespace

TEST_CASE("figures and analyse refuse damaged result files with exit code 2", "[unit][io][cli]") {
  const fs::path root = scratch("cli");
  const std::string case_text = grainwave::test::read_text(fs::path(GRAINWAVE_SOURCE_DIR) / "cases" / "default.toml");
  REQUIRE(!case_text.empty());
  auto pulse_dir = [&](const std::string& name) {
    const fs::path d = root / name;
    fs::create_directories(d);
    write_pulse_h5((d / "pulse.h5").string(), small_pulse(8, 3), {{"case", case_text}, {"case_path", "default.toml"}});
    write_analysis_h5((d / "analysis.h5").string(), small_analysis(), "test", case_text);
    return d;
  };
  {  // the spectrum's layer outside the map
    const fs::path d = pulse_dir("layer");
    set_double_attribute(d / "analysis.h5", "/spectrum", "layer", 40);
    expect_refusal("figures", d, "analysis.h5");
  }
  {  // a short signal in pulse.h5: figures and analyse
    const fs::path d = pulse_dir("short");
    shorten(d / "pulse.h5", "time", 3);
    expect_refusal("figures", d, "pulse.h5");
    expect_refusal("analyse", d, "pulse.h5");
  }
  {  // the case stored as h5py writes it (variable length) is the case analyse uses
    const fs::path d = pulse_dir("vlen");
    set_vlen_string_attribute(d / "pulse.h5", "/", "case", case_text + "\n[unknown_section]\n");
    shorten(d / "pulse.h5", "time", 3);
    expect_refusal("analyse", d, "unknown_section");
  }
  {  // a short dataset in modes.h5
    const fs::path d = root / "modes";
    fs::create_directories(d);
    write_small_modes(d / "modes.h5");
    shorten(d / "modes.h5", "dos", 2);
    expect_refusal("figures", d, "modes.h5");
  }
  fs::remove_all(root);
}

TEST_CASE("a damaged packing.h5 of the same parameters is refused, not reused", "[unit][io][cli]") {
  const fs::path root = scratch("reuse");
  const fs::path out = root / "out";
  std::ofstream(root / "case.toml") << "[packing]\nnz = 4\nseed = 1\n";
  std::ofstream(root / "other.toml") << "[packing]\nnz = 5\nseed = 1\n";
  auto pack = [&](const char* toml) {
    const fs::path log = root / "pack.log";
    const ProgramResult r =
        run_program({"timeout", "120", GRAINWAVE_CLI, "pack", (root / toml).string(), "-o", out.string(), "-q"}, root, log);
    INFO("pack " << toml << " -> exit " << r.exit_code << " signal " << r.signal << "\n" << grainwave::test::read_text(log));
    CHECK(r.signal == 0);
    return std::pair<int, std::string>(r.exit_code, grainwave::test::read_text(log));
  };
  REQUIRE(pack("case.toml").first == 0);
  poke(out / "packing.h5", "packing/u", 7, NAN);
  const auto [code, msg] = pack("case.toml");
  CHECK(code == 2);
  CHECK(has(msg, (out / "packing.h5").string()));
  CHECK(has(msg, "packing/u"));
  // Another parameter set does not read the damaged particles: a new packing replaces it.
  CHECK(pack("other.toml").first == 0);
  CHECK(load_packing((out / "packing.h5").string(), 5e-5).packing.nz == 5);
  fs::remove_all(root);
}

TEST_CASE("modes.h5: the window with its vectors reads as written, damaged shapes are refused", "[unit][io]") {
  const fs::path dir = scratch("modes-window");
  const fs::path file = dir / "modes.h5";
  const std::size_t n = 6, nw = 2, nz = 2;
  Eigen::MatrixXd vectors(n, nw), amplitude(nz, nw);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < nw; ++j) vectors(Eigen::Index(i), Eigen::Index(j)) = double(10 * i + j);
  amplitude << 0.25, 0.5, 0.75, 0.5;
  auto write = [&] {
    ModesFileWriter w(file.string(), "test", "");
    DofMap dofs;
    dofs.particle = {0, 0, 0, 1, 1, 1};
    dofs.component = {0, 1, 2, 0, 1, 2};
    w.dofs(dofs);
    w.window(Eigen::Vector2d(1e3, 2e3), Eigen::Vector2d(1e-12, 2e-12), Eigen::Vector2d(0.5, 0.7), amplitude, vectors);
    w.commit();
  };
  write();
  const auto win = read_modes_window(file.string());
  REQUIRE(win);
  CHECK(win->dofs == n);
  CHECK(win->layers == nz);
  CHECK(win->frequency == std::vector<double>{1e3, 2e3});
  CHECK(win->participation_ratio == std::vector<double>{0.5, 0.7});
  CHECK(win->layer_amplitude == std::vector<double>{0.25, 0.5, 0.75, 0.5});  // row-major [nz][W]
  REQUIRE(win->vectors.size() == n * nw);
  CHECK(win->vectors[3 * nw + 1] == 31.0);  // [n][W]: row 3, column 1
  auto refused = [&](const std::string& what) {
    const std::string msg = refusal([&] { read_modes_window(file.string()); });
    CHECK(has(msg, file.string()));
    CHECK(has(msg, what));
    write();
  };
  shorten(file, "window/residual", 1);
  refused("window/residual");
  replace_dataset(file, "window/vectors", std::vector<double>(10), {5, 2});
  refused("window/vectors");
  poke(file, "window/layer_amplitude", 1, NAN);
  refused("window/layer_amplitude");
  // A file without a window has none.
  write_small_modes(file);
  CHECK_FALSE(read_modes_window(file.string()));
  fs::remove_all(dir);
}
