// cosil/nn/encoder.hpp — observation encoders (docs/algorithms.md §3.3): a convolution stack with ReLUs, optional
// max-pooling, PyTorch-order flatten and an optional Linear + ReLU, for the Minigrid grid and the
// Block-Picking depth image. Vector observations use Mlp with a ReLU output (cosil/nn/mlp.hpp).
#pragma once

#include <span>
#include <string>
#include <vector>

#include "cosil/nn/conv.hpp"
#include "cosil/nn/linear.hpp"

namespace cosil::nn {

/// One stage of a convolution stack: Conv2d + ReLU, or MaxPool2d.
struct ConvStage {
  enum Kind { conv, pool } kind = conv;
  Index out_channels = 0, kernel = 1, stride = 1;
  static ConvStage convolution(Index out_channels, Index kernel, Index stride = 1) {
    return {conv, out_channels, kernel, stride};
  }
  static ConvStage max_pool(Index kernel) { return {pool, 0, kernel, kernel}; }
};

template <class S>
struct ConvEncoderWorkspace {
  std::vector<ConvWorkspace<S>> conv;
  std::vector<PoolWorkspace<S>> pool;
  std::vector<Matrix<S>> stage_grad;  // gradient w.r.t. each stage's output
  Matrix<S> flat, flat_grad, out, out_grad;
  Index columns = 0;
};

template <class S>
class ConvEncoder {
 public:
  ConvEncoder() = default;
  /// `linear_out` = 0: no Linear after the flatten (the output is the flattened features).
  ConvEncoder(ImageShape input, const std::vector<ConvStage>& stages, Index linear_out = 0) : input_(input) {
    ImageShape shape = input;
    for (const auto& st : stages) {
      if (st.kind == ConvStage::conv) {
        convs_.emplace_back(shape, st.out_channels, st.kernel, st.stride);
        order_.push_back({ConvStage::conv, convs_.size() - 1});
        shape = convs_.back().output_shape();
      } else {
        pools_.emplace_back(shape, st.kernel);
        order_.push_back({ConvStage::pool, pools_.size() - 1});
        shape = pools_.back().output_shape();
      }
    }
    flat_shape_ = shape;
    if (linear_out > 0) linear_ = Linear<S>(shape.size(), linear_out);
    has_linear_ = linear_out > 0;
  }

  /// Minigrid (7×7×3): Conv(3→16, 2) ReLU, MaxPool(2), Conv(16→32, 2) ReLU, Conv(32→64, 2) ReLU → 64.
  static ConvEncoder minigrid() {
    return ConvEncoder({7, 7, 3}, {ConvStage::convolution(16, 2), ConvStage::max_pool(2),
                                   ConvStage::convolution(32, 2), ConvStage::convolution(64, 2)});
  }
  /// Block-Picking (84×84×3): Conv(3→32, 8, 4), Conv(32→64, 4, 2), Conv(64→64, 3, 1), ReLUs, flatten 3136,
  /// Linear(3136 → 128) + ReLU.
  static ConvEncoder pixels(Index out = 128) {
    return ConvEncoder({84, 84, 3}, {ConvStage::convolution(32, 8, 4), ConvStage::convolution(64, 4, 2),
                                     ConvStage::convolution(64, 3, 1)}, out);
  }

  Index in() const { return input_.size(); }
  Index out() const { return has_linear_ ? linear_.out() : flat_shape_.size(); }
  std::vector<Conv2d<S>>& convolutions() { return convs_; }
  Linear<S>* linear() { return has_linear_ ? &linear_ : nullptr; }

  /// `columns` (optional): encode X's columns columns[0], columns[1], … (read in place by the first convolution).
  void forward(const ConstRef<S>& X, ConvEncoderWorkspace<S>& ws, std::span<const int> columns = {}) const {
    const Index n = columns.empty() ? X.cols() : static_cast<Index>(columns.size());
    if (!columns.empty() && order_.front().kind != ConvStage::conv)
      throw Error("ConvEncoder: selected input columns need a convolution as the first stage");
    ws.conv.resize(convs_.size());
    ws.pool.resize(pools_.size());
    ws.stage_grad.resize(order_.size());
    ws.columns = n;
    for (std::size_t s = 0; s < order_.size(); ++s) {
      const auto [kind, index] = order_[s];
      if (kind == ConvStage::conv) {
        const auto& layer = convs_[index];
        if (s == 0) layer.forward(X, ws.conv[index], /*relu=*/true, columns);
        else layer.forward(stage_output(ws, s - 1), ws.conv[index], /*relu=*/true);
      } else {
        const auto& layer = pools_[index];
        if (s == 0) layer.forward(X, ws.pool[index]);
        else layer.forward(stage_output(ws, s - 1), ws.pool[index]);
      }
    }
    reserve_cols(ws.flat, flat_shape_.size(), n);
    Flatten::forward<S>(flat_shape_, stage_output(ws, order_.size() - 1), ws.flat.leftCols(n));
    if (has_linear_) {
      reserve_cols(ws.out, linear_.out(), n);
      linear_.forward(ws.flat.leftCols(n), ws.out.leftCols(n));
      ReLU::forward<S>(ws.out.leftCols(n));
    }
  }

  auto output(ConvEncoderWorkspace<S>& ws) const {
    return has_linear_ ? ws.out.leftCols(ws.columns) : ws.flat.leftCols(ws.columns);
  }

  /// dOut: (out × N). Accumulates parameter gradients (the encoder's input is batch data: no dX; the first
  /// convolution reads the forward's input again, which must be unchanged).
  void backward(ConvEncoderWorkspace<S>& ws, const ConstRef<S>& dOut) {
    const Index n = ws.columns;
    reserve_cols(ws.flat_grad, flat_shape_.size(), n);
    if (has_linear_) {
      reserve_cols(ws.out_grad, linear_.out(), n);
      auto g = ws.out_grad.leftCols(n);
      g = dOut;
      ReLU::backward<S>(ws.out.leftCols(n), g);
      linear_.accumulate_gradients(ws.flat.leftCols(n), g);
      linear_.backward_input(g, ws.flat_grad.leftCols(n));
    } else {
      ws.flat_grad.leftCols(n) = dOut;
    }
    const std::size_t last = order_.size() - 1;
    for (std::size_t s = 0; s < order_.size(); ++s) reserve_cols(ws.stage_grad[s], stage_size(s), n);
    Flatten::backward<S>(flat_shape_, ws.flat_grad.leftCols(n), ws.stage_grad[last].leftCols(n));
    for (std::size_t s = order_.size(); s-- > 0;) {
      const auto [kind, index] = order_[s];
      auto g = ws.stage_grad[s].leftCols(n);
      if (kind == ConvStage::conv) {  // the ReLU's gradient is applied inside the convolution's blocks
        if (s > 0) {
          MutRef<S> dx = ws.stage_grad[s - 1].leftCols(n);
          convs_[index].backward_through_relu(ws.conv[index], g, &dx);
        } else {
          convs_[index].backward_through_relu(ws.conv[index], g, nullptr);
        }
      } else if (s > 0) {
        pools_[index].backward(ws.pool[index], g, ws.stage_grad[s - 1].leftCols(n));
      }
    }
  }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    for (std::size_t i = 0; i < convs_.size(); ++i) convs_[i].for_each_parameter(join_name(prefix, "conv" + std::to_string(i)), f);
    if (has_linear_) linear_.for_each_parameter(join_name(prefix, "linear"), f);
  }

 private:
  struct Ref_ {
    ConvStage::Kind kind;
    std::size_t index;
  };
  Index stage_size(std::size_t s) const {
    const auto [kind, index] = order_[s];
    return kind == ConvStage::conv ? convs_[index].output_shape().size() : pools_[index].output_shape().size();
  }
  auto stage_output(ConvEncoderWorkspace<S>& ws, std::size_t s) const {
    const auto [kind, index] = order_[s];
    return kind == ConvStage::conv ? ws.conv[index].output.leftCols(ws.columns) : ws.pool[index].output.leftCols(ws.columns);
  }

  ImageShape input_, flat_shape_;
  std::vector<Conv2d<S>> convs_;
  std::vector<MaxPool2d<S>> pools_;
  std::vector<Ref_> order_;
  Linear<S> linear_;
  bool has_linear_ = false;
};

}  // namespace cosil::nn
