#include "grainwave/util/threads.hpp"

#include <omp.h>

extern "C" void openblas_set_num_threads(int);

namespace grainwave {
namespace {
int current_threads = 1;
}

void set_library_threads(int n) {
  if (n < 1) n = 1;
  current_threads = n;
  openblas_set_num_threads(n);
  omp_set_num_threads(n);
}

int library_threads() { return current_threads; }

ScopedLibraryThreads::ScopedLibraryThreads(int n) : previous_(current_threads) {
  if (n != previous_) set_library_threads(n);
}

ScopedLibraryThreads::~ScopedLibraryThreads() {
  if (current_threads != previous_) set_library_threads(previous_);
}
}  // namespace grainwave
