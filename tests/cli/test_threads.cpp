// The thread count of the numerical libraries (--threads) must not change a
// bit of the results: the relaxed positions and every recorded signal of
// --threads 1 and --threads 2 are compared bit for bit.
#include <catch2/catch.hpp>

#include "support/cli.hpp"

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "grainwave/io/h5.hpp"
#include "grainwave/util/process.hpp"

using namespace grainwave;
namespace fs = std::filesystem;

namespace {

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
}  // namespace

TEST_CASE("library threads 1 and 2 (--threads) give the same relaxed packing and signals to the bit", "[cli][threads]") {
  const fs::path root = fs::temp_directory_path() / ("gw-threads-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  // The default cross-section and height: its supernodes are large enough
  // for OpenBLAS to thread the kernels of CHOLMOD's factorisation.
  std::ofstream(root / "case.toml") << "[packing]\nnx = 4\nny = 4\nnz = 200\nseed = 1\n"
                                       "[pulse]\nduration_s = 2e-4\n";
  for (const char* n : {"1", "2"}) {
    const fs::path out = root / (std::string("t") + n);
    const ProgramResult r = run_program(
        {GRAINWAVE_CLI, "--threads", n, "pulse", (root / "case.toml").string(), "-o", out.string(), "-q"}, root,
        root / "log.txt");
    INFO(grainwave::test::read_text(root / "log.txt"));
    REQUIRE(r.ok());
  }
  const auto p1 = H5File::open((root / "t1" / "packing.h5").string());
  const auto p2 = H5File::open((root / "t2" / "packing.h5").string());
  CHECK(same_bits(p1.read_doubles("packing/u"), p2.read_doubles("packing/u")));
  const auto s1 = H5File::open((root / "t1" / "pulse.h5").string());
  const auto s2 = H5File::open((root / "t2" / "pulse.h5").string());
  for (const char* name : {"u_x", "u_z", "v_x", "v_z", "sigma_xz", "sigma_zz", "sigma_zz_static", "kinetic",
                           "potential"}) {
    INFO(name);
    CHECK(same_bits(s1.read_doubles(name), s2.read_doubles(name)));
  }
  fs::remove_all(root);
}
