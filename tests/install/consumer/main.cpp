// A program built against an installed grainwave (find_package or pkg-config):
// the case parser (toml++), the Bloch matrix of the crystal (Eigen) and, given
// a directory, a whole run (HDF5, FFTW, CHOLMOD, ARPACK, LAPACK, OpenMP).
#include <cstdio>
#include <numbers>

#include "grainwave/modes/bloch.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/run/ensemble.hpp"
#include "grainwave/version.hpp"

int main(int argc, char** argv) {
  using namespace grainwave;
  const Case c = parse_case("[packing]\nnz = 12\nseed = 1\n[pulse]\nduration_s = 1e-4\n", "consumer.toml");
  const BlochCrystal crystal(c.packing.fcc, c.contact);
  // The top of the P branch, at the zone boundary q = pi / h along z [Hz].
  const Vec3 q(0, 0, std::numbers::pi / crystal.layer_spacing());
  std::printf("grainwave %s\nf_max_hz %.15e\n", version, crystal.frequencies(q).maxCoeff());
  if (argc > 1) run_case(c, argv[1], RunOptions{.command = "consumer", .quiet = true});
  return 0;
}
