#pragma once
// Private to src/pulse/forces: the order of the two passes of the force loops
// over blocks of particles (docs/theory.md section 11, summation order).
//
// Pass 1 of block b handles the pairs (i, j) with i in the block and writes
// per pair results only; pass 2 of block b sums, for every particle q of the
// block, the results of the pairs with j = q (in increasing pair index) and
// those with i = q.  Every pair has j > i, so pass 2 of block b needs pass 1
// of the blocks up to b only.  One thread: pass 1 and pass 2 block by block
// (the pair results are still in cache).  More threads: the same order within
// contiguous ranges of blocks, one range per thread.  Pairs span at most
// `lag` blocks (pass 2 of block b reads pass 1 of blocks b - lag .. b), so
// each thread first runs pass 1 of the last `lag` blocks of its range (the
// ones the next range's first blocks read, and the only ones whose pass 1
// reads particles of the next range), then, after one barrier, pass 1 and
// pass 2 block by block over its range: pass 1 of a block still reads the
// particles before any pass 2 at or after it has changed them, as with one
// thread.  Either way every pair result and every particle sum is formed by
// the same operations in the same order, and what is summed over blocks is
// kept per block and summed in block order afterwards: the bits do not
// depend on the thread count.
#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "grainwave/util/threads.hpp"

namespace grainwave::dem_blocks {

constexpr std::size_t kBlock = 64;        // particles per block
constexpr long kBlocksPerChunk = 4;       // blocks per parallel chunk
/// Particles per chunk of the element-by-element loops (drift, kicks, rows,
/// the layer sums): the chunks of the force loop's pass 2, so that the static
/// schedule hands every thread the same particles in every loop of a step
/// and a thread's particles stay in its own cache (with other chunks the
/// lines migrate between cores every step).
constexpr long kParticleGrain = long(kBlock) * kBlocksPerChunk;

/// Layers per chunk of the layer sums of n particles in n_layers layers.
inline long layer_grain(std::size_t n, int n_layers) {
  const long per_layer = std::max<long>(1, long(n) / std::max(1, n_layers));
  return std::max<long>(1, kParticleGrain / per_layer);
}

/// Chunks of particles of n particles.
inline std::size_t particle_chunks(std::size_t n) { return (n + kParticleGrain - 1) / kParticleGrain; }

/// body(k, c0, c1) for every chunk k of particles, with [c0, c1) the pairs
/// whose first particle is in the chunk (istart[q] is the first pair of
/// particle q, istart[n] the number of pairs): the same threads own the same
/// pairs as in pass 1 of the force loop.
template <class Body>
void pair_chunks(std::size_t n, const std::uint32_t* istart, Body&& body) {
  parallel_chunks(long(n), kParticleGrain, [&](long q0, long q1) {
    body(std::size_t(q0 / kParticleGrain), long(istart[q0]), long(istart[q1]));
  });
}

/// The chunks [c0, c1) of [0, chunks) that schedule(static) gives thread k of
/// a team: contiguous, the first chunks % team threads one more.
struct Range {
  long c0, c1;
};
inline Range static_range(long chunks, long k, long team) {
  const long q = chunks / team, r = chunks % team;
  const long c0 = k * q + std::min(k, r);
  return {c0, c0 + q + (k < r ? 1 : 0)};
}

/// One(), and body(b, e) for the chunks [c grain, min(n, (c+1) grain)) of
/// [0, n), side by side: the chunks dealt as schedule(static) deals them (so
/// that chunks of kParticleGrain particles, or of the layers that hold them,
/// run on the thread whose force loop and element loops touched those
/// particles: reading another core's lines costs both cores), and one() on
/// the last thread, which has the fewest chunks.  one() is a single task, so
/// a serial sum in it keeps its order and its bits.
template <class One, class Body>
void beside(One&& one, long n, long grain, Body&& body) {
  const long chunks = (n + grain - 1) / grain;
  const int t = int(std::min<long>(threads(), chunks + 1));
  if (t <= 1 || omp_in_parallel()) {
    one();
    for (long c = 0; c < chunks; ++c) body(c * grain, std::min(n, (c + 1) * grain));
    return;
  }
  FirstException error;
#pragma omp parallel num_threads(t)
  {
    const long k = omp_get_thread_num(), team = omp_get_num_threads();
    if (k == team - 1) error.run(one);
    const Range r = static_range(chunks, k, team);
    error.run([&] {
      for (long c = r.c0; c < r.c1; ++c) body(c * grain, std::min(n, (c + 1) * grain));
    });
  }
  error.rethrow();
}

inline std::size_t count(std::size_t n) { return (n + kBlock - 1) / kBlock; }

/// pair(b) and particle(b) for every block b of [0, count(n)), in the order
/// described above; lag: the largest block(j) - block(i) over the pairs (0
/// when no pair crosses a block).
template <class Pair, class Particle>
void run(std::size_t n, std::size_t lag, Pair&& pair, Particle&& particle) {
  const long nb = long(count(n));
  const long chunks = (nb + kBlocksPerChunk - 1) / kBlocksPerChunk;
  const int t = int(std::min<long>(threads(), chunks));
  if (t <= 1 || omp_in_parallel()) {
    for (long b = 0; b < nb; ++b) {
      pair(std::size_t(b));
      particle(std::size_t(b));
    }
    return;
  }
  FirstException error;
#pragma omp parallel num_threads(t)
  {
    // this thread's chunks as schedule(static) deals them, so that the
    // element loops' chunks (parallel_chunks, kParticleGrain) stay on it
    const long k = omp_get_thread_num(), team = omp_get_num_threads();
    const Range r = static_range(chunks, k, team);
    const long b0 = std::min(nb, r.c0 * kBlocksPerChunk), b1 = std::min(nb, r.c1 * kBlocksPerChunk);
    const long early = k + 1 < team ? std::max(b0, b1 - long(lag)) : b1;
    error.run([&] {
      for (long b = early; b < b1; ++b) pair(std::size_t(b));
    });
#pragma omp barrier
    error.run([&] {
      for (long b = b0; b < b1; ++b) {
        if (b < early) pair(std::size_t(b));
        particle(std::size_t(b));
      }
    });
  }
  error.rethrow();
}

}  // namespace grainwave::dem_blocks
