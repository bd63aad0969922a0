#pragma once
// Private to src/pulse/forces: the order of the two passes of the force loops
// over blocks of particles (docs/theory.md section 11, summation order).
//
// Pass 1 of block b handles the pairs (i, j) with i in the block and writes
// per pair results only; pass 2 of block b sums, for every particle q of the
// block, the results of the pairs with j = q (in increasing pair index) and
// those with i = q.  Every pair has j > i, so pass 2 of block b needs pass 1
// of the blocks up to b only.  One thread: pass 1 and pass 2 block by block
// (the pair results are still in cache); more threads: the same on a range
// of blocks per thread, and after a barrier pass 2 of the blocks at the
// start of each range that need pass 1 of the range before (run).  Either way
// every pair result and every particle sum is formed by the same operations
// in the same order, and what is summed over blocks is kept per block and
// summed in block order afterwards: the bits do not depend on the thread
// count.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <vector>

#include "grainwave/util/threads.hpp"

namespace grainwave::dem_blocks {

constexpr std::size_t kBlock = 64;        // particles per block
constexpr long kBlocksPerChunk = 4;       // fewest blocks per thread
/// Particles per chunk of the element-by-element loops (drift, kicks, rows)
/// and, summed over its layers, of a chunk of the layer sums: below this the
/// work (~10 us) does not pay for a parallel region and its barrier.
constexpr long kParticleGrain = 16384;
/// Pairs per chunk of the touching flag update.
constexpr long kPairGrain = 65536;

/// Layers per chunk of the layer sums of n particles in n_layers layers.
inline long layer_grain(std::size_t n, int n_layers) {
  const long per_layer = std::max<long>(1, long(n) / std::max(1, n_layers));
  return std::max<long>(1, kParticleGrain / per_layer);
}

inline std::size_t count(std::size_t n) { return (n + kBlock - 1) / kBlock; }

/// first[b] for every block b of [0, count(n)): the first block holding the
/// i of a pair whose j is in block b (b itself when there is none before),
/// from the pairs' i (sorted) and the lists of pairs by j of load_pairs.
inline std::vector<std::uint32_t> first_blocks(std::size_t n, const std::vector<std::uint32_t>& pi,
                                               const std::vector<std::uint32_t>& jstart,
                                               const std::vector<std::uint32_t>& jlist) {
  std::vector<std::uint32_t> first(count(n));
  for (std::size_t b = 0; b < first.size(); ++b) {
    std::size_t f = b;
    for (std::size_t q = b * kBlock; q < std::min(n, (b + 1) * kBlock); ++q)
      for (std::uint32_t k = jstart[q]; k < jstart[q + 1]; ++k) f = std::min<std::size_t>(f, pi[jlist[k]] / kBlock);
    first[b] = std::uint32_t(f);
  }
  return first;
}

/// pair(b) and particle(b) for every block b of [0, count(n)), in the order
/// described above, with first = first_blocks(...).  One thread: block by
/// block.  t threads: thread r takes the blocks [b0, b1) = [nb r / t,
/// nb (r + 1) / t) and runs pass 1 block by block, each followed by pass 2
/// of the block when every pair it sums is of a block in [b0, b] (first[b]
/// >= b0: the pair results are still in cache); after one barrier, pass 2 of
/// the remaining blocks (those near b0 whose pairs reach into the blocks of
/// thread r - 1).  Pass 2 of a block writes its particles' forces and, with
/// the kick, velocities, which pass 1 reads only for the pairs (i, j) with
/// j in the block, so only for blocks >= first[b]: none of them is run by
/// another thread before the barrier.  Either way every result is formed by
/// the same operations, whatever the thread count.
template <class Pair, class Particle>
void run(std::size_t n, const std::vector<std::uint32_t>& first, Pair&& pair, Particle&& particle) {
  const long nb = long(count(n));
  const int t = int(std::min<long>(threads(), nb / kBlocksPerChunk));
  if (t <= 1 || omp_in_parallel()) {
    for (long b = 0; b < nb; ++b) {
      pair(std::size_t(b));
      particle(std::size_t(b));
    }
    return;
  }
  std::exception_ptr error;
  std::mutex m;
  auto guarded = [&](auto&& body, long b) {
    try {
      body(std::size_t(b));
    } catch (...) {
      const std::lock_guard<std::mutex> lock(m);
      if (!error) error = std::current_exception();
    }
  };
#pragma omp parallel num_threads(t)
  {
    const long r = omp_get_thread_num();
    const long b0 = nb * r / t, b1 = nb * (r + 1) / t;
    for (long b = b0; b < b1; ++b) {
      guarded(pair, b);
      if (long(first[std::size_t(b)]) >= b0) guarded(particle, b);
    }
#pragma omp barrier
    for (long b = b0; b < b1; ++b)
      if (long(first[std::size_t(b)]) < b0) guarded(particle, b);
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace grainwave::dem_blocks
