// Rows (x, y, z, w) of four doubles, AVX2: the transposes shared by the
// force loops (forces/lanes_avx2.hpp, forces/tangential.cpp).  Included
// inside their #pragma GCC target("avx2") regions, in namespace avx2.

// Four rows (x, y, z, 0) transposed into x, y, z of four lanes.
__attribute__((always_inline)) inline void transpose3(__m256d u0, __m256d u1, __m256d u2, __m256d u3, __m256d& x,
                                                      __m256d& y, __m256d& z) {
  const __m256d t0 = _mm256_unpacklo_pd(u0, u1), t1 = _mm256_unpackhi_pd(u0, u1);  // (x0 x1 z0 z1), (y0 y1 0 0)
  const __m256d t2 = _mm256_unpacklo_pd(u2, u3), t3 = _mm256_unpackhi_pd(u2, u3);
  x = _mm256_permute2f128_pd(t0, t2, 0x20);
  y = _mm256_permute2f128_pd(t1, t3, 0x20);
  z = _mm256_permute2f128_pd(t0, t2, 0x31);
}

/// The row of particle p of rows r4 (32-byte aligned, four doubles per particle).
__attribute__((always_inline)) inline __m256d row(const double* r4, std::uint32_t p) {
  return _mm256_load_pd(r4 + 4 * std::size_t(p));
}

/// Lanes a, b, c, d of four pairs as four rows (a_k, b_k, c_k, d_k) at o
/// (32-byte aligned), k = 0..3.
__attribute__((always_inline)) inline void store_rows(double* o, __m256d a, __m256d b, __m256d c, __m256d d) {
  const __m256d w0 = _mm256_unpacklo_pd(a, b), w1 = _mm256_unpackhi_pd(a, b);  // (a0 b0 a2 b2), (a1 b1 a3 b3)
  const __m256d w2 = _mm256_unpacklo_pd(c, d), w3 = _mm256_unpackhi_pd(c, d);
  _mm256_store_pd(o, _mm256_permute2f128_pd(w0, w2, 0x20));
  _mm256_store_pd(o + 4, _mm256_permute2f128_pd(w1, w3, 0x20));
  _mm256_store_pd(o + 8, _mm256_permute2f128_pd(w0, w2, 0x31));
  _mm256_store_pd(o + 12, _mm256_permute2f128_pd(w1, w3, 0x31));
}
