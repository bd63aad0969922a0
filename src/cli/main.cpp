#include <cstdio>
#include "grainwave/relax.hpp"
#include "grainwave/structure.hpp"
#include "grainwave/threads.hpp"
int main() {
  grainwave::set_library_threads(1);
  using namespace grainwave;
  Packing p = make_fcc({});
  randomise_radii(p, 2e-6, 1);
  ContactLaw law;
  ContactList cl(0.05e-3);
  cl.build(p);
  RelaxOptions o; o.progress = true;
  auto r = relax(p, law, cl, o);
  auto s = analyse_structure(p, law, cl);
  std::printf("%s conv %d steps %ld res %.3e  t %.3f s  C %.4f rattlers %zu\n", r.method.c_str(), r.converged, r.steps, r.relative_residual, r.seconds, s.coordination, s.rattlers);
}
