// cosil/replay/episode_replay.hpp — the episode replay buffer (docs/algorithms.md §1.2, §1.3).
//
// Whole episodes: T + 1 observations (each stored once, in the observation space's own scalar type — uint8
// for grids —, or packed by the space when it is a PackedObservationSpace — Block-Picking's images keep one value
// per broadcast channel, cosil/core/spaces.hpp), T + 1 expert actions (the last observation's too [D1]), T actions, T rewards and
// the terminated flags; an episode that hit the limit is truncated (its last transition bootstraps).
// Discrete actions are stored as action numbers. Capacity is counted in transitions; when it is exceeded the
// oldest whole episodes are evicted. Sampling draws B episodes uniformly with replacement and packs them into
// an EpisodeBatch (cosil/replay/batch.hpp), whose storage is reused from batch to batch. The Markovian methods
// (docs/algorithms.md §2.12) draw B transitions uniformly instead, from the same storage: each becomes a window
// of two observation slots (o_t, o_{t+1}) with its action, reward and terminal flag, so one batch layout and one
// update serve both. With an asymmetric critic (docs/algorithms.md §3.2) every observation also carries the true
// state's features (floats), packed into EpisodeBatch::states. The on-policy methods with continuous actions also
// record the pre-squash sample u_t of each action a_t = tanh(u_t) (floats, "behaviour"), packed into
// EpisodeBatch::behaviour: their likelihood ratio is a density of u, which a saturated a cannot give back (§2.13).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include "cosil/core/io.hpp"
#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/replay/batch.hpp"

namespace cosil {

namespace detail {
template <class Space, bool packed = PackedObservationSpace<Space>>
struct stored_observation {
  using type = typename Space::Scalar;
  static constexpr int size = Space::size;
};
template <class Space>
struct stored_observation<Space, true> {
  using type = typename Space::packed_scalar;
  static constexpr int size = Space::packed_size;
};
}  // namespace detail

template <class ObservationSpaceT, class ActionSpaceT>
struct Episode {
  static constexpr bool packed = PackedObservationSpace<ObservationSpaceT>;
  /// What one observation is stored as: stored_size values of ObsScalar (its own, or the packed form).
  using ObsScalar = typename detail::stored_observation<ObservationSpaceT>::type;
  static constexpr int stored_size = detail::stored_observation<ObservationSpaceT>::size;
  using StoredAction = std::conditional_t<ActionSpaceT::is_discrete, std::int32_t, float>;
  static constexpr int obs_size = ObservationSpaceT::size;
  static constexpr int action_width = ActionSpaceT::is_discrete ? 1 : ActionSpaceT::size;

  std::vector<ObsScalar> observations;       // (T + 1) × stored_size
  std::vector<StoredAction> expert_actions;  // (T + 1) × action_width
  std::vector<StoredAction> actions;         // T × action_width
  std::vector<float> rewards;                // T
  std::vector<std::uint8_t> terminated;      // T (1 only possibly at the last transition)
  std::vector<float> states;                 // (T + 1) × state features, or empty (no asymmetric critic)
  std::vector<float> behaviour;              // T × |A| pre-squash samples u_t, or empty (not an on-policy method)
  double return_ = 0.0;
  bool success = false;

  int transitions() const { return static_cast<int>(rewards.size()); }

  void clear() {
    observations.clear();
    expert_actions.clear();
    actions.clear();
    rewards.clear();
    terminated.clear();
    states.clear();
    behaviour.clear();
    return_ = 0;
    success = false;
  }
  /// o_0 and μ(s_0).
  void begin(const typename ObservationSpaceT::Observation& o, const typename ActionSpaceT::Action& expert) {
    clear();
    store(o);
    push_action(expert_actions, expert);
  }
  /// a_t, r_t, d_t, then o_{t+1} and μ(s_{t+1}).
  void record(const typename ActionSpaceT::Action& a, double r, bool terminal,
              const typename ObservationSpaceT::Observation& next, const typename ActionSpaceT::Action& expert) {
    push_action(actions, a);
    rewards.push_back(static_cast<float>(r));
    terminated.push_back(terminal ? 1 : 0);
    store(next);
    push_action(expert_actions, expert);
    return_ += r;
  }
  /// The true state's features at the observation just begun or recorded (asymmetric critic only).
  template <std::size_t N>
  void record_state(const std::array<float, N>& features) {
    states.insert(states.end(), features.begin(), features.end());
  }
  /// The pre-squash sample u_t of the action just recorded (continuous on-policy methods: ActingState::sample).
  template <class Column>
  void record_behaviour(const Column& u) {
    static_assert(!ActionSpaceT::is_discrete, "only continuous actions have a pre-squash sample");
    require(u.size() == ActionSpaceT::size, "behaviour sample size", u.size(), "must be the action dimension");
    for (int j = 0; j < ActionSpaceT::size; ++j) behaviour.push_back(static_cast<float>(u(j)));
  }
  std::size_t bytes() const {
    return observations.size() * sizeof(ObsScalar) + (expert_actions.size() + actions.size()) * sizeof(StoredAction) +
           rewards.size() * sizeof(float) + terminated.size() + (states.size() + behaviour.size()) * sizeof(float);
  }

 private:
  void store(const typename ObservationSpaceT::Observation& o) {
    if constexpr (packed) {
      const std::size_t at = observations.size();
      observations.resize(at + static_cast<std::size_t>(stored_size));
      ObservationSpaceT::pack(o, observations.data() + at);
    } else {
      observations.insert(observations.end(), o.begin(), o.end());
    }
  }
  static void push_action(std::vector<StoredAction>& v, const typename ActionSpaceT::Action& a) {
    if constexpr (ActionSpaceT::is_discrete) v.push_back(static_cast<std::int32_t>(a));
    else v.insert(v.end(), a.begin(), a.end());
  }
};

template <class ObservationSpaceT, class ActionSpaceT>
class EpisodeReplay {
 public:
  using EpisodeT = Episode<ObservationSpaceT, ActionSpaceT>;
  static constexpr int obs_size = ObservationSpaceT::size;
  static constexpr int stored_size = EpisodeT::stored_size;
  static constexpr int action_dim = ActionSpaceT::size;

  explicit EpisodeReplay(long capacity_transitions = 1'000'000) : capacity_(capacity_transitions) {
    require(capacity_transitions >= 1, "replay capacity", capacity_transitions, "must be >= 1 transition");
  }

  /// Adds a whole episode (≥ 1 transition); evicts the oldest episodes while over capacity (the newest
  /// episode always stays).
  void add(EpisodeT episode) {
    require(episode.transitions() >= 1, "episode length", episode.transitions(), "must be >= 1 transition");
    require(static_cast<int>(episode.observations.size()) == (episode.transitions() + 1) * stored_size,
            "episode observations", episode.observations.size(), "must hold T + 1 observations");
    const std::size_t slots = static_cast<std::size_t>(episode.transitions() + 1);
    require(episode.states.size() % slots == 0, "episode states", episode.states.size(),
            "must hold the same number of features for each of the T + 1 observations");
    const int features = static_cast<int>(episode.states.size() / slots);
    const std::size_t T = static_cast<std::size_t>(episode.transitions());
    require(episode.behaviour.size() == 0 || episode.behaviour.size() == T * action_dim, "episode behaviour samples",
            episode.behaviour.size(), "must be empty or hold |A| values for each of the T transitions");
    const bool behaviour = !episode.behaviour.empty();
    if (episodes_.empty()) {
      state_size_ = features;
      behaviour_ = behaviour;
    }
    require(features == state_size_, "episode state features", features,
            "differ from the buffer's (every episode records the state, or none does)");
    require(behaviour == behaviour_, "episode behaviour samples", episode.behaviour.size(),
            "differ from the buffer's (every episode records them, or none does)");
    transitions_ += episode.transitions();
    bytes_ += episode.bytes();
    episodes_.push_back(std::move(episode));
    while (transitions_ > capacity_ && episodes_.size() > 1) {
      transitions_ -= episodes_.front().transitions();
      bytes_ -= episodes_.front().bytes();
      episodes_.pop_front();
    }
    ends_valid_ = false;
  }

  std::size_t episodes() const { return episodes_.size(); }
  long transitions() const { return transitions_; }
  /// Drops every episode (the on-policy loop's rollout, after its update); the capacity stays.
  void clear() {
    episodes_.clear();
    transitions_ = 0;
    bytes_ = 0;
    state_size_ = 0;
    behaviour_ = false;
    ends_valid_ = false;
  }
  long capacity() const { return capacity_; }
  /// Features of the true state per observation (0: no state recorded).
  int state_size() const { return state_size_; }
  /// Whether the episodes carry pre-squash samples (Episode::behaviour).
  bool has_behaviour() const { return behaviour_; }
  const EpisodeT& episode(std::size_t i) const { return episodes_[i]; }
  /// Bytes of episode data per stored transition (observations once, compact types).
  double bytes_per_transition() const { return transitions_ ? static_cast<double>(bytes_) / transitions_ : 0.0; }

  /// B episodes uniformly with replacement, packed into `out`.
  template <class S>
  void sample(int batch_episodes, Rng& rng, EpisodeBatch<S>& out) {
    require(!episodes_.empty(), "replay episodes", 0, "cannot sample from an empty buffer");
    require(batch_episodes >= 1, "batch episodes", batch_episodes, "must be >= 1");
    windows_.resize(static_cast<std::size_t>(batch_episodes));
    for (auto& w : windows_) {
      w.episode = static_cast<std::size_t>(rng.below(episodes_.size()));
      w.start = 0;
      w.transitions = episodes_[w.episode].transitions();
    }
    pack(out);
  }

  /// B transitions uniformly with replacement over every stored transition (the Markovian methods), each
  /// packed as a window of two observation slots.
  template <class S>
  void sample_transitions(int batch_transitions, Rng& rng, EpisodeBatch<S>& out) {
    require(!episodes_.empty(), "replay episodes", 0, "cannot sample from an empty buffer");
    require(batch_transitions >= 1, "batch transitions", batch_transitions, "must be >= 1");
    if (!ends_valid_) {
      ends_.resize(episodes_.size());
      long end = 0;
      for (std::size_t i = 0; i < episodes_.size(); ++i) ends_[i] = end += episodes_[i].transitions();
      ends_valid_ = true;
    }
    windows_.resize(static_cast<std::size_t>(batch_transitions));
    for (auto& w : windows_) {
      const long u = static_cast<long>(rng.below(static_cast<std::uint64_t>(transitions_)));
      w.episode = static_cast<std::size_t>(std::upper_bound(ends_.begin(), ends_.end(), u) - ends_.begin());
      w.start = static_cast<int>(u - (ends_[w.episode] - episodes_[w.episode].transitions()));
      w.transitions = 1;
    }
    pack(out);
  }

  /// The buffer in its compact form, for a checkpoint: the capacity, the state-feature count, then every episode
  /// (its length, success, return and arrays, in the stored types, bit for bit).
  void save(io::Bytes& b) const {
    b.put_le<std::int64_t>(capacity_);
    b.put_le<std::uint32_t>(static_cast<std::uint32_t>(state_size_));
    b.put_le<std::uint64_t>(episodes_.size());
    for (const EpisodeT& e : episodes_) {
      b.put_le<std::uint32_t>(static_cast<std::uint32_t>(e.transitions()));
      b.put_le<std::uint8_t>(e.success ? 1 : 0);
      b.put_f64(e.return_);
      put_vector(b, e.observations);
      put_vector(b, e.expert_actions);
      put_vector(b, e.actions);
      put_vector(b, e.rewards);
      put_vector(b, e.terminated);
      put_vector(b, e.states);
    }
  }
  /// Restores save()'s buffer. Its capacity must be this buffer's; every length, flag and discrete action is
  /// checked, and the buffer changes only when the whole record is valid.
  void load(io::Reader& r) {
    const auto capacity = r.get_le<std::int64_t>();
    if (capacity != capacity_)
      throw IoError(r.what + ": a replay buffer of capacity " + std::to_string(capacity) + ", this one holds " + std::to_string(capacity_));
    const auto state_size = r.get_le<std::uint32_t>();
    if (state_size > 1u << 16) throw IoError(r.what + ": " + std::to_string(state_size) + " state features (corrupt)");
    // an episode takes at least 17 bytes (its length, flag and return), so the count is bounded by the record
    const auto count = r.get_count(17, "episodes");
    EpisodeReplay loaded(capacity_);
    for (std::uint64_t i = 0; i < count; ++i) {
      EpisodeT e;
      const auto T = r.get_le<std::uint32_t>();
      const auto success = r.get_le<std::uint8_t>();
      e.return_ = r.get_f64();
      if (T < 1 || success > 1) throw IoError(r.what + ": episode " + std::to_string(i) + " has length " + std::to_string(T) + " and flag " + std::to_string(success) + " (corrupt)");
      e.success = success == 1;
      const std::size_t slots = std::size_t{T} + 1, aw = static_cast<std::size_t>(EpisodeT::action_width);
      get_vector(r, e.observations, slots * static_cast<std::size_t>(stored_size));
      get_vector(r, e.expert_actions, slots * aw);
      get_vector(r, e.actions, T * aw);
      get_vector(r, e.rewards, T);
      get_vector(r, e.terminated, T);
      get_vector(r, e.states, slots * state_size);
      for (std::size_t t = 0; t < e.terminated.size(); ++t)
        if (e.terminated[t] > 1 || (e.terminated[t] == 1 && t + 1 != e.terminated.size()))
          throw IoError(r.what + ": episode " + std::to_string(i) + " has a terminal flag at step " + std::to_string(t) + " (corrupt)");
      if constexpr (ActionSpaceT::is_discrete) {
        for (const auto* v : {&e.actions, &e.expert_actions})
          for (const auto a : *v)
            if (a < 0 || a >= action_dim)
              throw IoError(r.what + ": episode " + std::to_string(i) + " holds action " + std::to_string(a) + " of a space of " + std::to_string(action_dim) + " (corrupt)");
      }
      loaded.add(std::move(e));
    }
    if (loaded.episodes_.size() != count)  // add() evicted: more transitions than the capacity
      throw IoError(r.what + ": the episodes exceed the buffer's capacity (corrupt)");
    *this = std::move(loaded);
  }

  /// The episodes' pre-squash samples, a record of their own (a checkpoint section written only when they exist, so
  /// that the buffers of the other methods keep their format): the episode count, then each episode's T × |A|
  /// floats.
  void save_behaviour(io::Bytes& b) const {
    b.put_le<std::uint64_t>(episodes_.size());
    for (const EpisodeT& e : episodes_) put_vector(b, e.behaviour);
  }
  /// Restores save_behaviour()'s record into the episodes load() restored (the same count, every length checked).
  void load_behaviour(io::Reader& r) {
    const auto count = r.get_le<std::uint64_t>();
    if (count != episodes_.size())
      throw IoError(r.what + ": behaviour samples of " + std::to_string(count) + " episodes, the buffer holds " + std::to_string(episodes_.size()) + " (corrupt)");
    std::vector<std::vector<float>> loaded(episodes_.size());
    for (std::size_t i = 0; i < episodes_.size(); ++i)
      get_vector(r, loaded[i], static_cast<std::size_t>(episodes_[i].transitions()) * static_cast<std::size_t>(action_dim));
    for (std::size_t i = 0; i < episodes_.size(); ++i) {
      bytes_ += loaded[i].size() * sizeof(float);
      episodes_[i].behaviour = std::move(loaded[i]);
    }
    behaviour_ = !episodes_.empty();
  }

  /// Packs the given episodes (by index) into `out`: used by sample() and by tests.
  template <class S>
  void pack_episodes(const std::vector<std::size_t>& indices, EpisodeBatch<S>& out) {
    windows_.resize(indices.size());
    for (std::size_t i = 0; i < indices.size(); ++i)
      windows_[i] = {indices[i], 0, episodes_.at(indices[i]).transitions()};
    pack(out);
  }

 private:
  /// A run of `transitions` consecutive transitions of one episode, from step `start`.
  struct Window {
    std::size_t episode = 0;
    int start = 0, transitions = 0;
  };

  template <class S>
  void pack(EpisodeBatch<S>& out) {
    const int B = static_cast<int>(windows_.size());
    lengths_.resize(windows_.size());
    for (int i = 0; i < B; ++i) lengths_[static_cast<std::size_t>(i)] = windows_[static_cast<std::size_t>(i)].transitions + 1;
    out.layout.assign(lengths_);
    const int n_obs = out.layout.total(), n_trans = n_obs - B;
    out.observation_slots = n_obs;
    out.transitions = n_trans;
    nn::reserve_cols(out.observations, obs_size, n_obs);
    nn::reserve_cols(out.previous_actions, action_dim, n_obs);
    nn::reserve_cols(out.expert_actions, action_dim, n_obs);
    nn::reserve_cols(out.actions, action_dim, n_trans);
    nn::reserve_cols(out.rewards, 1, n_trans);
    nn::reserve_cols(out.terminals, 1, n_trans);
    out.now.resize(static_cast<std::size_t>(n_trans));
    nn::reserve_cols(out.states, state_size_, n_obs);
    nn::reserve_cols(out.behaviour, behaviour_ ? action_dim : 0, n_trans);
    if constexpr (ActionSpaceT::is_discrete) {
      out.expert_index.resize(static_cast<std::size_t>(n_obs));
      out.action_index.resize(static_cast<std::size_t>(n_trans));
    }
    for (int r = 0; r < B; ++r) {
      const Window& w = windows_[static_cast<std::size_t>(out.layout.original(r))];
      const EpisodeT& e = episodes_[w.episode];
      const int T = w.transitions, t0 = w.start;
      for (int k = 0; k <= T; ++k) {
        const int col = out.layout.column(k, r), step = t0 + k;
        if constexpr (EpisodeT::packed) {
          auto column = out.observations.col(col);
          ObservationSpaceT::unpack(e.observations.data() + static_cast<std::size_t>(step) * stored_size, column);
        } else {
          for (int j = 0; j < obs_size; ++j)
            out.observations(j, col) = static_cast<S>(e.observations[static_cast<std::size_t>(step * obs_size + j)]);
        }
        set_action(out.expert_actions, col, e.expert_actions, step);
        for (int j = 0; j < state_size_; ++j)
          out.states(j, col) = static_cast<S>(e.states[static_cast<std::size_t>(step * state_size_ + j)]);
        if constexpr (ActionSpaceT::is_discrete) out.expert_index[static_cast<std::size_t>(col)] = e.expert_actions[static_cast<std::size_t>(step)];
        if (step == 0) out.previous_actions.col(col).setZero();
        else set_action(out.previous_actions, col, e.actions, step - 1);
      }
      for (int t = 0; t < T; ++t) {
        const int c = out.layout.column(t + 1, r) - B, step = t0 + t;
        out.now[static_cast<std::size_t>(c)] = out.layout.column(t, r);
        set_action(out.actions, c, e.actions, step);
        if constexpr (ActionSpaceT::is_discrete) out.action_index[static_cast<std::size_t>(c)] = e.actions[static_cast<std::size_t>(step)];
        out.rewards(0, c) = static_cast<S>(e.rewards[static_cast<std::size_t>(step)]);
        out.terminals(0, c) = static_cast<S>(e.terminated[static_cast<std::size_t>(step)]);
        if (behaviour_)
          for (int j = 0; j < action_dim; ++j)
            out.behaviour(j, c) = static_cast<S>(e.behaviour[static_cast<std::size_t>(step * action_dim + j)]);
      }
    }
  }

  template <class T>
  static void put_vector(io::Bytes& b, const std::vector<T>& v) {
    b.put(v.data(), v.size() * sizeof(T));
  }
  /// `n` values of the stored type (the count comes from the record's own lengths, checked against what is left).
  template <class T>
  static void get_vector(io::Reader& r, std::vector<T>& v, std::size_t n) {
    if (n > r.remaining() / sizeof(T)) r.need(n * sizeof(T));
    v.resize(n);
    r.get(v.data(), n * sizeof(T));
  }

  template <class S, class Stored>
  static void set_action(nn::Matrix<S>& m, int col, const std::vector<Stored>& v, int k) {
    if constexpr (ActionSpaceT::is_discrete) {
      m.col(col).setZero();
      m(v[static_cast<std::size_t>(k)], col) = S(1);
    } else {
      for (int j = 0; j < action_dim; ++j) m(j, col) = static_cast<S>(v[static_cast<std::size_t>(k * action_dim + j)]);
    }
  }

  long capacity_;
  int state_size_ = 0;
  bool behaviour_ = false;
  long transitions_ = 0;
  std::size_t bytes_ = 0;
  std::deque<EpisodeT> episodes_;
  std::vector<Window> windows_;
  std::vector<int> lengths_;
  std::vector<long> ends_;  // cumulative transition counts, for sampling transitions
  bool ends_valid_ = false;
};

}  // namespace cosil
