// The stages of one tick (engine/loop/stage_*.cpp), in the order step_session calls them, and the
// physical side of a session they share. Internal to the loop: the server sees SessionData only.
#pragma once

#include <memory>
#include <random>

#include "engine/control/control.hpp"
#include "engine/driver/simulation.hpp"
#include "engine/loop/session.hpp"
#include "engine/world/world.hpp"

namespace graspd::engine {

/// The physical side of a session: the ODE world, the sensor models and the arm's commands.
struct PhysicsData {
  std::unique_ptr<World> world;
  WorldState state;
  std::mt19937_64 rng;
  VisionState vision;
  VisionMeasurement frame;
  ObjectEstimate estimate;
  TactileScratch tactile_scratch;
  KinematicsData true_kin;      ///< the robot as simulated (for the camera's occlusion and the truth)
  KinematicsData measured_kin;  ///< the robot as the encoders tell
  ArmIkData ik;
  Eigen::VectorXd q_target;     ///< servo targets, every dof
  Eigen::VectorXd q_target_previous;
  Eigen::VectorXd qd_target;    ///< target velocities, every dof
  Eigen::VectorXd gravity_ff;
  Pose measured_palm_previous;
  Vec6 palm_motion = Vec6::Zero();     ///< measured palm displacement of the last tick (at the palm origin)
  HandConfiguration at_measured_palm;  ///< planner scratch: the measured palm and fingers
  Eigen::VectorXd theta_before;        ///< scratch: measured fingers before the planner's step
  Pose prior_world_T_object;           ///< what is believed before the first camera frame
  Eigen::VectorXd q_servo;             ///< the servo's targets: q_target without the force-controlled directions
  std::unique_ptr<SimulationDriver> sim_driver;  ///< the world as a driver (unless on a robot)
};

/// The model's object of the session.
inline const ObjectModel& session_object(const Model& model, const SessionData& d) {
  return model.objects[static_cast<std::size_t>(d.setup.object)];
}

/// The scenario's scripted actions due this tick: object jumps, belief shifts, pushes.
void run_script(const Model& model, SessionData& d);
/// The driver's read through the safety layer; in simulation the truth and the camera's capture.
void sense(const Model& model, SessionData& d);
/// The believed object pose: the truth plus the belief offset (kinematic), or the estimator's
/// prediction (free or carried), vision and tactile correction (physical).
void estimate(const Model& model, SessionData& d);
/// Touch events and the grasp controller's phase machine; the in-hand truth metrics.
void update_phase(const Model& model, SessionData& d);
/// Eqn (28): the grasp target (virtual object), the controller's targets, the planner step.
void plan(const Model& model, SessionData& d);
/// The command: arm IK, finger targets, the grip-force loop, through the safety layer to the
/// driver (physical); the truth contacts.
void control(const Model& model, SessionData& d);
/// Disturbances, the physics step (or the kinematic object), the clock; true on a numerical fault.
bool actuate(const Model& model, SessionData& d);
/// One recording row from the recording schema.
void record(const Model& model, SessionData& d);
/// Reports a numerical fault and starts the session again from its setup (time goes on).
void recover_from_fault(const Model& model, SessionData& d);

/// Hands every disturbance due this tick to `apply` (impulses once, forces while they last),
/// books the total as disturbance_force_N, and forgets the finished ones.
template <class F>
void consume_disturbances(SessionData& d, double dt, F&& apply) {
  d.disturbance_force_N.setZero();
  for (std::size_t i = 0; i < d.disturbance_count;) {
    const Disturbance& dist = d.disturbances[i];
    if (dist.impulse || d.t_s < dist.until_s) {
      apply(dist);
      d.disturbance_force_N += dist.impulse ? Vec3(dist.vector / dt) : dist.vector;
    }
    if (dist.impulse || d.t_s >= dist.until_s) d.disturbances[i] = d.disturbances[--d.disturbance_count];
    else ++i;
  }
}

}  // namespace graspd::engine
