// Rows (x, y, z, w) of four doubles, AVX-512: the transposes shared by the
// force loops (forces/lanes_avx512.hpp, forces/tangential.cpp), eight pairs
// at a time.  Included inside their #pragma GCC target("avx512f") regions,
// in namespace avx512.  The rows of pairs (c, c+2), (c+1, c+3), (c+4, c+6),
// (c+5, c+7) share a register and are transposed there.

/// The rows of particles p | q of rows r4 (32-byte aligned) in one register.
__attribute__((always_inline)) inline __m512d rows(const double* r4, std::uint32_t p, std::uint32_t q) {
  return _mm512_insertf64x4(_mm512_broadcast_f64x4(_mm256_load_pd(r4 + 4 * std::size_t(p))),
                            _mm256_load_pd(r4 + 4 * std::size_t(q)), 1);
}

/// Rows (x, y, z, 0) of pairs 0 | 2, 1 | 3, 4 | 6, 5 | 7 transposed into x,
/// y, z of eight lanes.
__attribute__((always_inline)) inline void transpose3(__m512d A, __m512d B, __m512d C, __m512d D, __m512d& x,
                                                      __m512d& y, __m512d& z) {
  const __m512d t0 = _mm512_unpacklo_pd(A, B), t1 = _mm512_unpackhi_pd(A, B);  // (x0 x1 z0 z1 x2 x3 z2 z3), (y0 y1 0 0 y2 y3 0 0)
  const __m512d t2 = _mm512_unpacklo_pd(C, D), t3 = _mm512_unpackhi_pd(C, D);
  x = _mm512_shuffle_f64x2(t0, t2, 0x88);
  y = _mm512_shuffle_f64x2(t1, t3, 0x88);
  z = _mm512_shuffle_f64x2(t0, t2, 0xDD);
}

/// The rows of particles I[0..7] plus those of J[0..7], transposed.
__attribute__((always_inline)) inline void gather_row_sums(const double* r4, const std::uint32_t* I,
                                                           const std::uint32_t* J, __m512d& x, __m512d& y,
                                                           __m512d& z) {
  const auto sum = [&](int p, int q) { return _mm512_add_pd(rows(r4, I[p], I[q]), rows(r4, J[p], J[q])); };
  transpose3(sum(0, 2), sum(1, 3), sum(4, 6), sum(5, 7), x, y, z);
}

/// The rows of particles J[0..7] minus those of I[0..7], transposed.
__attribute__((always_inline)) inline void gather_row_differences(const double* r4, const std::uint32_t* I,
                                                                  const std::uint32_t* J, __m512d& x, __m512d& y,
                                                                  __m512d& z) {
  const auto diff = [&](int p, int q) { return _mm512_sub_pd(rows(r4, J[p], J[q]), rows(r4, I[p], I[q])); };
  transpose3(diff(0, 2), diff(1, 3), diff(4, 6), diff(5, 7), x, y, z);
}

/// Lanes a, b, c, d of eight pairs as eight rows (a_k, b_k, c_k, d_k) at o
/// (32-byte aligned), k = 0..7.
__attribute__((always_inline)) inline void store_rows(double* o, __m512d a, __m512d b, __m512d c, __m512d d) {
  const __m512i lo = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0);    // (a.l0, b.l0, a.l1, b.l1)
  const __m512i hi = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);  // (a.l2, b.l2, a.l3, b.l3)
  const __m512d w0 = _mm512_unpacklo_pd(a, b), w1 = _mm512_unpackhi_pd(a, b);  // (a0 b0 a2 b2 ..), (a1 b1 a3 b3 ..)
  const __m512d w2 = _mm512_unpacklo_pd(c, d), w3 = _mm512_unpackhi_pd(c, d);
  const __m512d r02 = _mm512_permutex2var_pd(w0, lo, w2), r46 = _mm512_permutex2var_pd(w0, hi, w2);
  const __m512d r13 = _mm512_permutex2var_pd(w1, lo, w3), r57 = _mm512_permutex2var_pd(w1, hi, w3);
  _mm256_store_pd(o, _mm512_castpd512_pd256(r02));
  _mm256_store_pd(o + 4, _mm512_castpd512_pd256(r13));
  _mm256_store_pd(o + 8, _mm512_extractf64x4_pd(r02, 1));
  _mm256_store_pd(o + 12, _mm512_extractf64x4_pd(r13, 1));
  _mm256_store_pd(o + 16, _mm512_castpd512_pd256(r46));
  _mm256_store_pd(o + 20, _mm512_castpd512_pd256(r57));
  _mm256_store_pd(o + 24, _mm512_extractf64x4_pd(r46, 1));
  _mm256_store_pd(o + 28, _mm512_extractf64x4_pd(r57, 1));
}
