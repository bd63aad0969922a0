#include "grainwave/crosscheck/compare.hpp"

#include <cmath>

namespace grainwave {

double relative_l2_difference(std::span<const double> a, std::span<const double> b, std::size_t n_samples,
                              int n_layers, int layer, double b_static) {
  double num = 0.0, den = 0.0;
  for (std::size_t s = 0; s < n_samples; ++s) {
    const double x = a[s * n_layers + layer], y = b[s * n_layers + layer];
    num += (x - y) * (x - y);
    den += (y - b_static) * (y - b_static);
  }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}

}  // namespace grainwave
