// Enum names: one table per enum gives parse, name and the "allowed:" list.
#include <catch2/catch.hpp>
#include <string>

#include "grainwave/core/enum_names.hpp"

namespace grainwave {
enum class Colour { red, green, blue };
template <>
struct EnumNames<Colour> {
  static constexpr std::array<EnumName<Colour>, 3> table{
      {{Colour::green, "green"}, {Colour::red, "red"}, {Colour::blue, "blue"}}};
};
enum class Twice { a, b };
template <>
struct EnumNames<Twice> {
  static constexpr std::array<EnumName<Twice>, 2> table{{{Twice::a, "a"}, {Twice::b, "a"}}};
};
}  // namespace grainwave

using namespace grainwave;

TEST_CASE("enum names: parse and name are inverse, the allowed list follows the table", "[unit][enum_names]") {
  for (Colour c : {Colour::red, Colour::green, Colour::blue}) {
    INFO(std::string(name(c)));
    REQUIRE(parse<Colour>(name(c)).has_value());
    CHECK(*parse<Colour>(name(c)) == c);
  }
  CHECK(name(Colour::blue) == "blue");
  CHECK(!parse<Colour>("Red").has_value());
  CHECK(!parse<Colour>("").has_value());
  CHECK(allowed_names<Colour>() == "green, red, blue");
  static_assert(parse<Colour>("red") == Colour::red, "parse is usable at compile time");
  static_assert(name(Colour::green) == "green", "name is usable at compile time");
  static_assert(distinct_names<Colour>());
  static_assert(!distinct_names<Twice>(), "a table with a name twice is caught");
}

TEST_CASE("enum names: the polarisation is spelt as core/polarisation.hpp names it", "[unit][enum_names]") {
  for (Polarisation p : {Polarisation::P, Polarisation::S}) {
    CHECK(name<Polarisation>(p) == std::string_view(name(p)));
    CHECK(parse<Polarisation>(name(p)) == p);
    CHECK(parse_polarisation(name<Polarisation>(p)) == p);
  }
  CHECK(allowed_names<Polarisation>() == "P, S");
  CHECK(!parse<Polarisation>("p").has_value());  // case files take "P" or "S" only
}
