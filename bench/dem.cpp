// Benchmark of the DEM pulse route (run_pulse): the paper's P-wave run
// (4 x 4 x 200 monodisperse FCC, dt = tc/50, T = 1.5e-3 s, samples every
// 1e-6 s) with linear, Hertz and frictional contacts, with and without
// recording, and the growth of the cost with the cross-section (4x4 .. 32x32,
// shorter T for the large ones so that every run does ~1e7 particle-steps).
//
// Throughput = particles x regular steps / time: wall time of the
// integration (run_pulse's own timer, setup excluded) and this thread's CPU
// time of the whole run_pulse call (setup included; less sensitive to other
// processes on a shared machine).  Best of the repeats.  Recorded runs use the
// default sampling (interpolation of the regular grid, one force evaluation
// per step, up to 3 steps past T); the "split" rows use the earlier scheme
// (Sampling::split: the step containing a sample time is split there, ~1.4
// force evaluations per regular step at dt = tc/50).  The table gives both
// counts.  The frictionless force loops run with the widest instruction set
// the CPU has (AVX-512, AVX2 or generic; see pulse/integrator.hpp and
// util/simd.hpp: GRAINWAVE_SIMD limits it); the rows marked "AVX2
// loops" and "generic loops" force a narrower one (same signals to the bit).
//
// Usage: bench_dem [repeats (default 3)] [--quick] [--only TEXT [--nz N]]
//        bench_dem --threads-8x8 [repeats (default 3)] [--only TEXT] [--with T]
//   --only TEXT: only the 4x4x200 linear / frictional rows (recording or
//   not) whose name contains TEXT (--nz N: on 4 x 4 x N, e.g. a column whose
//   arrays fit in cache); --threads-8x8: the 1- against 2-thread
//   runs of threads_8x8 below, with --only the laws ("frictionless",
//   "frictional") whose name contains TEXT, with --with T only the runs on
//   T threads (no ratio: for a profile of one of them).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "grainwave/pulse/run_pulse.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/util/simd.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/util/timer.hpp"

using namespace grainwave;

namespace {

struct Row {
  std::string name;
  std::size_t particles;
  long steps, evals;
  double seconds, rate, cpu_seconds, cpu_rate;
};

Row measure(const std::string& name, int nxy, double duration, const ContactLaw& law, bool record, int repeats,
            double dt = 0.0, Sampling sampling = Sampling::interpolate, Isa simd = Isa::avx512, int nz = 0) {
  const Isa before = set_isa_limit(simd);
  FccSpec spec;
  spec.nx = spec.ny = nxy;
  if (nz > 0) spec.nz = nz;
  const Packing p = make_fcc(spec);
  PulseOptions o;
  o.duration = duration;
  o.record = record;
  o.dt = dt;  // 0: tc / 50
  o.sampling = sampling;
  std::vector<double> t, c;
  PulseResult r;
  for (int k = 0; k < repeats; ++k) {
    const double c0 = thread_cpu_seconds();
    r = run_pulse(p, law, o);
    c.push_back(thread_cpu_seconds() - c0);
    if (!r.completed) std::fprintf(stderr, "%s: %s\n", name.c_str(), r.message.c_str());
    t.push_back(r.seconds);
  }
  set_isa_limit(before);
  const double sec = *std::min_element(t.begin(), t.end());
  const double cpu = *std::min_element(c.begin(), c.end());
  const double work = double(r.particles) * double(r.steps);
  return {name, r.particles, r.steps, r.force_evaluations, sec, work / sec, cpu, work / cpu};
}

// FNV-1a of the bytes of the recorded arrays: two builds record the same
// signals when their digests agree.
std::uint64_t digest(const PulseResult& r) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const auto* a : {&r.sigma_zz, &r.sigma_xz, &r.u_z, &r.u_x, &r.v_z, &r.v_x, &r.kinetic}) {
    const auto* b = reinterpret_cast<const unsigned char*>(a->data());
    for (std::size_t k = 0; k < a->size() * sizeof(double); ++k) h = (h ^ b[k]) * 1099511628211ULL;
  }
  return h;
}

void print(const Row& r) {
  std::printf("| %-46s | %7zu | %5ld | %5ld | %7.3f | %9.3g | %7.3f | %9.3g |\n", r.name.c_str(), r.particles, r.steps,
              r.evals, r.seconds, r.rate, r.cpu_seconds, r.cpu_rate);
  std::fflush(stdout);
}

// The relaxed Da = 2 delta_bar packing 8 x 8 x 200 (seed 1), P pulse with
// the default options (T = 1.5e-3 s), frictionless and frictional (k_t =
// 0.2 k, mu = 0.5), with 1 and 2 threads alternated (1, 2, 1, 2, ...):
// wall time of the integration (best of the repeats) and whether the
// recorded arrays are the same bits.
int threads_8x8(int repeats, const char* only, int with) {
  FccSpec spec;
  spec.nx = spec.ny = 8;
  Packing p = make_fcc(spec);
  randomise_radii(p, 2e-6, 1);
  {
    const ContactLaw law;
    ContactList cl(0.05e-3);
    cl.build(p);
    if (!relax(p, law, cl, {}).converged) {
      std::fprintf(stderr, "relaxation did not converge\n");
      return 1;
    }
  }
  std::printf("| 8x8x200 Da = 2 delta_bar | particles | steps | wall s, 1 thread (best of %d) | wall s, 2 threads | ratio | same bits |\n", repeats);
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | --- |\n");
  for (bool tangential : {false, true}) {
    if (only && !std::strstr(tangential ? "frictional" : "frictionless", only)) continue;
    ContactLaw law;
    law.tangential = tangential;
    double best[2] = {1e300, 1e300};
    PulseResult r[2];
    if (with > 0) {
      set_threads(with);
      for (int k = 0; k < repeats; ++k) best[0] = std::min(best[0], run_pulse(p, law, PulseOptions{}).seconds);
      set_threads(1);
      std::printf("| %s, %d threads only | | | %.3f | | | |\n", tangential ? "frictional" : "frictionless", with, best[0]);
      continue;
    }
    for (int k = 0; k < repeats; ++k)
      for (int t : {1, 2}) {
        set_threads(t);
        r[t - 1] = run_pulse(p, law, PulseOptions{});
        best[t - 1] = std::min(best[t - 1], r[t - 1].seconds);
      }
    set_threads(1);
    const bool same = digest(r[0]) == digest(r[1]) && r[0].sigma_zz == r[1].sigma_zz && r[0].kinetic == r[1].kinetic &&
                      r[0].v_z == r[1].v_z && r[0].u_z == r[1].u_z && r[0].potential == r[1].potential;
    std::printf("| %s | %zu | %ld | %.3f | %.3f | %.2f | %s |\n", tangential ? "frictional" : "frictionless",
                r[0].particles, r[0].steps, best[0], best[1], best[0] / best[1], same ? "yes" : "NO");
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  set_library_threads(1);
  int repeats = 3;
  bool quick = false;
  const char* only = nullptr;  // --only TEXT: the 4x4x200 rows whose name contains TEXT
  int nz = 200;                // --nz N: those rows on 4 x 4 x N instead
  bool threads_table = false;  // --threads-8x8
  int with = 0;                // --with T: the threads table's runs on T threads only
  for (int a = 1; a < argc; ++a) {
    if (std::strcmp(argv[a], "--quick") == 0) quick = true;
    else if (std::strcmp(argv[a], "--only") == 0 && a + 1 < argc) only = argv[++a];
    else if (std::strcmp(argv[a], "--nz") == 0 && a + 1 < argc) nz = std::max(2, std::atoi(argv[++a]));
    else if (std::strcmp(argv[a], "--threads-8x8") == 0) threads_table = true;
    else if (std::strcmp(argv[a], "--with") == 0 && a + 1 < argc) with = std::max(1, std::atoi(argv[++a]));
    else repeats = std::max(1, std::atoi(argv[a]));
  }
  if (threads_table) return threads_8x8(repeats, only, with);
  if (only) {
    const double T = 1.5e-3;
    ContactLaw linear, friction;
    friction.tangential = true;
    std::printf("| run | particles | steps | force evaluations | wall s | particle-steps/s (wall) | CPU s | particle-steps/s (CPU) |\n");
    std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    const std::string col = "4x4x" + std::to_string(nz);
    for (bool rec : {true, false}) {
      const std::string sfx = rec ? ", recording" : ", no recording";
      for (auto [law, what] : {std::pair{&linear, " linear"}, std::pair{&friction, " frictional"}})
        if (std::strstr(("4x4x200" + std::string(what) + sfx).c_str(), only))
          print(measure(col + what + sfx, 4, T, *law, rec, repeats, 0.0, Sampling::interpolate, Isa::avx512, nz));
    }
    return 0;
  }
  const double T = 1.5e-3;
  ContactLaw linear, hertz, friction;
  hertz.normal = NormalModel::hertz;
  friction.tangential = true;

  const char* simd = active_isa() == Isa::avx512 ? "AVX-512" : active_isa() == Isa::avx2 ? "AVX2" : "generic";
  std::printf("Force loops: %s (the best this CPU has; rows marked otherwise force a narrower set)\n\n", simd);
  std::printf("| run | particles | steps | force evaluations | wall s (best of %d) | particle-steps/s (wall) | CPU s (best, incl. setup) | particle-steps/s (CPU) |\n", repeats);
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  print(measure("4x4x200 linear, recording 1e-6 s", 4, T, linear, true, repeats));
  print(measure("4x4x200 Hertz, recording 1e-6 s", 4, T, hertz, true, repeats));
  print(measure("4x4x200 frictional (k_t = 0.2 k), recording", 4, T, friction, true, repeats));
  print(measure("4x4x200 linear, no recording", 4, T, linear, false, repeats));
  print(measure("4x4x200 Hertz, no recording", 4, T, hertz, false, repeats));
  print(measure("4x4x200 frictional, no recording", 4, T, friction, false, repeats));
  // dt = 1e-6/3 (tc/61): divides the interval, samples on grid times
  print(measure("4x4x200 linear, recording, dt = 1e-6/3 s", 4, T, linear, true, repeats, 1e-6 / 3.0));
  print(measure("4x4x200 linear, recording, split sampling", 4, T, linear, true, repeats, 0.0, Sampling::split));
  print(measure("4x4x200 linear, recording, AVX2 loops", 4, T, linear, true, repeats, 0.0, Sampling::interpolate,
                Isa::avx2));
  print(measure("4x4x200 linear, recording, generic loops", 4, T, linear, true, repeats, 0.0, Sampling::interpolate,
                Isa::generic));
  print(measure("4x4x200 Hertz, recording, AVX2 loops", 4, T, hertz, true, repeats, 0.0, Sampling::interpolate,
                Isa::avx2));
  print(measure("4x4x200 Hertz, recording, split sampling", 4, T, hertz, true, repeats, 0.0, Sampling::split));
  if (!quick)
    for (int nxy : {8, 16, 32}) {
      const double Tn = T * 16.0 / double(nxy * nxy) * (nxy >= 16 ? 4.0 : 1.0);
      char name[96];
      std::snprintf(name, sizeof name, "%dx%dx200 linear, recording, T = %.3g s", nxy, nxy, Tn);
      print(measure(name, nxy, Tn, linear, true, std::min(repeats, 2)));
      std::snprintf(name, sizeof name, "%dx%dx200 linear, no recording, T = %.3g s", nxy, nxy, Tn);
      print(measure(name, nxy, Tn, linear, false, std::min(repeats, 2)));
      std::snprintf(name, sizeof name, "%dx%dx200 Hertz, recording, T = %.3g s", nxy, nxy, Tn);
      print(measure(name, nxy, Tn, hertz, true, std::min(repeats, 2)));
    }
  {
    FccSpec spec;
    PulseOptions o;
    const PulseResult r = run_pulse(make_fcc(spec), linear, o);
    std::printf("\nDigest of the recorded arrays of the paper's run (linear, P, v = 0.01 m/s): %016llx\n",
                static_cast<unsigned long long>(digest(r)));
  }
  return 0;
}
