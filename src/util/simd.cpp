#include "grainwave/util/simd.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>

namespace grainwave {

namespace {

Isa detect() {
#if defined(__x86_64__) || defined(__i386__)
  // The AVX-512 kernels are compiled for x86-64-v4 (F, VL, BW, DQ, CD) and
  // the AVX2 ones for x86-64-v3 (AVX2, FMA, BMI2 ...): ask for the whole level.
  if (__builtin_cpu_supports("x86-64-v4")) return Isa::avx512;
  if (__builtin_cpu_supports("x86-64-v3")) return Isa::avx2;
#endif
  return Isa::generic;
}

int limit_from_environment() {
  const char* v = std::getenv("GRAINWAVE_SIMD");
  if (!v || !*v) return int(Isa::avx512);
  if (auto isa = parse_isa(v)) return int(*isa);
  std::fprintf(stderr, "grainwave: ignoring GRAINWAVE_SIMD=%s (allowed: generic, avx2, avx512)\n", v);
  return int(Isa::avx512);
}

std::atomic<int>& limit() {
  static std::atomic<int> value{limit_from_environment()};
  return value;
}

}  // namespace

Isa cpu_isa() {
  static const Isa isa = detect();
  return isa;
}

Isa isa_limit() { return Isa(limit().load(std::memory_order_relaxed)); }

Isa set_isa_limit(Isa l) { return Isa(limit().exchange(int(l))); }

Isa active_isa() { return Isa(std::min(int(cpu_isa()), int(isa_limit()))); }

const char* isa_name(Isa isa) {
  switch (isa) {
    case Isa::avx512: return "avx512";
    case Isa::avx2: return "avx2";
    case Isa::generic: break;
  }
  return "generic";
}

std::optional<Isa> parse_isa(std::string_view name) {
  for (Isa isa : {Isa::generic, Isa::avx2, Isa::avx512})
    if (name == isa_name(isa)) return isa;
  return std::nullopt;
}

}  // namespace grainwave
