// Benchmark: assembly of K on a fixed pattern (StiffnessAssembler::assemble)
// for 1 and 2 threads of grainwave's loops, alternated, best of the
// repeats; beside it the single loop over the pairs the assembler used
// before it was split into fixed chunks (same sums in the same order: the
// bits are checked equal).  8 x 8 x 200 FCC, Da = 2 delta_bar, unrelaxed
// (the assembly's cost does not depend on the positions), 3 DOF
// (frictionless) and 6 DOF (tangential springs).
//   build/bench/bench_assembly [repeats]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/util/timer.hpp"
#include "support/relaxed_system.hpp"

using namespace grainwave;

namespace {

/// The previous assembly: one loop over the pairs, adding into the pattern
/// at the assembler's positions (the same per-entry order as its chunks).
void one_loop(const Packing& p, const ContactLaw& law, const ContactList& cl, const DofMap& dofs,
              const std::vector<int>& index, SparseMatrix& K) {
  const int q = dofs.dofs_per_particle, w = 2 * q;
  double* val = K.valuePtr();
  std::fill(val, val + K.nonZeros(), 0.0);
  const double sign[2] = {-1.0, 1.0};
  ContactBlocks blk;
  for (std::size_t c = 0; c < cl.size(); ++c) {
    if (!contact_blocks(p, law, cl.pairs[c], 1.0, blk)) continue;
    const double a[2] = {p.radius[cl.pairs[c].i], p.radius[cl.pairs[c].j]};
    const int* idx = index.data() + c * w * w;
    for (int x = 0; x < 2; ++x)
      for (int y = 0; y < 2; ++y) {
        const int* base = idx + (x * q) * w + y * q;
        if (base[0] < 0) continue;
        const double s = sign[x] * sign[y];
        for (int r = 0; r < 3; ++r)
          for (int k = 0; k < 3; ++k) val[base[r * w + k]] += s * blk.uu(r, k);
        if (q == 6 && blk.kt != 0.0) {
          const double ut = sign[x] * a[y] * blk.kt, tu = sign[y] * a[x] * blk.kt, tt = a[x] * a[y] * blk.kt;
          for (int r = 0; r < 3; ++r)
            for (int k = 0; k < 3; ++k) {
              val[base[r * w + 3 + k]] += ut * blk.N(r, k);
              val[base[(3 + r) * w + k]] += tu * blk.N(k, r);
              val[base[(3 + r) * w + 3 + k]] += tt * blk.P(r, k);
            }
        }
      }
  }
}

void run(bool rotations, int repeats) {
  bench::SystemOptions o;  // unrelaxed: the assembly's cost does not depend on the positions
  o.relax = false;
  o.analyse = false;
  if (rotations) {
    o.law.tangential = true;
    o.law.k_t = 0.2 * o.law.k;
  }
  const bench::System sys = bench::relaxed_system(8, 8, 200, o);
  const Packing& p = sys.p;
  const ContactLaw& law = sys.law;
  const ContactList& cl = sys.contacts;
  const DofMap& dofs = sys.dofs;
  StiffnessAssembler a(p, cl, dofs);
  SparseMatrix old = a.matrix();
  const std::vector<int>& index = a.pair_positions();
  const int calls = 5;  // assemblies per timing
  double best[3] = {1e30, 1e30, 1e30}, cpu[3] = {0, 0, 0};
  for (int rep = 0; rep < repeats; ++rep)
    for (int v = 0; v < 3; ++v) {
      set_threads(v == 2 ? 2 : 1);
      const double c0 = cpu_seconds();
      const Stopwatch clock;
      for (int k = 0; k < calls; ++k) {
        if (v == 0) one_loop(p, law, cl, dofs, index, old);
        else a.assemble(p, law, cl);
      }
      const double s = clock.seconds() / calls;
      if (s < best[v]) {
        best[v] = s;
        cpu[v] = (cpu_seconds() - c0) / calls;
      }
    }
  const bool same = old.nonZeros() == a.matrix().nonZeros() &&
                    std::memcmp(old.valuePtr(), a.matrix().valuePtr(), sizeof(double) * std::size_t(old.nonZeros())) == 0;
  std::printf("8 x 8 x 200, %d DOF per particle: %zu particles, %zu pairs, %zu DOFs, %ld entries; K identical: %s\n",
              dofs.dofs_per_particle, p.size(), cl.size(), dofs.size(), long(old.nonZeros()), same ? "yes" : "NO");
  const char* names[3] = {"one loop (before)", "chunks, 1 thread", "chunks, 2 threads"};
  for (int v = 0; v < 3; ++v)
    std::printf("  %-18s  wall %.4f s  CPU %.4f s per assembly\n", names[v], best[v], cpu[v]);
}

}  // namespace

int main(int argc, char** argv) {
  set_library_threads(1);
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  run(false, repeats);
  run(true, repeats);
  return 0;
}
