// The grasp planner, Eqns (21), (22), (27)-(29): one step of
//   q_{k+1} = q_k + beta lambda_k,
//   lambda_k = -gamma_c G^+ M_l l - gamma_g (I - G^+ G) d eps_grasp/dq + V_c^q dc,
// with q = (theta, p) in dimensionless units: finger joints in rad, palm translation divided by
// params.length_scale_m, palm rotation in rad.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "engine/grasp/evaluation.hpp"

namespace graspd::engine {

/// The hand parameter q: palm pose and finger joints.
struct HandConfiguration {
  Pose world_T_palm;
  Eigen::VectorXd theta_rad;  ///< HandModel::finger_dofs order
};

/// A sphere covering part of a hand link's collision geometry: the link-clearance task keeps it
/// off the object. Built from the URDF collision shapes of the palm and the finger links.
struct ClearanceSphere {
  int link = -1;
  Vec3 centre_link_m = Vec3::Zero();
  double radius_m = 0.0;
  std::uint32_t columns = 0;   ///< bit c: theta column c moves it
};

/// The most rows the link-clearance task takes in one step (the closest spheres).
inline constexpr int kMaxClearanceRows = 12;
/// The most columns of q (finger joints + 6) the planner supports.
inline constexpr int kMaxPlannerColumns = 32;
using ClearanceMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxClearanceRows,
                                      kMaxPlannerColumns>;
using ClearanceSquare = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxClearanceRows,
                                      kMaxClearanceRows>;
using ClearanceVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxClearanceRows, 1>;

/// Everything the planner computes and needs per session, sized once (`resize_planner`).
struct PlannerData {
  KinematicsData kin;        ///< at the current q
  KinematicsData probe_kin;  ///< for gradient probes
  KinematicsData kin_at_q;   ///< the FK at q the probes return to
  ContactState contacts;
  ContactState probe_contacts;
  ContactState base_contacts;  ///< contacts at q, the starting point of every probe
  std::vector<std::vector<int>> joints_below_theta;  ///< per theta column: the joints it moves
  std::vector<std::vector<int>> pads_below_theta;    ///< per theta column: the pads it moves
  std::vector<std::uint32_t> column_subtree;  ///< per theta column j: bit d when column d's joint is in j's subtree
  Eigen::MatrixXd surface_jacobian;  ///< 3 x 9 m_c: per pad d o_k / d x_k, d n_k / d x_k and d n_k / d (pad normal) (world)
  Eigen::Matrix3Xd pad_normal_partial;  ///< scratch: d eps / d (pad normal) in total (through a patch normal n_k)
  Eigen::Matrix3Xd gradient_x;       ///< scratch: d eps / d x_k in total (through o_k and n_k)
  EvaluationWorkspace eval_ws;
  Evaluation evaluation;     ///< at the current q (before the step)
  Eigen::MatrixXd G;         ///< m_c x (m_theta + 6), dimensionless columns
  Eigen::MatrixXd GGt;
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd gradient;  ///< d eps_grasp / dq (dimensionless q)
  Eigen::VectorXd contact_step, null_step, step, tmp_mc, tmp_mc2;
  Eigen::VectorXd probe_theta;
  Vec6 pending_object_twist = Vec6::Zero();  ///< compensation not yet applied (step caps)
  /// The object's contacts while the planner grasps a trailing copy (planner.trail_object): what
  /// the reported distances and eps_contact are measured against.
  ContactState object_contacts;
  /// Per pad: the contact distance to the believed object (the planner's l_k, reported): the
  /// contacts' own while no copy trails, else object_contacts'.
  Eigen::VectorXd reported_distance_m;
  Eigen::VectorXd distance_target_m;  ///< per pad: the l the contact term drives to (0, or a grip penetration < 0)
  int gradient_evaluations = 0;
  /// The null-space step's trust scale in [kMinNullStepScale, 1]: times params.null_step_decay
  /// when a step reverses the last one (the last step passed the minimum of eps_grasp along its
  /// line), times params.null_step_recovery up to 1 otherwise (docs/grasp-math.md section 7b).
  double null_step_scale = 1.0;
  Eigen::VectorXd previous_null_direction;  ///< the last tick's projected descent direction (zero: none)
  // Link clearance: a task above the contact and null-space terms, for a hand whose links are
  // solid (physical sessions); the paper's free-floating hand passes through the object.
  bool link_clearance = false;
  /// A free-floating hand (no physics) may grasp a copy that trails an object motion faster than
  /// the palm follows (planner.trail_object): nothing else keeps its pads from passing through a
  /// thin wall when the object jumps. A solid hand's pads are pushed off by the wall instead.
  bool free_hand = false;
  /// The null-space term (grasp quality) runs; a physical hand holding an object turns it off,
  /// since every finger motion it makes then rolls or slides the object in the hand.
  bool null_space = true;
  /// The null-space term descends eps_grasp scaled by 1 / max(1, eps_grasp): the paper's term
  /// where eps_grasp <= 1 and the gradient of log eps_grasp above. eps_grasp spans 1e-1 to 1e5
  /// between a good and a degenerate grasp (parallel contact normals at the start of an approach),
  /// and its raw gradient there drives the palm at its speed cap for a tenth of a second: 4 cm
  /// sideways off a cylinder, measured. A physical hand sets it; the paper's free hand does not.
  bool null_space_scaled = false;
  std::vector<ClearanceSphere> clearance_spheres;
  /// The approach obstacle's spheres: every link's, those at the pads too, and the pads as
  /// spheres of radius 0 (against the object the planner grasps, the pads are the contact term's).
  std::vector<ClearanceSphere> approach_spheres;
  /// A physical approach grasps the virtual copy while the real object stands in the hand's way:
  /// the copy comes down onto it, and fingers that wrap the copy sweep into the real object (a
  /// long-fingered hand's fingertips, below the copy's equator, hit a sphere's top and roll it
  /// away). While set, the link-clearance task also keeps every clearance sphere and every pad
  /// kApproachObstacleShare * approach.clearance_m off the object at `world_T_approach_obstacle`.
  bool approach_obstacle = false;
  Pose world_T_approach_obstacle;
  ClearanceMatrix clearance_J;        ///< rows: d(gap)/dq of the active spheres (dimensionless q)
  ClearanceVector clearance_rhs;      ///< the gap change each active row asks for this step
  ClearanceVector clearance_gap;      ///< scratch
  ClearanceSquare clearance_JJt;
  int clearance_rows = 0;             ///< active rows of the last step
  double clearance_min_gap_m = 0.0;   ///< smallest gap (sphere surface to object) of a link without pads, last step
  Eigen::VectorXd clearance_fix;      ///< scratch: n
};

/// The clearance spheres of a model's hand (palm and finger links), for PlannerData: without the
/// spheres of the links that carry pads (the contact term's business), unless `keep_pad_spheres`.
std::vector<ClearanceSphere> hand_clearance_spheres(const Model& model, bool keep_pad_spheres = false);
/// The share of approach.clearance_m that the hand keeps off the approach obstacle (the real
/// object during the approach): the pads arrive at the full clearance when the copy merges.
inline constexpr double kApproachObstacleShare = 0.5;

void resize_planner(const Model& model, PlannerData& data);

/// The smallest trust scale of the null-space step (a floor, so that it can recover).
inline constexpr double kMinNullStepScale = 1e-6;

/// Forgets what the planner carries from tick to tick (object-motion compensation still pending,
/// the distance targets, the null-space step's trust scale, the wrench margin's tracked
/// direction): the state of a new session.
void reset_planner_state(PlannerData& data);

/// FK, contacts and evaluation of configuration `q` against the object at `world_T_object`,
/// using `kin`/`contacts` as scratch. Returns the evaluation.
Evaluation evaluate_configuration(const Model& model, const Params& params, const HandConfiguration& q,
                                  const ObjectModel& object, const Pose& world_T_object, KinematicsData& kin,
                                  ContactState& contacts, EvaluationWorkspace& ws);

/// d eps_grasp / dq by central differences (object held still), into data.gradient: the
/// reference, 2 (m_theta + 6) evaluations.
void grasp_gradient(const Model& model, const Params& params, const HandConfiguration& q,
                    const ObjectModel& object, const Pose& world_T_object, PlannerData& data);

/// d eps_grasp / dq analytically (object held still), into data.gradient: one evaluation with
/// its partials by the contact quantities, the chain rule through the hand's kinematics (its
/// Jacobian and the derivative of the Jacobian), and the object surface's Jacobian d(o, n)/dx at
/// each pad (central differences of the nearest-point query, 6 per pad). Also sets
/// data.evaluation, data.contacts and data.kin at q.
void grasp_gradient_analytic(const Model& model, const Params& params, const HandConfiguration& q,
                             const ObjectModel& object, const Pose& world_T_object, PlannerData& data);

/// What one plan step did.
struct PlanStepInfo {
  bool capped = false;            ///< a step cap limited the motion
  double compensation_m = 0.0;    ///< palm translation from object-motion compensation this step
};

/// One planner step: updates `q` in place. `object_twist` is dc (base-frame twist at the object
/// origin since the last step, real plus virtual, Eqn (29)); it is applied unscaled, within the
/// step caps (what the caps hold back is applied in the next steps). After the call,
/// data.evaluation and data.contacts hold the values at q before the step.
PlanStepInfo plan_step(const Model& model, const Params& params, const ObjectModel& object,
                       const Pose& world_T_object, const Vec6& object_twist, HandConfiguration& q,
                       PlannerData& data);

}  // namespace graspd::engine
