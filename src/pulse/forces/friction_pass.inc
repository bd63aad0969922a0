// Pass 1 of the frictional force loop (forces/tangential.cpp), written once
// and compiled for every instruction set: tangential.cpp includes this
// fragment in the namespaces generic, avx2 and avx512 (the last two inside
// #pragma GCC target regions), and the compiler vectorises the loop with the
// lanes of each (gathers of the particle arrays by pair index).  The branches
// of ContactLaw::normal_response, rotate_spring and tangential_response are
// selects here, every product and sum the one of those inline kernels in the
// same order (Eigen's 3-vector dot products and norms sum left to right;
// src/pulse is compiled without FMA contraction), so every version gives the
// pair results of the scalar kernels to the bit.  Only the sums over pairs
// (energy, normal force sum) are formed in another order.
//
// Before the loop, pair_rows (defined per namespace before this fragment)
// writes the particle data the pairs need in pair order into the scratch
// rows of the block: the separation d0 + (u_j - u_i), v_j - v_i and
// a_i w_i + a_j w_j, each x, y, z (the wide versions read one 32-byte row
// (x, y, z, 0) per particle and transpose in registers, rather than
// gathering nine arrays twice per pair), so the loop reads contiguous arrays
// only.

// The pairs [a.begin, a.end): per pair results, springs, touching flags; the
// sums of the block in a.sums.
template <NormalModel M, bool Rec, bool Bond>
void friction_pass(FrictionPass& a) {
  pair_rows(a);
  const FrictionPass s = a;  // a local copy: its pointers are known not to change in the loop
  const std::size_t len = s.end - s.begin;
  const double* __restrict Dx = s.rows;
  const double* __restrict Dy = Dx + len;
  const double* __restrict Dz = Dy + len;
  const double* __restrict Vx = Dz + len;
  const double* __restrict Vy = Vx + len;
  const double* __restrict Vz = Vy + len;
  const double* __restrict Sx = Vz + len;
  const double* __restrict Sy = Sx + len;
  const double* __restrict Sz = Sy + len;
  double e = 0.0, fs = 0.0, nc = 0.0, ns = 0.0, ch = 0.0;
#pragma omp simd reduction(+ : e, fs, nc, ns, ch)
  for (std::size_t c = s.begin; c < s.end; ++c) {
    const std::size_t k = c - s.begin;
    const double dx = Dx[k], dy = Dy[k], dz = Dz[k];
    const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double inv_r = 1.0 / r;
    const double delta = s.rsum[c] - r;
    const bool on = Bond ? s.bond[c] != 0.0 : delta > 0.0;
    const double nx = dx * inv_r, ny = dy * inv_r, nz = dz * inv_r;
    // normal_response (normal_response_bonded): f_n and U
    double fn, en;
    if constexpr (Bond || M == NormalModel::linear) {
      fn = s.k * delta;
      en = s.ek * delta * delta;
    } else {
      const double sq = std::sqrt(on ? delta : 0.0);
      fn = s.k * delta * sq;
      en = s.ek * delta * delta * sq;
    }
    // rotate_spring: xi turned into the tangent plane, its length kept
    double xx = s.xix[c], xy = s.xiy[c], xz = s.xiz[c];
    const double len2 = xx * xx + xy * xy + xz * xz;
    const double nd = nx * xx + ny * xy + nz * xz;
    double rx = xx - nx * nd, ry = xy - ny * nd, rz = xz - nz * nd;
    const double new2 = rx * rx + ry * ry + rz * rz;
    const double sc = std::sqrt(len2 / (new2 > 0.0 ? new2 : 1.0));
    rx = new2 > 0.0 ? rx * sc : rx;
    ry = new2 > 0.0 ? ry * sc : ry;
    rz = new2 > 0.0 ? rz * sc : rz;
    xx = len2 == 0.0 ? xx : rx;
    xy = len2 == 0.0 ? xy : ry;
    xz = len2 == 0.0 ? xz : rz;
    // relative velocity of the contact point, its tangential part over tau
    const double sx = Sx[k], sy = Sy[k], sz = Sz[k];
    const double vx = Vx[k] - (sy * nz - sz * ny);
    const double vy = Vy[k] - (sz * nx - sx * nz);
    const double vz = Vz[k] - (sx * ny - sy * nx);
    const double vn = nx * vx + ny * vy + nz * vz;
    xx = xx + (vx - nx * vn) * s.tau;
    xy = xy + (vy - ny * vn) * s.tau;
    xz = xz + (vz - nz * vn) * s.tau;
    // tangential_response: the Coulomb cap |k_t xi| <= mu max(f_n, 0)
    const double f_max = s.mu * (fn < 0.0 ? 0.0 : fn);
    const double ft = s.kt * std::sqrt(xx * xx + xy * xy + xz * xz);
    const bool slide = ft > f_max;
    const double cap = ft > 0.0 ? f_max / (ft > 0.0 ? ft : 1.0) : 0.0;
    xx = slide ? xx * cap : xx;
    xy = slide ? xy * cap : xy;
    xz = slide ? xz * cap : xz;
    const double ftx = s.mkt * xx, fty = s.mkt * xy, ftz = s.mkt * xz;  // -k_t xi, the force on j
    const double et = s.hkt * (xx * xx + xy * xy + xz * xz);
    const double gx = fn * nx + ftx, gy = fn * ny + fty, gz = fn * nz + ftz;
    // torques (a_i n) x (-f_t) on i and (-a_j n) x f_t on j
    const double px = s.ai[c] * nx, py = s.ai[c] * ny, pz = s.ai[c] * nz;
    const double maj = -s.aj[c];
    const double qx = maj * nx, qy = maj * ny, qz = maj * nz;
    const double tix = py * (-ftz) - pz * (-fty), tiy = pz * (-ftx) - px * (-ftz), tiz = px * (-fty) - py * (-ftx);
    const double tjx = qy * ftz - qz * fty, tjy = qz * ftx - qx * ftz, tjz = qx * fty - qy * ftx;
    s.xix[c] = on ? xx : 0.0;
    s.xiy[c] = on ? xy : 0.0;
    s.xiz[c] = on ? xz : 0.0;
    s.gx[c] = on ? gx : 0.0;
    s.gy[c] = on ? gy : 0.0;
    s.gz[c] = on ? gz : 0.0;
    s.tix[c] = on ? tix : 0.0;
    s.tiy[c] = on ? tiy : 0.0;
    s.tiz[c] = on ? tiz : 0.0;
    s.tjx[c] = on ? tjx : 0.0;
    s.tjy[c] = on ? tjy : 0.0;
    s.tjz[c] = on ? tjz : 0.0;
    const double t = on ? 1.0 : 0.0;
    const double change = t - s.told[c];
    ch += change * change;
    s.now[c] = t;
    if constexpr (Rec) {
      s.wzz[c] = on ? 0.5 * gz * dz : 0.0;
      s.wxz[c] = on ? 0.5 * gx * dz : 0.0;
      e += on ? en + et : 0.0;
      fs += on ? fn : 0.0;
      nc += t;
      ns += (on & slide) ? 1.0 : 0.0;
    }
  }
  a.sums[0] = e;
  a.sums[1] = ch;
  a.sums[2] = fs;
  a.sums[3] = nc;
  a.sums[4] = ns;
}
