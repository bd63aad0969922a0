#include "grainwave/contact/law.hpp"

#include <numbers>
#include <stdexcept>

namespace grainwave {

std::string_view to_string(NormalModel m) { return m == NormalModel::linear ? "linear" : "hertz"; }

NormalModel normal_model_from_string(std::string_view s) {
  if (s == "linear") return NormalModel::linear;
  if (s == "hertz") return NormalModel::hertz;
  throw std::invalid_argument("unknown contact model '" + std::string(s) + "' (allowed: linear, hertz)");
}

double ContactLaw::contact_duration(double mass, double delta) const {
  const double kn = normal == NormalModel::linear ? k : normal_stiffness(delta);
  return std::numbers::pi * std::sqrt(0.5 * mass / kn);
}

void ContactLaw::validate() const {
  if (!(k > 0)) throw std::invalid_argument("contact stiffness k must be > 0 N/m");
  if (!(k_hertz > 0)) throw std::invalid_argument("Hertz constant k_hertz must be > 0 N/m^1.5");
  if (tangential) {
    if (!(k_t > 0)) throw std::invalid_argument("tangential stiffness k_t must be > 0 N/m");
    if (!(mu >= 0)) throw std::invalid_argument("friction coefficient mu must be >= 0");
  }
}

}  // namespace grainwave
