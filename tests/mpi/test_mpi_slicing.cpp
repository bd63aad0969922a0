// The participation ratio per bin by SLEPc's spectrum slicing ([modes]
// solver = "slepc", participation = "slices"; src/mpi/slicing.cpp) against
// the serial slicing (modes/slicing.hpp, solver = "block"): `mpirun -np 2
// grainwave modes` on the 4 x 4 x 50 Da = 2 delta_bar packing with
// tangential springs (4800 DOFs), 8 bins on 10-20 kHz (482 modes): the
// inertia counts per bin exactly, every mode's frequency to 1e-9 relative,
// the mean PR per bin to 1e-8; every 2nd bin alone (participation_bin_stride
// = 2, one interval per bin) gives those bins of the full slicing; sampled
// bins (participation_modes_per_bin = 30: the 30 modes nearest each bin's
// midpoint) give the serial sampling's modes, means and standard errors; a
// bad band is refused with one message.  Skipped with a warning when
// grainwave was built without MPI (-DGRAINWAVE_MPI=ON).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "grainwave/io/h5.hpp"
#include "grainwave/util/process.hpp"
#include "support/cli.hpp"
#include "support/mpi.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

/// The MPI tests' packing (support/mpi.hpp), no window, the PR per bin on 10-20 kHz.
std::string slicing_case(const std::string& solver, const std::string& extra = "") {
  return test::mpi_case("mpi_slices", "spectrum = \"kpm\"\nsolver = \"" + solver +
                                          "\"\nnev = 0\nkpm_moments = 64\nkpm_vectors = 2\nbins = 80\n"
                                          "participation = \"slices\"\nparticipation_f_min_khz = 10\n"
                                          "participation_f_max_khz = 20\nparticipation_bins = 8\n" +
                                          extra);
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

/// `mpirun -np 2 grainwave -q modes CASE -o DIR` with DIR/packing.h5 from `packing`.
void run_distributed(const fs::path& dir, const std::string& name, const fs::path& packing) {
  fs::create_directories(dir / name);
  fs::copy_file(packing, dir / name / "packing.h5");
  const fs::path log = dir / (name + ".log");
  const ProgramResult r =
      test::mpirun2({"-q", "modes", (dir / (name + ".toml")).string(), "-o", (dir / name).string()}, log);
  INFO(test::read_text(log));
  REQUIRE(r.ok());
}

}  // namespace

TEST_CASE("mpirun -np 2 modes: the PR per bin by SLEPc spectrum slicing is the serial slicing's", "[mpi][physics]") {
  GRAINWAVE_SKIP_WITHOUT_MPI();
  const fs::path dir = test::fresh_test_dir("mpi-slicing");
  write(dir / "block.toml", slicing_case("block"));
  write(dir / "slepc.toml", slicing_case("slepc"));
  write(dir / "stride.toml", slicing_case("slepc", "participation_bin_stride = 2\n"));
  const test::CliResult serial =
      test::run_cli("-q modes " + (dir / "block.toml").string() + " -o " + (dir / "serial").string(), dir);
  INFO(serial.err);
  REQUIRE(serial.exit_code == 0);
  run_distributed(dir, "slepc", dir / "serial" / "packing.h5");
  run_distributed(dir, "stride", dir / "serial" / "packing.h5");
  const H5File a = H5File::open((dir / "serial" / "modes.h5").string());
  const H5File b = H5File::open((dir / "slepc" / "modes.h5").string());
  const H5File c = H5File::open((dir / "stride" / "modes.h5").string());
  const std::vector<std::int64_t> na = a.read_ints("participation/count");
  REQUIRE(na.size() == 8);
  CHECK(b.read_ints("participation/count") == na);
  CHECK(c.read_ints("participation/count") == na);
  CHECK(b.read_ints("participation/found") == na);
  CHECK(a.read_ints("participation/found") == na);
  CHECK(a.read_doubles("participation/edges") == b.read_doubles("participation/edges"));
  // Every mode of the band: frequencies to 1e-9 relative, in the same order.
  const std::vector<double> fa = a.read_doubles("participation/frequency"), fb = b.read_doubles("participation/frequency");
  long band = 0;
  for (std::int64_t v : na) band += long(v);
  CHECK(band > 400);  // a real test of many windows: 482 modes here
  REQUIRE(long(fa.size()) == band);
  REQUIRE(fb.size() == fa.size());
  for (std::size_t i = 0; i < fa.size(); ++i) CHECK(std::abs(fb[i] - fa[i]) <= 1e-9 * fa[i]);
  CHECK(b.unit("participation/frequency") == "Hz");
  CHECK(b.unit("participation/mean_pr") == "1");
  // Mean PR per bin to 1e-8 (the vectors' PR agree to ~1e-9; non-degenerate modes).
  const std::vector<double> ma = a.read_doubles("participation/mean_pr"), mb = b.read_doubles("participation/mean_pr"),
                            mc = c.read_doubles("participation/mean_pr"), sb = b.read_doubles("participation/stderr_pr");
  const std::vector<std::int64_t> fc = c.read_ints("participation/found");
  for (std::size_t k = 0; k < ma.size(); ++k) {
    INFO("bin " << k);
    CHECK(ma[k] > 0.0);
    CHECK(std::abs(mb[k] - ma[k]) <= 1e-8 * ma[k]);
    CHECK(sb[k] == 0.0);  // every mode found
    // bin_stride 2: the even bins alone (one interval each), the odd ones counted only.
    if (k % 2 == 0) {
      CHECK(fc[k] == na[k]);
      CHECK(std::abs(mc[k] - ma[k]) <= 1e-8 * ma[k]);
    } else {
      CHECK(fc[k] == 0);
      CHECK(std::isnan(mc[k]));
    }
  }
  // Sampled bins: the serial sampling's 30 nearest modes, means and standard errors.
  const std::string sampled = "participation_modes_per_bin = 30\n";
  write(dir / "block-sampled.toml", slicing_case("block", sampled));
  write(dir / "sampled.toml", slicing_case("slepc", sampled));
  const test::CliResult ss = test::run_cli(
      "-q modes " + (dir / "block-sampled.toml").string() + " -o " + (dir / "serial-sampled").string(), dir);
  INFO(ss.err);
  REQUIRE(ss.exit_code == 0);
  run_distributed(dir, "sampled", dir / "serial" / "packing.h5");
  const H5File d = H5File::open((dir / "serial-sampled" / "modes.h5").string());
  const H5File e = H5File::open((dir / "sampled" / "modes.h5").string());
  const std::vector<std::int64_t> nd = d.read_ints("participation/found");
  CHECK(e.read_ints("participation/found") == nd);
  CHECK(e.read_ints("participation/count") == na);
  long sampled_bins = 0;
  for (std::size_t k = 0; k < nd.size(); ++k) sampled_bins += na[k] > 30 ? 1 : 0;
  CHECK(sampled_bins >= 4);  // bins of 50 to 121 modes: 30 each
  const std::vector<double> fd = d.read_doubles("participation/frequency"), fe = e.read_doubles("participation/frequency");
  REQUIRE(fe.size() == fd.size());
  for (std::size_t i = 0; i < fd.size(); ++i) CHECK(std::abs(fe[i] - fd[i]) <= 1e-9 * fd[i]);
  const std::vector<double> md = d.read_doubles("participation/mean_pr"), me = e.read_doubles("participation/mean_pr"),
                            sd = d.read_doubles("participation/stderr_pr"), se = e.read_doubles("participation/stderr_pr");
  for (std::size_t k = 0; k < md.size(); ++k) {
    INFO("sampled, bin " << k);
    CHECK(std::abs(me[k] - md[k]) <= 1e-8 * md[k]);
    CHECK(std::abs(se[k] - sd[k]) <= 1e-8 * md[k]);
    CHECK((na[k] > 30) == (sd[k] > 0.0));  // a standard error where sampled, 0 where every mode was found
  }
  CHECK(e.read_string_attribute("estimator", "/participation") == d.read_string_attribute("estimator", "/participation"));
  const nlohmann::json s = nlohmann::json::parse(test::read_text(dir / "slepc" / "summary.json"));
  const auto& p = s.at("modes").at("participation");
  CHECK(p.at("modes_found").get<long>() == band);
  CHECK(p.at("max_residual").get<double>() < 1e-9);
  CHECK(p.at("estimator").get<std::string>() == "all modes");
  CHECK(p.at("slices").get<long>() >= 1);
  fs::remove_all(dir);
}

TEST_CASE("mpirun -np 2 modes: a bad slicing band is refused once, exit code 2, nothing written", "[mpi][cli]") {
  GRAINWAVE_SKIP_WITHOUT_MPI();
  const fs::path dir = test::fresh_test_dir("mpi-slicing-bad");
  std::string text = slicing_case("slepc");
  const std::string good = "participation_f_max_khz = 20";
  text.replace(text.find(good), good.size(), "participation_f_max_khz = 5");  // below participation_f_min_khz
  write(dir / "bad.toml", text);
  const auto line = std::count(text.begin(), text.begin() + long(text.find("participation_f_max_khz")), '\n') + 1;
  const ProgramResult r = test::mpirun2({"modes", (dir / "bad.toml").string(), "-o", (dir / "out").string()},
                                  dir / "mpirun.log");
  const std::string log = test::read_text(dir / "mpirun.log");
  INFO(log);
  CHECK(r.exit_code == 2);
  const std::string message = "bad.toml:" + std::to_string(line) + ":";
  std::size_t count = 0;
  for (std::size_t at = log.find(message); at != std::string::npos; at = log.find(message, at + 1)) ++count;
  CHECK(count == 1);
  CHECK(log.find("participation_f_max_khz") != std::string::npos);
  CHECK(log.find("must exceed participation_f_min_khz") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}
