// Lanes of eight doubles (AVX-512) for pass 1 of the frictionless loop
// (pair_pass.inc).  Included by frictionless.cpp inside its
// #pragma GCC target("avx512f") region, in namespace avx512, after PairPass.
struct V {
  __m512d v;
};
inline V operator+(V a, V b) { return {_mm512_add_pd(a.v, b.v)}; }
inline V operator-(V a, V b) { return {_mm512_sub_pd(a.v, b.v)}; }
inline V operator*(V a, V b) { return {_mm512_mul_pd(a.v, b.v)}; }
inline V operator/(V a, V b) { return {_mm512_div_pd(a.v, b.v)}; }
// Eight pairs: the rows of pairs (c, c+2), (c+1, c+3), (c+4, c+6), (c+5, c+7)
// share a register and are transposed there.  (On this class of CPU the
// square root and the division cost per 8 lanes what AVX2 costs per 4.)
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
  static __m512d rows(const double* u4, std::uint32_t p, std::uint32_t q) {
    return _mm512_insertf64x4(_mm512_broadcast_f64x4(_mm256_load_pd(u4 + 4 * std::size_t(p))),
                              _mm256_load_pd(u4 + 4 * std::size_t(q)), 1);
  }
  static __m512d row_differences(const PairPass& a, std::size_t p, std::size_t q) {  // (u_j - u_i, 0) of p | of q
    return _mm512_sub_pd(rows(a.u4, a.pj[p], a.pj[q]), rows(a.u4, a.pi[p], a.pi[q]));
  }
  static void separation(const PairPass& a, std::size_t c, V& dx, V& dy, V& dz) {
    const __m512d A = row_differences(a, c, c + 2), B = row_differences(a, c + 1, c + 3);
    const __m512d C = row_differences(a, c + 4, c + 6), D = row_differences(a, c + 5, c + 7);
    const __m512d t0 = _mm512_unpacklo_pd(A, B), t1 = _mm512_unpackhi_pd(A, B);  // (x0 x1 z0 z1 x2 x3 z2 z3), (y0 y1 0 0 y2 y3 0 0)
    const __m512d t2 = _mm512_unpacklo_pd(C, D), t3 = _mm512_unpackhi_pd(C, D);
    dx = {_mm512_add_pd(_mm512_loadu_pd(a.d0x + c), _mm512_shuffle_f64x2(t0, t2, 0x88))};
    dy = {_mm512_add_pd(_mm512_loadu_pd(a.d0y + c), _mm512_shuffle_f64x2(t1, t3, 0x88))};
    dz = {_mm512_add_pd(_mm512_loadu_pd(a.d0z + c), _mm512_shuffle_f64x2(t0, t2, 0xDD))};
  }
  static void store_records(double* out, std::size_t c, V fx, V fz, V fy, V rz) {
    const __m512i lo = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0);    // (a.l0, b.l0, a.l1, b.l1)
    const __m512i hi = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);  // (a.l2, b.l2, a.l3, b.l3)
    const __m512d w0 = _mm512_unpacklo_pd(fx.v, fz.v), w1 = _mm512_unpackhi_pd(fx.v, fz.v);  // (x0 z0 x2 z2 ..), (x1 z1 x3 z3 ..)
    const __m512d w2 = _mm512_unpacklo_pd(fy.v, rz.v), w3 = _mm512_unpackhi_pd(fy.v, rz.v);
    const __m512d r02 = _mm512_permutex2var_pd(w0, lo, w2), r46 = _mm512_permutex2var_pd(w0, hi, w2);
    const __m512d r13 = _mm512_permutex2var_pd(w1, lo, w3), r57 = _mm512_permutex2var_pd(w1, hi, w3);
    double* o = out + 4 * c;
    _mm256_store_pd(o, _mm512_castpd512_pd256(r02));
    _mm256_store_pd(o + 4, _mm512_castpd512_pd256(r13));
    _mm256_store_pd(o + 8, _mm512_extractf64x4_pd(r02, 1));
    _mm256_store_pd(o + 12, _mm512_extractf64x4_pd(r13, 1));
    _mm256_store_pd(o + 16, _mm512_castpd512_pd256(r46));
    _mm256_store_pd(o + 20, _mm512_castpd512_pd256(r57));
    _mm256_store_pd(o + 24, _mm512_extractf64x4_pd(r46, 1));
    _mm256_store_pd(o + 28, _mm512_extractf64x4_pd(r57, 1));
  }
  static double sum(V x) { return _mm512_reduce_add_pd(x.v); }
};
