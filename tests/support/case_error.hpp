#pragma once
// The message of parse_case's refusal of a case text, for the tests of the
// case-file keys.
#include <string>

#include "grainwave/run/case.hpp"

namespace grainwave::test {

/// What parse_case(text, "bad.toml") throws as CaseError ("" when it accepts).
inline std::string case_error_of(const std::string& text) {
  try {
    parse_case(text, "bad.toml");
  } catch (const CaseError& e) {
    return e.what();
  }
  return "";
}

}  // namespace grainwave::test
