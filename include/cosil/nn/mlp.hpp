// cosil/nn/mlp.hpp — a stack of Linear layers with ReLU between them (the spec's MLP heads [128, 128]).
//
// The activations of one pass live in an `MlpWorkspace` owned by the caller, so one network can be run on
// several batches in one update (the critic: prediction and actor-loss passes) without its passes
// overwriting each other. Workspaces are sized to a capacity in columns once and never reallocated.
#pragma once

#include <string>
#include <vector>

#include "cosil/nn/activation.hpp"
#include "cosil/nn/linear.hpp"

namespace cosil::nn {

template <class S>
struct MlpWorkspace {
  std::vector<Matrix<S>> activations;  // output of layer l (after its activation)
  std::vector<Matrix<S>> gradients;    // gradient w.r.t. the pre-activation of layer l
  Index columns = 0;                   // columns of the last forward pass
};

/// Linear(in → h1), ReLU, …, Linear(h_{k-1} → h_k), ReLU, Linear(h_k → out). With `relu_output` the last
/// layer is followed by a ReLU too (the embedders: ReLU(Linear(obs → 32))).
template <class S>
class Mlp {
 public:
  Mlp() = default;
  Mlp(Index in, const std::vector<Index>& hidden, Index out, bool relu_output = false)
      : relu_output_(relu_output) {
    Index width = in;
    for (Index h : hidden) {
      layers_.emplace_back(width, h);
      width = h;
    }
    layers_.emplace_back(width, out);
  }

  Index in() const { return layers_.front().in(); }
  Index out() const { return layers_.back().out(); }
  std::size_t depth() const { return layers_.size(); }
  Linear<S>& layer(std::size_t l) { return layers_[l]; }
  const Linear<S>& layer(std::size_t l) const { return layers_[l]; }

  void reserve(MlpWorkspace<S>& ws, Index columns) const {
    ws.activations.resize(layers_.size());
    ws.gradients.resize(layers_.size());
    for (std::size_t l = 0; l < layers_.size(); ++l) {
      reserve_cols(ws.activations[l], layers_[l].out(), columns);
      reserve_cols(ws.gradients[l], layers_[l].out(), columns);
    }
  }

  /// Runs the stack on X (in × N); the output is `output(ws)` (out × N).
  void forward(const ConstRef<S>& X, MlpWorkspace<S>& ws) const {
    const Index n = X.cols();
    reserve(ws, n);
    ws.columns = n;
    for (std::size_t l = 0; l < layers_.size(); ++l) {
      auto Y = ws.activations[l].leftCols(n);
      const bool relu = l + 1 < layers_.size() || relu_output_;
      if (l == 0) layers_[l].forward(X, Y, relu);
      else layers_[l].forward(ws.activations[l - 1].leftCols(n), Y, relu);
    }
  }

  auto output(MlpWorkspace<S>& ws) const { return ws.activations.back().leftCols(ws.columns); }

  /// Back-propagates dOut (out × N, the gradient w.r.t. the output of the last forward pass on `ws`).
  /// Accumulates the parameter gradients when `parameter_gradients`; writes (or, with accumulate_input,
  /// adds) dX when `dX` is given.
  void backward(const ConstRef<S>& X, MlpWorkspace<S>& ws, const ConstRef<S>& dOut, MutRef<S>* dX,
                bool parameter_gradients = true, bool accumulate_input = false) {
    const Index n = ws.columns;
    require_shape(dOut, out(), n, "Mlp output gradient");
    const std::size_t last = layers_.size() - 1;
    ws.gradients[last].leftCols(n) = dOut;
    for (std::size_t l = last + 1; l-- > 0;) {
      auto G = ws.gradients[l].leftCols(n);
      if (l < last || relu_output_) ReLU::backward<S>(ws.activations[l].leftCols(n), G);
      if (parameter_gradients) {
        if (l == 0) layers_[l].accumulate_gradients(X, G);
        else layers_[l].accumulate_gradients(ws.activations[l - 1].leftCols(n), G);
      }
      if (l > 0) layers_[l].backward_input(G, ws.gradients[l - 1].leftCols(n));
      else if (dX != nullptr) layers_[l].backward_input(G, *dX, accumulate_input);
    }
  }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    for (std::size_t l = 0; l < layers_.size(); ++l) layers_[l].for_each_parameter(join_name(prefix, std::to_string(l)), f);
  }

 private:
  std::vector<Linear<S>> layers_;
  bool relu_output_ = false;
};

}  // namespace cosil::nn
