// Lanes of four doubles (AVX2) for pass 1 of the frictionless loop
// (pair_pass.inc).  Included by frictionless.cpp inside its
// #pragma GCC target("avx2") region, in namespace avx2, after PairPass.
struct V {
  __m256d v;
};
inline V operator+(V a, V b) { return {_mm256_add_pd(a.v, b.v)}; }
inline V operator-(V a, V b) { return {_mm256_sub_pd(a.v, b.v)}; }
inline V operator*(V a, V b) { return {_mm256_mul_pd(a.v, b.v)}; }
inline V operator/(V a, V b) { return {_mm256_div_pd(a.v, b.v)}; }
struct Lanes {
  using V = avx2::V;
  static constexpr std::size_t width = 4;
  static V set1(double x) { return {_mm256_set1_pd(x)}; }
  static V load(const double* p) { return {_mm256_loadu_pd(p)}; }
  static void store(double* p, V v) { _mm256_storeu_pd(p, v.v); }
  static V sqrt(V x) { return {_mm256_sqrt_pd(x.v)}; }
  static V positive(V delta, V& touching) {
    const __m256d on = _mm256_cmp_pd(delta.v, _mm256_setzero_pd(), _CMP_GT_OQ);
    touching = {_mm256_and_pd(on, _mm256_set1_pd(1.0))};
    return {_mm256_and_pd(on, delta.v)};
  }
  static __m256d row_difference(const PairPass& a, std::size_t c) {  // (u_j - u_i, 0)
    return _mm256_sub_pd(_mm256_load_pd(a.u4 + 4 * std::size_t(a.pj[c])), _mm256_load_pd(a.u4 + 4 * std::size_t(a.pi[c])));
  }
  static void separation(const PairPass& a, std::size_t c, V& dx, V& dy, V& dz) {
    const __m256d u0 = row_difference(a, c), u1 = row_difference(a, c + 1);
    const __m256d u2 = row_difference(a, c + 2), u3 = row_difference(a, c + 3);
    const __m256d t0 = _mm256_unpacklo_pd(u0, u1), t1 = _mm256_unpackhi_pd(u0, u1);  // (x0 x1 z0 z1), (y0 y1 0 0)
    const __m256d t2 = _mm256_unpacklo_pd(u2, u3), t3 = _mm256_unpackhi_pd(u2, u3);
    dx = {_mm256_add_pd(_mm256_loadu_pd(a.d0x + c), _mm256_permute2f128_pd(t0, t2, 0x20))};
    dy = {_mm256_add_pd(_mm256_loadu_pd(a.d0y + c), _mm256_permute2f128_pd(t1, t3, 0x20))};
    dz = {_mm256_add_pd(_mm256_loadu_pd(a.d0z + c), _mm256_permute2f128_pd(t0, t2, 0x31))};
  }
  static void store_records(double* out, std::size_t c, V fx, V fz, V fy, V rz) {
    const __m256d w0 = _mm256_unpacklo_pd(fx.v, fz.v), w1 = _mm256_unpackhi_pd(fx.v, fz.v);  // (x0 z0 x2 z2), (x1 z1 x3 z3)
    const __m256d w2 = _mm256_unpacklo_pd(fy.v, rz.v), w3 = _mm256_unpackhi_pd(fy.v, rz.v);
    double* o = out + 4 * c;
    _mm256_store_pd(o, _mm256_permute2f128_pd(w0, w2, 0x20));
    _mm256_store_pd(o + 4, _mm256_permute2f128_pd(w1, w3, 0x20));
    _mm256_store_pd(o + 8, _mm256_permute2f128_pd(w0, w2, 0x31));
    _mm256_store_pd(o + 12, _mm256_permute2f128_pd(w1, w3, 0x31));
  }
  static double sum(V x) {
    alignas(32) double h[4];
    _mm256_store_pd(h, x.v);
    return (h[0] + h[1]) + (h[2] + h[3]);
  }
};
