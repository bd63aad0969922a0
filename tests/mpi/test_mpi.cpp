// The distributed route ([modes] solver = "slepc", src/mpi) against the
// serial one: `mpirun -np 2 grainwave modes` on a 4 x 4 x 50 Da = 2
// delta_bar packing with tangential springs (4800 DOFs, 6 per particle)
// gives the serial block solver's window and the serial KPM DOS and S(k, f);
// bad input prints its message once.  Skipped with a warning when grainwave
// was built without MPI (-DGRAINWAVE_MPI=ON).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "grainwave/io/h5.hpp"
#include "grainwave/util/process.hpp"
#include "support/cli.hpp"
#include "support/mpi.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

/// The MPI tests' packing (support/mpi.hpp); `solver` for the window.
std::string small_case(const std::string& solver, const std::string& extra = "") {
  return test::mpi_case("mpi_small", "spectrum = \"kpm\"\nsolver = \"" + solver +
                                         "\"\nnev = 40\ntarget_khz = 20\nkpm_moments = 128\nkpm_vectors = 2\nbins = 80\n" +
                                         extra);
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

}  // namespace

TEST_CASE("mpirun -np 2 modes with solver = slepc: the serial block window and the serial KPM", "[mpi][physics]") {
  GRAINWAVE_SKIP_WITHOUT_MPI();
  const fs::path dir = test::fresh_test_dir("mpi-window");
  write(dir / "block.toml", small_case("block"));
  write(dir / "slepc.toml", small_case("slepc"));
  const test::CliResult serial = test::run_cli("-q modes " + (dir / "block.toml").string() + " -o " +
                                                   (dir / "serial").string(), dir);
  REQUIRE(serial.exit_code == 0);
  // The same relaxed packing (reused: the solver is not a packing parameter).
  fs::create_directories(dir / "mpi");
  fs::copy_file(dir / "serial" / "packing.h5", dir / "mpi" / "packing.h5");
  const ProgramResult r = test::mpirun2({"-q", "modes", (dir / "slepc.toml").string(), "-o", (dir / "mpi").string()},
                                  dir / "mpirun.log");
  INFO(test::read_text(dir / "mpirun.log"));
  REQUIRE(r.ok());
  const H5File a = H5File::open((dir / "serial" / "modes.h5").string());
  const H5File b = H5File::open((dir / "mpi" / "modes.h5").string());
  const std::vector<double> fa = a.read_doubles("window/frequency"), fb = b.read_doubles("window/frequency");
  REQUIRE(fa.size() == 40);
  REQUIRE(fb.size() == 40);
  for (std::size_t i = 0; i < fa.size(); ++i) CHECK(std::abs(fb[i] - fa[i]) <= 1e-9 * std::abs(fa[i]));
  CHECK(max_abs(b.read_doubles("window/residual")) < 1e-9);
  CHECK(b.unit("window/frequency") == "Hz");
  // M-normalised vectors: sum_r m_r phi_r^2 = 1 is checked through the
  // participation ratios agreeing with the serial ones (they use phi and m).
  const std::vector<double> pa = a.read_doubles("window/participation_ratio"),
                            pb = b.read_doubles("window/participation_ratio");
  REQUIRE(pa.size() == pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) CHECK(std::abs(pb[i] - pa[i]) <= 1e-6 * pa[i]);
  // KPM: the DOS and S(k, f) to 1e-10 of their largest value (the sums of
  // the moments differ from the serial ones in their order only).
  for (const char* name : {"dos", "spectral/S_P", "spectral/S_S"}) {
    INFO(name);
    const std::vector<double> x = a.read_doubles(name), y = b.read_doubles(name);
    REQUIRE(x.size() == y.size());
    double diff = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) diff = std::max(diff, std::abs(x[i] - y[i]));
    CHECK(diff <= 1e-10 * max_abs(x));
    CHECK(max_abs(x) > 0.0);
  }
  fs::remove_all(dir);
}

TEST_CASE("KPM over MPI with a k stride and the typical DOS: the serial moments, to the bit on one rank", "[mpi][physics]") {
  GRAINWAVE_SKIP_WITHOUT_MPI();
  const fs::path dir = test::fresh_test_dir("mpi-kpm");
  const std::string kpm = "\"\nnev = 0\nkpm_moments = 64\nkpm_vectors = 3\nkpm_k_stride = 3\ntypical_dos_sites = 7\n";
  write(dir / "block.toml", test::mpi_case("mpi_kpm", "spectrum = \"kpm\"\nsolver = \"block" + kpm));
  write(dir / "slepc.toml", test::mpi_case("mpi_kpm", "spectrum = \"kpm\"\nsolver = \"slepc" + kpm));
  const test::CliResult serial = test::run_cli("-q modes " + (dir / "block.toml").string() + " -o " +
                                                   (dir / "serial").string(), dir);
  REQUIRE(serial.exit_code == 0);
  const H5File a = H5File::open((dir / "serial" / "modes.h5").string());
  REQUIRE(a.read_doubles("spectral/k").size() == 17);  // n = 1, 4, ..., 49 of nz = 50
  for (const int np : {1, 2}) {
    INFO(np << " ranks");
    const fs::path out = dir / ("mpi" + std::to_string(np));
    fs::create_directories(out);
    fs::copy_file(dir / "serial" / "packing.h5", out / "packing.h5");
    const ProgramResult r =
        run_program({test::mpiexec, "--allow-run-as-root", "--oversubscribe", "-np", std::to_string(np), GRAINWAVE_CLI,
                     "--threads", "1", "-q", "modes", (dir / "slepc.toml").string(), "-o", out.string()},
                    {}, dir / "mpirun.log");
    INFO(test::read_text(dir / "mpirun.log"));
    REQUIRE(r.ok());
    const H5File b = H5File::open((out / "modes.h5").string());
    CHECK(b.read_doubles("spectral/k") == a.read_doubles("spectral/k"));
    CHECK(b.read_ints("typical_dos/particles") == a.read_ints("typical_dos/particles"));
    for (const char* name : {"dos", "spectral/S_P", "spectral/S_S", "typical_dos/typical", "typical_dos/mean"}) {
      INFO(name);
      const std::vector<double> x = a.read_doubles(name), y = b.read_doubles(name);
      REQUIRE(x.size() == y.size());
      REQUIRE(max_abs(x) > 0.0);
      if (np == 1) {
        CHECK(x == y);  // the serial rows, chunks and panels: the same sums in the same order
      } else {
        double diff = 0.0;
        for (std::size_t i = 0; i < x.size(); ++i) diff = std::max(diff, std::abs(x[i] - y[i]));
        CHECK(diff <= 1e-10 * max_abs(x));
      }
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("mpirun -np 2 modes with bad input: one message, exit code 2, nothing written", "[mpi][cli]") {
  GRAINWAVE_SKIP_WITHOUT_MPI();
  const fs::path dir = test::fresh_test_dir("mpi-bad");
  const std::string text = small_case("slepc", "kpm_vectors_typo = 3\n");
  write(dir / "bad.toml", text);
  const auto line = std::count(text.begin(), text.begin() + long(text.find("kpm_vectors_typo")), '\n') + 1;
  const ProgramResult r = test::mpirun2({"modes", (dir / "bad.toml").string(), "-o", (dir / "out").string()},
                                  dir / "mpirun.log");
  const std::string log = test::read_text(dir / "mpirun.log");
  INFO(log);
  CHECK(r.exit_code == 2);
  const std::string message = "bad.toml:" + std::to_string(line) + ":";
  std::size_t count = 0;
  for (std::size_t at = log.find(message); at != std::string::npos; at = log.find(message, at + 1)) ++count;
  CHECK(count == 1);
  CHECK(log.find("kpm_vectors_typo") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST_CASE("solver = slepc without spectrum = kpm is refused", "[mpi][unit]") {
  const fs::path dir = test::fresh_test_dir("mpi-full");
  std::string text = small_case("slepc");
  text.replace(text.find("spectrum = \"kpm\""), 16, "spectrum = \"full\"");
  write(dir / "full.toml", text);
  const test::CliResult r = test::run_cli("check " + (dir / "full.toml").string(), dir);
  CHECK(r.exit_code == 2);
  if (*test::mpiexec) CHECK(r.err.find("needs spectrum = \"kpm\"") != std::string::npos);
  else CHECK(r.err.find("this grainwave was built without MPI (-DGRAINWAVE_MPI=ON)") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("The MPI module is opened only for the distributed route, and its absence is said before any work",
          "[mpi][unit]") {
  GRAINWAVE_SKIP_WITHOUT_MPI();
  // A copy of the CLI in a folder without grainwave-mpi.so: the serial verbs
  // run (they never open the module); solver = "slepc" (modes, check) fails with the paths
  // tried, exit code 1, before the packing is built.
  const fs::path dir = test::fresh_test_dir("mpi-module");
  const fs::path cli = dir / "bin" / "grainwave";
  fs::create_directories(cli.parent_path());
  fs::copy_file(GRAINWAVE_CLI, cli);
  write(dir / "serial.toml", small_case("block"));
  write(dir / "slepc.toml", small_case("slepc"));
  const ProgramResult check = run_program({cli.string(), "-q", "check", (dir / "serial.toml").string()}, dir,
                                          dir / "check.log");
  CHECK(check.ok());
  const ProgramResult r = run_program({cli.string(), "-q", "--threads", "1", "modes", (dir / "slepc.toml").string(),
                                       "-o", (dir / "out").string()},
                                      dir, dir / "slepc.log");
  CHECK(r.exit_code == 1);
  std::ifstream in(dir / "slepc.log");
  const std::string log((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  INFO(log);
  CHECK(log.find("needs the module grainwave-mpi.so") != std::string::npos);
  CHECK(log.find((dir / "bin" / "grainwave-mpi.so").string()) != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "out"));
  // `check` says it too
  const ProgramResult check_slepc =
      run_program({cli.string(), "-q", "check", (dir / "slepc.toml").string()}, dir, dir / "check-slepc.log");
  CHECK(check_slepc.exit_code == 1);
  fs::remove_all(dir);
}
