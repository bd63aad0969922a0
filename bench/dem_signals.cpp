// The recorded arrays of pulse runs as raw bytes, to compare builds of the
// integrator bit for bit (cmp): the paper's monodisperse P run and the
// relaxed Da = 2 delta_bar packing (seed 1, linear law, clapping contacts),
// both with the default PulseOptions; optionally the same two runs with
// tangential springs (k_t = 0.2 k, mu = 0.5, the ContactLaw defaults).  Uses
// only the public API that every version of the tool has had since the pulse
// route exists, so the same file builds against an older checkout.
//
// Usage: bench_dem_signals [--threads N] OUT_MONO OUT_DISORDERED [OUT_MONO_FRICTION OUT_DISORDERED_FRICTION]
//   writes sigma_zz, sigma_xz, u_z, u_x, v_z, v_x and the kinetic energy, in
//   that order, as native doubles.  --threads: grainwave's own thread count
//   (set_threads; default 1).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "grainwave/pulse/integrator.hpp"
#include "grainwave/pulse/run_pulse.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/util/threads.hpp"

using namespace grainwave;

namespace {

bool write(const PulseResult& r, const char* path) {
  std::FILE* f = std::fopen(path, "wb");
  if (!f) return false;
  bool ok = true;
  for (const auto* a : {&r.sigma_zz, &r.sigma_xz, &r.u_z, &r.u_x, &r.v_z, &r.v_x, &r.kinetic})
    ok = ok && std::fwrite(a->data(), sizeof(double), a->size(), f) == a->size();
  return std::fclose(f) == 0 && ok;
}

}  // namespace

int main(int argc, char** argv) {
  int first = 1, threads = 1;
  if (argc >= 3 && std::strcmp(argv[1], "--threads") == 0) {
    threads = std::atoi(argv[2]);
    first = 3;
  }
  const int outputs = argc - first;
  if ((outputs != 2 && outputs != 4) || threads < 1) {
    std::fprintf(stderr, "usage: %s [--threads N] OUT_MONO OUT_DISORDERED [OUT_MONO_FRICTION OUT_DISORDERED_FRICTION]\n",
                 argv[0]);
    return 2;
  }
  set_library_threads(1);
  set_threads(threads);
  for (int k = 0; k < outputs; ++k) {
    ContactLaw law;
    Packing p = make_fcc(FccSpec{});
    if (k % 2 == 1) {
      randomise_radii(p, 2e-6, 1);
      ContactList cl(0.05e-3);
      cl.build(p);
      if (!relax(p, law, cl, {}).converged) {
        std::fprintf(stderr, "relaxation did not converge\n");
        return 1;
      }
    }
    law.tangential = k >= 2;
    const PulseResult r = run_pulse(p, law, PulseOptions{});
    if (!r.completed || !write(r, argv[first + k])) {
      std::fprintf(stderr, "%s: run or write failed\n", argv[first + k]);
      return 1;
    }
    std::printf("%s: %zu samples of %d layers, %ld clapping contacts\n", argv[first + k], r.n_samples, r.n_layers,
                static_cast<long>(r.clapping_contacts));
  }
  return 0;
}
