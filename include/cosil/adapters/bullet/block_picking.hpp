// cosil/adapters/bullet/block_picking.hpp — Block-Picking on Bullet 3.24 (docs/domains.md §5): two identical
// blocks on a table, one fixed and one movable; a floating parallel-jaw gripper; the agent sees a top-down depth
// image and must probe the blocks to find the movable one; the state expert knows which it is and picks it.
// Needs the target cosil::bullet (Debian package libbullet-dev).
//
// The world (§5.1): the ground plane z = 0 (restitution 0, contact stiffness 3000 and damping 100), two cubes of
// side 0.05 with friction 1 and no rolling friction — the fixed one a static body, the movable one 0.02 kg with
// inertia diag(1, 1, 1) so that it does not tip —, time step 1/240 s, gravity −10, 50 solver iterations. The
// movable block's slot (A = (0.5, 0.12) or B = (0.5, 0)) is drawn at random every episode [D13].
//
// The gripper ([D13], §5.8; the reference's KUKA arm cannot be loaded by Debian's Bullet): three dynamic bodies
// that ignore gravity and never rotate — a palm and two finger pads (0.01 × 0.01 × 0.08 m, lower ends at the
// end-effector height, closing along world x, inner gap g = p·g_max with g_max = 0.11 m). The palm is held by a
// servo constraint to the world on x, y, z (speed 0.5 m/s, force ≤ 20 N), each finger by a servo slider to the
// palm (speed 0.25 m/s, squeeze force ≤ 5 N), so the gripper is moved *through the physics*: it pushes the movable
// block, is stopped by the fixed one, and produces contacts with both (dynamic bodies collide with static ones).
// A step (§5.4): target = clip(p_ee + 0.05·(a_x, a_y, a_z), workspace); up to 100 sub-steps until within 1e-3 m;
// the fingers towards p = (a_p + 1)/2 for up to 100 sub-steps until the opening is within 1e-3 or makes no progress
// for 3 sub-steps (blocked); the
// command stays in force, so a gripped block stays squeezed (the reference re-targets its position-controlled
// fingers slightly tighter than achieved for the same purpose). A block
// is held when it has ≥ 2 contact points with the gripper whose normals are near-horizontal (|n_z| < 0.3); the
// movable block, when held with a closing command, is attached rigidly to the palm (carried) until the gripper
// opens; the fixed block never is, so lifting while closed on it slides the fingers off. Success (reward 1, the
// episode ends): holding the movable block with p_ee,z > 0.08. A block that is not held with its centre outside
// the workspace box ends the episode with 0. Truncation at 50 steps.
//
// Departures (docs/domains.md §5): the gripper's geometry and drives are the project's; the world is rebuilt at
// every reset, so that an episode depends only on its seed; the heightmap is computed by exact ray–box
// intersection (cosil/envs/block_picking_view.hpp), which equals Bullet's ray test on these boxes (tested; with
// the GJK ray cast — Bullet's default sub-simplex cast reads a box's flat top up to 5 mm too high).
#pragma once

#include <BulletCollision/NarrowPhaseCollision/btRaycastCallback.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "cosil/core/concepts.hpp"
#include "cosil/core/error.hpp"
#include "cosil/envs/block_picking_view.hpp"
#include "cosil/train/defaults.hpp"

namespace cosil::bullet {

namespace bp = cosil::envs::block_picking;

struct BlockPickingOptions {
  bp::DepthMapping depth = bp::DepthMapping::reference;
  /// Sim-to-real noise (§5.2, off by default): per-block xy noise U(±0.01) m and yaw U(±0.15) rad at reset, and a
  /// fresh Perlin field of this amplitude on every depth image (bp::perlin; 0 = none).
  bool noise = false;
  double perlin_amplitude = 0.005;
  int perlin_cells = 6;
};

class BlockPicking {
 public:
  using ActionSpace = Box<4>;  ///< (a_p, a_x, a_y, a_z): opening p = (a_p + 1)/2, motion 0.05·(a_x, a_y, a_z) m
  using ObservationSpace = bp::ObservationSpace;  ///< 84×84×3 floats, packed in the replay buffer
  using Observation = ObservationSpace::Observation;
  /// The expert's input: the movable block's centre, the end effector, the holding flag.
  struct State {
    std::array<float, 3> block{}, ee{};
    bool holding = false;
    float opening = 1.0f;  ///< achieved opening ratio
    int slot = 0;          ///< the movable block's slot: 0 = A (y = 0.12), 1 = B (y = 0)
    /// [block x, y, z, ee x, y, z, holding, opening, movable in A]: what an asymmetric critic reads.
    std::array<float, 9> features() const {
      return {block[0], block[1], block[2], ee[0], ee[1], ee[2], holding ? 1.0f : 0.0f, opening, slot == 0 ? 1.0f : 0.0f};
    }
  };

  // §5.1
  static constexpr int limit = 50;
  static constexpr double dt = 1.0 / 240.0, gravity = -10.0, block_half = 0.025, movable_mass = 0.02;
  static constexpr double friction = 1.0, ground_stiffness = 3000.0, ground_damping = 100.0, body_damping = 0.04;
  static constexpr std::array<double, 2> slot_a{0.5, 0.12}, slot_b{0.5, 0.0};
  static constexpr std::array<double, 3> ee_start{0.5, 0.0, 0.2};
  static constexpr double max_move = 0.05;
  // §5.8, the project's gripper
  static constexpr double g_max = 0.11, finger_half_x = 0.005, finger_half_z = 0.04, palm_half_z = 0.05, palm_half_xy = 0.025;
  static constexpr double palm_mass = 0.1, finger_mass = 0.05;
  static constexpr double palm_speed = 1.0, palm_force = 20.0, finger_speed = 0.5, finger_force = 5.0;
  static constexpr int max_substeps = 100;
  static constexpr double move_tolerance = 1e-3, finger_tolerance = 1e-3, holding_normal = 0.3;
  static constexpr double success_height = 0.08;

  /// §4.2: 2000 iterations (100,250 steps), ρ 0.2, γ 0.99, lr 3e-4, α lr 1e-3, evaluation every 4 iterations over
  /// 10 episodes, D̄ = 0.1 (no usable reference value [D14]); the CNNs 128 wide, the action embedding 16, a replay
  /// of 1e5 transitions.
  static constexpr PaperDefaults paper_defaults{.iterations = 2000, .updates_per_step = 0.2, .gamma = 0.99, .lr = 3e-4,
                                                .alpha_lr = 1e-3, .eval_interval = 4, .eval_episodes = 10,
                                                .target_divergence = 0.1, .observation_embedding = 128,
                                                .action_embedding = 16, .replay_capacity = 100'000};

  explicit BlockPicking(BlockPickingOptions options = {}) : options_(options) {
    require(options.perlin_amplitude >= 0 && std::isfinite(options.perlin_amplitude), "perlin_amplitude", options.perlin_amplitude,
            "must be finite and >= 0");
    require(options.perlin_cells >= 1 && options.perlin_cells <= bp::image, "perlin_cells", options.perlin_cells, "must be in [1, 84]");
  }
  BlockPicking(BlockPicking&&) noexcept = default;
  BlockPicking& operator=(BlockPicking&&) noexcept = default;

  int episode_limit() const { return limit; }

  /// §5.2: a new world, the gripper at (0.5, 0, 0.2) fully open, the movable block in slot A or B (½ each).
  Observation reset(Rng& rng) {
    slot_ = static_cast<int>(rng.below(2));
    std::array<std::array<double, 3>, 2> pose{};  // x, y, yaw per slot (A, B)
    pose[0] = {slot_a[0], slot_a[1], 0.0};
    pose[1] = {slot_b[0], slot_b[1], 0.0};
    if (options_.noise)
      for (auto& p : pose) {
        p[0] += rng.uniform(-0.01, 0.01);
        p[1] += rng.uniform(-0.01, 0.01);
        p[2] = rng.uniform(-0.15, 0.15);
      }
    noise_rng_ = rng.split();
    world_.reset();  // its bodies go back to the configuration's pools before the new world takes from them
    if (!collision_config_) collision_config_ = std::make_unique<btDefaultCollisionConfiguration>();
    world_ = std::make_unique<World>(*collision_config_, pose, slot_);
    t_ = 0;
    holding_ = false;
    last_reward_ = 0.0;
    return observe();
  }

  /// §5.4 and §5.5.
  Step<Observation> step(const typename ActionSpace::Action& action) {
    require(world_ != nullptr, "BlockPicking::step", "before reset", "call reset() first");
    for (const float v : action) require(std::isfinite(v), "Block-Picking action", v, "must be finite");
    const auto a = ActionSpace::clip(action);
    World& w = *world_;
    // 1–2. move the end effector towards the clipped target
    const std::array<double, 3> ee = w.ee();
    std::array<double, 3> target{std::clamp(ee[0] + max_move * a[1], bp::x_min, bp::x_max),
                                 std::clamp(ee[1] + max_move * a[2], bp::y_min, bp::y_max),
                                 std::clamp(ee[2] + max_move * a[3], bp::z_min, bp::z_max)};
    w.set_palm_target(target);
    for (int k = 0; k < max_substeps; ++k) {
      w.substep();
      const auto p = w.ee();
      if (std::hypot(p[0] - target[0], p[1] - target[1], p[2] - target[2]) < move_tolerance) break;
    }
    // 3. the fingers towards the commanded opening; the command stays in force, so a block between the fingers
    //    stays squeezed (with at most finger_force) while the gripper moves on
    const double p = (static_cast<double>(a[0]) + 1.0) / 2.0;
    if (p * g_max > w.gap() + finger_tolerance) w.detach();  // opening: let go of a carried block
    w.set_gap_target(p * g_max);
    double previous = w.gap();
    int stalled = 0;
    for (int k = 0; k < max_substeps; ++k) {
      if (std::abs(w.gap() - p * g_max) < finger_tolerance) break;
      w.substep();
      const double g = w.gap();
      // blocked (by a block between the fingers): no progress towards the command for 3 sub-steps
      const bool progress = p * g_max < previous ? g < previous - 1e-5 : g > previous + 1e-5;
      stalled = progress ? 0 : stalled + 1;
      previous = g;
      if (stalled >= 3) break;
    }
    // 4. holding: the first block with ≥ 2 near-horizontal contacts with the gripper
    const int held = w.held_block(holding_normal);
    holding_ = held >= 0;
    const bool holding_movable = held == w.movable_index();
    if (holding_movable && p * g_max <= w.gap() + finger_tolerance) w.attach();
    if (!holding_movable) w.detach();
    ++t_;
    // 5–6. reward, termination
    bool valid = true;
    for (int b = 0; b < 2; ++b) {
      if (b == held) continue;
      const auto c = w.block_centre(b);
      valid = valid && c[0] > bp::x_min && c[0] < bp::x_max && c[1] > bp::y_min && c[1] < bp::y_max && c[2] > bp::z_min && c[2] < bp::z_max;
    }
    const bool success = valid && holding_movable && w.ee()[2] > success_height;
    const bool terminated = !valid || success;
    last_reward_ = success ? 1.0 : 0.0;
    Step<Observation> st;
    st.observation = observe();
    st.reward = last_reward_;
    st.terminated = terminated;
    st.truncated = !terminated && t_ >= limit;
    st.success = success;
    return st;
  }

  State state() const {
    State s;
    if (!world_) return s;
    const auto b = world_->block_centre(world_->movable_index()), e = world_->ee();
    for (int k = 0; k < 3; ++k) s.block[k] = static_cast<float>(b[k]), s.ee[k] = static_cast<float>(e[k]);
    s.holding = holding_;
    s.opening = static_cast<float>(world_->gap() / g_max);
    s.slot = slot_;
    return s;
  }

  // ---- for tests and the benchmark ----------------------------------------------------------------------
  std::array<double, 3> end_effector() const { return world_->ee(); }
  std::array<double, 3> block_centre(int slot) const { return world_->block_centre(slot); }
  int movable_slot() const { return slot_; }
  bool holding() const { return holding_; }
  double opening() const { return world_->gap() / g_max; }
  /// Bullet's own ray test from (x, y, c) down to the ground, ignoring the gripper: the height hit (0: the ground).
  double bullet_ray_height(double x, double y, double c) const { return world_->ray_height(x, y, c); }
  /// The blocks as the renderer sees them.
  std::vector<bp::OrientedBox> blocks() const { return {world_->box(0), world_->box(1)}; }

 private:
  /// One Bullet world and its bodies; owned through a unique_ptr so that the environment can move.
  class World {
   public:
    static constexpr int gripper_group = 1 << 6;

    World(btDefaultCollisionConfiguration& config, const std::array<std::array<double, 3>, 2>& pose, int movable) : movable_(movable) {
      dispatcher_ = std::make_unique<btCollisionDispatcher>(&config);
      world_ = std::make_unique<btDiscreteDynamicsWorld>(dispatcher_.get(), &broadphase_, &solver_, &config);
      world_->setGravity(btVector3(0, 0, static_cast<btScalar>(gravity)));
      btContactSolverInfo& info = world_->getSolverInfo();
      info.m_numIterations = 50;
      info.m_leastSquaresResidualThreshold = 1e-7f;
      // the ground
      ground_shape_ = std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), 0);
      ground_ = make_body(ground_shape_.get(), 0.0, {0, 0, 0}, 0.0, btVector3(0, 0, 0));
      ground_->setRestitution(0);
      ground_->setFriction(static_cast<btScalar>(friction));
      ground_->setContactStiffnessAndDamping(static_cast<btScalar>(ground_stiffness), static_cast<btScalar>(ground_damping));
      world_->addRigidBody(ground_.get());
      // the blocks: slot A first, then slot B (the reference's object order)
      block_shape_ = std::make_unique<btBoxShape>(btVector3(block_half, block_half, block_half));
      block_shape_->setMargin(0.001f);
      for (int b = 0; b < 2; ++b) {
        const bool is_movable = b == movable_;
        auto& body = blocks_[static_cast<std::size_t>(b)];
        body = make_body(block_shape_.get(), is_movable ? movable_mass : 0.0, {pose[b][0], pose[b][1], block_half}, pose[b][2],
                         btVector3(1, 1, 1));
        body->setFriction(static_cast<btScalar>(friction));
        body->setRollingFriction(0);
        body->setRestitution(0);
        body->setDamping(static_cast<btScalar>(body_damping), static_cast<btScalar>(body_damping));
        if (is_movable) body->setActivationState(DISABLE_DEACTIVATION);
        world_->addRigidBody(body.get());
      }
      // the gripper
      palm_shape_ = std::make_unique<btBoxShape>(btVector3(palm_half_xy, palm_half_xy, palm_half_z));
      finger_shape_ = std::make_unique<btBoxShape>(btVector3(finger_half_x, finger_half_x, finger_half_z));
      palm_shape_->setMargin(0.001f);
      finger_shape_->setMargin(0.001f);
      const double palm_z = ee_start[2] + 2 * finger_half_z + palm_half_z;
      palm_ = make_body(palm_shape_.get(), palm_mass, {ee_start[0], ee_start[1], palm_z}, 0.0, btVector3(0, 0, 0));
      add_gripper_body(*palm_);
      for (int f = 0; f < 2; ++f) {
        const double side = f == 0 ? -1.0 : 1.0, x = ee_start[0] + side * (g_max / 2 + finger_half_x);
        auto& finger = fingers_[static_cast<std::size_t>(f)];
        finger = make_body(finger_shape_.get(), finger_mass, {x, ee_start[1], ee_start[2] + finger_half_z}, 0.0, btVector3(0, 0, 0));
        finger->setFriction(static_cast<btScalar>(friction));
        add_gripper_body(*finger);
        // a slider along x to the palm, every other degree of freedom locked; a servo drives the offset
        btTransform in_palm, in_finger;
        in_palm.setIdentity();
        in_palm.setOrigin(btVector3(0, 0, static_cast<btScalar>(-(2 * finger_half_z + palm_half_z) + finger_half_z)));
        in_finger.setIdentity();
        auto joint = std::make_unique<btGeneric6DofSpring2Constraint>(*palm_, *finger, in_palm, in_finger);
        const double inner = finger_half_x, outer = g_max / 2 + finger_half_x;
        joint->setLinearLowerLimit(btVector3(static_cast<btScalar>(f == 0 ? -outer : inner), 0, 0));
        joint->setLinearUpperLimit(btVector3(static_cast<btScalar>(f == 0 ? -inner : outer), 0, 0));
        joint->setAngularLowerLimit(btVector3(0, 0, 0));
        joint->setAngularUpperLimit(btVector3(0, 0, 0));
        joint->enableMotor(0, true);
        joint->setServo(0, true);
        joint->setTargetVelocity(0, static_cast<btScalar>(finger_speed));
        joint->setMaxMotorForce(0, static_cast<btScalar>(finger_force));
        joint->setServoTarget(0, static_cast<btScalar>(side * outer));
        world_->addConstraint(joint.get(), /*disableCollisionsBetweenLinkedBodies=*/true);
        finger_joints_[static_cast<std::size_t>(f)] = std::move(joint);
      }
      // the palm: a servo on each axis to a world frame, rotation locked
      btTransform in_palm;
      in_palm.setIdentity();
      drive_ = std::make_unique<btGeneric6DofSpring2Constraint>(*palm_, in_palm);
      drive_->setLinearLowerLimit(btVector3(1, 1, 1));  // lower > upper: free
      drive_->setLinearUpperLimit(btVector3(-1, -1, -1));
      drive_->setAngularLowerLimit(btVector3(0, 0, 0));
      drive_->setAngularUpperLimit(btVector3(0, 0, 0));
      for (int k = 0; k < 3; ++k) {
        drive_->enableMotor(k, true);
        drive_->setServo(k, true);
        drive_->setTargetVelocity(k, static_cast<btScalar>(palm_speed));
        drive_->setMaxMotorForce(k, static_cast<btScalar>(palm_force));
      }
      world_->addConstraint(drive_.get());
      set_palm_target(ee_start);
    }

    ~World() {
      if (attachment_) world_->removeConstraint(attachment_.get());
      world_->removeConstraint(drive_.get());
      for (auto& j : finger_joints_) world_->removeConstraint(j.get());
      for (btRigidBody* b : {palm_.get(), fingers_[0].get(), fingers_[1].get(), blocks_[0].get(), blocks_[1].get(), ground_.get()})
        world_->removeRigidBody(b);
    }
    World(const World&) = delete;
    World& operator=(const World&) = delete;

    int movable_index() const { return movable_; }

    void substep() { world_->stepSimulation(static_cast<btScalar>(dt), 0); }

    /// The end effector: the point between the fingers' lower ends, below the palm's centre.
    std::array<double, 3> ee() const {
      const btVector3 p = palm_->getCenterOfMassPosition();
      return {p.x(), p.y(), p.z() - 2 * finger_half_z - palm_half_z};
    }
    void set_palm_target(const std::array<double, 3>& ee_target) {
      // the servo's world frame is the palm's start pose (the one-body constraint's frame): targets are offsets
      drive_->setServoTarget(0, static_cast<btScalar>(ee_target[0] - ee_start[0]));
      drive_->setServoTarget(1, static_cast<btScalar>(ee_target[1] - ee_start[1]));
      drive_->setServoTarget(2, static_cast<btScalar>(ee_target[2] - ee_start[2]));
    }
    /// The inner gap between the finger pads.
    double gap() const {
      return static_cast<double>(fingers_[1]->getCenterOfMassPosition().x() - fingers_[0]->getCenterOfMassPosition().x()) - 2 * finger_half_x;
    }
    void set_gap_target(double gap) {
      const double offset = gap / 2 + finger_half_x;
      finger_joints_[0]->setServoTarget(0, static_cast<btScalar>(-offset));
      finger_joints_[1]->setServoTarget(0, static_cast<btScalar>(offset));
    }
    std::array<double, 3> block_centre(int b) const {
      const btVector3 p = blocks_[static_cast<std::size_t>(b)]->getCenterOfMassPosition();
      return {p.x(), p.y(), p.z()};
    }
    bp::OrientedBox box(int b) const {
      const btTransform& t = blocks_[static_cast<std::size_t>(b)]->getWorldTransform();
      bp::OrientedBox o;
      for (int k = 0; k < 3; ++k) {
        o.centre[static_cast<std::size_t>(k)] = t.getOrigin()[k];
        o.half[static_cast<std::size_t>(k)] = block_half;
        for (int r = 0; r < 3; ++r) o.axes[static_cast<std::size_t>(k)][static_cast<std::size_t>(r)] = t.getBasis()[r][k];
      }
      return o;
    }
    /// The first block (slot A, then B) with at least 2 contact points with the gripper whose normals are
    /// near-horizontal (|n_z| < threshold); −1 when none.
    int held_block(double threshold) const {
      std::array<int, 2> count{};
      const int m = dispatcher_->getNumManifolds();
      for (int i = 0; i < m; ++i) {
        const btPersistentManifold* mf = dispatcher_->getManifoldByIndexInternal(i);
        const auto* a = mf->getBody0();
        const auto* b = mf->getBody1();
        for (int blk = 0; blk < 2; ++blk) {
          const btCollisionObject* block = blocks_[static_cast<std::size_t>(blk)].get();
          const btCollisionObject* other = a == block ? b : b == block ? a : nullptr;
          if (other == nullptr || !is_gripper(other)) continue;
          for (int k = 0; k < mf->getNumContacts(); ++k) {
            const btManifoldPoint& pt = mf->getContactPoint(k);
            if (pt.getDistance() <= 1e-3f && std::abs(pt.m_normalWorldOnB.z()) < threshold) ++count[static_cast<std::size_t>(blk)];
          }
        }
      }
      for (int blk = 0; blk < 2; ++blk)
        if (count[static_cast<std::size_t>(blk)] >= 2) return blk;
      return -1;
    }
    /// Carries the movable block with the palm (once: a block already carried stays as it is).
    void attach() {
      if (attachment_) return;
      btRigidBody& block = *blocks_[static_cast<std::size_t>(movable_)];
      const btTransform in_palm = palm_->getWorldTransform().inverse() * block.getWorldTransform();
      btTransform in_block;
      in_block.setIdentity();
      attachment_ = std::make_unique<btFixedConstraint>(*palm_, block, in_palm, in_block);
      world_->addConstraint(attachment_.get(), true);
    }
    /// Lets the carried block go (nothing when none is).
    void detach() {
      if (!attachment_) return;
      world_->removeConstraint(attachment_.get());
      attachment_.reset();
    }
    double ray_height(double x, double y, double c) const {
      const btVector3 from(static_cast<btScalar>(x), static_cast<btScalar>(y), static_cast<btScalar>(c)), to(from.x(), from.y(), -0.01f);
      btCollisionWorld::ClosestRayResultCallback hit(from, to);
      hit.m_collisionFilterGroup = btBroadphaseProxy::DefaultFilter;
      hit.m_collisionFilterMask = btBroadphaseProxy::AllFilter & ~gripper_group;
      hit.m_flags |= btTriangleRaycastCallback::kF_UseGjkConvexCastRaytest;  // the default sub-simplex cast is mm-inexact on boxes
      world_->rayTest(from, to, hit);
      return hit.hasHit() ? std::max(0.0, static_cast<double>(hit.m_hitPointWorld.z())) : 0.0;
    }

   private:
    std::unique_ptr<btRigidBody> make_body(btCollisionShape* shape, double mass, const std::array<double, 3>& at, double yaw,
                                           const btVector3& inertia) {
      btTransform t;
      t.setIdentity();
      t.setOrigin(btVector3(static_cast<btScalar>(at[0]), static_cast<btScalar>(at[1]), static_cast<btScalar>(at[2])));
      t.setRotation(btQuaternion(btVector3(0, 0, 1), static_cast<btScalar>(yaw)));
      motion_states_.push_back(std::make_unique<btDefaultMotionState>(t));
      btRigidBody::btRigidBodyConstructionInfo info(static_cast<btScalar>(mass), motion_states_.back().get(), shape,
                                                    mass > 0 ? inertia : btVector3(0, 0, 0));
      return std::make_unique<btRigidBody>(info);
    }
    void add_gripper_body(btRigidBody& body) {
      body.setFlags(body.getFlags() | BT_DISABLE_WORLD_GRAVITY);
      body.setGravity(btVector3(0, 0, 0));
      body.setAngularFactor(0);
      body.setActivationState(DISABLE_DEACTIVATION);
      world_->addRigidBody(&body, gripper_group, btBroadphaseProxy::AllFilter);
      body.setGravity(btVector3(0, 0, 0));  // addRigidBody applies the world's gravity unless the flag is set
    }
    bool is_gripper(const btCollisionObject* o) const { return o == palm_.get() || o == fingers_[0].get() || o == fingers_[1].get(); }

    int movable_;
    std::unique_ptr<btCollisionDispatcher> dispatcher_;
    btDbvtBroadphase broadphase_;
    btSequentialImpulseConstraintSolver solver_;
    std::unique_ptr<btDiscreteDynamicsWorld> world_;
    std::vector<std::unique_ptr<btDefaultMotionState>> motion_states_;
    std::unique_ptr<btCollisionShape> ground_shape_;
    std::unique_ptr<btBoxShape> block_shape_, palm_shape_, finger_shape_;
    std::unique_ptr<btRigidBody> ground_, palm_;
    std::array<std::unique_ptr<btRigidBody>, 2> blocks_, fingers_;
    std::array<std::unique_ptr<btGeneric6DofSpring2Constraint>, 2> finger_joints_;
    std::unique_ptr<btGeneric6DofSpring2Constraint> drive_;
    std::unique_ptr<btFixedConstraint> attachment_;
  };

  Observation observe() {
    bp::View v;
    v.blocks = blocks();
    v.ee = world_->ee();
    v.open_ratio = std::clamp(world_->gap() / g_max, 0.0, 1.0);
    v.holding = holding_;
    v.last_reward = last_reward_;
    Observation obs;
    bp::render(v, options_.depth, bp::DepthNoise{options_.noise ? options_.perlin_amplitude : 0.0, options_.perlin_cells}, noise_rng_, obs);
    return obs;
  }

  BlockPickingOptions options_;
  // the collision configuration (Bullet's memory pools, ≈ 0.5 ms to build) outlives the world rebuilt at every reset
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config_;
  std::unique_ptr<World> world_;
  Rng noise_rng_;
  int slot_ = 0, t_ = 0;
  bool holding_ = false;
  double last_reward_ = 0.0;
};

/// The state expert, the reference's planner (§5.7): towards the movable block's centre, at most 5 cm per axis, open
/// until within 5 cm on every axis, then closed; once holding, closed and lifting 5 cm per step.
struct BlockPickingExpert {
  BlockPicking::ActionSpace::Action operator()(const BlockPicking::State& s) const {
    constexpr double step = BlockPicking::max_move;
    if (s.holding) return {-1.0f, 0.0f, 0.0f, 1.0f};
    std::array<double, 3> diff{};
    for (int k = 0; k < 3; ++k) diff[static_cast<std::size_t>(k)] = static_cast<double>(s.block[static_cast<std::size_t>(k)]) - static_cast<double>(s.ee[static_cast<std::size_t>(k)]);
    const bool near = std::abs(diff[0]) < step && std::abs(diff[1]) < step && std::abs(diff[2]) < step;
    BlockPicking::ActionSpace::Action a{near ? -1.0f : 1.0f, 0.0f, 0.0f, 0.0f};
    for (int k = 0; k < 3; ++k) a[static_cast<std::size_t>(k + 1)] = static_cast<float>(std::clamp(diff[static_cast<std::size_t>(k)], -step, step) / step);
    return a;
  }
};

/// Block-Picking with the sim-to-real noise on (BlockPickingOptions::noise, §5.2), the environment of the paper's
/// training for the real robot, as a type of its own: default-constructible with the noise, so that the program
/// (`cosil train --domain block-picking-sim2real`, or `--domain block-picking --sim2real`), its run.cfg and the
/// evaluation's extra environments all get the noisy one. The expert is BlockPickingExpert.
class BlockPickingSim2Real : public BlockPicking {
 public:
  BlockPickingSim2Real() : BlockPicking(BlockPickingOptions{.noise = true}) {}
};

static_assert(PrivilegedEnv<BlockPicking>);
static_assert(Expert<BlockPickingExpert, BlockPicking>);
static_assert(PrivilegedEnv<BlockPickingSim2Real>);
static_assert(Expert<BlockPickingExpert, BlockPickingSim2Real>);

}  // namespace cosil::bullet
