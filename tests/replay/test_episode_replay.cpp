#include <catch2/catch.hpp>

#include <cmath>

#include "cosil/replay/episode_replay.hpp"

using namespace cosil;

namespace {
using Obs = ObservationSpace<std::uint8_t, 2>;
using Replay = EpisodeReplay<Obs, Discrete<3>>;

// An episode of T transitions whose values encode (episode id, step) so that every slot can be checked.
Replay::EpisodeT make_episode(int id, int T, bool terminal) {
  Replay::EpisodeT e;
  e.begin({static_cast<std::uint8_t>(id), 0}, id % 3);
  for (int t = 0; t < T; ++t)
    e.record((id + t) % 3, 10.0 * id + t, terminal && t == T - 1, {static_cast<std::uint8_t>(id), static_cast<std::uint8_t>(t + 1)},
             (id + t + 1) % 3);
  return e;
}
}  // namespace

TEST_CASE("replay: a packed batch holds every slot of every episode, aligned as the spec says", "[replay]") {
  Replay replay(1000);
  replay.add(make_episode(1, 4, true));
  replay.add(make_episode(2, 2, false));
  replay.add(make_episode(3, 5, false));
  EpisodeBatch<double> b;
  replay.pack_episodes({0, 1, 2}, b);
  REQUIRE(b.episodes() == 3);
  CHECK(b.observation_slots == 5 + 3 + 6);
  CHECK(b.transitions == 4 + 2 + 5);
  // every observation slot: o_k, μ(s_k) (one-hot), previous action (0 at k = 0)
  for (int r = 0; r < 3; ++r) {
    const int id = b.layout.original(r) + 1;
    const int T = b.layout.sorted_length(r) - 1;
    for (int k = 0; k <= T; ++k) {
      const int col = b.layout.column(k, r);
      CHECK(b.observations(0, col) == id);
      CHECK(b.observations(1, col) == k);
      CHECK(b.expert_index[static_cast<std::size_t>(col)] == (id + k) % 3);  // μ(s_k) [D1]
      CHECK(b.expert_actions(b.expert_index[static_cast<std::size_t>(col)], col) == 1.0);
      CHECK(b.expert_actions.col(col).sum() == 1.0);
      if (k == 0) CHECK(b.previous_actions.col(col).isZero(0.0));
      else CHECK(b.previous_actions((id + k - 1) % 3, col) == 1.0);
    }
  }
  // every transition column: its own observation (now) and the next one (c + B), a_t, r_t, d_t
  for (int c = 0; c < b.transitions; ++c) {
    const int now = b.now[static_cast<std::size_t>(c)], next = b.next(c);
    const double id = b.observations(0, now);
    const int t = static_cast<int>(b.observations(1, now));
    CHECK(b.observations(0, next) == id);
    CHECK(b.observations(1, next) == t + 1);
    CHECK(b.action_index[static_cast<std::size_t>(c)] == (static_cast<int>(id) + t) % 3);
    CHECK(b.rewards(0, c) == Approx(10.0 * id + t));
    const bool last = t == (id == 1 ? 3 : id == 2 ? 1 : 4);
    CHECK(b.terminals(0, c) == ((id == 1 && last) ? 1.0 : 0.0));  // episode 2 and 3 are truncations
  }
}

TEST_CASE("replay: capacity in transitions evicts whole oldest episodes", "[replay]") {
  Replay replay(10);
  replay.add(make_episode(1, 4, true));
  replay.add(make_episode(2, 4, true));
  CHECK(replay.transitions() == 8);
  replay.add(make_episode(3, 4, true));  // 12 > 10: episode 1 goes
  CHECK(replay.episodes() == 2);
  CHECK(replay.transitions() == 8);
  CHECK(replay.episode(0).observations[0] == 2);
  replay.add(make_episode(4, 20, true));  // larger than the capacity: only the newest stays
  CHECK(replay.episodes() == 1);
  CHECK(replay.episode(0).observations[0] == 4);
  // compact storage: 2 uint8 observation values per slot, int32 actions, float reward, 1 byte flag
  CHECK(replay.bytes_per_transition() == Approx((21.0 * 2 + 21 * 4 + 20 * 4 + 20 * 4 + 20) / 20));
  CHECK_THROWS_AS(Replay(0), Error);
  Replay::EpisodeT empty;
  empty.begin({0, 0}, 0);
  CHECK_THROWS_AS(replay.add(empty), Error);
}

TEST_CASE("replay: uniform sampling with replacement is reproducible", "[replay]") {
  Replay replay(1000);
  for (int i = 0; i < 5; ++i) replay.add(make_episode(i, 1 + i, false));
  EpisodeBatch<float> a, b;
  Rng ra(3), rb(3);
  std::vector<int> counts(5, 0);
  for (int k = 0; k < 200; ++k) {
    replay.sample(8, ra, a);
    replay.sample(8, rb, b);
    REQUIRE(a.observation_slots == b.observation_slots);
    CHECK(a.observations.leftCols(a.observation_slots) == b.observations.leftCols(b.observation_slots));
    for (int r = 0; r < 8; ++r) ++counts[static_cast<std::size_t>(a.layout.sorted_length(r) - 2)];
  }
  for (int c : counts) CHECK(c == Approx(320).margin(80));
}

TEST_CASE("replay: continuous actions and float observations round-trip", "[replay]") {
  using R = EpisodeReplay<ObservationSpace<float, 1>, Box<2>>;
  R replay(100);
  R::EpisodeT e;
  e.begin({0.5f}, {0.25f, -1.0f});
  e.record({0.1f, -0.2f}, 1.5, true, {0.75f}, {1.0f, 0.0f});
  replay.add(e);
  EpisodeBatch<float> b;
  replay.pack_episodes({0}, b);
  CHECK(b.observations(0, 0) == 0.5f);
  CHECK(b.observations(0, 1) == 0.75f);
  CHECK(b.expert_actions(0, 0) == 0.25f);
  CHECK(b.expert_actions(1, 0) == -1.0f);
  CHECK(b.expert_actions(0, 1) == 1.0f);
  CHECK(b.previous_actions(1, 1) == -0.2f);
  CHECK(b.actions(0, 0) == 0.1f);
  CHECK(b.rewards(0, 0) == 1.5f);
  CHECK(b.terminals(0, 0) == 1.0f);
}

TEST_CASE("replay: the on-policy pre-squash samples travel with their transitions, through packing and checkpoints",
          "[replay][ppo]") {
  using R = EpisodeReplay<ObservationSpace<float, 1>, Box<2>>;
  R replay(100);
  const auto episode = [](int id, int T) {  // u_t = (id + t, −(id + t) − 0.5); a_t = tanh(u_t) saturates in float
    R::EpisodeT e;
    e.begin({0.0f}, {0.0f, 0.0f});
    for (int t = 0; t < T; ++t) {
      const float u0 = static_cast<float>(10 * id + t), u1 = -u0 - 0.5f;
      e.record({std::tanh(u0), std::tanh(u1)}, 0.0, false, {static_cast<float>(t + 1)}, {0.0f, 0.0f});
      e.record_behaviour(Eigen::Vector2f(u0, u1));
    }
    return e;
  };
  replay.add(episode(1, 3));
  replay.add(episode(2, 5));
  REQUIRE(replay.has_behaviour());
  EpisodeBatch<double> b;
  replay.pack_episodes({0, 1}, b);
  REQUIRE(b.behaviour.rows() == 2);
  int checked = 0;
  for (int r = 0; r < 2; ++r) {
    const int id = b.layout.original(r) + 1;
    for (int t = 0; t + 1 < b.layout.sorted_length(r); ++t) {
      const int c = b.layout.column(t + 1, r) - b.layout.batch_size(0);
      CHECK(b.behaviour(0, c) == 10 * id + t);
      CHECK(b.behaviour(1, c) == -(10 * id + t) - 0.5);
      if (10 * id + t >= 10) CHECK(b.actions(0, c) == 1.0);  // the action alone could not give u back
      ++checked;
    }
  }
  CHECK(checked == 8);
  // PPO's minibatches carry them along
  EpisodeBatch<double> mb;
  std::vector<int> from, lengths;
  gather_episodes(b, {1}, mb, from, lengths);
  REQUIRE(mb.behaviour.rows() == 2);
  for (int c = 0; c < mb.transitions; ++c) CHECK(mb.behaviour.col(c) == b.behaviour.col(from[static_cast<std::size_t>(c)]));
  // a checkpoint's two records give them back; without the second the episodes have none
  io::Bytes main, behaviour;
  replay.save(main);
  replay.save_behaviour(behaviour);
  R restored(100);
  io::Reader rm{main.data, 0, "replay"}, rb{behaviour.data, 0, "behaviour"};
  restored.load(rm);
  CHECK_FALSE(restored.has_behaviour());
  restored.load_behaviour(rb);
  REQUIRE(restored.has_behaviour());
  EpisodeBatch<double> b2;
  restored.pack_episodes({0, 1}, b2);
  CHECK(b2.behaviour == b.behaviour);
  // a record for another number of episodes is refused
  R other(100);
  other.add(episode(1, 3));
  io::Reader rb2{behaviour.data, 0, "behaviour"};
  CHECK_THROWS_WITH(other.load_behaviour(rb2), Catch::Contains("behaviour samples of 2 episodes, the buffer holds 1"));
  // every episode records them, or none does; and |A| per transition
  R::EpisodeT plain;
  plain.begin({0.0f}, {0.0f, 0.0f});
  plain.record({0.0f, 0.0f}, 0.0, false, {1.0f}, {0.0f, 0.0f});
  CHECK_THROWS_WITH(replay.add(plain), Catch::Contains("episode behaviour samples = 0"));
  R::EpisodeT short_one = episode(3, 2);
  short_one.behaviour.pop_back();
  CHECK_THROWS_WITH(replay.add(short_one), Catch::Contains("episode behaviour samples = 3"));
}
