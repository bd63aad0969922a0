#include "grainwave/util/threads.hpp"

#include <omp.h>

extern "C" void openblas_set_num_threads(int);

namespace grainwave {
void set_library_threads(int n) {
  if (n < 1) n = 1;
  openblas_set_num_threads(n);
  omp_set_num_threads(n);
}
}  // namespace grainwave
