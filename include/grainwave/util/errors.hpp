#pragma once
// Bad input (a case file, a data file, a result file read back) is refused
// with InputError, whose message names the file and what is wrong; the
// command line maps it to exit code 2.  Numerical trouble and failures of
// the machine (std::runtime_error) map to exit code 1.
#include <stdexcept>

namespace grainwave {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace grainwave
