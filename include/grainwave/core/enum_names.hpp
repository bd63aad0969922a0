#pragma once
// The spelling of an enum's values in case files, result files and reports,
// written once per enum as a constexpr table:
//
//   template <> struct EnumNames<Window> {
//     static constexpr std::array<EnumName<Window>, 2> table{{{Window::hann, "hann"}, {Window::none, "none"}}};
//   };
//
// gives parse<Window>("hann"), name(Window::none) == "none" through name<E>(),
// and allowed_names<Window>() == "hann, none" for error messages.  The table's
// order is the order of the "allowed:" list; names must be distinct.  An enum
// without a table does not compile with these functions.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "grainwave/core/polarisation.hpp"

namespace grainwave {

template <class E>
struct EnumName {
  E value;
  std::string_view name;
};

/// Specialise with `static constexpr std::array<EnumName<E>, N> table`.
template <class E>
struct EnumNames;

/// The value spelt `s`; nullopt if the table has no such name.
template <class E>
constexpr std::optional<E> parse(std::string_view s) {
  for (const auto& entry : EnumNames<E>::table)
    if (entry.name == s) return entry.value;
  return std::nullopt;
}

/// The spelling of `e`; "?" for a value missing from the table.
template <class E>
constexpr std::string_view name(E e) {
  for (const auto& entry : EnumNames<E>::table)
    if (entry.value == e) return entry.name;
  return "?";
}

/// "a, b, c": every name, in the table's order.
template <class E>
std::string allowed_names() {
  std::string list;
  for (const auto& entry : EnumNames<E>::table) {
    if (!list.empty()) list += ", ";
    list += entry.name;
  }
  return list;
}

/// True when no two entries share a name or a value (for static_assert).
template <class E>
constexpr bool distinct_names() {
  const auto& t = EnumNames<E>::table;
  for (std::size_t i = 0; i < t.size(); ++i)
    for (std::size_t j = i + 1; j < t.size(); ++j)
      if (t[i].name == t[j].name || t[i].value == t[j].value) return false;
  return true;
}

/// "P", "S": the spelling of core/polarisation.hpp's name().
template <>
struct EnumNames<Polarisation> {
  static constexpr std::array<EnumName<Polarisation>, 2> table{
      {{Polarisation::P, name(Polarisation::P)}, {Polarisation::S, name(Polarisation::S)}}};
};
static_assert(distinct_names<Polarisation>());

}  // namespace grainwave
