#pragma once
namespace grainwave {
/// Number of threads the numerical libraries (OpenBLAS, OpenMP in CHOLMOD)
/// may use.  grainwave itself is single-threaded; on a shared 2-core machine
/// spinning library threads cost more than they bring, so the CLI and the
/// benchmarks default to 1.
void set_library_threads(int n);
}  // namespace grainwave
