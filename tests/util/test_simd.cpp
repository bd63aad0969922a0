// The one switch of the hand-vectorised kernels (util/simd.hpp).
#include <catch2/catch.hpp>

#include "grainwave/util/simd.hpp"

using namespace grainwave;

TEST_CASE("the instruction-set limit caps what the kernels use and names round-trip", "[unit][simd]") {
  for (Isa isa : {Isa::generic, Isa::avx2, Isa::avx512}) REQUIRE(parse_isa(isa_name(isa)) == isa);
  REQUIRE_FALSE(parse_isa("sse9").has_value());
  const Isa before = set_isa_limit(Isa::generic);
  CHECK(active_isa() == Isa::generic);
  set_isa_limit(Isa::avx512);
  CHECK(active_isa() == cpu_isa());
  set_isa_limit(Isa::avx2);
  CHECK(int(active_isa()) <= int(Isa::avx2));
  CHECK(int(active_isa()) <= int(cpu_isa()));
  set_isa_limit(before);
}
