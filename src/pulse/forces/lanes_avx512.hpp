// Lanes of eight doubles (AVX-512) for pass 1 of the frictionless loop
// (pair_pass.inc).  Included by frictionless.cpp inside its
// #pragma GCC target("avx512f") region, in namespace avx512, after PairPass
// and rows_avx512.hpp.
struct V {
  __m512d v;
};
inline V operator+(V a, V b) { return {_mm512_add_pd(a.v, b.v)}; }
inline V operator-(V a, V b) { return {_mm512_sub_pd(a.v, b.v)}; }
inline V operator*(V a, V b) { return {_mm512_mul_pd(a.v, b.v)}; }
inline V operator/(V a, V b) { return {_mm512_div_pd(a.v, b.v)}; }
// Eight pairs, the rows transposed by rows_avx512.hpp.  (On this class of CPU
// the square root and the division cost per 8 lanes what AVX2 costs per 4.)
struct Lanes {
  using V = avx512::V;
  static constexpr std::size_t width = 8;
  static V set1(double x) { return {_mm512_set1_pd(x)}; }
  static V load(const double* p) { return {_mm512_loadu_pd(p)}; }
  static void store(double* p, V v) { _mm512_storeu_pd(p, v.v); }
  static V sqrt(V x) { return {_mm512_sqrt_pd(x.v)}; }
  static V positive(V delta, V& touching) {
    const __mmask8 on = _mm512_cmp_pd_mask(delta.v, _mm512_setzero_pd(), _CMP_GT_OQ);
    touching = {_mm512_maskz_mov_pd(on, _mm512_set1_pd(1.0))};
    return {_mm512_maskz_mov_pd(on, delta.v)};
  }
  static void separation(const PairPass& a, std::size_t c, V& dx, V& dy, V& dz) {
    __m512d x, y, z;
    gather_row_differences(a.u4, a.pi + c, a.pj + c, x, y, z);  // rows_avx512.hpp
    dx = {_mm512_add_pd(_mm512_loadu_pd(a.d0x + c), x)};
    dy = {_mm512_add_pd(_mm512_loadu_pd(a.d0y + c), y)};
    dz = {_mm512_add_pd(_mm512_loadu_pd(a.d0z + c), z)};
  }
  static void store_records(double* out, std::size_t c, V fx, V fz, V fy, V rz) {
    store_rows(out + 4 * c, fx.v, fz.v, fy.v, rz.v);
  }
  static double sum(V x) { return _mm512_reduce_add_pd(x.v); }
};
