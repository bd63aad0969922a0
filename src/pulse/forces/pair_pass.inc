// Pass 1 of the frictionless force loop (see pulse/integrator.hpp), written
// once for every instruction set.  frictionless.cpp includes this fragment
// three times, in
// the namespaces generic, avx2 and avx512 (the last two inside #pragma GCC
// target regions), each after its lane type (lanes_generic.hpp,
// lanes_avx2.hpp, lanes_avx512.hpp):
//
//   struct Lanes {
//     using V = ...;                          // `width` doubles
//     static constexpr std::size_t width;
//     static V set1(double), load(const double*), sqrt(V);
//     static void store(double*, V);
//     static V positive(V delta, V& touching);  // max(delta, 0), touching = (delta > 0) as 1.0/0.0
//     static void separation(const PairPass&, std::size_t c, V& dx, V& dy, V& dz);
//                                             // d0 + (u_j - u_i) of the pairs c .. c + width - 1
//     static void store_records(double* out, std::size_t c, V fx, V fz, V fy, V rz);
//     static double sum(V);
//   };
//
// with +, -, *, / on V.  Every version does the same floating-point
// operations in the same order (src/pulse is compiled without FMA
// contraction), so the forces and the recorded signals are the same to the
// bit whichever runs; only the energy is summed in another order.

// The pairs c .. c + width - 1: force on j, overlap energy (Rec), touching
// flags and their changes (unilateral contacts).
template <NormalModel M, bool Rec, bool Bond>
__attribute__((always_inline)) inline void pair_step(const PairPass& a, std::size_t c, Lanes::V& e, Lanes::V& ch) {
  using V = Lanes::V;
  V dx, dy, dz;
  Lanes::separation(a, c, dx, dy, dz);
  const V r = Lanes::sqrt(dx * dx + dy * dy + dz * dz);
  const V inv_r = Lanes::set1(1.0) / r;
  const V delta = Lanes::load(a.rsum + c) - r;
  const V k = Lanes::set1(a.k);
  const V ek = Lanes::set1(a.ek);  // energy = ek delta^2 (linear), ek delta^5/2 (Hertz)
  V fn, en;
  if constexpr (Bond) {
    const V t = Lanes::load(a.bond + c);
    fn = t * (k * delta);
    en = t * (ek * delta * delta);
  } else {
    V t;
    const V dp = Lanes::positive(delta, t);
    if constexpr (M == NormalModel::linear) {
      fn = k * dp;
      en = ek * dp * dp;
    } else {
      const V sq = Lanes::sqrt(dp);
      fn = k * dp * sq;
      en = ek * dp * dp * sq;
    }
    const V change = t - Lanes::load(a.told + c);
    ch = ch + change * change;  // |change|, the flags being 0 or 1
    Lanes::store(a.now + c, t);
  }
  const V sc = fn * inv_r;
  Lanes::store_records(reinterpret_cast<double*>(a.out), c, sc * dx, sc * dz, sc * dy, dz);
  if constexpr (Rec) e = e + en;
}

// The pairs [a.begin, a.end); a.energy and a.changes of them.  Lanes wider
// than one leave the last pairs to the generic version.
template <NormalModel M, bool Rec, bool Bond>
void pair_pass(PairPass& a) {
  if constexpr (Lanes::width == 1) {
    // vectorised by the compiler (src/pulse is compiled with -fno-math-errno,
    // the square roots being of non-negative numbers)
    double e = 0.0, ch = 0.0;
    const PairPass local = a;  // a local copy: its pointers are known not to change in the loop
#pragma omp simd reduction(+ : e, ch)
    for (std::size_t c = local.begin; c < local.end; ++c) pair_step<M, Rec, Bond>(local, c, e, ch);
    a.energy = e;
    a.changes = ch;
  } else {
    Lanes::V e = Lanes::set1(0.0), ch = Lanes::set1(0.0);
    std::size_t c = a.begin;
    for (; c + Lanes::width <= a.end; c += Lanes::width) pair_step<M, Rec, Bond>(a, c, e, ch);
    PairPass tail = a;
    tail.begin = c;
    generic::pair_pass<M, Rec, Bond>(tail);
    a.energy = tail.energy + Lanes::sum(e);
    a.changes = tail.changes + Lanes::sum(ch);
  }
}
