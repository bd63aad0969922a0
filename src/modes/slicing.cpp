// Participation ratio per frequency bin by spectrum slicing
// (modes/slicing.hpp; docs/theory.md section 8): inertia counts at the bin
// edges, intervals of at most modes_per_slice modes found by bisection in
// w^2, one block shift-invert window per interval, each mode kept by the one
// interval that contains it.
#include "grainwave/modes/slicing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "grainwave/modes/spectrum.hpp"
#include "grainwave/util/progress.hpp"
#include "grainwave/util/timer.hpp"
#include "layer_factor.hpp"

namespace grainwave {

long modes_below(const SparseMatrix& K, const Eigen::VectorXd& m, double sigma, const ModeRequest& r) {
  if (K.rows() != K.cols() || m.size() != K.rows() || K.rows() < 2)
    throw std::invalid_argument("modes_below: K must be square with one mass entry per row (and >= 2 rows)");
  if (!(m.minCoeff() > 0.0)) throw std::invalid_argument("modes_below: every mass entry must be > 0");
  const Eigen::VectorXd sc = m.cwiseSqrt().cwiseInverse();
  if (K.isCompressed()) return modes_internal::count_below_shift(K, m, sc, r, sigma);
  SparseMatrix Kc = K;
  Kc.makeCompressed();
  return modes_internal::count_below_shift(Kc, m, sc, r, sigma);
}

namespace {

double omega2_of(double f_hz) {
  const double w = 2.0 * std::numbers::pi * f_hz;
  return w * w;
}

double hz_of(double omega2) { return std::copysign(std::sqrt(std::abs(omega2)), omega2) / (2.0 * std::numbers::pi); }

/// An interval [lo, hi) of w^2 [rad^2/s^2] with its inertia count, or a
/// sampled bin (the `take` modes nearest its midpoint).
struct Slice {
  double lo, hi;
  long count;
  bool sampled = false;
  long take = 0;
};


/// Counts the inertia evaluations (one factorisation each).
class Inertia {
 public:
  Inertia(const SparseMatrix& K, const Eigen::VectorXd& m, const ModeRequest& r) : K_(K), m_(m), r_(r) {}
  long below(double omega2) {
    ++calls;
    return modes_below(K_, m_, omega2, r_);
  }
  long calls = 0;

 private:
  const SparseMatrix& K_;
  const Eigen::VectorXd& m_;
  const ModeRequest& r_;
};

/// [lo, hi) with count modes, bisected in w^2 until every piece holds at
/// most cap modes (or is narrower than 1e-9 of hi: a cluster, kept whole);
/// pieces appended in ascending order.
void bisect(Inertia& in, double lo, double hi, long nu_lo, long nu_hi, long cap, std::vector<Slice>& out) {
  const long count = nu_hi - nu_lo;
  if (count <= cap || hi - lo <= 1e-9 * std::abs(hi)) {
    out.push_back({lo, hi, count});
    return;
  }
  const double mid = 0.5 * (lo + hi);
  const long nu_mid = in.below(mid);
  bisect(in, lo, mid, nu_lo, nu_mid, cap, out);
  bisect(in, mid, hi, nu_mid, nu_hi, cap, out);
}

/// The windows: sampled bins one each; the fully sliced bins cut by
/// bisection and consecutive pieces merged while they hold <= cap modes.
std::vector<Slice> plan(Inertia& in, const std::vector<double>& edge, const std::vector<long>& nu,
                        const SliceOptions& o, long cap) {
  std::vector<Slice> pieces, slices;
  const int nb = int(edge.size()) - 1;
  for (int b = 0; b < nb; ++b) {
    if (b % o.bin_stride != 0) continue;
    const long count = nu[b + 1] - nu[b];
    if (o.modes_per_bin > 0 && count > o.modes_per_bin) {
      Slice s{edge[b], edge[b + 1], count, true, o.modes_per_bin};
      pieces.push_back(s);
    } else {
      bisect(in, edge[b], edge[b + 1], nu[b], nu[b + 1], cap, pieces);
    }
  }
  for (const Slice& p : pieces) {
    Slice* last = slices.empty() ? nullptr : &slices.back();
    if (!p.sampled && last && !last->sampled && last->hi == p.lo && last->count + p.count <= cap) {
      last->hi = p.hi;
      last->count += p.count;
    } else if (p.sampled || p.count > 0) {
      slices.push_back(p);
    }
  }
  return slices;
}

/// What one window keeps: w^2, PR and residual of its modes in [lo, hi).
struct Kept {
  std::vector<double> omega2, pr;
  double max_residual = 0.0;
  long solves = 0;
};

std::string describe(const Slice& s) {
  std::ostringstream t;
  t << "slice [" << hz_of(s.lo) << ", " << hz_of(s.hi) << ") Hz";
  return t.str();
}

/// Solves one window of nev modes nearest sigma for the slice s (on
/// CHOLMOD's factor when `cholmod`, else the request's); returns
/// false (with `why`) when it did not find the modes the inertia counts, or
/// did not converge and one of the modes kept has a returned residual above
/// 100 x the tolerance (a window whose last pairs stall just above the
/// tolerance at the factor's round-off floor is kept: the residuals of its
/// modes are measured, not estimated).
bool solve_slice(const DofMap& dofs, const SparseMatrix& K, const Eigen::VectorXd& m, const SliceOptions& o,
                 const Slice& s, double sigma, int nev, std::uint64_t seed, bool cholmod, Kept& kept,
                 std::string& why) {
  ModeRequest rq = o.window;
  if (cholmod) rq.factor = ShiftFactor::cholmod;
  rq.solver = ModeSolver::block;
  rq.vectors = true;
  rq.lowest = false;
  rq.nev = nev;
  rq.seed = seed;
  rq.target_hz = hz_of(sigma);
  // A window converges in 3-6 cycles; one whose last pairs stall at the
  // factor's round-off floor is judged by its returned residuals after 40.
  rq.max_iterations = std::min(rq.max_iterations, 40);
  rq.progress = nullptr;
  const Modes md = solve_modes(K, m, rq);
  kept.solves += md.operations;
  std::vector<long> inside;
  for (long j = 0; j < md.omega2.size(); ++j)
    if (md.omega2[j] >= s.lo && md.omega2[j] < s.hi) inside.push_back(j);
  const long want = s.sampled ? s.take : s.count;
  if (s.sampled && long(inside.size()) >= want) {  // the `take` nearest the midpoint, ascending
    const double mid = 0.5 * (s.lo + s.hi);
    std::stable_sort(inside.begin(), inside.end(), [&](long x, long y) {
      return std::abs(md.omega2[x] - mid) < std::abs(md.omega2[y] - mid);
    });
    inside.resize(std::size_t(want));
    std::sort(inside.begin(), inside.end());
  }
  if (long(inside.size()) != want) {
    std::ostringstream t;
    t << describe(s) << ": the inertia counts " << s.count << " modes, " << (s.sampled ? "sampling " : "")
      << "the window of " << nev << " modes nearest its midpoint found " << inside.size() << " inside";
    why = t.str();
    return false;
  }
  if (!md.ok()) {
    double worst = 0.0;
    for (long j : inside) worst = std::max(worst, md.residual[j]);
    if (!(worst <= 100.0 * rq.tolerance)) {
      why = md.message;
      return false;
    }
  }
  Eigen::MatrixXd v(md.vectors.rows(), long(inside.size()));
  kept.omega2.clear();
  kept.pr.clear();
  kept.max_residual = 0.0;
  for (std::size_t q = 0; q < inside.size(); ++q) {
    v.col(long(q)) = md.vectors.col(inside[q]);
    kept.omega2.push_back(md.omega2[inside[q]]);
    kept.max_residual = std::max(kept.max_residual, md.residual[inside[q]]);
  }
  const Eigen::VectorXd pr = participation_ratio(dofs, m, v);
  kept.pr.assign(pr.data(), pr.data() + pr.size());
  return true;
}

/// The modes omega2 are the `want` nearest mid when no other mode lies as
/// close: the inertia of [mid - r, mid + r] (r their largest distance,
/// widened by 1e-12 relative) counts exactly want.
bool nearest_complete(Inertia& in, const std::vector<double>& omega2, double mid, long want, std::string& why) {
  double r = 0.0;
  for (double w2 : omega2) r = std::max(r, std::abs(w2 - mid));
  r += 1e-12 * std::abs(mid) + 1e-300;
  const long c = in.below(mid + r) - in.below(mid - r);
  if (c == want) return true;
  why = "the " + std::to_string(want) + " modes found nearest " + std::to_string(hz_of(mid)) +
        " Hz are not the nearest: the inertia counts " + std::to_string(c) + " as close";
  return false;
}

/// Per-bin statistics of the modes kept (assigned to bins by w^2 against the
/// edges, as the inertia counts them).
void accumulate(ParticipationBins& out, const std::vector<double>& edge, const std::vector<double>& omega2,
                const std::vector<double>& pr) {
  const int nb = int(edge.size()) - 1, H = out.histogram_bins;
  std::vector<std::vector<double>> per(nb);
  for (std::size_t i = 0; i < omega2.size(); ++i) {
    const long b = long(std::upper_bound(edge.begin(), edge.end(), omega2[i]) - edge.begin()) - 1;
    if (b < 0 || b >= nb) continue;
    per[b].push_back(pr[i]);
    const int h = std::clamp(int(pr[i] * H), 0, H - 1);
    ++out.histogram[std::size_t(b) * H + h];
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int b = 0; b < nb; ++b) {
    const std::vector<double>& x = per[b];
    const long n = long(x.size()), N = out.count[b];
    out.found[b] = n;
    double mean = nan, sd = nan, se = nan;
    if (n > 0) {
      mean = 0.0;
      for (double v : x) mean += v;
      mean /= double(n);
    }
    if (n > 1) {
      double ss = 0.0;
      for (double v : x) ss += (v - mean) * (v - mean);
      sd = std::sqrt(ss / double(n - 1));
    }
    if (n > 0 && n >= N) se = 0.0;
    else if (n > 1) se = sd / std::sqrt(double(n)) * std::sqrt(std::max(0.0, 1.0 - double(n) / double(N)));
    out.mean_pr[b] = mean;
    out.std_pr[b] = sd;
    out.stderr_pr[b] = se;
  }
}

}  // namespace

void validate_slice_options(const SliceOptions& o) {
  auto fail = [](const std::string& what) { throw std::invalid_argument("participation_by_slices: " + what); };
  if (!(o.f_lo_hz >= 0.0) || !std::isfinite(o.f_lo_hz)) fail("f_lo_hz must be >= 0 Hz");
  if (!(o.f_hi_hz > o.f_lo_hz) || !std::isfinite(o.f_hi_hz)) fail("f_hi_hz must exceed f_lo_hz");
  if (o.bins < 1) fail("bins must be >= 1");
  if (o.modes_per_slice < 1) fail("modes_per_slice must be >= 1");
  if (o.modes_per_bin < 0) fail("modes_per_bin must be >= 0 (0: every mode)");
  if (o.bin_stride < 1) fail("bin_stride must be >= 1");
  if (o.histogram_bins < 1) fail("histogram_bins must be >= 1");
}

void participation_statistics(ParticipationBins& out, const std::vector<double>& omega2, const std::vector<double>& pr) {
  const int nb = int(out.count.size());
  std::vector<double> edge(out.edges_hz.size());
  for (std::size_t e = 0; e < edge.size(); ++e) edge[e] = omega2_of(out.edges_hz[e]);
  out.found.assign(nb, 0);
  out.mean_pr.assign(nb, 0.0);
  out.std_pr.assign(nb, 0.0);
  out.stderr_pr.assign(nb, 0.0);
  out.histogram.assign(std::size_t(nb) * out.histogram_bins, 0);
  accumulate(out, edge, omega2, pr);
  out.frequency_hz.clear();
  for (double w2 : omega2) out.frequency_hz.push_back(hz_of(w2));
  out.pr = pr;
}

namespace {
// "2nd", "3rd", "11th", "21st"
std::string ordinal(long n) {
  const long h = n % 100, d = n % 10;
  const char* suffix = (h >= 11 && h <= 13) ? "th" : d == 1 ? "st" : d == 2 ? "nd" : d == 3 ? "rd" : "th";
  return std::to_string(n) + suffix;
}
}  // namespace

std::string slice_estimator(const SliceOptions& o) {
  if (o.modes_per_bin == 0 && o.bin_stride == 1) return "all modes";
  std::ostringstream t;
  if (o.bin_stride > 1) t << "every " << ordinal(long(o.bin_stride)) << " bin";
  if (o.modes_per_bin > 0)
    t << (o.bin_stride > 1 ? "; " : "") << "up to " << o.modes_per_bin << " modes nearest each bin's midpoint in w^2";
  return t.str();
}

ParticipationBins participation_by_slices(const DofMap& dofs, const SparseMatrix& K, const Eigen::VectorXd& m,
                                          const SliceOptions& o) {
  validate_slice_options(o);
  const Stopwatch clock;
  const long n = K.rows();
  ParticipationBins out;
  out.histogram_bins = o.histogram_bins;
  out.estimator = slice_estimator(o);
  const int nb = o.bins;
  out.modes_per_slice = int(std::min<long>(o.modes_per_slice, std::max<long>(1, n / 4)));
  Inertia in(K, m, o.window);
  std::vector<double> edge(nb + 1);
  std::vector<long> nu(nb + 1);
  for (int e = 0; e <= nb; ++e) {
    const double f = o.f_lo_hz + (o.f_hi_hz - o.f_lo_hz) * double(e) / double(nb);
    out.edges_hz.push_back(e == nb ? o.f_hi_hz : f);
    edge[e] = omega2_of(out.edges_hz[e]);
    nu[e] = in.below(edge[e]);
  }
  out.count.resize(nb);
  for (int b = 0; b < nb; ++b) out.count[b] = nu[b + 1] - nu[b];
  out.band_modes = nu[nb] - nu[0];
  const std::vector<Slice> slices = plan(in, edge, nu, o, out.modes_per_slice);
  ProgressThrottle progress(o.progress);
  long total = 0, done = 0;
  for (const Slice& s : slices) total += s.sampled ? s.take : s.count;
  std::vector<double> omega2, pr;
  for (const Slice& s : slices) {
    const long want = s.sampled ? s.take : s.count;
    const long margin = std::max<long>(4, want / 8);
    const double mid = 0.5 * (s.lo + s.hi), half = 0.5 * (s.hi - s.lo);
    const int nev0 = int(std::min<long>(want + margin, n - 2));
    Kept kept;
    std::string why;
    if (!solve_slice(dofs, K, m, o, s, mid, nev0, o.window.seed, false, kept, why)) {
      // Again on CHOLMOD's factor (the layer factor's explicit inverses have a
      // round-off floor near 1e-10 in parts of the spectrum) from a shift
      // moved by 0.3 half-widths (off an eigenvalue the midpoint may sit on),
      // with as many modes as the inertia counts within the farther edge.
      // A sampled bin: twice the window, the N nearest the midpoint checked
      // against the inertia of the interval they span.
      // (A sampled bin's N modes span ~N / count of it: the shift moves by a
      // tenth of that.)
      const double move = s.sampled ? 0.1 * double(want) / double(s.count) : 0.3;
      const double sigma = mid + move * half, reach = 1.3 * half;
      const long cover = s.sampled ? 2 * (want + margin) : in.below(sigma + reach) - in.below(sigma - reach);
      const int nev1 = int(std::min<long>(cover + 2 * margin, n - 2));
      std::string why1;
      if (!solve_slice(dofs, K, m, o, s, sigma, nev1, o.window.seed + 1, true, kept, why1) ||
          (s.sampled && !nearest_complete(in, kept.omega2, mid, want, why1)))
        throw std::runtime_error("participation by spectrum slicing: " + why + "; again with " +
                                 std::to_string(nev1) + " modes nearest " + std::to_string(hz_of(sigma)) +
                                 " Hz and another start vector: " + why1);
    }
    omega2.insert(omega2.end(), kept.omega2.begin(), kept.omega2.end());
    pr.insert(pr.end(), kept.pr.begin(), kept.pr.end());
    out.max_residual = std::max(out.max_residual, kept.max_residual);
    out.solves += kept.solves;
    ++out.slices;
    done += want;
    progress(double(done) / double(std::max<long>(1, total)));
  }
  out.inertia_counts = in.calls;
  participation_statistics(out, omega2, pr);
  progress.done();
  out.seconds = clock.seconds();
  return out;
}

}  // namespace grainwave
