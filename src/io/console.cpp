#include "grainwave/io/console.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace grainwave {

void discard_standard_output() {
  std::fflush(stdout);
  const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (null < 0) throw std::runtime_error(std::string("cannot open /dev/null: ") + std::strerror(errno));
  const bool ok = ::dup2(null, STDOUT_FILENO) >= 0;
  const int saved = errno;
  ::close(null);
  if (!ok) throw std::runtime_error(std::string("cannot redirect standard output: ") + std::strerror(saved));
}

}  // namespace grainwave
