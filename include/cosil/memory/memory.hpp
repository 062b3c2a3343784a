// cosil/memory/memory.hpp — the Memory policies of Learner<Divergence, ActionSpace, Memory> (algorithms.md
// §3.1, [D9]): which recurrent layer summarises the history, and how wide it is.
#pragma once

#include "cosil/nn/gru.hpp"
#include "cosil/nn/lstm.hpp"

namespace cosil::memory {

/// One-layer LSTM with H hidden units (the default, LSTM(128), as the released configs).
template <int H = 128>
struct Lstm {
  static_assert(H >= 1);
  static constexpr int hidden = H;
  static constexpr const char* name = "lstm";
  template <class S>
  using Layer = nn::Lstm<S>;
};

/// One-layer GRU with H hidden units (the paper's table), one template argument away [D9].
template <int H = 128>
struct Gru {
  static_assert(H >= 1);
  static constexpr int hidden = H;
  static constexpr const char* name = "gru";
  template <class S>
  using Layer = nn::Gru<S>;
};

template <class M>
concept Memory = requires {
  M::hidden;
  M::name;
  typename M::template Layer<float>;
};

}  // namespace cosil::memory
