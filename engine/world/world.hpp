// The physical world of graspd: the robot, the object and the table as an ODE 0.16 (double
// precision) simulation, built once from the immutable Model. One World per session; it owns
// every ODE object, allocates everything in its constructor, and a step allocates nothing.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "engine/math/se3.hpp"
#include "engine/model/model.hpp"
#include "engine/model/params.hpp"
#include "engine/model/posture.hpp"  // home_joint_positions_rad: where reset starts the robot
#include "engine/sensors/pad_contact.hpp"  // PadContactReading, shared with the tactile model

namespace graspd::engine {

/// The state of the world after a step (or a reset).
struct WorldState {
  Eigen::VectorXd joint_position_rad;    ///< every robot dof, RobotModel::dof_joints order (m for prismatic)
  Eigen::VectorXd joint_velocity_rad_s;  ///< rad/s (m/s for prismatic)
  Eigen::VectorXd joint_torque_Nm;       ///< the applied joint torque (N for prismatic), after clamping
  Pose world_T_object;                   ///< object frame (origin at its centre of gravity) in the world
  Vec6 object_twist = Vec6::Zero();      ///< (v of the centre of gravity, w), world frame, m/s and rad/s
  std::vector<PadContactReading> pads;   ///< one per Model pad (HandModel::pads order)
  bool object_on_table = false;          ///< any object-table contact during the last step
  int contact_count = 0;                 ///< every contact of the last step
};

/// Sizes `state` for `model` so that World::read allocates nothing.
void resize_world_state(const Model& model, WorldState& state);

/// Mass properties of the ODE body that carries a link (links merged by fixed joints share one).
struct BodyMassProperties {
  double mass_kg = 0.0;
  Vec3 com_world_m = Vec3::Zero();
  Mat3 inertia_world_kg_m2 = Mat3::Zero();  ///< about the centre of mass, world axes
};

/// An ODE world for one session. Every robot link with mass is a body (links on fixed joints
/// are merged into their parent's body), every movable joint a hinge or slider with the URDF
/// limits, the root is kinematic (fixed in the world at Model::world_T_robot_base). The object
/// is one free body; the table a static box. Contacts: object-table, object-hand, hand-table,
/// arm-table (none between robot links). Not thread-safe: step it from one thread at a time
/// (any thread; ODE's per-thread data is set up at the first step on a new thread). Stepped
/// alone it is deterministic; worlds stepped concurrently share ODE's random seed (see step).
class World {
 public:
  /// Contacts per step are capped at this many (the arrays are fixed).
  static constexpr int kMaxContacts = 256;

  /// Throws std::invalid_argument for a null model or an object index out of range.
  World(std::shared_ptr<const Model> model, int object_index, const Params& params);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Places the robot at `joint_position_rad` (every dof, clamped into the joint limits) and the
  /// object at `world_T_object`; every velocity, force, pending impulse and torque is zeroed, and
  /// the solver's random sequence restarts (the same commands then give the same trajectory).
  void reset(const Eigen::VectorXd& joint_position_rad, const Pose& world_T_object);
  /// Torque (N m, or N for prismatic joints) per dof, held until changed; clamped to the URDF
  /// effort limits (a limit <= 0 means unlimited), non-finite values become 0.
  void set_joint_torques(const Eigen::VectorXd& torque_Nm);
  /// A force on the object at a world point, for the next step only.
  void add_object_force(const Vec3& force_N, const Vec3& point_world_m);
  /// An impulse at a world point, applied as a change of momentum during the next step
  /// (a force impulse/dt, so the contacts take their share).
  void add_object_impulse(const Vec3& impulse_N_s, const Vec3& point_world_m);
  /// Moves the object to a pose and twist (v of the centre of gravity, w; world frame).
  void set_object_pose(const Pose& world_T_object, const Vec6& twist);
  /// Gravity, friction, contact softness, iterations and contacts per pair, effective at the next step.
  void set_params(const Params& params);
  /// Collision detection, then one dWorldQuickStep of `dt_s`. A world that is not finite() is
  /// left as it is (ODE aborts the process on non-finite states): reset() it.
  void step(double dt_s);
  /// The current state; allocates nothing when `out` was sized by resize_world_state.
  void read(WorldState& out) const;
  /// Every body's pose and velocity are finite, |v| < 100 m/s and |w| < 1000 rad/s.
  bool finite() const;

  /// The pose of a robot link as simulated (its body's pose times the link offset).
  Pose world_T_link(int link) const;
  /// Mass properties of the body carrying `link`, read back from ODE.
  BodyMassProperties link_body_mass(int link) const;
  /// Mass properties of the object body, read back from ODE.
  BodyMassProperties object_body_mass() const;
  /// Contacts ODE produced with a NaN or non-unit normal (dropped, counted) since construction.
  long invalid_contact_count() const;
  /// Number of ODE bodies (robot and object).
  int body_count() const;
  const Model& model() const;
  int object_index() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Why an object counts as lost (see object_lost).
enum class ObjectLoss {
  None,              ///< on the table, in the hand, or on its way between them
  BelowTable,        ///< its centre is below the table top by more than its bounding radius
  OutsideWorkspace,  ///< its centre is off the table's footprint by more than its bounding
                     ///< radius, or higher than kWorkspaceHeight_m above the table top
};

/// Height above the table top that still counts as the workspace (m).
inline constexpr double kWorkspaceHeight_m = 1.5;

/// Whether the object is lost: off the table and out of the hand (`in_hand`: the loop's own
/// judgement, e.g. pads touching it). The object's size is its bounding radius. Allocation free;
/// the loop may call it every tick.
ObjectLoss object_lost(const Model& model, int object, const Pose& world_T_object, bool in_hand);

/// "below_table", "outside_workspace" (or "none"): for events and summaries.
const char* object_loss_name(ObjectLoss loss);

}  // namespace graspd::engine
