// cosil/core/state_features.hpp — the true state as a vector of floats, for an asymmetric critic
// (docs/algorithms.md §3.2): during training the critic may read the state a PrivilegedEnv exposes, while the
// actor (and the deployed policy) sees only the history.
//
// A State gives its features by a member `std::array<float, N> features() const`; a std::array<float, N> state
// and an arithmetic state (an int cue, say) are their own features:
//
//   struct State {
//     double x = 0, v = 0;
//     int side = 1;
//     std::array<float, 3> features() const { return {float(x), float(v), float(side)}; }
//   };
#pragma once

#include <array>
#include <cstddef>
#include <type_traits>
#include <utility>

#include "cosil/core/concepts.hpp"

namespace cosil {

namespace detail {
template <class T>
struct is_float_array : std::false_type {};
template <std::size_t N>
struct is_float_array<std::array<float, N>> : std::true_type {};
}  // namespace detail

/// A state type with features: its own features() member, a std::array<float, N>, or an arithmetic value.
template <class State>
concept StateWithFeatures = std::is_arithmetic_v<State> || detail::is_float_array<State>::value ||
                            requires(const State& s) {
                              { s.features() };
                              requires detail::is_float_array<std::remove_cvref_t<decltype(s.features())>>::value;
                            };

template <StateWithFeatures State>
auto state_features(const State& s) {
  if constexpr (std::is_arithmetic_v<State>) return std::array<float, 1>{static_cast<float>(s)};
  else if constexpr (detail::is_float_array<State>::value) return s;
  else return s.features();
}

/// A PrivilegedEnv whose state has features: what `critic_input = history+state` trains on.
template <class E>
concept FeaturedEnv = PrivilegedEnv<E> && StateWithFeatures<state_t<E>>;

/// The number of features of E's state.
template <FeaturedEnv E>
inline constexpr int state_feature_size_v =
    static_cast<int>(std::tuple_size_v<decltype(state_features(std::declval<const state_t<E>&>()))>);

}  // namespace cosil
