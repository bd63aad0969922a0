#pragma once
// Contact laws (docs/theory.md section 2): the one place where force, stiffness
// and energy of a contact are defined.  The integrator, the relaxation and
// the dynamical matrix all call these functions.
//
// Conventions, for particles i, j with separation r_ij = r_j - r_i:
//   n = r_ij / |r_ij|, overlap delta = a_i + a_j - |r_ij| (contact while > 0);
//   the normal force on j is +f_n n, on i it is -f_n n;
//   the tangential spring xi (a vector in the tangent plane, [m]) gives the
//   force f_t = -k_t xi on j and +k_t xi on i;
//   lever arm = the radius a_i (not a_i - delta/2): particle i gets the torque
//   (a_i n) x f_t^(i), particle j gets (-a_j n) x f_t^(j).
#include <cmath>
#include <string>
#include <string_view>

#include "grainwave/core/geometry.hpp"

namespace grainwave {

enum class NormalModel { linear, hertz };

std::string_view to_string(NormalModel m);
/// "linear" or "hertz"; throws std::invalid_argument otherwise.
NormalModel normal_model_from_string(std::string_view s);

/// Force, stiffness and energy of the normal spring at one overlap.
struct NormalResponse {
  double force = 0.0;      ///< f_n >= 0 [N] (repulsive)
  double stiffness = 0.0;  ///< k_n = d f_n / d delta [N/m]
  double energy = 0.0;     ///< U(delta) with dU/d delta = f_n [J]
};

/// Result of updating a tangential spring.
struct TangentialResponse {
  Vec3 force_on_j = Vec3::Zero();  ///< f_t^(j) = -k_t xi [N]
  double energy = 0.0;             ///< 1/2 k_t |xi|^2 [J]
  bool sliding = false;            ///< the Coulomb cap was hit and xi shortened
};

/// Parameters of the contact law, with the paper's values as defaults.
struct ContactLaw {
  NormalModel normal = NormalModel::linear;
  double k = 1e5;          ///< linear normal stiffness [N/m]
  double k_hertz = 4.5e7;  ///< Hertz constant k_H [N/m^(3/2)]
  bool tangential = false; ///< tangential spring with Coulomb limit on/off
  double k_t = 2e4;        ///< tangential stiffness [N/m] (paper: 0.2 k)
  double mu = 0.5;         ///< Coulomb friction coefficient (sticking and sliding)

  /// Normal response at overlap delta [m]; zero for delta <= 0.
  NormalResponse normal_response(double delta) const {
    NormalResponse r;
    if (delta <= 0.0) return r;
    if (normal == NormalModel::linear) {
      r.force = k * delta;
      r.stiffness = k;
      r.energy = energy_coefficient(NormalModel::linear) * k * delta * delta;
    } else {
      const double s = std::sqrt(delta);
      r.force = k_hertz * delta * s;
      r.stiffness = 1.5 * k_hertz * s;
      r.energy = energy_coefficient(NormalModel::hertz) * k_hertz * delta * delta * s;
    }
    return r;
  }

  /// The energy U = c k delta^2 (linear) or c k_H delta^(5/2) (Hertz) of
  /// normal_response: c = 1/2 or 2/5 (the force loops of src/pulse/forces
  /// form U with the same products).
  static constexpr double energy_coefficient(NormalModel m) { return m == NormalModel::linear ? 0.5 : 0.4; }

  /// The linear law continued through delta <= 0 (bonded contacts, tension
  /// included): f_n = k delta, k_n = k, U = 1/2 k delta^2, whatever `normal`.
  NormalResponse normal_response_bonded(double delta) const {
    NormalResponse r;
    r.force = k * delta;
    r.stiffness = k;
    r.energy = energy_coefficient(NormalModel::linear) * k * delta * delta;
    return r;
  }

  /// Normal stiffness at overlap delta [N/m] (the dynamical matrix uses this).
  double normal_stiffness(double delta) const { return normal_response(delta).stiffness; }

  /// Apply the Coulomb cap to the spring xi given the normal force f_n and
  /// return the tangential force.  When |k_t xi| > mu f_n, xi is shortened
  /// along itself so that |k_t xi| = mu f_n (sliding).
  TangentialResponse tangential_response(Vec3& xi, double f_n) const {
    TangentialResponse r;
    if (!tangential) { xi.setZero(); return r; }
    const double f_max = mu * std::max(f_n, 0.0);
    const double ft = k_t * xi.norm();
    if (ft > f_max) {
      r.sliding = true;
      xi *= (ft > 0.0 ? f_max / ft : 0.0);
    }
    r.force_on_j = -k_t * xi;
    r.energy = 0.5 * k_t * xi.squaredNorm();
    return r;
  }

  /// Contact duration of two particles of mass m with linear contacts,
  /// tc = pi sqrt(m_red / k), m_red = m/2 [s].  Uses k_n at overlap delta.
  double contact_duration(double mass, double delta) const;

  /// Throws std::invalid_argument naming the bad parameter.
  void validate() const;
};

/// Rotate a tangential spring into the tangent plane of the new normal n,
/// keeping its length (the spring turns with the contact).
inline void rotate_spring(Vec3& xi, const Vec3& n) {
  const double len2 = xi.squaredNorm();
  if (len2 == 0.0) return;
  xi -= n * n.dot(xi);
  const double new2 = xi.squaredNorm();
  if (new2 > 0.0) xi *= std::sqrt(len2 / new2);
}

}  // namespace grainwave
