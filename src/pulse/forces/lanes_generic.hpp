// Lanes of one double for pass 1 of the frictionless loop (pair_pass.inc):
// the x86-64 baseline, vectorised by the compiler.  Included by
// frictionless.cpp inside its namespace generic, after PairPass.
struct Lanes {
  using V = double;
  static constexpr std::size_t width = 1;
  static V set1(double x) { return x; }
  static V load(const double* p) { return *p; }
  static void store(double* p, V v) { *p = v; }
  static V sqrt(V x) { return std::sqrt(x); }
  static V positive(V delta, V& touching) {
    touching = delta > 0.0 ? 1.0 : 0.0;
    return delta > 0.0 ? delta : 0.0;
  }
  static void separation(const PairPass& a, std::size_t c, V& dx, V& dy, V& dz) {
    const std::uint32_t i = a.pi[c], j = a.pj[c];
    dx = a.d0x[c] + (a.ux[j] - a.ux[i]);
    dy = a.d0y[c] + (a.uy[j] - a.uy[i]);
    dz = a.d0z[c] + (a.uz[j] - a.uz[i]);
  }
  static void store_records(double* out, std::size_t c, V fx, V fz, V fy, V rz) {
    out[4 * c] = fx;
    out[4 * c + 1] = fz;
    out[4 * c + 2] = fy;
    out[4 * c + 3] = rz;
  }
  static double sum(V v) { return v; }
};
