// The recorded arrays of two pulse runs as raw bytes, to compare builds of
// the integrator bit for bit (cmp): the paper's monodisperse P run and the
// relaxed Da = 2 delta_bar packing (seed 1, linear law, clapping contacts),
// both with the default PulseOptions.  Uses only the public API that every
// version of the tool has had since the pulse route exists, so the same file
// builds against an older checkout.
//
// Usage: bench_dem_signals OUT_MONO OUT_DISORDERED
//   writes sigma_zz, sigma_xz, u_z, u_x, v_z, v_x and the kinetic energy, in
//   that order, as native doubles.
#include <cstdio>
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
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s OUT_MONO OUT_DISORDERED\n", argv[0]);
    return 2;
  }
  set_library_threads(1);
  const ContactLaw law;
  for (int k = 0; k < 2; ++k) {
    Packing p = make_fcc(FccSpec{});
    if (k == 1) {
      randomise_radii(p, 2e-6, 1);
      ContactList cl(0.05e-3);
      cl.build(p);
      if (!relax(p, law, cl, {}).converged) {
        std::fprintf(stderr, "relaxation did not converge\n");
        return 1;
      }
    }
    const PulseResult r = run_pulse(p, law, PulseOptions{});
    if (!r.completed || !write(r, argv[1 + k])) {
      std::fprintf(stderr, "%s: run or write failed\n", argv[1 + k]);
      return 1;
    }
    std::printf("%s: %zu samples of %d layers, %ld clapping contacts\n", argv[1 + k], r.n_samples, r.n_layers,
                static_cast<long>(r.clapping_contacts));
  }
  return 0;
}
