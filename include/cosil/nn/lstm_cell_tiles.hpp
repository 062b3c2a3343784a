// cosil/nn/lstm_cell_tiles.hpp — the LSTM cell's element-wise work (cosil/nn/lstm_cell.hpp), written once for every
// instruction set. Included several times on purpose (no include guard): lstm_cell.hpp compiles it through
// cosil/nn/simd_tiles.hpp inside each namespace of cosil/nn/simd.hpp (which defines `Vec` there), in a region
// compiled for that namespace's target. Nothing else may include it.

/// This instruction set's LSTM cell, one column (one sequence's step) at a time, H a whole number of vectors.
struct LstmCellKernels {
  /// eˣ for x in [−86, 88] (clamped there, so the result stays a normal float): n = round(x·log₂e) and
  /// r = x − n·ln 2 (ln 2 split in two so n·ln2_hi is exact), |r| ≤ ln2 / 2; eʳ by its Taylor polynomial to r⁷
  /// (the first term left out, r⁸/8! < 6·10⁻⁹, is below float's rounding), then scaled by 2ⁿ.
  template <class S>
  static typename Vec<S>::Type exp(typename Vec<S>::Type x) {
    using V = Vec<S>;
    x = V::clamp(x, V::broadcast(S(-86)), V::broadcast(S(88)));
    const auto n = V::round(V::mul(x, V::broadcast(S(1.4426950408889634))));
    auto r = V::fma(n, V::broadcast(S(-0.693145751953125)), x);  // ln2_hi: 12 significant bits, n·ln2_hi exact
    r = V::fma(n, V::broadcast(S(-1.4286068203094172e-06)), r);  // ln2_lo = ln 2 − ln2_hi
    auto p = V::broadcast(S(1.0 / 5040));
    p = V::fma(p, r, V::broadcast(S(1.0 / 720)));
    p = V::fma(p, r, V::broadcast(S(1.0 / 120)));
    p = V::fma(p, r, V::broadcast(S(1.0 / 24)));
    p = V::fma(p, r, V::broadcast(S(1.0 / 6)));
    p = V::fma(p, r, V::broadcast(S(0.5)));
    p = V::fma(p, r, V::broadcast(S(1)));
    p = V::fma(p, r, V::broadcast(S(1)));
    return V::ldexp(p, n);
  }

  /// σ(x) = 1 / (1 + e⁻ˣ): no cancellation anywhere (1 + e⁻ˣ ≥ 1), a few units in the last place.
  template <class S>
  static typename Vec<S>::Type logistic(typename Vec<S>::Type x) {
    using V = Vec<S>;
    const auto one = V::broadcast(S(1));
    return V::div(one, V::add(one, exp<S>(V::sub(V::broadcast(S(0)), x))));
  }

  /// tanh x. For |x| < 0.55 its Taylor series to x¹⁷ (the first term left out is < 5·10⁻⁹ of x there); beyond,
  /// sign(x)·(1 − 2 / (e^{2|x|} + 1)), where the subtraction loses at most a bit or two (tanh ≥ 0.5). |x| is
  /// clamped at 10 (tanh 10 rounds to 1).
  template <class S>
  static typename Vec<S>::Type tanh(typename Vec<S>::Type x) {
    using V = Vec<S>;
    const auto one = V::broadcast(S(1)), zero = V::broadcast(S(0));
    const auto x2 = V::mul(x, x);
    auto p = V::broadcast(S(6404582.0 / 10854718875.0));
    p = V::fma(p, x2, V::broadcast(S(-929569.0 / 638512875.0)));
    p = V::fma(p, x2, V::broadcast(S(21844.0 / 6081075.0)));
    p = V::fma(p, x2, V::broadcast(S(-1382.0 / 155925.0)));
    p = V::fma(p, x2, V::broadcast(S(62.0 / 2835.0)));
    p = V::fma(p, x2, V::broadcast(S(-17.0 / 315.0)));
    p = V::fma(p, x2, V::broadcast(S(2.0 / 15.0)));
    p = V::fma(p, x2, V::broadcast(S(-1.0 / 3.0)));
    const auto small = V::fma(V::mul(x, x2), p, x);
    const auto a = V::clamp(V::abs(x), zero, V::broadcast(S(10)));
    const auto e = exp<S>(V::add(a, a));
    const auto large = V::sub(one, V::div(V::broadcast(S(2)), V::add(e, one)));
    const auto signed_large = V::select(V::less(x, zero), V::sub(zero, large), large);
    // NaN: |x| < 0.55 is false, and the large branch carries it (clamp keeps NaN, and so do exp and the division)
    return V::select(V::less(V::abs(x), V::broadcast(S(0.55))), small, signed_large);
  }

  /// y = fn(x) over n values, n a whole number of vectors (the tests measure the functions' accuracy through it).
  template <class S>
  static void map(CellFunction fn, Index n, const S* x, S* y) {
    using V = Vec<S>;
    for (Index r = 0; r < n; r += V::size) {
      const auto v = V::load(x + r);
      V::store(y + r, fn == CellFunction::exp ? exp<S>(v) : fn == CellFunction::logistic ? logistic<S>(v) : tanh<S>(v));
    }
  }

  /// One column's forward step. g (4H): the pre-activations on entry — W_ih·x + W_hh·h_{t-1}, plus `bias`
  /// (b_ih + b_hh, 4H) unless it is null — the gates i, f, g, o after (σ, σ, tanh, σ). c = f ⊙ c_prev + i ⊙ g (c_prev null: c_{-1} = 0; c may be c_prev), then
  /// tanh(c) into tc (unless null) and h = o ⊙ tanh(c).
  template <class S>
  static void forward(Index H, S* g, const S* bias, const S* c_prev, S* c, S* tc, S* h) {
    using V = Vec<S>;
    constexpr Index ps = V::size;
    auto pre = [&](Index q) { return bias != nullptr ? V::add(V::load(g + q), V::load(bias + q)) : V::load(g + q); };
    for (Index r = 0; r < H; r += ps) {
      const auto i = logistic<S>(pre(r));
      const auto f = logistic<S>(pre(H + r));
      const auto gg = tanh<S>(pre(2 * H + r));
      const auto o = logistic<S>(pre(3 * H + r));
      V::store(g + r, i);
      V::store(g + H + r, f);
      V::store(g + 2 * H + r, gg);
      V::store(g + 3 * H + r, o);
      const auto ig = V::mul(i, gg);
      const auto cell = c_prev != nullptr ? V::fma(f, V::load(c_prev + r), ig) : ig;
      V::store(c + r, cell);
      const auto t = tanh<S>(cell);
      if (tc != nullptr) V::store(tc + r, t);
      V::store(h + r, V::mul(o, t));
    }
  }

  /// One column's backward step, from the gates, tanh(c) and c_prev (null at t = 0) of its forward step and dH, the
  /// loss's gradient w.r.t. this step's h. dh_carry and dc_carry hold what step t+1 sent back (zero at a sequence's
  /// end). Writes d (4H), the gradient w.r.t. the pre-activations, and, where c_prev exists, dc_carry ← dc ⊙ f for
  /// step t−1 (its dh_carry comes from the recurrent product W_hhᵀ·d, computed by the caller).
  template <class S>
  static void backward(Index H, const S* g, const S* tc, const S* c_prev, const S* dH, const S* dh_carry, S* dc_carry, S* d) {
    using V = Vec<S>;
    constexpr Index ps = V::size;
    const auto one = V::broadcast(S(1));
    for (Index r = 0; r < H; r += ps) {
      const auto i = V::load(g + r), f = V::load(g + H + r), gg = V::load(g + 2 * H + r), o = V::load(g + 3 * H + r);
      const auto t = V::load(tc + r);
      const auto dh = V::add(V::load(dh_carry + r), V::load(dH + r));
      // dc = dc_carry + dh ⊙ o ⊙ (1 − tanh²c)
      const auto dc = V::fma(V::mul(dh, o), V::sub(one, V::mul(t, t)), V::load(dc_carry + r));
      V::store(d + 3 * H + r, V::mul(V::mul(dh, t), V::mul(o, V::sub(one, o))));   // do
      V::store(d + r, V::mul(V::mul(dc, gg), V::mul(i, V::sub(one, i))));          // di
      V::store(d + 2 * H + r, V::mul(V::mul(dc, i), V::sub(one, V::mul(gg, gg))));  // dg
      if (c_prev != nullptr) {
        V::store(d + H + r, V::mul(V::mul(dc, V::load(c_prev + r)), V::mul(f, V::sub(one, f))));  // df
        V::store(dc_carry + r, V::mul(dc, f));
      } else {
        V::store(d + H + r, V::broadcast(S(0)));  // c_{-1} = 0
      }
    }
  }
};
