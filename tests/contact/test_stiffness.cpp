// The stiffness assembler fills K in parallel over fixed chunks: every entry
// must be the sum of the same terms in the same order as one loop over the
// pairs, whatever the thread count.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/core/packing.hpp"
#include "grainwave/util/threads.hpp"
#include "support/fixtures.hpp"

using namespace grainwave;

namespace {

/// K as one loop over the pairs in the list's order makes it: the 12 x 12
/// local matrix of every touching pair (ContactBlocks::local) added into a
/// dense matrix, the rows and columns of DOF-less particles dropped.
Eigen::MatrixXd reference_k(const Packing& p, const ContactLaw& law, const ContactList& cl, const DofMap& dofs) {
  const int q = dofs.dofs_per_particle;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(Eigen::Index(dofs.size()), Eigen::Index(dofs.size()));
  ContactBlocks b;
  for (const Pair& pr : cl.pairs) {
    if (!contact_blocks(p, law, pr, 1.0, b)) continue;
    const Eigen::Matrix<double, 12, 12> L = b.local(p.radius[pr.i], p.radius[pr.j]);
    const int first[2] = {dofs.first_dof[pr.i], dofs.first_dof[pr.j]};
    for (int x = 0; x < 2; ++x)
      for (int y = 0; y < 2; ++y) {
        if (first[x] < 0 || first[y] < 0) continue;
        for (int r = 0; r < q; ++r)
          for (int s = 0; s < q; ++s) {
            // The assembler skips the rotation blocks of a frictionless
            // pair; adding their zeros would not change a bit either.
            if ((r >= 3 || s >= 3) && b.kt == 0.0) continue;
            K(first[x] + r, first[y] + s) += L(6 * x + r, 6 * y + s);
          }
      }
  }
  return K;
}

bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), std::size_t(a.size()) * sizeof(double)) == 0;
}

}  // namespace

TEST_CASE("parallel assembly of K: the same bits as one loop over the pairs, for 1, 2 and 3 threads and any chunk",
          "[unit][contact][threads]") {
  FccSpec spec;
  spec.nz = 12;  // 4 x 4 x 14 = 224 particles
  Packing p = make_fcc(spec);
  randomise_radii(p, 2e-6, 5);
  for (std::size_t i = 0; i < p.size(); ++i)  // out of equilibrium: no symmetry makes sums exact
    p.u[i] = Vec3(1e-8 * std::sin(double(i)), 2e-8 * std::cos(3.0 * double(i)), 1.5e-8 * std::sin(7.0 * double(i)));
  ContactList cl(1e-4);
  cl.build(p);
  // Some particles without DOFs (as rattlers are), so pairs with removed blocks occur.
  std::vector<std::uint8_t> exclude(p.size(), 0);
  for (std::size_t i = 5; i < p.size(); i += 37) exclude[i] = 1;
  for (const bool rotations : {false, true}) {
    const ContactLaw law = rotations ? test::frictional() : ContactLaw{};
    const DofMap dofs = make_dof_map(p, rotations, exclude);
    const Eigen::MatrixXd ref = reference_k(p, law, cl, dofs);
    const int before = threads();
    // Chunks of 64 and 50 particles (several, pairs between them) and the
    // default size (one chunk here).
    for (const std::size_t chunk : {std::size_t(64), std::size_t(50), StiffnessAssembler::kParticlesPerChunk}) {
      for (const int t : {1, 2, 3}) {
        INFO("rotations " << rotations << ", threads " << t << ", chunks of " << chunk << " particles");
        set_threads(t);
        StiffnessAssembler a(p, cl, dofs, chunk);
        const Eigen::MatrixXd K(a.assemble(p, law, cl));
        CHECK(same_bits(K, ref));
        // A second fill on the same pattern (the relaxation's use) after the
        // packing moved: the new values, again in the same order.
        Packing moved = p;
        for (auto& u : moved.u) u *= 0.5;
        const Eigen::MatrixXd K2(a.assemble(moved, law, cl));
        CHECK(same_bits(K2, reference_k(moved, law, cl, dofs)));
      }
    }
    set_threads(before);
  }
}

// The pattern the assembler writes directly (StiffnessAssembler::build_pattern)
// against the one Eigen makes from triplets of every entry a pair's blocks
// touch plus the diagonal: particles without DOFs, fixed end layers, a
// particle in no pair (diagonal only), 3 and 6 DOFs, 4 x 4 and 3 x 3
// cross-sections (the smallest the minimum image allows).
TEST_CASE("stiffness pattern written directly: the triplet pattern, entry for entry", "[unit][contact]") {
  for (const int nxy : {4, 3}) {
    FccSpec spec;
    spec.nx = spec.ny = nxy;
    spec.nz = 10;
    Packing p = make_fcc(spec);
    p.radius[std::size_t(3 * nxy * nxy)] *= 0.5;  // no contact within the skin: in no pair
    p.update_masses();
    ContactList cl(1e-4);
    cl.build(p);
    std::vector<std::uint8_t> exclude(p.size(), 0);
    for (std::size_t i = 7; i < p.size(); i += 23) exclude[i] = 1;
    for (const bool rotations : {false, true}) {
      INFO(nxy << " x " << nxy << ", rotations " << rotations);
      const DofMap dofs = make_dof_map(p, rotations, exclude);
      const int q = dofs.dofs_per_particle;
      std::vector<Eigen::Triplet<double, int>> t;
      for (const Pair& pr : cl.pairs) {
        const int first[2] = {dofs.first_dof[pr.i], dofs.first_dof[pr.j]};
        for (int a = 0; a < 2; ++a)
          for (int b = 0; b < 2; ++b)
            if (first[a] >= 0 && first[b] >= 0)
              for (int r = 0; r < q; ++r)
                for (int s = 0; s < q; ++s) t.emplace_back(first[a] + r, first[b] + s, 1.0);
      }
      for (int r = 0; r < int(dofs.size()); ++r) t.emplace_back(r, r, 1.0);
      SparseMatrix ref(int(dofs.size()), int(dofs.size()));
      ref.setFromTriplets(t.begin(), t.end());
      ref.makeCompressed();
      const StiffnessAssembler a(p, cl, dofs);
      const SparseMatrix& K = a.matrix();
      REQUIRE(K.isCompressed());
      REQUIRE(K.nonZeros() == ref.nonZeros());
      CHECK(std::equal(ref.outerIndexPtr(), ref.outerIndexPtr() + ref.cols() + 1, K.outerIndexPtr()));
      CHECK(std::equal(ref.innerIndexPtr(), ref.innerIndexPtr() + ref.nonZeros(), K.innerIndexPtr()));
      // the particle in no pair keeps its diagonal only
      const int lone = dofs.first_dof[std::size_t(3 * nxy * nxy)];
      REQUIRE(lone >= 0);
      CHECK(K.outerIndexPtr()[lone + 1] - K.outerIndexPtr()[lone] == 1);
    }
  }
}
