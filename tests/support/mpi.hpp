#pragma once
// Shared by the tests of the distributed route (tests/mpi): the mpirun of the
// build, the skip when there is none, and a 2-rank run of the CLI.
#include <filesystem>
#include <string>
#include <vector>

#include "grainwave/util/process.hpp"

namespace grainwave::test {

#ifdef GRAINWAVE_MPIEXEC
inline constexpr const char* mpiexec = GRAINWAVE_MPIEXEC;
#else
inline constexpr const char* mpiexec = "";
#endif

/// The packing of the MPI tests: 4 x 4 x 50, radii a0 + U(-2 delta_bar,
/// 2 delta_bar), seed 1, linear contacts with tangential springs (4800 DOFs,
/// 6 per particle); the [case] name and a [modes] table follow.
inline std::string mpi_case(const std::string& name, const std::string& modes) {
  return "[case]\nname = \"" + name +
         "\"\n"
         "[packing]\nnx = 4\nny = 4\nnz = 50\nradius_m = 1e-3\ndensity_kg_m3 = 2000\noverlap_m = 1e-6\n"
         "radius_spread_overlaps = 2.0\nseeds = [1]\n"
         "[contact]\nmodel = \"linear\"\nk_N_m = 1e5\ntangential = true\nkt_over_k = 0.2\nmu = 0.5\n"
         "[modes]\n" +
         modes;
}

/// `mpirun -np 2 grainwave --threads 1 ARGS`, output and errors in `log`.
inline ProgramResult mpirun2(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<std::string> argv{mpiexec, "--allow-run-as-root", "--oversubscribe", "-np", "2", GRAINWAVE_CLI,
                                "--threads", "1"};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_program(argv, {}, log);
}

}  // namespace grainwave::test

/// At the top of an [mpi] test: returns (with a warning saying why) when
/// grainwave was built without MPI.
#define GRAINWAVE_SKIP_WITHOUT_MPI()                                          \
  do {                                                                        \
    if (!*grainwave::test::mpiexec) {                                         \
      WARN("skipped: grainwave was built without MPI (-DGRAINWAVE_MPI=ON)"); \
      return;                                                                 \
    }                                                                         \
  } while (0)
