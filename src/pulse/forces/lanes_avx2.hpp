// Lanes of four doubles (AVX2) for pass 1 of the frictionless loop
// (pair_pass.inc).  Included by frictionless.cpp inside its
// #pragma GCC target("avx2") region, in namespace avx2, after PairPass and
// rows_avx2.hpp.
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
    return _mm256_sub_pd(row(a.u4, a.pj[c]), row(a.u4, a.pi[c]));
  }
  static void separation(const PairPass& a, std::size_t c, V& dx, V& dy, V& dz) {
    __m256d x, y, z;
    transpose3(row_difference(a, c), row_difference(a, c + 1), row_difference(a, c + 2), row_difference(a, c + 3), x, y,
               z);  // rows_avx2.hpp
    dx = {_mm256_add_pd(_mm256_loadu_pd(a.d0x + c), x)};
    dy = {_mm256_add_pd(_mm256_loadu_pd(a.d0y + c), y)};
    dz = {_mm256_add_pd(_mm256_loadu_pd(a.d0z + c), z)};
  }
  static void store_records(double* out, std::size_t c, V fx, V fz, V fy, V rz) {
    store_rows(out + 4 * c, fx.v, fz.v, fy.v, rz.v);
  }
  static double sum(V x) {
    alignas(32) double h[4];
    _mm256_store_pd(h, x.v);
    return (h[0] + h[1]) + (h[2] + h[3]);
  }
};
