// cosil/nn/conv.hpp — Conv2d, MaxPool2d and Flatten for the image and grid encoders (docs/algorithms.md §3.3).
//
// Layout inside a convolution stack: one column per sample, each image stored height × width × channels
// with the channel fastest ("HWC", the layout in which Minigrid's 7×7×3 views arrive). With that layout a
// convolution of the whole batch is ONE product Y = W·P + b, where P holds the patches of every output
// position of every sample (im2col) and Y (out_channels × N·positions) is, in memory, exactly the HWC
// output of every sample one after the other — no transposition. Weights keep PyTorch's layout
// (out_channels × in_channels·kh·kw, flattened as (c, i, j)), and `Flatten` permutes HWC into PyTorch's CHW
// order, so a following Linear layer has PyTorch's weights too.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "cosil/nn/activation.hpp"
#include "cosil/nn/gemm.hpp"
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
  Matrix<S> patches;   // (C·k·k × N·positions)
  Matrix<S> output;    // (positions·OC × N): HWC images, one per column
  Matrix<S> dpatches;  // gradient w.r.t. the patches
  Index columns = 0;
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
    // im2col as a gather table: patch entry (q, position) of a sample reads input row gather_[position·CKK + q],
    // so the patches of one sample are one tight loop over a contiguous block of P (col-major, CKK rows).
    const Index ckk = input.channels * kernel * kernel;
    gather_.resize(static_cast<std::size_t>(output_.height * output_.width * ckk));
    for (Index oh = 0; oh < output_.height; ++oh)
      for (Index ow = 0; ow < output_.width; ++ow)
        for (Index c = 0; c < input.channels; ++c)
          for (Index i = 0; i < kernel; ++i)
            for (Index j = 0; j < kernel; ++j)
              gather_[static_cast<std::size_t>((oh * output_.width + ow) * ckk + (c * kernel + i) * kernel + j)] =
                  static_cast<int>(((oh * stride + i) * input.width + (ow * stride + j)) * input.channels + c);
  }

  ImageShape input_shape() const { return input_; }
  ImageShape output_shape() const { return output_; }
  Index kernel() const { return kernel_; }
  Index stride() const { return stride_; }
  Parameter<S>& weight() { return weight_; }
  Parameter<S>& bias() { return bias_; }

  void reserve(ConvWorkspace<S>& ws, Index n) const {
    const Index positions = output_.height * output_.width;
    reserve_cols(ws.patches, weight_.value.cols(), n * positions);
    reserve_cols(ws.dpatches, weight_.value.cols(), n * positions);
    reserve_cols(ws.output, output_.size(), n);
  }

  /// X: (input.size() × N) HWC images. Output: ws.output.leftCols(N), (output.size() × N) HWC images.
  void forward(const ConstRef<S>& X, ConvWorkspace<S>& ws) const {
    const Index n = X.cols(), positions = output_.height * output_.width;
    require_shape(X, input_.size(), n, "Conv2d input");
    reserve(ws, n);
    ws.columns = n;
    auto P = ws.patches.leftCols(n * positions);
    const Index block = positions * weight_.value.cols();
    const int* table = gather_.data();
    for (Index s = 0; s < n; ++s) {
      const S* x = X.data() + s * X.outerStride();
      S* p = P.data() + s * block;  // P is contiguous: its leftCols of a CKK-row matrix
      for (Index e = 0; e < block; ++e) p[e] = x[table[e]];
    }
    Eigen::Map<Matrix<S>> Y(ws.output.data(), output_.channels, n * positions);
    gemm<S>(S(1), weight_.value, false, P, false, S(0), Y);
    Y.colwise() += bias_.value.col(0);
  }

  auto output(ConvWorkspace<S>& ws) const { return ws.output.leftCols(ws.columns); }

  /// dOut: (output.size() × N), contiguous. Accumulates dW, db; writes dX when given.
  void backward(ConvWorkspace<S>& ws, const ConstRef<S>& dOut, MutRef<S>* dX, bool parameter_gradients = true) {
    const Index n = ws.columns, positions = output_.height * output_.width;
    require_shape(dOut, output_.size(), n, "Conv2d output gradient");
    if (dOut.outerStride() != dOut.rows()) throw Error("Conv2d backward: the output gradient must be contiguous");
    Eigen::Map<const Matrix<S>> dY(dOut.data(), output_.channels, n * positions);
    if (parameter_gradients) {
      gemm<S>(S(1), dY, false, ws.patches.leftCols(n * positions), true, S(1), weight_.grad);
      bias_.grad.col(0) += dY.rowwise().sum();
    }
    if (dX == nullptr) return;
    auto dP = ws.dpatches.leftCols(n * positions);
    gemm<S>(S(1), weight_.value, true, dY, false, S(0), dP);
    dX->setZero();
    const Index block = positions * weight_.value.cols();
    const int* table = gather_.data();
    for (Index s = 0; s < n; ++s) {  // col2im: the transpose of the gather
      S* dx = dX->data() + s * dX->outerStride();
      const S* dp = dP.data() + s * block;
      for (Index e = 0; e < block; ++e) dx[table[e]] += dp[e];
    }
  }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    f(join_name(prefix, "weight"), weight_);
    f(join_name(prefix, "bias"), bias_);
  }

 private:
  ImageShape input_, output_;
  Index kernel_ = 1, stride_ = 1;
  Parameter<S> weight_, bias_;
  std::vector<int> gather_;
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

/// HWC → CHW (PyTorch's flatten order of an NCHW tensor), and back for the gradient.
struct Flatten {
  template <class S>
  static void forward(ImageShape shape, const ConstRef<S>& X, MutRef<S> Y) {
    const Index hw = shape.height * shape.width, C = shape.channels;
    for (Index s = 0; s < X.cols(); ++s)
      for (Index p = 0; p < hw; ++p)
        for (Index c = 0; c < C; ++c) Y(c * hw + p, s) = X(p * C + c, s);
  }
  template <class S>
  static void backward(ImageShape shape, const ConstRef<S>& dY, MutRef<S> dX) {
    const Index hw = shape.height * shape.width, C = shape.channels;
    for (Index s = 0; s < dY.cols(); ++s)
      for (Index p = 0; p < hw; ++p)
        for (Index c = 0; c < C; ++c) dX(p * C + c, s) = dY(c * hw + p, s);
  }
};

}  // namespace cosil::nn
