// cosil/adapters/box2d/lunar_lander.hpp — continuous LunarLander on Box2D 2.4, and the paper's partially
// observable wrappers LunarLander-P and LunarLander-V (docs/domains.md §4). Needs the target cosil::box2d
// (Debian package libbox2d-dev).
//
// The core environment is gym 0.21's LunarLanderContinuous-v2 rebuilt on Box2D's C++ API with every constant of
// §4.2: random terrain of 11 chunks with a flat pad between x = 8 and 12, a lander with two spring-loaded legs on
// revolute joints, a main engine and two side engines that fire impulses with random dispersion, and gym's reward
// shaping. The agent of -P sees (x, y, angle, leg contacts), the agent of -V sees (vx, vy, angular velocity, leg
// contacts); the state expert reads the full 8-dimensional state (gym's hand-coded heuristic, [D12]).
//
// Departures from gym, all without effect on the lander: the engines' particles are not simulated (in gym they
// never touch the lander, §4.4), and one Box2D world is built per episode (so that an episode depends only on
// its seed, not on what the world did before). Box2D 2.4 differs from pybox2d 2.3 in small numerical ways; only
// statistical agreement with gym is possible (§8.2).
#pragma once

#include <box2d/box2d.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>

#include "cosil/core/concepts.hpp"
#include "cosil/train/defaults.hpp"
#include "cosil/core/error.hpp"

namespace cosil::box2d {

/// What the agent observes of the 8-dimensional lander state.
enum class LanderView {
  Full,      ///< all 8 fields (the fully observable task; the expert's input)
  Position,  ///< LunarLander-P: fields 0, 1, 4, 6, 7 = x, y, angle, leg contacts
  Velocity,  ///< LunarLander-V: fields 2, 3, 5, 6, 7 = vx, vy, angular velocity, leg contacts
};

/// The continuous lunar lander (gym 0.21) without a time limit of its own; see LunarLander<View> below for the
/// environment with the paper's observation and episode limit.
class LunarLanderSim {
 public:
  /// s = [x, y, vx, vy, angle, angular velocity, leg-0 contact, leg-1 contact], normalised as in gym (§4.4 item 5).
  using State = std::array<float, 8>;

  // §4.2, gym 0.21's constants.
  static constexpr double fps = 50.0, scale = 30.0;
  static constexpr double main_engine_power = 13.0, side_engine_power = 0.6;
  static constexpr double initial_random = 1000.0;
  static constexpr double leg_away = 20.0, leg_down = 18.0, leg_w = 2.0, leg_h = 8.0, leg_spring_torque = 40.0;
  static constexpr double side_engine_height = 14.0, side_engine_away = 12.0;
  static constexpr double viewport_w = 600.0, viewport_h = 400.0;
  static constexpr double world_w = viewport_w / scale, world_h = viewport_h / scale;  // 20, 13.333
  static constexpr int chunks = 11;
  static constexpr int velocity_iterations = 6 * 30, position_iterations = 2 * 30;

  /// The outcome of one physics step.
  struct Outcome {
    State state{};
    double reward = 0.0;
    bool done = false;  ///< crashed, flew off the screen (|x| ≥ 1) or came to rest (§4.4 item 7)
  };

  LunarLanderSim() = default;
  LunarLanderSim(LunarLanderSim&&) noexcept = default;
  LunarLanderSim& operator=(LunarLanderSim&&) noexcept = default;
  LunarLanderSim(const LunarLanderSim&) = delete;
  LunarLanderSim& operator=(const LunarLanderSim&) = delete;

  /// Builds a new world from `seed` (terrain, initial push) and returns the state after gym's first no-op step.
  State reset(std::uint64_t seed) {
    rng_.reseed(seed);
    world_ = std::make_unique<World>();
    World& w = *world_;

    // §4.3 item 1: terrain. 12 heights, 11 chunk positions, the pad's five heights set to H/4, smoothed with
    // gym's factor 0.33 (not 1/3) and Python's wrap-around h[−1] = h[11].
    std::array<double, chunks + 1> height{};
    for (double& h : height) h = rng_.uniform(0.0, world_h / 2);
    std::array<double, chunks> chunk_x{}, smooth_y{};
    for (int i = 0; i < chunks; ++i) chunk_x[i] = world_w / (chunks - 1) * i;
    helipad_x1_ = chunk_x[chunks / 2 - 1];
    helipad_x2_ = chunk_x[chunks / 2 + 1];
    helipad_y_ = world_h / 4;
    for (int k = chunks / 2 - 2; k <= chunks / 2 + 2; ++k) height[k] = helipad_y_;
    for (int i = 0; i < chunks; ++i) {
      const double prev = height[i == 0 ? chunks : i - 1];
      smooth_y[i] = 0.33 * (prev + height[i] + height[i + 1]);
    }

    // §4.3 item 2: the moon, a two-sided floor edge (default fixture) and 10 terrain edges.
    b2BodyDef moon_def;
    b2Body* moon = w.world.CreateBody(&moon_def);
    {
      b2EdgeShape floor;
      floor.SetTwoSided(b2Vec2(0.0f, 0.0f), b2Vec2(float(world_w), 0.0f));
      b2FixtureDef fd;
      fd.shape = &floor;
      moon->CreateFixture(&fd);
    }
    for (int i = 0; i < chunks - 1; ++i) {
      b2EdgeShape edge;
      edge.SetTwoSided(b2Vec2(float(chunk_x[i]), float(smooth_y[i])),
                       b2Vec2(float(chunk_x[i + 1]), float(smooth_y[i + 1])));
      b2FixtureDef fd;
      fd.shape = &edge;
      fd.density = 0.0f;
      fd.friction = 0.1f;
      moon->CreateFixture(&fd);
    }

    // §4.3 item 3: the lander, pushed once by a random force at its centre.
    const double initial_x = world_w / 2, initial_y = world_h;
    {
      b2BodyDef bd;
      bd.type = b2_dynamicBody;
      bd.position.Set(float(initial_x), float(initial_y));
      bd.angle = 0.0f;
      w.lander = w.world.CreateBody(&bd);
      static constexpr double poly[6][2] = {{-14, 17}, {-17, 0}, {-17, -10}, {17, -10}, {17, 0}, {14, 17}};
      b2Vec2 vertices[6];
      for (int k = 0; k < 6; ++k) vertices[k].Set(float(poly[k][0] / scale), float(poly[k][1] / scale));
      b2PolygonShape shape;
      shape.Set(vertices, 6);
      b2FixtureDef fd;
      fd.shape = &shape;
      fd.density = 5.0f;
      fd.friction = 0.1f;
      fd.restitution = 0.0f;
      fd.filter.categoryBits = 0x0010;
      fd.filter.maskBits = 0x0001;
      w.lander->CreateFixture(&fd);
      const float fx = float(rng_.uniform(-initial_random, initial_random));
      const float fy = float(rng_.uniform(-initial_random, initial_random));
      w.lander->ApplyForceToCenter(b2Vec2(fx, fy), true);
    }

    // §4.3 item 4: the legs on motorised, limited revolute joints (reference angle 0, not Initialize()).
    for (int k = 0; k < 2; ++k) {
      const double i = k == 0 ? -1.0 : 1.0;
      b2BodyDef bd;
      bd.type = b2_dynamicBody;
      bd.position.Set(float(initial_x - i * leg_away / scale), float(initial_y));
      bd.angle = float(i * 0.05);
      w.legs[k] = w.world.CreateBody(&bd);
      b2PolygonShape box;
      box.SetAsBox(float(leg_w / scale), float(leg_h / scale));
      b2FixtureDef fd;
      fd.shape = &box;
      fd.density = 1.0f;
      fd.restitution = 0.0f;
      fd.filter.categoryBits = 0x0020;
      fd.filter.maskBits = 0x0001;
      w.legs[k]->CreateFixture(&fd);

      b2RevoluteJointDef jd;
      jd.bodyA = w.lander;
      jd.bodyB = w.legs[k];
      jd.localAnchorA.Set(0.0f, 0.0f);
      jd.localAnchorB.Set(float(i * leg_away / scale), float(leg_down / scale));
      jd.referenceAngle = 0.0f;
      jd.enableMotor = true;
      jd.enableLimit = true;
      jd.maxMotorTorque = float(leg_spring_torque);
      jd.motorSpeed = float(0.3 * i);
      jd.lowerAngle = float(k == 0 ? 0.9 - 0.5 : -0.9);
      jd.upperAngle = float(k == 0 ? 0.9 : -0.9 + 0.5);
      w.world.CreateJoint(&jd);
    }
    w.contacts.lander = w.lander;
    w.contacts.legs = {w.legs[0], w.legs[1]};
    w.world.SetContactListener(&w.contacts);

    // §4.3 item 6: the first observation is the state after one no-op step, whose reward is 0.
    has_shaping_ = false;
    return step(0.0, 0.0).state;
  }

  /// One physics step with the engines' throttles (main, lateral) in [−1, 1] (clipped; §4.4).
  Outcome step(double main, double lateral) {
    if (!world_) throw Error("LunarLander: step() called before reset()");
    require(std::isfinite(main), "LunarLander action[0]", main, "must be finite");
    require(std::isfinite(lateral), "LunarLander action[1]", lateral, "must be finite");
    World& w = *world_;
    main = std::clamp(main, -1.0, 1.0);
    lateral = std::clamp(lateral, -1.0, 1.0);

    const double angle = w.lander->GetAngle();
    const double tip_x = std::sin(angle), tip_y = std::cos(angle);
    const double side_x = -tip_y, side_y = tip_x;
    // Two dispersion values every step, fired or not, so that the random stream does not depend on the actions.
    const double d0 = rng_.uniform(-1.0, 1.0) / scale, d1 = rng_.uniform(-1.0, 1.0) / scale;
    const b2Vec2 pos = w.lander->GetPosition();

    double m_power = 0.0;
    if (main > 0.0) {  // main engine: throttle (0, 1] maps to power (0.5, 1]
      m_power = (std::clamp(main, 0.0, 1.0) + 1.0) * 0.5;
      const double ox = tip_x * (4 / scale + 2 * d0) + side_x * d1;
      const double oy = -tip_y * (4 / scale + 2 * d0) - side_y * d1;
      const b2Vec2 impulse(float(-ox * main_engine_power * m_power), float(-oy * main_engine_power * m_power));
      w.lander->ApplyLinearImpulse(impulse, b2Vec2(float(pos.x + ox), float(pos.y + oy)), true);
    }
    double s_power = 0.0;
    if (std::abs(lateral) > 0.5) {  // side engines: |throttle| in (0.5, 1]
      const double direction = lateral > 0 ? 1.0 : -1.0;
      s_power = std::clamp(std::abs(lateral), 0.5, 1.0);
      const double ox = tip_x * d0 + side_x * (3 * d1 + direction * side_engine_away / scale);
      const double oy = -tip_y * d0 - side_y * (3 * d1 + direction * side_engine_away / scale);
      const b2Vec2 point(float(pos.x + ox - tip_x * 17 / scale), float(pos.y + oy + tip_y * side_engine_height / scale));
      const b2Vec2 impulse(float(-ox * side_engine_power * s_power), float(-oy * side_engine_power * s_power));
      w.lander->ApplyLinearImpulse(impulse, point, true);
    }

    w.world.Step(float(1.0 / fps), velocity_iterations, position_iterations);

    // §4.4 item 5: the state, in double as gym computes it; the agent gets its float32 copy.
    const b2Vec2 p = w.lander->GetPosition();
    const b2Vec2 v = w.lander->GetLinearVelocity();
    const std::array<double, 8> x = {(p.x - world_w / 2) / (world_w / 2),
                                     (p.y - (helipad_y_ + leg_down / scale)) / (world_h / 2),
                                     v.x * (world_w / 2) / fps,
                                     v.y * (world_h / 2) / fps,
                                     w.lander->GetAngle(),
                                     20.0 * w.lander->GetAngularVelocity() / fps,
                                     w.contacts.leg_contact[0] ? 1.0 : 0.0,
                                     w.contacts.leg_contact[1] ? 1.0 : 0.0};
    Outcome out;
    for (int k = 0; k < 8; ++k) out.state[k] = static_cast<float>(x[k]);

    // §4.4 item 6: potential-based shaping, minus the fuel.
    const double shaping = -100 * std::sqrt(x[0] * x[0] + x[1] * x[1]) - 100 * std::sqrt(x[2] * x[2] + x[3] * x[3]) -
                           100 * std::abs(x[4]) + 10 * x[6] + 10 * x[7];
    double reward = has_shaping_ ? shaping - prev_shaping_ : 0.0;
    prev_shaping_ = shaping;
    has_shaping_ = true;
    reward -= m_power * 0.30;
    reward -= s_power * 0.03;

    // §4.4 item 7: crash or off-screen first, then rest (each overwrites the reward).
    if (w.contacts.game_over || std::abs(x[0]) >= 1.0) {
      out.done = true;
      reward = -100;
    }
    if (!w.lander->IsAwake()) {
      out.done = true;
      reward = +100;
    }
    out.reward = reward;
    state_ = out.state;
    return out;
  }

  const State& state() const { return state_; }
  /// The pad's corners and height (world units), for tests and drawing.
  double helipad_x1() const { return helipad_x1_; }
  double helipad_x2() const { return helipad_x2_; }
  double helipad_y() const { return helipad_y_; }
  /// The world of the current episode (read-only use: tests, drawing). Null before the first reset.
  const b2World* world() const { return world_ ? &world_->world : nullptr; }
  const b2Body* lander() const { return world_ ? world_->lander : nullptr; }
  const b2Body* leg(int k) const { return world_ ? world_->legs[k] : nullptr; }

 private:
  // Contact callbacks only record flags: Box2D forbids changing the world inside them, and a contact may be
  // reported several times per step; the step reads the flags after b2World::Step (§8.2).
  struct Contacts : b2ContactListener {
    const b2Body* lander = nullptr;
    std::array<const b2Body*, 2> legs{};
    bool game_over = false;
    std::array<bool, 2> leg_contact{};

    void BeginContact(b2Contact* contact) override { update(contact, true); }
    void EndContact(b2Contact* contact) override { update(contact, false); }

   private:
    void update(b2Contact* contact, bool begin) {
      const b2Body* a = contact->GetFixtureA()->GetBody();
      const b2Body* b = contact->GetFixtureB()->GetBody();
      if (begin && (a == lander || b == lander)) game_over = true;  // the hull touched the ground
      for (int k = 0; k < 2; ++k)
        if (a == legs[k] || b == legs[k]) leg_contact[k] = begin;
    }
  };
  // The world and the listener live on the heap together so that the environment can move freely.
  struct World {
    b2World world{b2Vec2(0.0f, -10.0f)};
    b2Body* lander = nullptr;
    std::array<b2Body*, 2> legs{};
    Contacts contacts;
    World() { world.SetAllowSleeping(true); }
    ~World() { world.SetContactListener(nullptr); }
  };

  std::unique_ptr<World> world_;
  Rng rng_;
  State state_{};
  double helipad_x1_ = 0, helipad_x2_ = 0, helipad_y_ = 0;
  double prev_shaping_ = 0;
  bool has_shaping_ = false;
};

/// LunarLander with the observation of `View` and an episode limit (160 steps for -P and -V, the paper's
/// setting; gym's 1000 for the fully observable task). Success is always false: these domains are judged by
/// their return (§4.1, §9 item 14). The privileged state is the full 8-dimensional state.
template <LanderView View>
class LunarLander {
 public:
  static constexpr int observed = View == LanderView::Full ? 8 : 5;
  static constexpr int default_limit = View == LanderView::Full ? 1000 : 160;
  /// docs/algorithms.md §4.2 (-P and -V): 500 iterations (160 × 505 = 80,800 steps), ρ 0.2, γ 0.99, lr 3e-4, α lr
  /// 3e-4, 10 evaluation episodes every 4 iterations; D̄ = 0.1 squared action units: the released flags give no
  /// usable value [D14].
  static constexpr PaperDefaults paper_defaults{.iterations = 500, .updates_per_step = 0.2, .gamma = 0.99, .lr = 3e-4,
                                                .alpha_lr = 3e-4, .eval_interval = 4, .eval_episodes = 10,
                                                .target_divergence = 0.1};
  using ActionSpace = Box<2>;  ///< (main engine, side engines), each in [−1, 1]
  using ObservationSpace = cosil::ObservationSpace<float, observed>;
  using Observation = typename ObservationSpace::Observation;
  using State = LunarLanderSim::State;

  /// `episode_limit`: the truncation step (the tests also run the -P wrapper at gym's 1000).
  explicit LunarLander(int episode_limit = default_limit) : limit_(episode_limit) {
    require(episode_limit >= 1, "LunarLander episode_limit", episode_limit, "must be >= 1");
  }

  Observation reset(Rng& rng) {
    steps_ = 0;
    return observe(sim_.reset(rng()));
  }

  Step<Observation> step(const ActionSpace::Action& action) {
    const LunarLanderSim::Outcome out = sim_.step(action[0], action[1]);
    ++steps_;
    Step<Observation> st;
    st.observation = observe(out.state);
    st.reward = out.reward;
    st.terminated = out.done;
    st.truncated = !out.done && steps_ >= limit_;
    st.success = false;
    return st;
  }

  int episode_limit() const { return limit_; }
  State state() const { return sim_.state(); }
  const LunarLanderSim& simulation() const { return sim_; }

  /// Which state fields the agent sees.
  static constexpr std::array<int, observed> fields() {
    if constexpr (View == LanderView::Full) return {0, 1, 2, 3, 4, 5, 6, 7};
    else if constexpr (View == LanderView::Position) return {0, 1, 4, 6, 7};
    else return {2, 3, 5, 6, 7};
  }

 private:
  static Observation observe(const State& s) {
    Observation o{};
    constexpr auto f = fields();
    for (int k = 0; k < observed; ++k) o[k] = s[f[k]];
    return o;
  }

  LunarLanderSim sim_;
  int limit_;
  int steps_ = 0;
};

using LunarLanderP = LunarLander<LanderView::Position>;
using LunarLanderV = LunarLander<LanderView::Velocity>;
using LunarLanderFull = LunarLander<LanderView::Full>;

/// gym's hand-coded heuristic (continuous branch) on the full state: the default state expert [D12] (§4.5).
/// It steers the angle towards a target that brings the lander over the pad and holds a hover height that falls
/// as it nears the centre; once a leg touches, it only cancels the vertical speed.
struct LunarLanderHeuristic {
  Box<2>::Action operator()(const LunarLanderSim::State& s) const {
    const double angle_targ = std::clamp(0.5 * s[0] + 1.0 * s[2], -0.4, 0.4);
    const double hover_targ = 0.55 * std::abs(double(s[0]));
    double angle_todo = 0.5 * (angle_targ - s[4]) - 1.0 * s[5];
    double hover_todo = 0.5 * (hover_targ - s[1]) - 0.5 * s[3];
    if (s[6] != 0.0f || s[7] != 0.0f) {
      angle_todo = 0.0;
      hover_todo = -0.5 * s[3];
    }
    return {float(std::clamp(20 * hover_todo - 1, -1.0, 1.0)), float(std::clamp(-20 * angle_todo, -1.0, 1.0))};
  }
};

static_assert(PrivilegedEnv<LunarLanderP>);
static_assert(Expert<LunarLanderHeuristic, LunarLanderP>);
static_assert(Expert<LunarLanderHeuristic, LunarLanderV>);

}  // namespace cosil::box2d
