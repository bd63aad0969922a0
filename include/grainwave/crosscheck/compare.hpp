#pragma once
// Comparison of the two routes to the pulse signals (the integrator,
// pulse/run_pulse.hpp, and the modal superposition, crosscheck/modal.hpp).
#include <cstddef>
#include <span>

namespace grainwave {

/// Relative L2 difference of one layer's signal, static value removed:
/// |a - b| / |b - b_static| over the samples both have ([n_samples][n_layers] arrays).
double relative_l2_difference(std::span<const double> a, std::span<const double> b, std::size_t n_samples,
                              int n_layers, int layer, double b_static);

}  // namespace grainwave
