// Tests of the block kernel polynomial method (modes/kpm.hpp, modes/bsr.hpp):
// the BSR operator against Eigen's sparse product, the moments of every kind
// of start vector against a full diagonalisation, their independence of the
// thread count, the panel width and the other vectors of a panel, and the
// typical DOS (closed forms: the trace identity and equivalent sites).
#include <catch2/catch.hpp>

#include <Eigen/SparseCore>
#include <cmath>
#include <numbers>
#include <cstdio>
#include <random>
#include <string>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/modes/bsr.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/modes/kpm.hpp"
#include "grainwave/modes/spectrum.hpp"
#include "grainwave/run/case.hpp"
#include "grainwave/statics/relax.hpp"
#include "grainwave/statics/structure.hpp"
#include "grainwave/util/simd.hpp"
#include "grainwave/util/threads.hpp"
#include "support/case_error.hpp"
#include "support/fixtures.hpp"

using namespace grainwave;

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Sys {
  Packing p;
  DofMap dofs;
  SparseMatrix K;
  Eigen::VectorXd m;
};

/// nxy x nxy x nz FCC, radii spread da (0: monodisperse crystal), relaxed when spread.
Sys make(int nxy, int nz, double da, bool rotations) {
  Sys s;
  FccSpec spec;
  spec.nx = spec.ny = nxy;
  spec.nz = nz;
  s.p = make_fcc(spec);
  const ContactLaw law = rotations ? test::frictional() : ContactLaw{};
  if (da > 0) randomise_radii(s.p, da, 1);
  ContactList cl(0.05e-3);
  cl.build(s.p);
  if (da > 0) {
    REQUIRE(relax(s.p, law, cl, RelaxOptions{}).converged);
    cl.build(s.p);
  }
  const Structure st = analyse_structure(s.p, law, cl);
  s.dofs = make_dof_map(s.p, rotations, st.rattler);
  s.K = assemble_stiffness(s.p, law, cl, s.dofs);
  s.m = mass_diagonal(s.p, s.dofs);
  return s;
}

/// The operator of commit e413632's recursion, formed with Eigen.
Eigen::SparseMatrix<double, Eigen::RowMajor> eigen_scaled(const Sys& s, double a, double b) {
  const long n = s.K.rows();
  const Eigen::VectorXd v = s.m.cwiseSqrt().cwiseInverse();
  Eigen::SparseMatrix<double, Eigen::RowMajor> A = (v.asDiagonal() * s.K * v.asDiagonal());
  Eigen::SparseMatrix<double, Eigen::RowMajor> I(n, n);
  I.setIdentity();
  A = (A - b * I) / a;
  return A;
}

/// Local moments per DOF of each particle from the eigenpairs: weights m_r phi_rj^2.
Eigen::MatrixXd exact_ldos(const Sys& s, const Modes& md, const std::vector<std::uint32_t>& parts, double a, double b,
                           int M) {
  const int B = s.dofs.dofs_per_particle;
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(long(parts.size()), md.vectors.cols());
  for (std::size_t i = 0; i < parts.size(); ++i)
    for (int c = 0; c < B; ++c) {
      const long r = s.dofs.first_dof[parts[i]] + c;
      w.row(long(i)) += s.m[r] * md.vectors.row(r).cwiseAbs2() / double(B);
    }
  return kpm_moments_from_weights(md.omega2, w, a, b, M);
}

bool same(const KpmSpectrumResult& x, const KpmSpectrumResult& y) {
  return x.dos_moments == y.dos_moments && x.spectral_P == y.spectral_P && x.spectral_S == y.spectral_S &&
         x.ldos_moments == y.ldos_moments;
}

}  // namespace

TEST_CASE("BSR multiply equals Eigen's sparse product to the bit", "[kpm][unit]") {
  for (const bool rot : {false, true}) {
    const Sys s = make(3, 6, 2e-6, rot);
    const double a = 0.5 * (1.0 + 1e-3) * gershgorin_bound(s.K, s.m);
    const BsrMatrix A = scaled_bsr(s.K, s.m, s.dofs.dofs_per_particle, a, a);
    const auto E = eigen_scaled(s, a, a);
    REQUIRE(A.rows() == E.rows());
    std::mt19937_64 gen(3);
    std::normal_distribution<double> nd;
    for (const int W : {8, 16, 32}) {
      RowMatrix X(A.rows(), W);
      for (long i = 0; i < X.size(); ++i) X.data()[i] = nd(gen);
      const RowMatrix ref = E * X;
      for (const Isa isa : {Isa::generic, Isa::avx2, Isa::avx512}) {
        const Isa old = set_isa_limit(isa);
        RowMatrix Y(A.rows(), W);
        bsr_multiply(A, X.data(), Y.data(), W);
        set_isa_limit(old);
        CHECK(Y == ref);
      }
    }
  }
}

TEST_CASE("scaled_bsr_rows from K's rows is scaled_bsr from its columns, block for block", "[kpm][unit]") {
  // The two constructions of A~ (the serial one from the compressed
  // columns, the distributed one from rows, src/mpi/kpm.cpp) must agree to
  // the bit; with a row left out (a ghost row) it has no blocks.
  for (const bool rot : {false, true}) {
    const Sys s = make(3, 6, 2e-6, rot);
    const int B = s.dofs.dofs_per_particle;
    const double a = 0.5 * (1.0 + 1e-3) * gershgorin_bound(s.K, s.m), b = 0.7 * a;
    const BsrMatrix A = scaled_bsr(s.K, s.m, B, a, b);
    const Eigen::SparseMatrix<double, Eigen::RowMajor> Kr = s.K;
    auto row = [&](long i, std::vector<long>& c, std::vector<double>& v) {
      c.clear();
      v.clear();
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(Kr, i); it; ++it) {
        c.push_back(long(it.col()));
        v.push_back(it.value());
      }
    };
    const BsrMatrix R = scaled_bsr_rows(A.block_rows, B, s.m.cwiseSqrt().cwiseInverse(), a, b,
                                        [](long) { return true; }, row);
    CHECK(R.ptr == A.ptr);
    CHECK(R.column == A.column);
    CHECK(R.value == A.value);
    const BsrMatrix G = scaled_bsr_rows(A.block_rows, B, s.m.cwiseSqrt().cwiseInverse(), a, b,
                                        [](long I) { return I != 2; }, row);
    CHECK(G.ptr[3] == G.ptr[2]);
    CHECK(G.blocks() + (A.ptr[3] - A.ptr[2]) == A.blocks());
  }
}

TEST_CASE("block KPM moments equal the eigenpair moments to round-off", "[kpm][physics]") {
  for (const bool rot : {false, true}) {
    const Sys s = make(3, 10, 2e-6, rot);
    ModeRequest rq;
    rq.solver = ModeSolver::dense;
    const Modes md = solve_modes(s.K, s.m, rq);
    REQUIRE(md.ok());
    KpmSpectrumOptions o;
    o.moments = 256;
    o.random_vectors = 4;
    o.ldos_particles = typical_dos_particles(s.dofs, 1 << 30);  // every particle with DOFs
    const KpmSpectrumResult r = kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o);
    REQUIRE(long(r.ldos_particles.size()) * s.dofs.dofs_per_particle == long(s.dofs.size()));
    for (const Polarisation pol : {Polarisation::P, Polarisation::S}) {
      const Eigen::MatrixXd w = plane_wave_weights(s.p, s.dofs, s.m, md.vectors, pol);
      const Eigen::MatrixXd mu = kpm_moments_from_weights(md.omega2, w, r.a, r.b, o.moments);
      CHECK((mu - (pol == Polarisation::P ? r.spectral_P : r.spectral_S)).cwiseAbs().maxCoeff() < 1e-11);
    }
    const Eigen::MatrixXd ld = exact_ldos(s, md, r.ldos_particles, r.a, r.b, o.moments);
    CHECK((ld - r.ldos_moments).cwiseAbs().maxCoeff() < 1e-11);
    // the trace: B x the sum of the local moments per DOF over all particles
    const Eigen::VectorXd tr = kpm_moments_from_eigenvalues(md.omega2, r.a, r.b, o.moments);
    const Eigen::VectorXd sum = double(s.dofs.dofs_per_particle) * r.ldos_moments.colwise().sum().transpose();
    CHECK((tr - sum).cwiseAbs().maxCoeff() < 1e-9 * double(s.dofs.size()));
    CHECK(r.dos_moments[0] == double(s.dofs.size()));  // Rademacher: r.r = ndof exactly
  }
}

TEST_CASE("block KPM moments do not depend on threads, panels or the other vectors", "[kpm][unit]") {
  const Sys s = make(4, 30, 2e-6, false);  // 480 particles: 8 chunks of 64
  KpmSpectrumOptions o;
  o.moments = 64;
  o.random_vectors = 5;
  o.ldos_particles = typical_dos_particles(s.dofs, 3);
  const int before = threads();
  set_threads(1);
  const KpmSpectrumResult one = kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o);
  // 5 panels of 16 (run side by side on the threads) ...
  for (const int t : {2, 3}) {
    set_threads(t);
    CHECK(same(kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o), one));
  }
  // ... and one panel (its row chunks on the threads)
  KpmSpectrumOptions o1 = o;
  o1.spectral_P = o1.spectral_S = false;
  set_threads(1);
  const KpmSpectrumResult one1 = kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o1);
  REQUIRE(one1.vectors <= 16);
  for (const int t : {2, 3}) {
    set_threads(t);
    CHECK(same(kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o1), one1));
  }
  CHECK(one1.dos_moments == one.dos_moments);
  CHECK(one1.ldos_moments == one.ldos_moments);
  set_threads(2);
  for (const int w : {8, 32}) {
    KpmSpectrumOptions ow = o;
    ow.panel = w;
    CHECK(same(kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, ow), one));
  }
  for (const Isa isa : {Isa::generic, Isa::avx2}) {
    const Isa old = set_isa_limit(isa);
    const KpmSpectrumResult ri = kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o);
    set_isa_limit(old);
    CHECK(same(ri, one));
  }
  set_threads(before);
  // one polarisation alone (kpm_moments): the same bits as in the joint recursion
  KpmOptions ko;
  ko.moments = o.moments;
  ko.random_vectors = o.random_vectors;
  ko.polarisation = Polarisation::S;
  const KpmResult rs = kpm_moments(s.p, s.dofs, s.K, s.m, ko);
  CHECK(rs.spectral_moments == one.spectral_S);
  CHECK(rs.dos_moments == one.dos_moments);
}

TEST_CASE("a panel holding all vectors gives the bits of four panels of eight", "[kpm][unit]") {
  const Sys s = make(3, 10, 2e-6, false);  // P 10 + S 10 + 8 random + 3 unit vectors = 31 <= 32
  KpmSpectrumOptions o;
  o.moments = 100;
  o.random_vectors = 8;
  o.ldos_particles = typical_dos_particles(s.dofs, 1);
  o.panel = 32;
  const KpmSpectrumResult whole = kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o);
  REQUIRE(whole.vectors == 31);  // one panel
  o.panel = 8;
  CHECK(same(kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o), whole));
  // and the start vectors are those of the plane waves and the seed
  KpmSpectrumOptions other = o;
  other.seed = 8;
  CHECK(kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, other).dos_moments != whole.dos_moments);
}

TEST_CASE("typical DOS: equal to the mean on equivalent sites, below it on a disordered packing", "[kpm][physics]") {
  // Monodisperse crystal, periodic in x and y: the particles of one layer
  // are equivalent, so their local DOS agree and typical = mean.
  const Sys c = make(4, 12, 0.0, false);
  KpmSpectrumOptions o;
  o.moments = 256;
  o.random_vectors = 0;
  o.spectral_P = o.spectral_S = false;
  for (std::uint32_t i = 0; i < c.p.size(); ++i)
    if (c.p.layer[i] == 6 && c.dofs.first_dof[i] >= 0) o.ldos_particles.push_back(i);
  REQUIRE(o.ldos_particles.size() == 16);
  const KpmSpectrumResult r = kpm_spectrum_moments(c.p, c.dofs, c.K, c.m, o);
  const FrequencyBins bins = make_bins(1.02 * frequency_bound_hz(c.K, c.m), 60);
  const TypicalDos t = kpm_typical_dos(r, bins);
  for (int b = 0; b < bins.nbins; ++b)
    if (t.mean[b] > 1e-3 * t.mean.maxCoeff()) CHECK(t.typical[b] == Approx(t.mean[b]).epsilon(1e-9));
  // each local DOS per DOF integrates to 1, so does the mean
  CHECK(t.mean.sum() * bins.width() == Approx(1.0).epsilon(1e-6));
  // Disordered packing, all sites: the mean is DOS / ndof (trace), and the
  // geometric mean lies below the arithmetic one where the sites differ.
  const Sys d = make(3, 10, 2e-6, false);
  o.ldos_particles = typical_dos_particles(d.dofs, 1 << 30);
  const KpmSpectrumResult rd = kpm_spectrum_moments(d.p, d.dofs, d.K, d.m, o);
  ModeRequest rq;
  rq.solver = ModeSolver::dense;
  rq.vectors = false;
  const Modes md = solve_modes(d.K, d.m, rq);
  const FrequencyBins bd = make_bins(1.02 * frequency_bound_hz(d.K, d.m), 60);
  const TypicalDos td = kpm_typical_dos(rd, bd);
  const Eigen::VectorXd dos = kpm_binned(kpm_moments_from_eigenvalues(md.omega2, rd.a, rd.b, o.moments), rd.a, rd.b, bd);
  CHECK((td.mean * double(d.dofs.size()) - dos).cwiseAbs().maxCoeff() < 1e-9 * dos.maxCoeff());
  CHECK((td.typical.array() <= td.mean.array() * (1.0 + 1e-12)).all());
  CHECK(td.typical.sum() < 0.95 * td.mean.sum());
}

TEST_CASE("kpm k_stride: the plane waves n = 1, 1 + s, ... with the bits of the full set", "[kpm][unit]") {
  const Sys s = make(3, 10, 2e-6, false);
  KpmSpectrumOptions o;
  o.moments = 64;
  o.random_vectors = 4;
  const KpmSpectrumResult all = kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o);
  REQUIRE(all.spectral_P.rows() == 10);
  for (const int stride : {1, 3, 4, 10, 11}) {
    INFO("stride " << stride);
    o.k_stride = stride;
    const KpmSpectrumResult r = kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o);
    const int count = kpm_strided_count(10, stride);
    CHECK(count == (9 / stride) + 1);
    REQUIRE(r.spectral_P.rows() == count);
    REQUIRE(r.spectral_S.rows() == count);
    for (int i = 0; i < count; ++i) {
      CHECK(r.spectral_P.row(i) == all.spectral_P.row(i * stride));
      CHECK(r.spectral_S.row(i) == all.spectral_S.row(i * stride));
    }
    CHECK(r.dos_moments == all.dos_moments);
    CHECK(r.vectors == 2 * count + 4);
  }
  o.k_stride = 0;
  CHECK_THROWS_AS(kpm_spectrum_moments(s.p, s.dofs, s.K, s.m, o), std::invalid_argument);
}

TEST_CASE("[modes] kpm_k_stride: default 1, range and spectrum checked", "[kpm][unit]") {
  CHECK(parse_case("", "x.toml").modes.kpm_k_stride == 1);
  CHECK(parse_case("[modes]\nkpm_k_stride = 5\n", "x.toml").modes.kpm_k_stride == 5);
  CHECK(test::case_error_of("[modes]\nkpm_k_stride = 0\n").find("kpm_k_stride") != std::string::npos);
  CHECK(test::case_error_of("[modes]\nspectrum = \"full\"\nkpm_k_stride = 2\n").find("spectrum = \"kpm\"") != std::string::npos);
}

TEST_CASE("[modes] typical_dos_sites: default off, range and route checked", "[kpm][unit]") {
  CHECK(parse_case("", "x.toml").modes.typical_dos_sites == 0);
  CHECK(parse_case("[modes]\ntypical_dos_sites = 40\n", "x.toml").modes.typical_dos_sites == 40);
  CHECK(test::case_error_of("[modes]\ntypical_dos_sites = -1\n").find("typical_dos_sites") != std::string::npos);
  CHECK(test::case_error_of("[modes]\ntypical_dos_sites = 200000\n").find("typical_dos_sites") != std::string::npos);
  CHECK(test::case_error_of("[modes]\nspectrum = \"full\"\ntypical_dos_sites = 4\n").find("spectrum = \"kpm\"") !=
        std::string::npos);
}

TEST_CASE("ridge_analysis on every fourth k: the sine fit starts from the column's h, not the sampled grid's", "[kpm][unit]") {
  // The dispersion of a chain, w = w0 |sin(h k / 2)|, as a sharp S(k, f) on
  // nz = 200 wavenumbers, and the same on n = 1, 5, 9, ... (kpm_k_stride 4).
  const int nz = 200, nb = 400;
  const double h = 1.9e-3, w0 = 2.0 * std::numbers::pi * 48e3;
  const FrequencyBins bins = make_bins(60e3, nb);
  auto chain = [&](int stride) {
    const int nk = kpm_strided_count(nz, stride);
    SpectralFunction s{Eigen::VectorXd(nk), bins, Eigen::MatrixXd::Zero(nk, nb)};
    for (int i = 0; i < nk; ++i) {
      const int n = 1 + i * stride;
      s.k[i] = n * std::numbers::pi / ((nz + 1) * h);
      const double f = w0 * std::abs(std::sin(h * s.k[i] / 2.0)) / (2.0 * std::numbers::pi);
      s.S(i, std::min(nb - 1, int(f / bins.width()))) = 1.0 / bins.width();
    }
    return s;
  };
  const RidgeAnalysis all = ridge_analysis(chain(1));
  const RidgeAnalysis strided = ridge_analysis(chain(4), 6.0, nz);
  REQUIRE(all.sine.points == nz);
  REQUIRE(strided.sine.points == 50);
  CHECK(all.sine.omega0 == Approx(w0).epsilon(0.01));
  CHECK(all.sine.h == Approx(h).epsilon(0.01));
  CHECK(strided.sine.omega0 == Approx(w0).epsilon(0.01));
  CHECK(strided.sine.h == Approx(h).epsilon(0.01));
}
