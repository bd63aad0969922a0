// The ridge's sine fit and velocities in modes.h5 (io/modes_file.hpp):
// written with units, read back checked.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "grainwave/io/h5.hpp"
#include "grainwave/io/modes_file.hpp"

namespace fs = std::filesystem;
using namespace grainwave;

TEST_CASE("modes.h5: ridge, sine fit and velocities of one polarisation, with units, read back", "[unit][io]") {
  const fs::path dir = fs::temp_directory_path() / ("grainwave-test-ridge-files-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "modes.h5").string();
  RidgeAnalysis r;
  for (int n = 1; n <= 6; ++n) {
    r.ridge.k.push_back(10.0 * n);
    r.ridge.omega.push_back(2000.0 * n + 5.0 * n * n);
  }
  r.sine = fit::fit_ridge_sine(r.ridge, 1.4e-3);
  r.velocity = fit::ridge_velocity(r.ridge);
  {
    ModesFileWriter w(path, "test", "");
    w.grid({10.0, 20.0}, {100.0, 300.0});
    w.ridge(Polarisation::P, r, 49e3, 218.0);
    w.ridge(Polarisation::S, r, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
    w.commit();
  }
  const auto p = read_modes_velocity(path, Polarisation::P);
  REQUIRE(p);
  CHECK(p->velocity.k == r.velocity.k);
  CHECK(p->velocity.frequency == r.velocity.frequency);
  CHECK(p->velocity.phase == r.velocity.phase);
  for (std::size_t i = 0; i < r.velocity.k.size(); ++i) CHECK(p->velocity.group[i] == r.velocity.group[i]);
  CHECK(p->crystal_f0_hz == 49e3);
  CHECK(p->crystal_speed_m_s == 218.0);
  const auto s = read_modes_velocity(path, Polarisation::S);
  REQUIRE(s);
  CHECK(std::isnan(s->crystal_f0_hz));  // not written: no closed form
  const H5File f = H5File::open(path);
  CHECK(f.unit("sine_fit/P/f0") == "Hz");
  CHECK(f.unit("sine_fit/P/speed") == "m/s");
  CHECK(f.unit("sine_fit/P/k_min") == "rad/m");
  CHECK(f.unit("velocity/P/group_error") == "m/s");
  CHECK(f.unit("ridge/S/omega") == "rad/s");
  CHECK(f.read_scalar("sine_fit/P/f0") == r.sine.omega0 / (2 * M_PI));
  CHECK(f.read_scalar("sine_fit/P/points") == 6.0);
  CHECK(f.read_scalar("sine_fit/P/k_max") == 60.0);
  // A file without velocities (written before them): none.
  {
    ModesFileWriter w(path, "test", "");
    w.grid({10.0, 20.0}, {100.0, 300.0});
    w.commit();
  }
  CHECK_FALSE(read_modes_velocity(path, Polarisation::P));
  fs::remove_all(dir);
}
