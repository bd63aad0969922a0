#pragma once
// Private to src/io: numbers as text for the ASCII writers (VTK XML,
// LAMMPS data) through std::to_chars, which gives the characters of
// printf's %.{precision}g (the C++ standard specifies it so), i.e. what
// std::ostream with that precision writes, at a fraction of the cost.
#include <charconv>
#include <string>
#include <system_error>

namespace grainwave::io_text {

/// Appends x as printf("%.{precision}g", x) would write it.
inline void append_general(std::string& out, double x, int precision) {
  char buf[64];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, precision);
  out.append(buf, r.ec == std::errc() ? r.ptr : buf);
}

/// Appends an integer in decimal.
template <class Int>
inline void append_integer(std::string& out, Int n) {
  char buf[24];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, n);
  out.append(buf, r.ptr);
}

}  // namespace grainwave::io_text
