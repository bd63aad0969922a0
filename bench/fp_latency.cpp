// Latency and throughput of the square root and the division of eight
// doubles (AVX-512) and of four (AVX2) on this CPU: the numbers behind the
// stages of the frictional force loop (docs/performance.md, "The frictional
// loop in five stages").  Latency: one chain of dependent operations;
// throughput: eight independent chains.  Nanoseconds per instruction, best
// of five runs.
//
// Usage: bench_fp_latency
#include <algorithm>
#include <chrono>
#include <cstdio>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace {

constexpr long kSteps = 20'000'000;

template <class F>
double best_ns(F&& f, double per) {
  double best = 1e300;
  for (int r = 0; r < 5; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::min(best, s / per * 1e9);
  }
  return best;
}

#if defined(__x86_64__)
// The chains run on local variables, which the compiler keeps in registers
// (an array element would go through memory, adding a store-to-load
// forwarding to every link).
#define GW_CHAIN1(OP, V, ...)                                  \
  [&] {                                                         \
    auto v = V;                                                 \
    for (long i = 0; i < kSteps; ++i) asm volatile(OP : "+v"(v) __VA_ARGS__); \
    sink += v[0];                                               \
  }
#define GW_CHAIN8(OP, V, ...)                                                        \
  [&] {                                                                               \
    auto v0 = V, v1 = V + 1.0, v2 = V + 2.0, v3 = V + 3.0, v4 = V + 4.0, v5 = V + 5.0, v6 = V + 6.0, v7 = V + 7.0; \
    for (long i = 0; i < kSteps; ++i) {                                               \
      asm volatile(OP : "+v"(v0) __VA_ARGS__); asm volatile(OP : "+v"(v1) __VA_ARGS__); \
      asm volatile(OP : "+v"(v2) __VA_ARGS__); asm volatile(OP : "+v"(v3) __VA_ARGS__); \
      asm volatile(OP : "+v"(v4) __VA_ARGS__); asm volatile(OP : "+v"(v5) __VA_ARGS__); \
      asm volatile(OP : "+v"(v6) __VA_ARGS__); asm volatile(OP : "+v"(v7) __VA_ARGS__); \
    }                                                                                 \
    sink += v0[0] + v1[0] + v2[0] + v3[0] + v4[0] + v5[0] + v6[0] + v7[0];           \
  }

// GCC 12 warns about the undefined upper half in its own AVX-512 intrinsics:
// a false positive.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC push_options
#pragma GCC target("avx512f")
double avx512() {
  double sink = 0.0;
  const __m512d x = _mm512_set1_pd(2.0), d = _mm512_set1_pd(1.0000001);
  const double sl = best_ns(GW_CHAIN1("vsqrtpd %0, %0", x), kSteps);
  const double st = best_ns(GW_CHAIN8("vsqrtpd %0, %0", x), 8.0 * kSteps);
  const double dl = best_ns(GW_CHAIN1("vdivpd %1, %0, %0", x, : "v"(d)), kSteps);
  const double dt = best_ns(GW_CHAIN8("vdivpd %1, %0, %0", x, : "v"(d)), 8.0 * kSteps);
  std::printf("| AVX-512 (8 doubles) | %.2f | %.2f | %.2f | %.2f |\n", sl, st, dl, dt);
  return sink;
}
#pragma GCC pop_options
#pragma GCC diagnostic pop

#pragma GCC push_options
#pragma GCC target("avx2")
double avx2() {
  double sink = 0.0;
  const __m256d x = _mm256_set1_pd(2.0), d = _mm256_set1_pd(1.0000001);
  const double sl = best_ns(GW_CHAIN1("vsqrtpd %0, %0", x), kSteps);
  const double st = best_ns(GW_CHAIN8("vsqrtpd %0, %0", x), 8.0 * kSteps);
  const double dl = best_ns(GW_CHAIN1("vdivpd %1, %0, %0", x, : "v"(d)), kSteps);
  const double dt = best_ns(GW_CHAIN8("vdivpd %1, %0, %0", x, : "v"(d)), 8.0 * kSteps);
  std::printf("| AVX2 (4 doubles) | %.2f | %.2f | %.2f | %.2f |\n", sl, st, dl, dt);
  return sink;
}
#pragma GCC pop_options
#undef GW_CHAIN1
#undef GW_CHAIN8
#endif

}  // namespace

int main() {
#if !defined(__x86_64__)
  std::printf("bench_fp_latency: x86-64 only\n");
  return 0;
#else
  std::printf("| lanes | sqrt latency ns | sqrt throughput ns | div latency ns | div throughput ns |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: |\n");
  __builtin_cpu_init();
  double sink = 0.0;
  if (__builtin_cpu_supports("avx512f")) sink += avx512();
  if (__builtin_cpu_supports("avx2")) sink += avx2();
  return sink == 1.0 ? 1 : 0;  // keeps the chains' results live
#endif
}
