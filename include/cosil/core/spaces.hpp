// cosil/core/spaces.hpp — action and observation spaces.
//
// Discrete actions are numbers 0 … N-1 (one-hot vectors inside the networks, docs/algorithms.md §1.1);
// continuous actions live in [-1, 1]^D and are clipped by the environment (docs/domains.md §0.1).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <concepts>
#include <type_traits>

#include "cosil/core/rng.hpp"

namespace cosil {

/// N discrete actions, numbered 0 … N-1.
template <int N>
struct Discrete {
  static_assert(N >= 2, "a discrete action space needs at least two actions");
  using Action = int;
  static constexpr bool is_discrete = true;
  static constexpr int size = N;  ///< |A|: the number of actions (the width of a one-hot action)

  static constexpr bool contains(Action a) { return a >= 0 && a < N; }
  static Action sample(Rng& rng) { return static_cast<Action>(rng.below(N)); }
};

/// A D-dimensional continuous action in [-1, 1]^D.
template <int D>
struct Box {
  static_assert(D >= 1, "a continuous action space needs at least one dimension");
  using Action = std::array<float, D>;
  static constexpr bool is_discrete = false;
  static constexpr int size = D;  ///< |A|: the action dimension
  static constexpr float low = -1.0f;
  static constexpr float high = 1.0f;

  static bool contains(const Action& a) {
    return std::all_of(a.begin(), a.end(), [](float x) { return x >= low && x <= high; });
  }
  static Action clip(Action a) {
    for (auto& x : a) x = std::clamp(x, low, high);
    return a;
  }
  static Action sample(Rng& rng) {
    Action a{};
    for (auto& x : a) x = static_cast<float>(rng.uniform(low, high));
    return a;
  }
};

/// An observation of `Size` values of type `Scalar`, flattened in the layout `Shape...` (row-major,
/// e.g. ObservationSpace<std::uint8_t, 7, 7, 3> for a 7×7×3 Minigrid view). Compact scalars (uint8) are
/// stored as they are in the replay buffer and converted to float only inside the networks.
template <class ScalarT, int... Shape>
struct ObservationSpace {
  static_assert(sizeof...(Shape) >= 1, "an observation space needs a shape");
  static_assert(((Shape > 0) && ...), "every observation dimension must be positive");
  static_assert(std::is_arithmetic_v<ScalarT>, "observations are arrays of numbers");
  using Scalar = ScalarT;
  static constexpr int size = (Shape * ...);
  static constexpr std::array<int, sizeof...(Shape)> shape{Shape...};
  using Observation = std::array<Scalar, size>;
};

/// An observation space whose observations the replay buffer stores in a packed form of `packed_size` values
/// (`packed_scalar`): pack(o, out) writes them, unpack(in, column) writes the observation's `size` values back into
/// any indexable column. Packing must be exact (unpack(pack(o)) == o): an observation it cannot hold exactly is
/// refused by pack. Block-Picking's images keep their depth channel and one value of each broadcast channel.
template <class Space>
concept PackedObservationSpace = requires(const typename Space::Observation& o, typename Space::packed_scalar* out,
                                          const typename Space::packed_scalar* in, std::array<float, Space::size>& column) {
  { Space::packed_size } -> std::convertible_to<int>;
  Space::pack(o, out);
  Space::unpack(in, column);
};

namespace detail {
template <class T>
struct is_discrete_space : std::false_type {};
template <int N>
struct is_discrete_space<Discrete<N>> : std::true_type {};
template <class T>
struct is_box_space : std::false_type {};
template <int D>
struct is_box_space<Box<D>> : std::true_type {};
}  // namespace detail

/// The action spaces the learners support.
template <class S>
concept ActionSpace = detail::is_discrete_space<S>::value || detail::is_box_space<S>::value;

}  // namespace cosil
