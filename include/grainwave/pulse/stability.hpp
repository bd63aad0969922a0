#pragma once
// The time step of the pulse route: the contact duration that sets the
// default dt = tc / dt_divisor, and the Gershgorin bound of the highest
// angular frequency that limits it (velocity Verlet is stable for
// dt < 2 / w_max).  docs/theory.md section 6.
#include "grainwave/contact/law.hpp"
#include "grainwave/contact/list.hpp"
#include "grainwave/core/packing.hpp"

namespace grainwave {

/// Upper bound of the highest angular frequency of the linearised packing
/// [rad/s]: Gershgorin bound max_r sum_c |K_rc| / sqrt(M_r M_c) of the
/// mass-normalised dynamical matrix of the touching contacts (translations,
/// and rotations when law.tangential; prestress term included by modulus;
/// fixed particles removed), summed contact by contact.
double omega_max_estimate(const Packing& p, const ContactLaw& law, const ContactList& contacts);

/// Contact duration tc = pi sqrt(m/(2 k_n)) (ContactLaw::contact_duration) of
/// the mean mobile particle at the mean overlap of the touching contacts [s].
/// Throws std::invalid_argument without a mobile particle or a contact.
double mean_contact_duration(const Packing& p, const ContactLaw& law, const ContactList& contacts);

}  // namespace grainwave
