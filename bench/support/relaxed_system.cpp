#include "relaxed_system.hpp"

namespace grainwave::bench {

System relaxed_system(int nx, int ny, int nz, const SystemOptions& options) {
  System s;
  s.law = options.law;
  FccSpec spec;
  spec.nx = nx;
  spec.ny = ny;
  spec.nz = nz;
  s.p = make_fcc(spec);
  if (options.radius_spread_m > 0.0) randomise_radii(s.p, options.radius_spread_m, options.seed);
  s.contacts.build(s.p);
  if (options.relax) {
    s.relax = relax(s.p, s.law, s.contacts, RelaxOptions{});
    s.contacts.build(s.p);
  }
  if (options.analyse) {
    s.structure = analyse_structure(s.p, s.law, s.contacts);
    s.dofs = make_dof_map(s.p, s.law.tangential, s.structure.rattler);
  } else {
    s.dofs = make_dof_map(s.p, s.law.tangential);
  }
  s.K = assemble_stiffness(s.p, s.law, s.contacts, s.dofs);
  s.m = mass_diagonal(s.p, s.dofs);
  return s;
}

}  // namespace grainwave::bench
