// cosil/memory/memory.hpp — the Memory policies of Learner<Divergence, ActionSpace, Memory> (docs/algorithms.md
// §3.1, [D9]): which recurrent layer summarises the history, and how wide it is — or, with `None`, that there
// is no history at all (the Markovian methods of §2.12: actor and critics see the current observation only,
// and replay draws single transitions).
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
  static constexpr bool markovian = false;
  template <class S>
  using Layer = nn::Lstm<S>;
};

/// One-layer GRU with H hidden units (the paper's table), one template argument away [D9].
template <int H = 128>
struct Gru {
  static_assert(H >= 1);
  static constexpr int hidden = H;
  static constexpr const char* name = "gru";
  static constexpr bool markovian = false;
  template <class S>
  using Layer = nn::Gru<S>;
};

/// The layer type of `None`: no parameters, no state. The networks test for it and skip the history branch.
template <class S>
struct NoLayer {};

/// No memory: the Markovian methods (§2.12). The networks keep only the observation shortcut, so the actor is
/// an MLP on encoder(o_t) and each critic head an MLP on its shortcut of (o_t, a); the replay samples
/// transitions.
struct None {
  static constexpr int hidden = 0;
  static constexpr const char* name = "none";
  static constexpr bool markovian = true;
  template <class S>
  using Layer = NoLayer<S>;
};

template <class M>
concept Memory = requires {
  M::hidden;
  M::name;
  M::markovian;
  typename M::template Layer<float>;
};

}  // namespace cosil::memory
