// Statics: the crystal preconditioner is the exact stiffness of the FCC
// crystal, inverted through the layer Fourier transform and block elimination.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/statics/crystal_preconditioner.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/util/threads.hpp"

using namespace grainwave;

namespace {
Eigen::VectorXd random_vector(long n, unsigned seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd v(n);
  for (long i = 0; i < n; ++i) v[i] = u(g);
  return v;
}
}  // namespace

TEST_CASE("crystal preconditioner: P x = K x of the crystal and P^-1 K x = x", "[statics][preconditioner]") {
  struct Size { int nx, ny, nz; };
  for (const Size s : {Size{3, 3, 1}, Size{4, 5, 7}, Size{6, 4, 12}}) {
    for (const bool hertz : {false, true}) {
      FccSpec spec;
      spec.nx = s.nx;
      spec.ny = s.ny;
      spec.nz = s.nz;
      const Packing p = make_fcc(spec);
      ContactLaw law;
      if (hertz) law.normal = NormalModel::hertz;
      ContactList cl(1e-5);
      cl.build(p);
      const DofMap dofs = make_dof_map(p, false);
      for (const double prestress : {1.0, -1.0}) {
        // The exact prestress term (+1) and the relaxation's flipped one (-1).
        StiffnessAssembler a(p, cl, dofs);
        const SparseMatrix& Ks = a.assemble_scaled(p, law, cl, prestress);
        const SparseMatrix& K = Ks;
        const double shift = 1e-3 * K.diagonal().mean();
        const CrystalPreconditioner pc(p, law, dofs, prestress, shift);
        SparseMatrix Kshift = Ks;
        for (long r = 0; r < Kshift.rows(); ++r) Kshift.coeffRef(r, r) += shift;
        const Eigen::VectorXd x = random_vector(K.rows(), 7);
        Eigen::VectorXd y;
        pc.multiply(x, y);
        const Eigen::VectorXd Kx = Kshift * x;
        INFO(s.nx << "x" << s.ny << "x" << s.nz << (hertz ? " hertz" : " linear") << " prestress " << prestress);
        CHECK((y - Kx).norm() <= 1e-12 * Kx.norm());
        Eigen::VectorXd z;
        pc.apply(Kx, z);
        CHECK((z - x).norm() <= 1e-9 * x.norm());
      }
    }
  }
}

TEST_CASE("crystal preconditioner: the same bits for 1, 2 and 3 threads", "[statics][preconditioner][threads]") {
  FccSpec spec;
  spec.nx = 5;
  spec.ny = 4;
  spec.nz = 40;
  Packing p = make_fcc(spec);
  randomise_radii(p, 2e-6, 3);
  const ContactLaw law;
  const DofMap dofs = make_dof_map(p, false);
  const Eigen::VectorXd r = random_vector(long(dofs.size()), 11);
  std::vector<Eigen::VectorXd> out;
  const int before = threads();
  for (int t : {1, 2, 3}) {
    set_threads(t);
    const CrystalPreconditioner pc(p, law, dofs, -1.0, 1.0);
    Eigen::VectorXd z;
    pc.apply(r, z);
    out.push_back(z);
  }
  set_threads(before);
  CHECK(out[0] == out[1]);
  CHECK(out[0] == out[2]);
}

TEST_CASE("Newton by crystal-preconditioned CG relaxes to the factorised route's packing", "[statics][preconditioner]") {
  for (const bool hertz : {false, true}) {
    FccSpec spec;
    spec.nx = 5;
    spec.ny = 4;
    spec.nz = 40;
    Packing p0 = make_fcc(spec);
    randomise_radii(p0, 2e-6, 5);  // Da = 2 delta_bar: some contacts open
    ContactLaw law;
    if (hertz) law.normal = NormalModel::hertz;
    RelaxOptions o;
    o.force_tolerance = 1e-11;
    Packing pc = p0, pf = p0;
    ContactList cc(5e-5), cf(5e-5);
    cc.build(pc);
    cf.build(pf);
    o.linear_solver = NewtonSolver::cg;
    const RelaxReport rc = relax(pc, law, cc, o);
    o.linear_solver = NewtonSolver::cholmod;
    const RelaxReport rf = relax(pf, law, cf, o);
    INFO((hertz ? "hertz" : "linear") << ": cg " << rc.steps << " steps, " << rc.krylov_iterations
                                      << " iterations; cholmod " << rf.steps << " steps");
    REQUIRE(rc.converged);
    REQUIRE(rf.converged);
    CHECK(rc.method == "newton");
    CHECK(rc.linear_solver == "cg");
    CHECK(rf.linear_solver == "cholmod");
    // Fewer than 40 iterations per Newton step on average (it is ~12 here).
    CHECK(rc.krylov_iterations < 40 * rc.steps);
    CHECK(cc.touching == cf.touching);
    CHECK(std::abs(rc.energy - rf.energy) <= 1e-12 * rf.energy);
    // Both states have |F| < 1e-11 of the mean contact force (~1e-12 N); the
    // softest mode of a 40-layer column has a stiffness of ~k (pi/40)^2 ~
    // 600 N/m, so the two may differ by ~1e-15 m: 1e-9 of Da bounds it with
    // a wide margin, and a wrong solve would miss it by orders of magnitude.
    double du = 0.0;
    for (std::size_t i = 0; i < pc.size(); ++i) du = std::max(du, (pc.u[i] - pf.u[i]).norm());
    CHECK(du < 1e-9 * 2e-6);
  }
}

TEST_CASE("linear_solver cg is refused, with the reason, for a packing off the FCC lattice", "[statics][preconditioner]") {
  FccSpec spec;
  spec.nx = 4;
  spec.ny = 4;
  spec.nz = 6;
  Packing p = make_fcc(spec);
  randomise_radii(p, 1e-6, 2);
  p.ref[40].x() += 0.3 * 2e-3;  // one particle moved off its site
  const ContactLaw law;
  ContactList cl(5e-5);
  cl.build(p);
  RelaxOptions o;
  o.linear_solver = NewtonSolver::cg;
  CHECK_THROWS_WITH(relax(p, law, cl, o), Catch::Contains("not on a lattice site"));
}

TEST_CASE("K in 3 x 3 blocks multiplies to symmetric_multiply's bits", "[statics][preconditioner]") {
  FccSpec spec;
  spec.nx = 5;
  spec.ny = 4;
  spec.nz = 30;
  Packing p = make_fcc(spec);
  randomise_radii(p, 2e-6, 3);  // Da = 2 delta_bar: some contacts open
  for (const bool hertz : {false, true}) {
    ContactLaw law;
    if (hertz) law.normal = NormalModel::hertz;
    ContactList cl(5e-5);
    cl.build(p);
    const DofMap dofs = make_dof_map(p, false);
    StiffnessAssembler a(p, cl, dofs);
    SparseMatrix K = a.assemble_scaled(p, law, cl, -1.0);
    // Entries K does not store inside a stored block (the blocks' other
    // entries then stand for them as zeros): drop a few off-diagonal pairs.
    std::mt19937_64 g(5);
    for (int drop = 0; drop < 40; ++drop) {
      const long c = long(g() % std::uint64_t(K.cols()));
      for (SparseMatrix::InnerIterator it(K, c); it; ++it)
        if (it.row() / 3 != c / 3 && g() % 3 == 0) {
          const long r = it.row();
          K.coeffRef(r, c) = 0.0;
          K.coeffRef(c, r) = 0.0;
        }
    }
    K.prune(0.0);
    K.makeCompressed();
    // The assembler's K is symmetric to the bit: the blocks left of the
    // diagonal are read from their mirrors.  One entry changed by one ulp
    // (its mirror not) is not: then every block is kept.
    SparseMatrix Kasym = K;
    {
      SparseMatrix::InnerIterator it(Kasym, 17);
      while (it.row() / 3 == 17 / 3) ++it;
      it.valueRef() = std::nextafter(it.value(), 2.0 * it.value());
    }
    for (const SparseMatrix* A : {&K, &Kasym}) {
      const SymmetricBlocks Kb(*A);
      CHECK(Kb.half() == (A == &K));
      for (unsigned seed : {1u, 2u}) {
        const Eigen::VectorXd x = random_vector(A->rows(), seed);
        Eigen::VectorXd y0, y1;
        symmetric_multiply(*A, x, y0);
        Kb.multiply(x, y1);
        INFO((hertz ? "hertz" : "linear") << ", seed " << seed << (A == &K ? "" : ", not symmetric"));
        CHECK(y1 == y0);
        CHECK((y1 - *A * x).norm() <= 1e-14 * (*A * x).norm());
      }
    }
  }
}

TEST_CASE("K in 3 x 3 blocks: a symmetric K whose blocks are not", "[statics][preconditioner]") {
  // The assembler's blocks are symmetric themselves, so they cannot tell a
  // block from its transpose: here K(i, j) = K(j, i) = v_ij at random
  // places, with some entries of a block missing.
  const long n = 3 * 60;
  std::mt19937_64 g(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Triplet<double>> t;
  for (long i = 0; i < n; ++i) {
    t.emplace_back(i, i, 4.0 + u(g));
    for (int e = 0; e < 6; ++e) {
      const long j = long(g() % std::uint64_t(n));
      if (j == i) continue;
      const double v = u(g);
      t.emplace_back(i, j, v);
      t.emplace_back(j, i, v);
    }
  }
  SparseMatrix K(n, n);
  K.setFromTriplets(t.begin(), t.end());
  K.makeCompressed();
  const SymmetricBlocks Kb(K);
  CHECK(Kb.half());
  const Eigen::VectorXd x = random_vector(n, 4);
  Eigen::VectorXd y0, y1;
  symmetric_multiply(K, x, y0);
  Kb.multiply(x, y1);
  CHECK(y1 == y0);
}
