#pragma once
// The one place that decides which instruction set the hand-vectorised
// kernels use (the DEM force loops in src/pulse/forces, the layer solves of
// the block eigensolver in src/modes/kernels).  Every version computes the
// same operations in the same order, so the choice changes speed only, never
// a bit of a result (tests/pulse/test_integrator.cpp proves it for the DEM).
//
// The version that runs is the best one the CPU has, limited by
//   - the environment variable GRAINWAVE_SIMD = generic | avx2 | avx512
//     (read once, at the first query), and
//   - set_isa_limit(), for tests and benchmarks that compare versions.
#include <optional>
#include <string_view>

namespace grainwave {

/// Instruction sets of the hand-vectorised kernels, in increasing order.
enum class Isa { generic = 0, avx2 = 1, avx512 = 2 };

/// The best instruction set this CPU supports.
Isa cpu_isa();

/// The current limit (GRAINWAVE_SIMD, or the last set_isa_limit()).
Isa isa_limit();

/// Limit the kernels to `limit` (and below); returns the previous limit.
Isa set_isa_limit(Isa limit);

/// What the kernels use now: min(cpu_isa(), isa_limit()).
Isa active_isa();

/// "generic", "avx2", "avx512".
const char* isa_name(Isa isa);

/// The inverse of isa_name(); nullopt for anything else.
std::optional<Isa> parse_isa(std::string_view name);

}  // namespace grainwave
