// Contact laws: force = -dE/dx, stiffness = dF/dx, Coulomb cap, action =
// reaction, minimum image.
#include <catch2/catch.hpp>
#include <cmath>

#include "grainwave/contact/list.hpp"
#include "support/fixtures.hpp"

using namespace grainwave;
using Catch::Matchers::WithinRel;

namespace {

ContactLaw law_of(NormalModel m, bool tangential = false) {
  ContactLaw law;
  law.normal = m;
  law.tangential = tangential;
  return law;
}

}  // namespace

TEST_CASE("normal law: force = dU/d delta and stiffness = d f / d delta (central differences)", "[unit][contact]") {
  for (auto model : {NormalModel::linear, NormalModel::hertz}) {
    const ContactLaw law = law_of(model);
    for (double delta : {1e-7, 1e-6, 3.7e-6}) {
      const double h = 1e-4 * delta;
      const auto plus = law.normal_response(delta + h), minus = law.normal_response(delta - h);
      const auto at = law.normal_response(delta);
      CHECK_THAT((plus.energy - minus.energy) / (2 * h), WithinRel(at.force, 1e-7));
      CHECK_THAT((plus.force - minus.force) / (2 * h), WithinRel(at.stiffness, 1e-7));
    }
    CHECK(law.normal_response(0.0).force == 0.0);
    CHECK(law.normal_response(-1e-6).stiffness == 0.0);
  }
  // The paper's numbers: Hertz stiffness at delta_bar, 3/2 k_H sqrt(1e-6) = 6.75e4 N/m.
  CHECK_THAT(law_of(NormalModel::hertz).normal_stiffness(1e-6), WithinRel(6.75e4, 1e-12));
}

TEST_CASE("pair force is minus the gradient of the energy in 3D, for every law", "[unit][contact]") {
  const Vec3 d = Vec3(1.2, -0.7, 1.4).normalized() * (2e-3 - 1.3e-6);
  for (auto model : {NormalModel::linear, NormalModel::hertz}) {
    const ContactLaw law = law_of(model);
    Packing p = test::pair_packing(d, 1e-3, 1e-3);
    ContactList cl(1e-4);
    cl.build(p);
    ForceField f;
    compute_forces(p, law, cl, f);
    REQUIRE(f.contacts == 1);
    // Equal and opposite.
    CHECK((f.force[0] + f.force[1]).norm() <= 1e-15 * f.force[0].norm());
    const double h = 1e-10;
    for (int c = 0; c < 3; ++c) {
      ForceField fp, fm;
      p.u[1][c] = h;
      compute_forces(p, law, cl, fp);
      p.u[1][c] = -h;
      compute_forces(p, law, cl, fm);
      p.u[1][c] = 0.0;
      const double grad = (fp.energy - fm.energy) / (2 * h);
      CHECK_THAT(-grad, WithinRel(f.force[1][c], 1e-6));
      // Stiffness: dF_j/dx_j along n equals k_n n n^T + prestress, checked via the projection on n.
      const double dfn = (fp.force[1] - fm.force[1]).dot(d.normalized()) / (2 * h);
      const Vec3 n = d.normalized();
      const double delta = 2e-3 - d.norm();
      const auto nr = law.normal_response(delta);
      // d(f_n n)/dx_c projected on n = -k_n n_c (the prestress term is orthogonal to n).
      CHECK_THAT(dfn, WithinRel(-nr.stiffness * n[c], 1e-5));
    }
  }
}

TEST_CASE("tangential spring: force = -dE/dxi, Coulomb cap, torques balance", "[unit][contact]") {
  const ContactLaw law = law_of(NormalModel::linear, true);
  const Vec3 n(0, 0, 1);
  Packing p = test::pair_packing(n * (2e-3 - 1e-6));
  ContactList cl(1e-4);
  cl.build(p);
  std::vector<Vec3> v(2, Vec3::Zero()), w(2, Vec3::Zero());
  const double dt = 1e-7;
  // Small tangential slide of j along x by s: sticking, xi = s.
  const double s = 1e-8;
  v[1] = Vec3(s / dt, 0, 0);
  ForceField f;
  SpringRates rates{v, w, dt};
  compute_forces(p, law, cl, f, &rates);
  CHECK(f.sliding == 0);
  CHECK_THAT(cl.xi[0].x(), WithinRel(s, 1e-12));
  CHECK_THAT(f.force[1].x(), WithinRel(-law.k_t * s, 1e-12));
  // Energy: E = 1/2 k delta^2 + 1/2 k_t s^2 (dE/ds = k_t s = -f_t).
  const double delta = 2e-3 - p.separation(0, 1).norm();
  CHECK_THAT(f.energy - 0.5 * law.k * delta * delta, WithinRel(0.5 * law.k_t * s * s, 1e-6));
  // Torques: i gets (a n) x f_t^(i), j gets (-a n) x f_t^(j).  With the
  // lever arm a (not a - delta/2, see contact/law.hpp) the total moment
  // r_i x F_i + r_j x F_j + T_i + T_j is -delta n x f_t^(j), not zero.
  const Vec3 ft_j = f.force[1] - n * n.dot(f.force[1]);
  const Vec3 ti = (1e-3 * n).cross(-ft_j);
  CHECK((f.torque[0] - ti).norm() <= 1e-12 * ti.norm());
  CHECK((f.torque[1] - ti).norm() <= 1e-12 * ti.norm());
  const Vec3 total = p.position(0).cross(f.force[0]) + p.position(1).cross(f.force[1]) + f.torque[0] + f.torque[1];
  const Vec3 expected = -1e-6 * n.cross(ft_j);
  CHECK((total - expected).norm() <= 1e-6 * expected.norm());
  // A large slide hits the cap: |f_t| = mu f_n exactly, xi shortened.
  v[1] = Vec3(1e-5 / dt, 2e-5 / dt, 0);
  compute_forces(p, law, cl, f, &rates);
  CHECK(f.sliding == 1);
  const double fn = n.dot(f.force[1]);
  const Vec3 ft = f.force[1] - n * fn;
  CHECK_THAT(ft.norm(), WithinRel(law.mu * fn, 1e-12));
  CHECK_THAT(cl.xi[0].norm(), WithinRel(law.mu * fn / law.k_t, 1e-12));
}

TEST_CASE("the spring turns with the contact and keeps its length", "[unit][contact]") {
  Vec3 xi(1e-8, 0, 0);
  const Vec3 n = Vec3(0.1, 0, 1).normalized();
  rotate_spring(xi, n);
  CHECK(std::abs(xi.dot(n)) < 1e-24);
  CHECK_THAT(xi.norm(), WithinRel(1e-8, 1e-14));
}

TEST_CASE("minimum image: contacts across the periodic faces", "[unit][contact]") {
  FccSpec spec;
  spec.nz = 3;
  Packing p = make_fcc(spec);
  const double d = 2 * spec.radius - spec.overlap;
  // In layer 1 (mobile; particles 16..31), particle 16 at x = d/2 and
  // particle 19 at x = 3.5 d are neighbours through the face x = 0 = 4d.
  const Vec3 s = p.separation(16, 19);
  CHECK_THAT(s.x(), WithinRel(-d, 1e-14));
  CHECK(std::abs(s.y()) < 1e-18);
  ContactList cl(1e-5);
  cl.build(p);
  ForceField f;
  compute_forces(p, ContactLaw{}, cl, f);
  bool found = false;
  for (std::size_t c = 0; c < cl.size(); ++c)
    if (cl.pairs[c].i == 16 && cl.pairs[c].j == 19 && cl.touching[c]) found = true;
  CHECK(found);
  // Every mobile particle of the crystal has exactly 12 contacts.
  std::vector<int> count(p.size(), 0);
  for (std::size_t c = 0; c < cl.size(); ++c)
    if (cl.touching[c]) ++count[cl.pairs[c].i], ++count[cl.pairs[c].j];
  for (std::size_t i = 0; i < p.size(); ++i)
    if (!p.fixed[i]) CHECK(count[i] == 12);
}

TEST_CASE("the cell grid stays small for a few particles in a huge box", "[unit][contact]") {
  // 2 particles in a 100 m periodic box: box / reach would be 2e9 cells.
  Packing p = test::pair_packing(Vec3(0, 0, 2e-3 - 1e-6));
  p.box.lx = p.box.ly = 100.0;
  ContactList cl(1e-4);
  REQUIRE_NOTHROW(cl.build(p));
  REQUIRE(cl.size() == 1);
  ForceField f;
  compute_forces(p, ContactLaw{}, cl, f);
  CHECK(f.contacts == 1);
}
