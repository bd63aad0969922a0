// Benchmark of the full-spectrum solvers on one core (the measurements behind
// the rule of solver = "auto", docs/performance.md "Full spectrum").
// Usage:
//   bench_full_spectrum DOFS TANGENTIAL METHOD...
// DOFS: 1200, 2400, 4800 or 9600 (4 x 4 particles per layer, nz layers; 6-DOF
// cases use half the layers); TANGENTIAL: 0 (3-DOF) or 1 (6-DOF, k_t = 0.2 k);
// METHOD: the LAPACK drivers on A = M^-1/2 K M^-1/2
//   syevd-N syevd-V   dsyevd (divide and conquer) values only / with vectors
//   syevr-N syevr-V   dsyevr (MRRR) values only / with vectors
//   sbev-N sbevd-V    banded dsbev values only, dsbevd with vectors
//   auto-N auto-V     solve_modes with the rule of solver = "auto" (the
//                     staged dense route or the banded solver)
//   dc-N dc-V mrrr-V  solve_modes, the staged dense route with divide and
//                     conquer or MRRR (stage CPU seconds on stderr)
// One line per method: DOF, half-bandwidth, CPU s (process), the workspace of
// the workspace query and the matrices [MB], max |w - w_ref| / w_max against
// the first method's eigenvalues.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "grainwave/contact/stiffness.hpp"
#include "grainwave/modes/eigensolver.hpp"
#include "grainwave/statics/structure.hpp"
#include "grainwave/util/threads.hpp"
#include "grainwave/util/timer.hpp"

extern "C" {
void dsyevd_(const char*, const char*, const int*, double*, const int*, double*, double*, const int*, int*,
             const int*, int*, std::size_t, std::size_t);
void dsyevr_(const char*, const char*, const char*, const int*, double*, const int*, const double*, const double*,
             const int*, const int*, const double*, int*, double*, double*, const int*, int*, double*, const int*,
             int*, const int*, int*, std::size_t, std::size_t, std::size_t);
void dsbev_(const char*, const char*, const int*, const int*, double*, const int*, double*, double*, const int*,
            double*, int*, std::size_t, std::size_t);
void dsbevd_(const char*, const char*, const int*, const int*, double*, const int*, double*, double*, const int*,
             double*, const int*, int*, const int*, int*, std::size_t, std::size_t);
}

using namespace grainwave;

namespace {

struct System {
  Packing p;
  DofMap dofs;
  SparseMatrix K;
  Eigen::VectorXd m;
};

System make_system(int dofs, bool tangential) {
  System s;
  FccSpec spec;
  spec.nx = spec.ny = 4;
  spec.nz = dofs / (tangential ? 96 : 48);
  s.p = make_fcc(spec);
  ContactLaw law;
  law.tangential = tangential;
  ContactList cl(0.05e-3);
  cl.build(s.p);
  const Structure st = analyse_structure(s.p, law, cl);
  s.dofs = make_dof_map(s.p, tangential, st.rattler);
  s.K = assemble_stiffness(s.p, law, cl, s.dofs);
  s.m = mass_diagonal(s.p, s.dofs);
  return s;
}

Eigen::MatrixXd dense_a(const System& s) {
  const Eigen::VectorXd d = s.m.cwiseSqrt().cwiseInverse();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(s.K.rows(), s.K.cols());
  for (int c = 0; c < s.K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(s.K, c); it; ++it) A(it.row(), c) = it.value() * d[it.row()] * d[c];
  return A;
}

struct Run {
  Eigen::VectorXd w;
  double mb = 0;
};

Run syevd(const System& s, char jobz) {
  Eigen::MatrixXd A = dense_a(s);
  const int n = int(A.rows());
  Run r;
  r.w.resize(n);
  int lwork = -1, liwork = -1, iq = 0, info = 0;
  double wq = 0;
  dsyevd_(&jobz, "L", &n, A.data(), &n, r.w.data(), &wq, &lwork, &iq, &liwork, &info, 1, 1);
  lwork = int(wq);
  liwork = iq;
  std::vector<double> work(static_cast<std::size_t>(lwork));
  std::vector<int> iwork(static_cast<std::size_t>(liwork));
  r.mb = (double(n) * n + lwork) * 8e-6 + liwork * 4e-6;
  dsyevd_(&jobz, "L", &n, A.data(), &n, r.w.data(), work.data(), &lwork, iwork.data(), &liwork, &info, 1, 1);
  if (info) std::printf("dsyevd info %d\n", info);
  return r;
}

Run syevr(const System& s, char jobz) {
  Eigen::MatrixXd A = dense_a(s);
  const int n = int(A.rows());
  Run r;
  r.w.resize(n);
  Eigen::MatrixXd Z(jobz == 'V' ? n : 1, jobz == 'V' ? n : 1);
  const int ldz = int(Z.rows());
  std::vector<int> isuppz(std::size_t(2 * n));
  int lwork = -1, liwork = -1, iq = 0, info = 0, found = 0, il = 0, iu = 0;
  double wq = 0, vl = 0, vu = 0, abstol = 0;
  dsyevr_(&jobz, "A", "L", &n, A.data(), &n, &vl, &vu, &il, &iu, &abstol, &found, r.w.data(), Z.data(), &ldz,
          isuppz.data(), &wq, &lwork, &iq, &liwork, &info, 1, 1, 1);
  lwork = int(wq);
  liwork = iq;
  std::vector<double> work(static_cast<std::size_t>(lwork));
  std::vector<int> iwork(static_cast<std::size_t>(liwork));
  r.mb = (double(n) * n + double(Z.size()) + lwork) * 8e-6 + liwork * 4e-6;
  dsyevr_(&jobz, "A", "L", &n, A.data(), &n, &vl, &vu, &il, &iu, &abstol, &found, r.w.data(), Z.data(), &ldz,
          isuppz.data(), work.data(), &lwork, iwork.data(), &liwork, &info, 1, 1, 1);
  if (info) std::printf("dsyevr info %d\n", info);
  return r;
}

Run banded(const System& s, char jobz) {
  const int n = int(s.K.rows());
  const int kd = std::max(1, half_bandwidth(s.K)), ldab = kd + 1;
  const Eigen::VectorXd d = s.m.cwiseSqrt().cwiseInverse();
  std::vector<double> ab(std::size_t(ldab) * n, 0.0);
  for (int c = 0; c < s.K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(s.K, c); it; ++it)
      if (it.row() >= c) ab[std::size_t(c) * ldab + (it.row() - c)] = it.value() * d[it.row()] * d[c];
  Run r;
  r.w.resize(n);
  int info = 0;
  if (jobz == 'N') {
    std::vector<double> work(std::size_t(3 * n));
    double z = 0;
    const int one = 1;
    r.mb = (double(ab.size()) + work.size()) * 8e-6;
    dsbev_("N", "L", &n, &kd, ab.data(), &ldab, r.w.data(), &z, &one, work.data(), &info, 1, 1);
  } else {
    Eigen::MatrixXd Z(n, n);
    int lwork = -1, liwork = -1, iq = 0;
    double wq = 0;
    dsbevd_("V", "L", &n, &kd, ab.data(), &ldab, r.w.data(), Z.data(), &n, &wq, &lwork, &iq, &liwork, &info, 1, 1);
    lwork = int(wq);
    liwork = iq;
    std::vector<double> work(static_cast<std::size_t>(lwork));
    std::vector<int> iwork(static_cast<std::size_t>(liwork));
    r.mb = (double(ab.size()) + double(Z.size()) + lwork) * 8e-6 + liwork * 4e-6;
    dsbevd_("V", "L", &n, &kd, ab.data(), &ldab, r.w.data(), Z.data(), &n, work.data(), &lwork, iwork.data(),
            &liwork, &info, 1, 1);
  }
  if (info) std::printf("dsbev(d) info %d\n", info);
  return r;
}

/// solve_modes: the rule's choice ("auto"), or the staged dense route with
/// divide and conquer ("dc") or MRRR ("mrrr"); the CPU seconds of each stage on stderr.
Run staged(const System& s, const std::string& how, bool vectors) {
  ModeRequest rq;
  const FullSpectrumPlan plan =
      plan_full_spectrum(std::size_t(s.K.rows()), std::size_t(half_bandwidth(s.K)), vectors, 0.0);
  rq.solver = how == "auto" ? plan.solver : ModeSolver::dense;
  rq.dense_method = how == "auto" ? plan.method : how == "dc" ? DenseMethod::divide_conquer : DenseMethod::mrrr;
  rq.vectors = vectors;
  double t0 = cpu_seconds();
  int last = -1;
  std::string name;
  rq.stage_progress = [&](int stage, int, const char* what, double) {
    if (stage == last) return;
    const double t = cpu_seconds();
    if (last >= 0) std::fprintf(stderr, "  %s %.2f s\n", name.c_str(), t - t0);
    t0 = t;
    last = stage;
    name = what;
  };
  const Modes md = solve_modes(s.K, s.m, rq);
  std::fprintf(stderr, "  %s %.2f s (with the residuals)\n", name.c_str(), cpu_seconds() - t0);
  Run r;
  r.w = md.omega2;
  r.mb = double(full_spectrum_bytes(std::size_t(s.K.rows()), std::size_t(half_bandwidth(s.K)), rq.solver, vectors,
                                    rq.dense_method)) * 1e-6;
  std::fprintf(stderr, "  %s: %s %s, model %.2f s\n", how.c_str(), md.solver.c_str(),
               std::string(to_string(rq.dense_method)).c_str(),
               full_spectrum_seconds(std::size_t(s.K.rows()), std::size_t(half_bandwidth(s.K)), rq.solver, vectors,
                                     rq.dense_method));
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: bench_full_spectrum DOFS TANGENTIAL METHOD...\n");
    return 2;
  }
  set_library_threads(1);
  set_threads(1);
  const System s = make_system(std::atoi(argv[1]), std::atoi(argv[2]) != 0);
  const int kd = half_bandwidth(s.K);
  Eigen::VectorXd ref;
  for (int a = 3; a < argc; ++a) {
    const std::string m = argv[a];
    const char jobz = m.back() == 'V' ? 'V' : 'N';
    const double c0 = cpu_seconds();
    Run r;
    if (m.rfind("syevd", 0) == 0) r = syevd(s, jobz);
    else if (m.rfind("syevr", 0) == 0) r = syevr(s, jobz);
    else if (m.rfind("sbev", 0) == 0) r = banded(s, jobz);
    else r = staged(s, m.substr(0, m.size() - 2), jobz == 'V');
    const double cpu = cpu_seconds() - c0;
    std::sort(r.w.data(), r.w.data() + r.w.size());
    if (ref.size() == 0) ref = r.w;
    const double diff = (r.w - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff();
    std::printf("| %zu | %s | %d | %s | %.2f | %.0f | %.1e |\n", s.dofs.size(), std::atoi(argv[2]) ? "6" : "3", kd,
                m.c_str(), cpu, r.mb, diff);
    std::fflush(stdout);
  }
  return 0;
}
