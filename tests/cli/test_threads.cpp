// The thread counts (--threads, --library-threads) must not change a bit of
// the results: the relaxed positions and every recorded signal of 1 and 2
// library threads, and every dataset of a whole ensemble run (two
// realisations side by side or one after the other) for --threads 1, 2, 3.
#include <catch2/catch.hpp>

#include "support/cli.hpp"
#include "support/python.hpp"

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

TEST_CASE("library threads 1 and 2 (--library-threads) give the same relaxed packing and signals to the bit", "[cli][threads]") {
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
        {GRAINWAVE_CLI, "--library-threads", n, "pulse", (root / "case.toml").string(), "-o", out.string(), "-q"}, root,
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

namespace {

// Every dataset of every HDF5 file under two output directories, compared
// byte for byte (dtype, shape and raw bytes), except the window of modes
// (docs/performance.md: the one result the library threads may change);
// summary.json compared with the times (and the rate from a time), the
// stages' times and memory (a measurement of the machine; realisations side
// by side share the process's peak), the command line and the window left
// out.  Prints what differs; exit code 1
// then.
const char* const compare_runs_py = R"PY(
import json, os, sys
import h5py
a, b = sys.argv[1], sys.argv[2]
bad = []
files = 0
datasets = 0
for root, _, names in os.walk(a):
    for n in sorted(names):
        pa = os.path.join(root, n)
        pb = os.path.join(b, os.path.relpath(pa, a))
        if n.endswith('.h5'):
            files += 1
            if not os.path.exists(pb):
                bad.append('missing ' + pb); continue
            with h5py.File(pa, 'r') as fa, h5py.File(pb, 'r') as fb:
                names_a, names_b = [], []
                fa.visititems(lambda k, o: names_a.append(k) if isinstance(o, h5py.Dataset) else None)
                fb.visititems(lambda k, o: names_b.append(k) if isinstance(o, h5py.Dataset) else None)
                if sorted(names_a) != sorted(names_b):
                    bad.append(pa + ': other datasets'); continue
                for k in names_a:
                    if n == 'modes.h5' and k.startswith('window/'):
                        continue
                    x, y = fa[k], fb[k]
                    datasets += 1
                    if x.dtype != y.dtype or x.shape != y.shape or x[()].tobytes() != y[()].tobytes():
                        bad.append(pa + ': ' + k)
        elif n == 'summary.json':
            def strip(j):
                if isinstance(j, dict):
                    return {k: strip(v) for k, v in j.items()
                            if k not in ('command', 'window', 'seconds', 'wall_time_s', 'particle_steps_per_s',
                                      'stages', 'peak_resident_gib')}
                if isinstance(j, list):
                    return [strip(v) for v in j]
                return j
            if strip(json.load(open(pa))) != strip(json.load(open(pb))):
                bad.append(pa + ': summary.json differs')
print(files, 'files,', datasets, 'datasets compared')
for x in bad:
    print('differs:', x)
sys.exit(1 if bad or files < 10 else 0)
)PY";

}  // namespace

TEST_CASE("a whole ensemble run (pulse, KPM modes, 2 seeds) gives the same bits for --threads 1, 2 and 3",
          "[cli][threads]") {
  if (!grainwave::test::python_module("h5py")) {
    WARN("skipped: no python3 with h5py");
    return;
  }
  const fs::path root = fs::temp_directory_path() / ("gw-threads-run-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  // Small enough for three runs in seconds; more than 64 particles, so the
  // assembly of K has several column chunks.
  std::ofstream(root / "case.toml") << "[packing]\nnx = 3\nny = 3\nnz = 10\nseeds = [1, 2]\n"
                                       "[pulse]\nduration_s = 1e-4\n"
                                       "[modes]\nkpm_moments = 256\nkpm_vectors = 4\nnev = 8\nbins = 100\n";
  for (const char* n : {"1", "2", "3"}) {
    const fs::path out = root / (std::string("t") + n);
    const fs::path log = root / (std::string("log") + n + ".txt");
    const ProgramResult r =
        run_program({GRAINWAVE_CLI, "--threads", n, "run", (root / "case.toml").string(), "-o", out.string()}, root,
                    log);
    const std::string text = grainwave::test::read_text(log);
    INFO(text);
    REQUIRE(r.ok());
    // Side by side, one line per finished stage of each realisation and no
    // progress lines of the stages; one after the other, the stages' own lines.
    const bool parallel = std::string(n) != "1";
    CHECK((text.find("seed 2: modes done") != std::string::npos) == parallel);
    CHECK((text.find("modes: KPM") != std::string::npos) == !parallel);
  }
  for (const char* n : {"2", "3"}) {
    INFO("--threads 1 against --threads " << n);
    const auto cmp = grainwave::test::run_python("h5py", root, std::string("compare") + n, compare_runs_py,
                                                 {(root / "t1").string(), (root / (std::string("t") + n)).string()});
    INFO(cmp.output);
    CHECK(cmp.ok);
  }
  fs::remove_all(root);
}
