// cosil/nn/conv.hpp — Conv2d, MaxPool2d and Flatten for the image and grid encoders (docs/algorithms.md §3.3).
//
// Layout inside a convolution stack: one column per sample, each image stored height × width × channels
// with the channel fastest ("HWC", the layout in which Minigrid's 7×7×3 views arrive). With that layout a
// convolution of the whole batch is ONE product Y = W·P + b, where P holds the patches of every output
// position of every sample (im2col) and Y (out_channels × N·positions) is, in memory, exactly the HWC
// output of every sample one after the other — no transposition. P is never stored: it is written block by
// block (256 output positions) straight into the GEMM kernel's packed right-operand format, run by run
// (im2col and packing in one pass, in cache — a stored P was 125 MB per Block-Picking CNN at B = 8, written, then
// copied again by the kernel's packing), and backward rebuilds the blocks from the forward's input for
// dW = dY·Pᵀ. The samples are split over the engine's threads (dW summed over the threads in a fixed order).
// Weights keep PyTorch's layout (out_channels × in_channels·kh·kw, flattened as (c, i, j)), and `Flatten`
// permutes HWC into PyTorch's CHW order, so a following Linear layer has PyTorch's weights too.
#pragma once

#include <algorithm>
#include <limits>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "cosil/nn/activation.hpp"
#include "cosil/nn/conv_kernels.hpp"
#include "cosil/nn/gemm.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {

/// The shape of one image: height × width × channels.
struct ImageShape {
  Index height = 0, width = 0, channels = 0;
  Index size() const { return height * width * channels; }
  bool operator==(const ImageShape&) const = default;
};

template <class S>
struct ConvWorkspace {
  Matrix<S> output;  // (positions·OC × N): HWC images, one per column
  const S* input = nullptr;  // the last forward's input (read again by backward: it must stay unchanged)
  Matrix<S> weight;          // the weight with its columns in the products' patch order (W'), from the forward
  Matrix<S> weight_t;        // W'ᵀ (C·k·k × out_channels), for the implicit dX kernel
  PackedLhs<S> packed_weight;  // W' (forward) or W'ᵀ (backward's dX), packed once and read by every thread
  Index input_stride = 0, columns = 0;
  int channel_tile = 0;  // the forward's implicit-kernel channel tile (packets), 0: it ran on packed patches
  bool relu = false;  // the forward applied the ReLU (backward_through_relu undoes it)
  std::vector<int> sample_columns;  // the input column of each sample, when the forward read selected columns
  /// per thread: a block of patches in the kernel's packed format, the block's packed output gradient (for dW), a
  /// partial weight gradient, a block of patch gradients
  struct Part {
    std::vector<S, Eigen::aligned_allocator<S>> panels;
    PackedLhs<S> lhs;
    Matrix<S> dweight, dbias, dpatches;
  };
  std::vector<Part> parts;
};

template <class S>
class Conv2d {
 public:
  Conv2d() = default;
  Conv2d(ImageShape input, Index out_channels, Index kernel, Index stride)
      : input_(input), kernel_(kernel), stride_(stride),
        weight_("weight", out_channels, input.channels * kernel * kernel), bias_("bias", out_channels, 1) {
    require(input.height > 0 && input.width > 0 && input.channels > 0, "Conv2d input size", input.size(),
            "every dimension must be > 0");
    require(kernel >= 1 && kernel <= std::min(input.height, input.width), "Conv2d kernel", kernel,
            "must be in [1, min(height, width)]");
    require(stride >= 1, "Conv2d stride", stride, "must be >= 1");
    require(out_channels >= 1, "Conv2d out_channels", out_channels, "must be >= 1");
    output_ = {(input.height - kernel) / stride + 1, (input.width - kernel) / stride + 1, out_channels};
    // Inside the products a patch is ordered (i, j, c), not PyTorch's (c, i, j): then it is `kernel` runs of
    // kernel·channels consecutive input values (one per kernel row, the HWC image's rows being contiguous), which
    // the packing copies run by run. order_[q'] = the PyTorch column of internal patch row q'; the weight is
    // permuted to it for the products and its gradient permuted back.
    const Index ckk = input.channels * kernel * kernel;
    order_.resize(static_cast<std::size_t>(ckk));
    for (Index i = 0; i < kernel; ++i)
      for (Index j = 0; j < kernel; ++j)
        for (Index c = 0; c < input.channels; ++c)
          order_[static_cast<std::size_t>((i * kernel + j) * input.channels + c)] = static_cast<int>((c * kernel + i) * kernel + j);
    run_start_.resize(static_cast<std::size_t>(output_.height * output_.width));
    for (Index oh = 0; oh < output_.height; ++oh)
      for (Index ow = 0; ow < output_.width; ++ow)
        run_start_[static_cast<std::size_t>(oh * output_.width + ow)] = static_cast<int>((oh * stride * input.width + ow * stride) * input.channels);
    run_length_ = kernel * input.channels;
    row_stride_ = input.width * input.channels;
    // the widest kernel set the CPU has (simd::selected_isa); the build's own vectors where that set's
    // are too wide for this layer's channels
    isa_ = simd::selected_isa<S>();
    int vector_size = 1;
    auto tile_for = [&](simd::Isa isa) {
      return conv_kernels::with_kernels(isa, [&]<class K>(K) {
        if constexpr (K::template supports_scalar<S>) {
          vector_size = K::template ShapeFor<S>::vector_size;
          return K::template ShapeFor<S>::channel_tile(out_channels);
        } else {
          return 0;
        }
      });
    };
    channel_tile_ = tile_for(isa_);
    if (channel_tile_ == 0 && isa_ != simd::Isa::portable) channel_tile_ = tile_for(isa_ = simd::Isa::portable);
    input_gradient_fits_ = channel_tile_ > 0 && run_length_ % vector_size == 0;
  }

  ImageShape input_shape() const { return input_; }
  ImageShape output_shape() const { return output_; }
  Index kernel() const { return kernel_; }
  Index stride() const { return stride_; }
  Parameter<S>& weight() { return weight_; }
  Parameter<S>& bias() { return bias_; }

  /// Output positions handled per block: the block's patches (C·k·k × block, packed) stay in the core's cache.
  static constexpr Index block_columns = 256;

  /// X: (input.size() × N) HWC images. Output: ws.output.leftCols(N), (output.size() × N) HWC images.
  /// Y = W·P + b, with the patches P written block by block straight into the product kernel's packed format
  /// (im2col and packing in one pass, in cache): no patch matrix is stored; backward rebuilds the blocks from X.
  /// relu = true applies the ReLU that follows every convolution of an encoder to each block of Y right after
  /// its product, while the block is in cache (then backward_through_relu is the matching backward). The bias is
  /// written block by block too, so Y is written once instead of three passes (bias, product, ReLU).
  ///
  /// `columns` (optional): the samples are X's columns columns[0], columns[1], …, read in place (the learner's
  /// critic encodes the images of the transition slots without copying them out of the batch).
  void forward(const ConstRef<S>& X, ConvWorkspace<S>& ws, bool relu = false, std::span<const int> columns = {}) const {
    const Index n = columns.empty() ? X.cols() : static_cast<Index>(columns.size()),
                positions = output_.height * output_.width, oc = output_.channels;
    if (X.rows() != input_.size()) require_shape(X, input_.size(), X.cols(), "Conv2d input");
    ws.sample_columns.assign(columns.begin(), columns.end());
    for (const int c : columns)
      if (c < 0 || c >= X.cols())
        throw Error(cosil::detail::concat("Conv2d input column = ", c, ": must be in [0, ", X.cols(), ")"));
    reserve_cols(ws.output, output_.size(), n);
    ws.columns = n;
    ws.input = X.data();
    ws.input_stride = X.outerStride();
    ws.relu = relu;
    ws.channel_tile = implicit_convolutions() ? channel_tile_ : 0;
    S* Y = ws.output.data();  // (oc × n·positions), column-major
    permute_weight(ws);
    const int parts = work_parts(ws, n);
    auto part = [&](int p) {
      auto& w = ws.parts[static_cast<std::size_t>(p)];
      const Index s0 = split_begin(n, parts, p), s1 = split_begin(n, parts, p + 1);
      if (ws.channel_tile > 0) {
        forward_implicit(ws, s0 * positions, s1 * positions, Y, relu);
        return;
      }
      for (Index c0 = s0 * positions; c0 < s1 * positions; c0 += block_columns) {
        const Index cols = std::min(block_columns, s1 * positions - c0);
        Eigen::Map<Matrix<S>> y(Y + c0 * oc, oc, cols);
        y.colwise() = bias_.value.col(0);
        pack_patches(ws, c0, cols, w.panels);
        ws.packed_weight.multiply_packed(S(1), w.panels.data(), cols, y.data(), oc);
        if (relu) y = y.cwiseMax(S(0));
      }
    };
    if (ws.channel_tile == 0) ws.packed_weight.pack_for_packed_rhs(ws.weight, false);
    thread_pool().run(parts, part);
  }

  /// Whether the products can run on the implicit-GEMM kernels (cosil/nn/conv_kernels.hpp) rather than on
  /// Eigen's kernel with packed patches: the forward and dW when out_channels is a whole number of packets, dX
  /// when the runs (kernel · in_channels) are too. They do while implicit_convolutions() is true (the default).
  bool implicit_products() const { return channel_tile_ > 0; }
  bool implicit_input_gradient() const { return input_gradient_fits_; }
  /// The kernel set the implicit products run on (simd::selected_isa, or the portable one).
  simd::Isa kernel_isa() const { return isa_; }

  auto output(ConvWorkspace<S>& ws) const { return ws.output.leftCols(ws.columns); }

  /// dOut: (output.size() × N), contiguous. Accumulates dW, db (the patches rebuilt from the forward's input);
  /// writes dX when given (col2im of Wᵀ·dY, block by block). For a forward without the fused ReLU.
  void backward(ConvWorkspace<S>& ws, const ConstRef<S>& dOut, MutRef<S>* dX, bool parameter_gradients = true) {
    if (ws.relu) throw Error("Conv2d backward: the forward applied the ReLU; use backward_through_relu");
    require_shape(dOut, output_.size(), ws.columns, "Conv2d output gradient");
    if (dOut.outerStride() != dOut.rows()) throw Error("Conv2d backward: the output gradient must be contiguous");
    backward_blocks(ws, dOut.data(), nullptr, dX, parameter_gradients);
  }
  /// The backward of forward(X, ws, relu = true): dOut holds the gradient w.r.t. the ReLU's output; it is scratch,
  /// turned in place, block by block inside the threads, into the gradient w.r.t. the convolution's output
  /// (× [Y > 0]) where the backward uses it.
  void backward_through_relu(ConvWorkspace<S>& ws, MutRef<S> dOut, MutRef<S>* dX, bool parameter_gradients = true) {
    if (!ws.relu) throw Error("Conv2d backward_through_relu: the forward applied no ReLU; use backward");
    require_shape(dOut, output_.size(), ws.columns, "Conv2d output gradient");
    if (dOut.outerStride() != dOut.rows()) throw Error("Conv2d backward: the output gradient must be contiguous");
    backward_blocks(ws, dOut.data(), dOut.data(), dX, parameter_gradients);
  }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    f(join_name(prefix, "weight"), weight_);
    f(join_name(prefix, "bias"), bias_);
  }

 private:
  /// The backward's work, split over the threads by samples. dY: oc × n·positions, column-major. `masked`: null,
  /// or dY itself, whose blocks then get the ReLU's gradient (× [Y > 0]) in place before their first use. Each
  /// thread zeroes its own samples' dX just before their col2im (in cache).
  void backward_blocks(ConvWorkspace<S>& ws, const S* dY, S* masked, MutRef<S>* dX, bool parameter_gradients) {
    const Index n = ws.columns, positions = output_.height * output_.width, oc = output_.channels, ckk = weight_.value.cols();
    const int tile = ws.channel_tile;  // the forward's choice, so a forward and its backward always agree
    const bool dx_implicit = tile > 0 && input_gradient_fits_;
    if (dX != nullptr) {
      require_shape(*dX, input_.size(), n, "Conv2d input gradient");
      if (dx_implicit) ws.weight_t = ws.weight.transpose();  // W'ᵀ (ckk × oc), the forward's W'
      else ws.packed_weight.pack(ws.weight, true);  // W'ᵀ packed: the forward's permuted weight, unchanged since
    }
    const S* Y = ws.output.data();
    const bool mask = masked != nullptr;
    const auto apply_mask = [&](Index c0, Index cols) {
      S* d = masked + c0 * oc;
      const S* y = Y + c0 * oc;
      for (Index k = 0; k < cols * oc; ++k) d[k] = y[k] > S(0) ? d[k] : S(0);
    };
    const int parts = work_parts(ws, n);
    auto part = [&](int p) {
      auto& w = ws.parts[static_cast<std::size_t>(p)];
      const Index s0 = split_begin(n, parts, p), s1 = split_begin(n, parts, p + 1);
      if (parameter_gradients) {
        w.dweight.setZero(oc, ckk);
        w.dbias.setZero(oc, 1);
        // the implicit kernel's blocks hold ≈ 16 KB of dY, which every tile of patch rows reads again (in L1)
        const Index block = tile > 0 ? std::clamp<Index>(static_cast<Index>(16384 / sizeof(S)) / oc, 16, block_columns) : block_columns;
        for (Index c0 = s0 * positions; c0 < s1 * positions; c0 += block) {
          const Index cols = std::min(block, s1 * positions - c0);
          if (mask) apply_mask(c0, cols);
          const Eigen::Map<const Matrix<S>> dy(dY + c0 * oc, oc, cols);
          add_row_sums<S>(dy, w.dbias);
          if (tile > 0) {
            weight_gradient_implicit(ws, dY, c0, cols, w.dweight.data());
            continue;
          }
          // dW += dY_block · P_blockᵀ: the block's dY is the packed left operand, Pᵀ (cols × ckk) the right one
          w.lhs.pack_for_packed_rhs(dy, false);
          pack_patches_transposed(ws, c0, cols, w.panels);
          w.lhs.multiply_packed(S(1), w.panels.data(), ckk, w.dweight.data(), oc);
        }
      }
      if (dX != nullptr) {
        for (Index s = s0; s < s1; ++s) {  // col2im per sample, run by run: the transpose of the packing
          S* dx = dX->data() + s * dX->outerStride();
          std::fill(dx, dx + input_.size(), S(0));
          if (dx_implicit) {
            if (mask && !parameter_gradients) apply_mask(s * positions, positions);
            input_gradient_implicit(ws, dY + s * positions * oc, dx);
            continue;
          }
          for (Index q0 = 0; q0 < positions; q0 += block_columns) {
            const Index cols = std::min(block_columns, positions - q0);
            if (mask && !parameter_gradients) apply_mask(s * positions + q0, cols);
            reserve_cols(w.dpatches, ckk, cols);
            const Eigen::Map<const Matrix<S>> dy(dY + (s * positions + q0) * oc, oc, cols);
            ws.packed_weight.multiply(S(1), dy, S(0), w.dpatches.leftCols(cols));
            const S* dp = w.dpatches.data();
            for (Index j = 0; j < cols; ++j) {
              S* run = dx + run_start_[static_cast<std::size_t>(q0 + j)];
              for (Index i = 0; i < kernel_; ++i, run += row_stride_, dp += run_length_)
                for (Index r = 0; r < run_length_; ++r) run[r] += dp[r];
            }
          }
        }
      }
    };
    thread_pool().run(parts, part);
    if (parameter_gradients)  // the parts' sums in a fixed order (the same result for the same thread count),
      for (int p = 0; p < parts; ++p) {  // each column back in PyTorch's order
        const auto& part_grad = ws.parts[static_cast<std::size_t>(p)];
        for (Index q = 0; q < ckk; ++q) weight_.grad.col(order_[static_cast<std::size_t>(q)]) += part_grad.dweight.col(q);
        bias_.grad += part_grad.dbias;
      }
  }
  /// Calls f(K{}, std::integral_constant<int, OCP>{}) with the layer's kernel set K and its channel tile OCP.
  template <class F>
  void with_channel_tile(const ConvWorkspace<S>& ws, F&& f) const {
    conv_kernels::with_kernels(isa_, [&]<class K>(K k) {
      if constexpr (K::template supports_scalar<S>) {
        if (ws.channel_tile == 4) f(k, std::integral_constant<int, 4>{});
        else if (ws.channel_tile == 2) f(k, std::integral_constant<int, 2>{});
        else f(k, std::integral_constant<int, 1>{});
      }
    });
  }
  /// Y's columns [c0, c1) by the implicit forward kernel of the layer's kernel set and channel tile.
  void forward_implicit(const ConvWorkspace<S>& ws, Index c0, Index c1, S* Y, bool relu) const {
    with_channel_tile(ws, [&]<class K, int OCP>(K, std::integral_constant<int, OCP>) { forward_implicit<K, OCP>(ws, c0, c1, Y, relu); });
  }
  template <class K, int OCP>
  void forward_implicit(const ConvWorkspace<S>& ws, Index c0, Index c1, S* Y, bool relu) const {
    using Shape = typename K::template ShapeFor<S>;
    constexpr int np = Shape::forward_columns(OCP);
    const Index oc = output_.channels, tile = OCP * Shape::vector_size;
    COSIL_COUNT_MADDS(oc, c1 - c0, weight_.value.cols());
    const S* x[np];
    S* y[np];
    for (Index c = c0; c < c1; c += np) {
      const int valid = static_cast<int>(std::min<Index>(np, c1 - c));
      for (int j = 0; j < np; ++j) x[j] = patch(ws, c + std::min(j, valid - 1));  // a short tile repeats its last
      for (Index o = 0; o < oc; o += tile) {
        for (int j = 0; j < np; ++j) y[j] = Y + (c + std::min(j, valid - 1)) * oc + o;
        K::template forward_tile<S, OCP, np>(ws.weight.data() + o, bias_.value.data() + o, oc, kernel_, run_length_,
                                             row_stride_, x, valid, y, relu);
      }
    }
  }
  /// dW' (oc × ckk, column-major) += dY_block·P_blockᵀ for the block's columns [c0, c0 + cols) (≤ block_columns).
  void weight_gradient_implicit(const ConvWorkspace<S>& ws, const S* dY, Index c0, Index cols, S* dw) const {
    with_channel_tile(ws, [&]<class K, int OCP>(K, std::integral_constant<int, OCP>) {
      weight_gradient_implicit<K, OCP>(ws, dY, c0, cols, dw);
    });
  }
  template <class K, int OCP>
  void weight_gradient_implicit(const ConvWorkspace<S>& ws, const S* dY, Index c0, Index cols, S* dw) const {
    using Shape = typename K::template ShapeFor<S>;
    constexpr int nq = Shape::gradient_rows(OCP);
    const Index oc = output_.channels, L = run_length_, tile = OCP * Shape::vector_size;
    COSIL_COUNT_MADDS(oc, cols, weight_.value.cols());
    const S* x[block_columns];
    for (Index j = 0; j < cols; ++j) x[j] = patch(ws, c0 + j);
    const S* dy = dY + c0 * oc;
    for (Index o = 0; o < oc; o += tile)
      for (Index i = 0; i < kernel_; ++i)
        for (Index r = 0; r < L;) {  // tiles of nq consecutive rows of run i, then single rows to its end
          S* dwq = dw + (i * L + r) * oc + o;
          if (r + nq <= L) {
            K::template weight_gradient_tile<S, OCP, nq>(dy + o, oc, x, i * row_stride_ + r, cols, dwq);
            r += nq;
          } else {
            K::template weight_gradient_tile<S, OCP, 1>(dy + o, oc, x, i * row_stride_ + r, cols, dwq);
            r += 1;
          }
        }
  }
  /// One sample's input gradient dx (zeroed) += col2im(W'ᵀ·dY) by the implicit kernel; dy: its oc × positions.
  void input_gradient_implicit(const ConvWorkspace<S>& ws, const S* dy, S* dx) const {
    conv_kernels::with_kernels(isa_, [&]<class K>(K) {
      if constexpr (K::template supports_scalar<S>) input_gradient_implicit<K>(ws, dy, dx);
    });
  }
  template <class K>
  void input_gradient_implicit(const ConvWorkspace<S>& ws, const S* dy, S* dx) const {
    using Shape = typename K::template ShapeFor<S>;
    constexpr int np = Shape::input_gradient_columns, vs = Shape::vector_size;
    const Index oc = output_.channels, ckk = weight_.value.cols(), L = run_length_,
                positions = output_.height * output_.width;
    COSIL_COUNT_MADDS(ckk, positions, oc);
    const S* d[np];
    S* x[np];
    Index start[np];
    for (Index c = 0; c < positions; c += np) {
      const int valid = static_cast<int>(std::min<Index>(np, positions - c));
      for (int j = 0; j < np; ++j) {
        const Index cj = c + std::min(j, valid - 1);
        d[j] = dy + cj * oc;
        start[j] = run_start_[static_cast<std::size_t>(cj)];
      }
      for (Index i = 0; i < kernel_; ++i)
        for (Index r = 0; r < L;) {  // chunks of 4 (where there are 32 registers), 2 or 1 vectors of run i
          for (int j = 0; j < np; ++j) x[j] = dx + start[j] + i * row_stride_ + r;
          const S* wt = ws.weight_t.data() + i * L + r;
          const Index left = (L - r) / vs;
          if constexpr (Shape::max_tile >= 4) {
            if (left >= 4) {
              K::template input_gradient_tile<S, 4, np>(wt, ckk, oc, d, valid, x);
              r += 4 * vs;
              continue;
            }
          }
          if (left >= 2) {
            K::template input_gradient_tile<S, 2, np>(wt, ckk, oc, d, valid, x);
            r += 2 * vs;
          } else {
            K::template input_gradient_tile<S, 1, np>(wt, ckk, oc, d, valid, x);
            r += vs;
          }
        }
    }
  }
  /// The number of threads sharing the samples (each takes a contiguous range), and their workspaces.
  int work_parts(ConvWorkspace<S>& ws, Index n) const {
    const double madds = static_cast<double>(n) * output_.size() * weight_.value.cols();
    const int parts = madds < parallel_gemm_min_madds ? 1 : static_cast<int>(std::min<Index>(available_threads(), n));
    if (ws.parts.size() < static_cast<std::size_t>(parts)) ws.parts.resize(static_cast<std::size_t>(parts));
    return std::max(parts, 1);
  }
  void permute_weight(ConvWorkspace<S>& ws) const {
    ws.weight.resize(weight_.value.rows(), weight_.value.cols());
    for (Index q = 0; q < weight_.value.cols(); ++q) ws.weight.col(q) = weight_.value.col(order_[static_cast<std::size_t>(q)]);
  }
  /// Output column c's patch: `kernel` runs of run_length_ values, from this pointer on, row_stride_ apart.
  const S* patch(const ConvWorkspace<S>& ws, Index c) const {
    const Index positions = output_.height * output_.width, s = c / positions;
    const Index column = ws.sample_columns.empty() ? s : ws.sample_columns[static_cast<std::size_t>(s)];
    return ws.input + column * ws.input_stride + run_start_[static_cast<std::size_t>(c - s * positions)];
  }
  /// The patches of output columns [c0, c0 + cols) (column = sample·positions + position), C·k·k × cols, in the
  /// kernel's packed format (rhs_panel_width's layout, written directly, run by run).
  void pack_patches(const ConvWorkspace<S>& ws, Index c0, Index cols, std::vector<S, Eigen::aligned_allocator<S>>& out) const {
    const Index ckk = weight_.value.cols(), L = run_length_;
    constexpr Index nr = rhs_panel_width<S>;
    static_assert(nr == 4, "the packed layout written here is Eigen 3.4's for nr = 4 (see rhs_panel_width)");
    if (out.size() < static_cast<std::size_t>(ckk * block_columns)) out.resize(static_cast<std::size_t>(ckk * block_columns));
    S* o = out.data();
    const Index full = cols / nr * nr;
    for (Index j = 0; j < full; j += nr) {
      const S* x0 = patch(ws, c0 + j);
      const S* x1 = patch(ws, c0 + j + 1);
      const S* x2 = patch(ws, c0 + j + 2);
      const S* x3 = patch(ws, c0 + j + 3);
      for (Index i = 0; i < kernel_; ++i, x0 += row_stride_, x1 += row_stride_, x2 += row_stride_, x3 += row_stride_)
        for (Index r = 0; r < L; ++r, o += nr) {
          o[0] = x0[r];
          o[1] = x1[r];
          o[2] = x2[r];
          o[3] = x3[r];
        }
    }
    for (Index j = full; j < cols; ++j) {
      const S* x = patch(ws, c0 + j);
      for (Index i = 0; i < kernel_; ++i, x += row_stride_, o += L) std::copy(x, x + L, o);
    }
  }
  /// Their transpose, cols × C·k·k, packed (the right operand of dW = dY·Pᵀ): panels of 4 patch rows, each
  /// holding, column after column, that column's 4 values (4 consecutive input values when the panel lies in one
  /// run, as it always does for Block-Picking's runs of 24, 128 and 192).
  void pack_patches_transposed(const ConvWorkspace<S>& ws, Index c0, Index cols, std::vector<S, Eigen::aligned_allocator<S>>& out) const {
    const Index ckk = weight_.value.cols(), L = run_length_;
    constexpr Index nr = rhs_panel_width<S>;
    static_assert(nr == 4, "the packed layout written here is Eigen 3.4's for nr = 4 (see rhs_panel_width)");
    if (out.size() < static_cast<std::size_t>(ckk * block_columns)) out.resize(static_cast<std::size_t>(ckk * block_columns));
    const S* x[block_columns];
    for (Index j = 0; j < cols; ++j) x[j] = patch(ws, c0 + j);
    const auto at = [&](Index j, Index q) { return x[j][(q / L) * row_stride_ + q % L]; };
    const Index full = ckk / nr * nr;
    // Column groups of 16: the group's patches (16 × ckk values, ≤ 37 KB for Block-Picking) stay in L1 while all
    // the panels are written, each panel receiving 16 consecutive 4-value entries (one pass over the patches
    // instead of one per panel).
    constexpr Index group = 16;
    for (Index j0 = 0; j0 < cols; j0 += group) {
      const Index j1 = std::min(cols, j0 + group);
      for (Index q = 0; q < full; q += nr) {
        S* o = out.data() + q * cols + j0 * nr;
        if (q % L + nr <= L) {  // the panel's 4 rows are consecutive values of one run
          const Index offset = (q / L) * row_stride_ + q % L;
          for (Index j = j0; j < j1; ++j, o += nr) std::copy(x[j] + offset, x[j] + offset + nr, o);
        } else {
          for (Index j = j0; j < j1; ++j, o += nr)
            for (Index c = 0; c < nr; ++c) o[c] = at(j, q + c);
        }
      }
    }
    S* o = out.data() + full * cols;
    for (Index q = full; q < ckk; ++q)
      for (Index j = 0; j < cols; ++j) *o++ = at(j, q);
  }

  ImageShape input_, output_;
  Index kernel_ = 1, stride_ = 1;
  Parameter<S> weight_, bias_;
  std::vector<int> order_;      // internal patch row → PyTorch weight column
  std::vector<int> run_start_;  // per output position: the input offset of its patch's first run
  Index run_length_ = 0, row_stride_ = 0;
  simd::Isa isa_ = simd::Isa::portable;  // the implicit kernels' instruction set
  int channel_tile_ = 0;  // vectors of output channels per implicit-kernel tile; 0: the packed path
  bool input_gradient_fits_ = false;  // dX can run on the implicit kernel (the runs are whole packets)
};

template <class S>
struct PoolWorkspace {
  Matrix<S> output;
  Eigen::Matrix<Index, Eigen::Dynamic, Eigen::Dynamic> argmax;  // input row of each output's maximum
  Index columns = 0;
};

/// Max pooling over k × k windows with stride k (PyTorch's MaxPool2d(k): floor mode, no padding). Ties go
/// to the first maximum in row-major window order, as in PyTorch.
template <class S>
class MaxPool2d {
 public:
  MaxPool2d() = default;
  MaxPool2d(ImageShape input, Index kernel) : input_(input), kernel_(kernel) {
    require(kernel >= 1 && kernel <= std::min(input.height, input.width), "MaxPool2d kernel", kernel,
            "must be in [1, min(height, width)]");
    output_ = {input.height / kernel, input.width / kernel, input.channels};
    // the input rows of each output's window, in PyTorch's scan order (row-major in the window)
    window_.resize(static_cast<std::size_t>(output_.size() * kernel * kernel));
    for (Index oh = 0; oh < output_.height; ++oh)
      for (Index ow = 0; ow < output_.width; ++ow)
        for (Index c = 0; c < input.channels; ++c)
          for (Index i = 0; i < kernel; ++i)
            for (Index j = 0; j < kernel; ++j)
              window_[static_cast<std::size_t>((((oh * output_.width + ow) * input.channels + c) * kernel + i) * kernel + j)] =
                  static_cast<int>(((oh * kernel + i) * input.width + (ow * kernel + j)) * input.channels + c);
  }
  ImageShape input_shape() const { return input_; }
  ImageShape output_shape() const { return output_; }

  void forward(const ConstRef<S>& X, PoolWorkspace<S>& ws) const {
    const Index n = X.cols();
    require_shape(X, input_.size(), n, "MaxPool2d input");
    reserve_cols(ws.output, output_.size(), n);
    if (ws.argmax.rows() != output_.size() || ws.argmax.cols() < n) ws.argmax.resize(output_.size(), n);
    ws.columns = n;
    const Index window = kernel_ * kernel_, outputs = output_.size();
    for (Index s = 0; s < n; ++s) {
      const S* x = X.data() + s * X.outerStride();
      for (Index r = 0; r < outputs; ++r) {
        const int* rows = window_.data() + r * window;
        Index where = rows[0];
        S best = x[where];
        for (Index w = 1; w < window; ++w)
          if (x[rows[w]] > best) {  // strictly greater: ties keep the first maximum
            best = x[rows[w]];
            where = rows[w];
          }
        ws.output(r, s) = best;
        ws.argmax(r, s) = where;
      }
    }
  }
  auto output(PoolWorkspace<S>& ws) const { return ws.output.leftCols(ws.columns); }

  void backward(const PoolWorkspace<S>& ws, const ConstRef<S>& dOut, MutRef<S> dX) const {
    require_shape(dOut, output_.size(), ws.columns, "MaxPool2d output gradient");
    dX.setZero();
    for (Index s = 0; s < ws.columns; ++s)
      for (Index r = 0; r < output_.size(); ++r) dX(ws.argmax(r, s), s) += dOut(r, s);
  }

 private:
  ImageShape input_, output_;
  Index kernel_ = 2;
  std::vector<int> window_;
};

/// HWC → CHW (PyTorch's flatten order of an NCHW tensor), and back for the gradient; the samples split over the
/// engine's threads.
struct Flatten {
  template <class S>
  static void forward(ImageShape shape, const ConstRef<S>& X, MutRef<S> Y) {
    const Index hw = shape.height * shape.width, C = shape.channels;
    parallel_ranges(X.cols(), static_cast<double>(X.size()), [&](Index s0, Index s1) {
      for (Index s = s0; s < s1; ++s)  // per sample: Y (hw × C) = X (C × hw)ᵀ
        Eigen::Map<Matrix<S>>(Y.data() + s * Y.outerStride(), hw, C) =
            Eigen::Map<const Matrix<S>>(X.data() + s * X.outerStride(), C, hw).transpose();
    });
  }
  template <class S>
  static void backward(ImageShape shape, const ConstRef<S>& dY, MutRef<S> dX) {
    const Index hw = shape.height * shape.width, C = shape.channels;
    parallel_ranges(dY.cols(), static_cast<double>(dY.size()), [&](Index s0, Index s1) {
      for (Index s = s0; s < s1; ++s)
        Eigen::Map<Matrix<S>>(dX.data() + s * dX.outerStride(), C, hw) =
            Eigen::Map<const Matrix<S>>(dY.data() + s * dY.outerStride(), hw, C).transpose();
    });
  }
};

}  // namespace cosil::nn
