// The sample stencil of Sampling::interpolate (pulse/stencil.hpp).
#include "grainwave/pulse/stencil.hpp"

#include <algorithm>
#include <cmath>

namespace grainwave {

SampleStencil sample_stencil(long sample, double interval, double dt) {
  constexpr int P = SampleStencil::kPoints;
  SampleStencil st;
  const double g = double(sample) * interval / dt;
  const double gr = std::round(g);
  if (std::abs(g - gr) <= 1e-9) {
    st.on_grid = true;
    st.k0 = st.last = st.floor = long(gr);
    return st;
  }
  st.floor = long(std::floor(g));
  st.k0 = std::max(0L, st.floor - (P / 2 - 1));
  st.last = st.k0 + P - 1;
  st.x = g - double(st.k0);
  for (int q = 0; q < P; ++q) {
    double w = 1.0;
    for (int r = 0; r < P; ++r)
      if (r != q) w *= (st.x - r) / double(q - r);
    st.w[std::size_t(q)] = w;
  }
  return st;
}

}  // namespace grainwave
