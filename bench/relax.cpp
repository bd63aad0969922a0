// Benchmark: relax the paper's 4 x 4 x 200, Da = 2 delta_bar packing (linear
// contacts, seed 1) to max |F| < 1e-10 N on a mobile particle, one core.
// Newton (the default for frictionless contacts) and FIRE (damped dynamics,
// what a DEM code would do) side by side on the same packing.
//   build/bench/bench_relax [--fire]
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/util/timer.hpp"

using namespace grainwave;

namespace {

void run(RelaxMethod method, double tolerance) {
  Packing p = make_fcc({});
  randomise_radii(p, 2e-6, 1);
  const ContactLaw law;
  ContactList cl(5e-5);
  const Stopwatch clock;
  cl.build(p);
  RelaxOptions o;
  o.method = method;
  o.force_tolerance = tolerance;
  o.progress = std::getenv("GRAINWAVE_PROGRESS") != nullptr;
  const RelaxReport r = relax(p, law, cl, o);
  const double s = clock.seconds();
  const Structure st = analyse_structure(p, law, cl);
  std::printf("%-8s factorizations=%ld krylov=%ld\n", r.method.c_str(), r.factorizations, r.krylov_solves);
  std::printf("%-8s converged=%d steps=%-6ld force_evals=%-6ld max|F|=%.2e N (%.1e of mean)  C=%.4f  time=%.3f s\n",
              r.method.c_str(), int(r.converged), r.steps, r.force_evaluations, r.max_force, r.relative_residual,
              st.coordination, s);
}

}  // namespace

int main(int argc, char** argv) {
  set_library_threads(1);
  // 1e-10 N absolute: the mean contact force here is ~0.15 N, so 6e-10 relative.
  const double tolerance = 1e-10 / 0.152;
  std::printf("4 x 4 x 200 FCC, Da = 2 delta_bar, linear contacts, seed 1; target max |F| < 1e-10 N\n");
  run(RelaxMethod::newton, tolerance);
  if (argc > 1 && std::strcmp(argv[1], "--fire") == 0) run(RelaxMethod::fire, tolerance);
  return 0;
}
