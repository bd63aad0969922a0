// Pass 1 of the frictional force loop (forces/tangential.cpp), written once
// and compiled for every instruction set: tangential.cpp includes this
// fragment in the namespaces generic, avx2 and avx512 (the last two inside
// #pragma GCC target regions).  The stages are written over a lane type V:
// double (one pair) or the namespace's Wide (kWide pairs in one register,
// __m256d or __m512d as GCC vectors), with the namespace's pair_inputs, load,
// store, store_rows, vsqrt and lane_sum, defined before the include.
//
// The pairs of a block go through five stages, each a loop over the block
// with its values in the block's scratch columns (in cache): the particle
// data of the pairs (gathered by pair index and transposed); the normal, the
// normal force and the tangential increment (a square root, a division);
// the spring turned into the tangent plane plus the increment (a division, a
// square root); the Coulomb cap (a square root, a division); the forces,
// torques and virials.  As one loop, every pair would wait on a chain of
// three square roots and three divisions (~50 ns), and the next pairs' work
// would find the scheduler full of it; split, each loop's chain is short and
// the processor runs several pairs' chains side by side
// (docs/performance.md, "The frictional loop in five stages").
//
// The branches of ContactLaw::normal_response, rotate_spring and
// tangential_response are selects here, every product and sum the one of
// those inline kernels in the same order (Eigen's 3-vector dot products and
// norms sum left to right; src/pulse is compiled without FMA contraction), so
// every version gives the pair results of the scalar kernels to the bit.
// Only the sums over pairs (energy, normal force sum) are formed in another
// order.

// The scratch columns of a block: column j of pair c at col[j * stride + c -
// begin].  A stage may write over the columns it has read and no later stage
// reads.
enum Column : std::size_t {
  // stage_inputs -> stage_normal: d0 + u_j - u_i, v_j - v_i, a_i w_i + a_j w_j
  kDx, kDy, kDz, kVx, kVy, kVz, kSx, kSy, kSz,
  // stage_normal -> stage_spring, stage_contact: the normal, the increment of
  // the spring, f_n, U_n, touching (1.0 / 0.0); d_z stays for the virial
  kNx = kDx, kNy = kDy, kNz = kVx, kIx = kSx, kIy = kSy, kIz = kSz, kFn = kSz + 1, kEn, kOn,
  // stage_spring -> stage_contact: the spring turned and advanced
  kXx = kIx, kXy = kIy, kXz = kIz,
  // stage_cap -> stage_contact: the spring capped (over the above), sliding (1.0 / 0.0)
  kSlide = kVy,
  kColumns = kOn + 1
};
struct BlockColumns {
  double* col;
  std::size_t stride, begin;
  double* at(Column j, std::size_t c) const { return col + j * stride + (c - begin); }
};

// Stage 1: the particle data of the pairs.
template <class V>
__attribute__((always_inline)) inline void stage_inputs(const FrictionPass& s, const BlockColumns& b, std::size_t c) {
  V dx, dy, dz, vx, vy, vz, sx, sy, sz;
  pair_inputs(s, c, dx, dy, dz, vx, vy, vz, sx, sy, sz);
  store(b.at(kDx, c), dx); store(b.at(kDy, c), dy); store(b.at(kDz, c), dz);
  store(b.at(kVx, c), vx); store(b.at(kVy, c), vy); store(b.at(kVz, c), vz);
  store(b.at(kSx, c), sx); store(b.at(kSy, c), sy); store(b.at(kSz, c), sz);
}

// Stage 2: r, the normal, the overlap, touching; normal_response
// (normal_response_bonded): f_n and U; the relative velocity of the contact
// point and its tangential part over tau.
template <NormalModel M, bool Rec, bool Bond, class V>
__attribute__((always_inline)) inline void stage_normal(const FrictionPass& s, const BlockColumns& b, std::size_t c) {
  const V zero = V{}, one = zero + 1.0;
  const V dx = load(b.at(kDx, c), zero), dy = load(b.at(kDy, c), zero), dz = load(b.at(kDz, c), zero);
  const V r = vsqrt(dx * dx + dy * dy + dz * dz);
  const V inv_r = one / r;
  const V delta = load(s.rsum + c, zero) - r;
  const auto on = Bond ? load(s.bond + c, zero) != 0.0 : delta > 0.0;
  const V nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
  V fn, en;
  if constexpr (Bond || M == NormalModel::linear) {
    fn = s.k * delta;
    en = s.ek * delta * delta;
  } else {
    const V sq = vsqrt(on ? delta : zero);
    fn = s.k * delta * sq;
    en = s.ek * delta * delta * sq;
  }
  const V sx = load(b.at(kSx, c), zero), sy = load(b.at(kSy, c), zero), sz = load(b.at(kSz, c), zero);
  const V vx = load(b.at(kVx, c), zero) - (sy * nz - sz * ny);
  const V vy = load(b.at(kVy, c), zero) - (sz * nx - sx * nz);
  const V vz = load(b.at(kVz, c), zero) - (sx * ny - sy * nx);
  const V vn = nx * vx + ny * vy + nz * vz;
  store(b.at(kNx, c), nx); store(b.at(kNy, c), ny); store(b.at(kNz, c), nz);
  store(b.at(kIx, c), (vx - nx * vn) * s.tau);
  store(b.at(kIy, c), (vy - ny * vn) * s.tau);
  store(b.at(kIz, c), (vz - nz * vn) * s.tau);
  store(b.at(kFn, c), fn);
  if constexpr (Rec) store(b.at(kEn, c), en);
  store(b.at(kOn, c), on ? one : zero);
}

// Stage 3: rotate_spring (xi turned into the tangent plane, its length
// kept), plus the increment.
template <class V>
__attribute__((always_inline)) inline void stage_spring(const FrictionPass& s, const BlockColumns& b, std::size_t c) {
  const V zero = V{}, one = zero + 1.0;
  const V nx = load(b.at(kNx, c), zero), ny = load(b.at(kNy, c), zero), nz = load(b.at(kNz, c), zero);
  V xx = load(s.xix + c, zero), xy = load(s.xiy + c, zero), xz = load(s.xiz + c, zero);
  const V len2 = xx * xx + xy * xy + xz * xz;
  const V nd = nx * xx + ny * xy + nz * xz;
  V rx = xx - nx * nd, ry = xy - ny * nd, rz = xz - nz * nd;
  const V new2 = rx * rx + ry * ry + rz * rz;
  const auto turned = new2 > 0.0;
  const V sc = vsqrt(len2 / (turned ? new2 : one));
  rx = turned ? rx * sc : rx;
  ry = turned ? ry * sc : ry;
  rz = turned ? rz * sc : rz;
  const auto unset = len2 == 0.0;
  xx = unset ? xx : rx;
  xy = unset ? xy : ry;
  xz = unset ? xz : rz;
  store(b.at(kXx, c), xx + load(b.at(kIx, c), zero));
  store(b.at(kXy, c), xy + load(b.at(kIy, c), zero));
  store(b.at(kXz, c), xz + load(b.at(kIz, c), zero));
}

// Stage 4: tangential_response, the Coulomb cap |k_t xi| <= mu max(f_n, 0)
// on the spring, and whether it slides.
template <class V>
__attribute__((always_inline)) inline void stage_cap(const FrictionPass& s, const BlockColumns& b, std::size_t c) {
  const V zero = V{}, one = zero + 1.0;
  const V fn = load(b.at(kFn, c), zero);
  V xx = load(b.at(kXx, c), zero), xy = load(b.at(kXy, c), zero), xz = load(b.at(kXz, c), zero);
  const V f_max = s.mu * (fn < 0.0 ? zero : fn);
  const V ft = s.kt * vsqrt(xx * xx + xy * xy + xz * xz);
  const auto slide = ft > f_max;
  const auto pulled = ft > 0.0;
  const V cap = pulled ? f_max / (pulled ? ft : one) : zero;
  store(b.at(kXx, c), slide ? xx * cap : xx);
  store(b.at(kXy, c), slide ? xy * cap : xy);
  store(b.at(kXz, c), slide ? xz * cap : xz);
  store(b.at(kSlide, c), slide ? one : zero);
}

// The sums of pairs, per lane.
template <class V>
struct PairSums {
  V e, fs, nc, ns, ch;  // energy, normal force, contacts, sliding contacts, squared flag changes
};

// Stage 5: the force on j, the torques, the virial terms as rows
// (FrictionPairs), the spring and the touching flag; the sums.
template <bool Rec, class V>
__attribute__((always_inline)) inline PairSums<V> stage_contact(const FrictionPass& s, const BlockColumns& b,
                                                                std::size_t c) {
  const V zero = V{};
  const V t = load(b.at(kOn, c), zero);
  const auto on = t != 0.0;
  const V fn = load(b.at(kFn, c), zero);
  const V xx = load(b.at(kXx, c), zero), xy = load(b.at(kXy, c), zero), xz = load(b.at(kXz, c), zero);
  const V nx = load(b.at(kNx, c), zero), ny = load(b.at(kNy, c), zero), nz = load(b.at(kNz, c), zero);
  const V ftx = s.mkt * xx, fty = s.mkt * xy, ftz = s.mkt * xz;  // -k_t xi, the force on j
  const V gx = fn * nx + ftx, gy = fn * ny + fty, gz = fn * nz + ftz;
  // torques (a_i n) x (-f_t) on i and (-a_j n) x f_t on j
  const V ai = load(s.ai + c, zero), maj = -load(s.aj + c, zero);
  const V px = ai * nx, py = ai * ny, pz = ai * nz;
  const V qx = maj * nx, qy = maj * ny, qz = maj * nz;
  const V tix = py * (-ftz) - pz * (-fty), tiy = pz * (-ftx) - px * (-ftz), tiz = px * (-fty) - py * (-ftx);
  const V tjx = qy * ftz - qz * fty, tjy = qz * ftx - qx * ftz, tjz = qx * fty - qy * ftx;
  const V dz = load(b.at(kDz, c), zero);
  // the virial terms, only read when recording (the rows are stored whole)
  const V wzz = Rec ? (on ? 0.5 * gz * dz : zero) : zero, wxz = Rec ? (on ? 0.5 * gx * dz : zero) : zero;
  store(s.xix + c, on ? xx : zero);
  store(s.xiy + c, on ? xy : zero);
  store(s.xiz + c, on ? xz : zero);
  store_rows(s.g + 4 * c, on ? gx : zero, on ? gy : zero, on ? gz : zero, wzz);
  store_rows(s.tj + 4 * c, on ? tjx : zero, on ? tjy : zero, on ? tjz : zero, wxz);
  store_rows(s.ti + 4 * c, on ? tix : zero, on ? tiy : zero, on ? tiz : zero, wxz);
  const V change = t - load(s.told + c, zero);
  store(s.now + c, t);
  PairSums<V> u{zero, zero, zero, zero, change * change};
  if constexpr (Rec) {
    const V et = s.hkt * (xx * xx + xy * xy + xz * xz);
    u.e = on ? load(b.at(kEn, c), zero) + et : zero;
    u.fs = on ? fn : zero;
    u.nc = t;
    u.ns = on ? load(b.at(kSlide, c), zero) : zero;
  }
  return u;
}

// Stage f of the pairs [s.begin, s.end): kWide at a time, the rest one at a time.
template <class F>
__attribute__((always_inline)) inline void each_pair(const FrictionPass& s, F&& f) {
  const std::size_t end = s.end;
  std::size_t c = s.begin;
  if constexpr (kWide > 1)
    for (; c + kWide <= end; c += kWide) f(c, Wide{});
#pragma omp simd
  for (std::size_t q = c; q < end; ++q) f(q, 0.0);
}

// The pairs [a.begin, a.end) through the five stages, with the scratch
// columns a.scratch; the sums of the block in a.sums.
template <NormalModel M, bool Rec, bool Bond>
void friction_pass(FrictionPass& a) {
  const FrictionPass s = a;  // a local copy: its pointers are known not to change in the loops
  const BlockColumns b{s.scratch, s.stride, s.begin};
  each_pair(s, [&](std::size_t c, auto v) { stage_inputs<decltype(v)>(s, b, c); });
  each_pair(s, [&](std::size_t c, auto v) { stage_normal<M, Rec, Bond, decltype(v)>(s, b, c); });
  each_pair(s, [&](std::size_t c, auto v) { stage_spring<decltype(v)>(s, b, c); });
  each_pair(s, [&](std::size_t c, auto v) { stage_cap<decltype(v)>(s, b, c); });
  std::size_t c = s.begin;
  double e = 0.0, fs = 0.0, nc = 0.0, ns = 0.0, ch = 0.0;
  if constexpr (kWide > 1) {
    PairSums<Wide> w{};
    for (; c + kWide <= s.end; c += kWide) {
      const PairSums<Wide> u = stage_contact<Rec, Wide>(s, b, c);
      w.e += u.e; w.fs += u.fs; w.nc += u.nc; w.ns += u.ns; w.ch += u.ch;
    }
    e = lane_sum(w.e); fs = lane_sum(w.fs); nc = lane_sum(w.nc); ns = lane_sum(w.ns); ch = lane_sum(w.ch);
  }
  const std::size_t c0 = c;
#pragma omp simd reduction(+ : e, fs, nc, ns, ch)
  for (std::size_t q = c0; q < s.end; ++q) {
    const PairSums<double> u = stage_contact<Rec, double>(s, b, q);
    e += u.e; fs += u.fs; nc += u.nc; ns += u.ns; ch += u.ch;
  }
  a.sums[0] = e;
  a.sums[1] = ch;
  a.sums[2] = fs;
  a.sums[3] = nc;
  a.sums[4] = ns;
}
