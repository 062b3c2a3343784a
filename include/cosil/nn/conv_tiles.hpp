// cosil/nn/conv_tiles.hpp — the three implicit-GEMM tiles of cosil/nn/conv_kernels.hpp, written once for every
// instruction set. Included several times on purpose (no include guard): conv_kernels.hpp compiles it through
// cosil/nn/simd_tiles.hpp inside each namespace of cosil/nn/simd.hpp (which defines `Vec`, `isa` and `supports`
// there), in a region compiled for that namespace's target. Nothing else may include it.

/// This instruction set's convolution kernels, as one type that Conv2d is handed at run time
/// (conv_kernels::with_kernels).
struct ConvKernels {
  template <class S>
  static constexpr bool supports_scalar = supports<S>;
  /// The tile shapes for this set's vectors of S (only used where supports_scalar<S>).
  template <class S>
  using ShapeFor = conv_kernels::Shape<Vec<S>::size, Vec<S>::registers>;

  /// y_j = [ReLU](b + Σ_q W'[:, q]·x_j[(q / L)·row_stride + q % L]) for j < valid, OCP vectors of channels.
  /// w: W' at the tile's first channel (column stride `oc`); x: NP column pointers (entries ≥ valid repeat a valid
  /// one); y: NP output pointers at the tile's first channel.
  template <class S, int OCP, int NP>
  static void forward_tile(const S* w, const S* bias, Index oc, Index kernel, Index L, Index row_stride, const S* const* x,
                           int valid, S* const* y, bool relu) {
    using V = Vec<S>;
    using P = typename V::Type;
    constexpr int ps = V::size;
    P acc[OCP][NP];
    for (int p = 0; p < OCP; ++p) {
      const P b = V::load(bias + p * ps);
      for (int j = 0; j < NP; ++j) acc[p][j] = b;
    }
    const S* xs[NP];
    for (int j = 0; j < NP; ++j) xs[j] = x[j];
    const S* wq = w;
    for (Index i = 0; i < kernel; ++i) {
      for (Index r = 0; r < L; ++r, wq += oc) {
        P wv[OCP];
        for (int p = 0; p < OCP; ++p) wv[p] = V::load(wq + p * ps);
        for (int j = 0; j < NP; ++j) {
          const P xb = V::broadcast(xs[j][r]);
          for (int p = 0; p < OCP; ++p) acc[p][j] = V::fma(wv[p], xb, acc[p][j]);
        }
      }
      for (int j = 0; j < NP; ++j) xs[j] += row_stride;
    }
    const P zero = V::broadcast(S(0));
    for (int j = 0; j < NP; ++j) {
      if (j >= valid) break;
      for (int p = 0; p < OCP; ++p) V::store(y[j] + p * ps, relu ? V::max(acc[p][j], zero) : acc[p][j]);
    }
  }

  /// dw[:, jq] += Σ_c dy[:, c]·x[c][offset + jq] for jq < NQ (NQ consecutive patch rows of one run), c < cols; OCP
  /// vectors of channels. dy: the block's output gradient at the tile's first channel (column stride `oc`); dw: dW'
  /// at (the tile's first channel, its first row) (column stride `oc`).
  template <class S, int OCP, int NQ>
  static void weight_gradient_tile(const S* dy, Index oc, const S* const* x, Index offset, Index cols, S* dw) {
    using V = Vec<S>;
    using P = typename V::Type;
    constexpr int ps = V::size;
    P acc[OCP][NQ];
    for (int q = 0; q < NQ; ++q)
      for (int p = 0; p < OCP; ++p) acc[p][q] = V::load(dw + q * oc + p * ps);
    for (Index c = 0; c < cols; ++c, dy += oc) {
      P d[OCP];
      for (int p = 0; p < OCP; ++p) d[p] = V::load(dy + p * ps);
      const S* xc = x[c] + offset;
      for (int q = 0; q < NQ; ++q) {
        const P xb = V::broadcast(xc[q]);
        for (int p = 0; p < OCP; ++p) acc[p][q] = V::fma(d[p], xb, acc[p][q]);
      }
    }
    for (int q = 0; q < NQ; ++q)
      for (int p = 0; p < OCP; ++p) V::store(dw + q * oc + p * ps, acc[p][q]);
  }

  /// dx_j[0 … QP·size) += Σ_o wt[o·ckk + …]·dy_j[o] for j < valid: QP vectors of consecutive patch rows (of one
  /// run) × NP columns. wt: W'ᵀ (ckk × oc, column-major) at the tile's first row; dy: NP column pointers into dY
  /// (entries ≥ valid repeat a valid one); dx: NP pointers to where the rows' input gradients lie.
  template <class S, int QP, int NP>
  static void input_gradient_tile(const S* wt, Index ckk, Index oc, const S* const* dy, int valid, S* const* dx) {
    using V = Vec<S>;
    using P = typename V::Type;
    constexpr int ps = V::size;
    P acc[QP][NP];
    for (int p = 0; p < QP; ++p)
      for (int j = 0; j < NP; ++j) acc[p][j] = V::broadcast(S(0));
    const S* ds[NP];
    for (int j = 0; j < NP; ++j) ds[j] = dy[j];
    for (Index o = 0; o < oc; ++o, wt += ckk) {
      P wv[QP];
      for (int p = 0; p < QP; ++p) wv[p] = V::load(wt + p * ps);
      for (int j = 0; j < NP; ++j) {
        const P b = V::broadcast(ds[j][o]);
        for (int p = 0; p < QP; ++p) acc[p][j] = V::fma(wv[p], b, acc[p][j]);
      }
    }
    // Neighbouring patches overlap where stride < kernel: the columns are added one after the other.
    for (int j = 0; j < NP; ++j) {
      if (j >= valid) break;
      for (int p = 0; p < QP; ++p) {
        S* d = dx[j] + p * ps;
        V::store(d, V::add(V::load(d), acc[p][j]));
      }
    }
  }
};
