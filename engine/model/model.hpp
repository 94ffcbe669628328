// The immutable model: the robot (from URDF), the hand description (palm, pads), the objects and
// the scene, and the default parameters. Built once by `load_model`, then shared read-only by
// every session (`std::shared_ptr<const Model>`).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/geometry/shape.hpp"
#include "engine/math/se3.hpp"
#include "engine/model/params.hpp"

namespace graspd::engine {

enum class JointType { Revolute, Prismatic, Fixed };

/// A piece of link geometry (URDF visual or collision), placed in the link frame.
struct LinkGeometry {
  Shape shape;
  Pose link_T_geometry;
  std::string mesh_path;  ///< set when the shape came from a mesh file
  Vec3 mesh_scale{1, 1, 1};
};

struct LinkModel {
  std::string name;
  int parent_joint = -1;  ///< index into RobotModel::joints; -1 for the root
  double mass_kg = 0.0;
  Pose link_T_com;        ///< centre of mass and principal frame of the inertia
  Mat3 inertia_kg_m2 = Mat3::Zero();  ///< about the COM, in the link_T_com frame
  std::vector<LinkGeometry> collisions;
  std::vector<LinkGeometry> visuals;
};

struct JointModel {
  std::string name;
  JointType type = JointType::Fixed;
  int parent_link = -1;
  int child_link = -1;
  Pose parent_T_joint;   ///< joint frame in the parent link frame (URDF origin)
  Vec3 axis{0, 0, 1};    ///< unit, in the joint frame (= child frame at q = 0)
  double lower_rad = 0.0;   ///< position limits (rad or m)
  double upper_rad = 0.0;
  double velocity_limit = 0.0;  ///< rad/s or m/s
  double effort_limit = 0.0;    ///< N m or N
  double damping = 0.0;
  int dof = -1;          ///< index in the robot's joint vector, -1 for fixed joints
};

/// A kinematic tree in topological order: a joint's parent link comes before its child link.
struct RobotModel {
  std::string name;
  std::string urdf_path;
  std::vector<LinkModel> links;    ///< links[0] is the root
  std::vector<JointModel> joints;
  std::vector<int> dof_joints;     ///< joint index of each degree of freedom
  int link_index(const std::string& name) const;  ///< -1 when absent
  int joint_index(const std::string& name) const;
  int dof_count() const { return static_cast<int>(dof_joints.size()); }
};

/// A tactile pad, whose centre is a virtual contact point x_k.
struct PadModel {
  std::string name;
  int link = -1;
  Vec3 position_link_m;   ///< x_k in the link frame
  Vec3 normal_link;       ///< pad's outward unit normal in the link frame
  double radius_m = 0.008;
  int finger = -1;        ///< index into HandModel::fingers
  /// The movable joints between the palm and the pad's link: {joint index, column in theta}.
  std::vector<std::pair<int, int>> chain;
};

/// One finger: the chain of movable joints from the palm to its tip.
struct FingerModel {
  std::string name;
  std::vector<int> dofs;  ///< robot dof indices, palm to tip
};

struct HandModel {
  int palm_link = -1;
  std::vector<int> arm_dofs;     ///< robot dofs between the root and the palm, root first
  std::vector<int> finger_dofs;  ///< robot dofs below the palm: theta, in this order
  std::vector<FingerModel> fingers;
  std::vector<PadModel> pads;    ///< the enabled pads: m_c = pads.size()
  Vec3 grasp_centre_palm_m{0.07, 0.0, 0.05};  ///< where a grasped object's centre sits
  std::vector<double> home_finger_rad;        ///< start posture, one per finger dof
  std::vector<double> home_arm_rad;           ///< start posture, one per arm dof
  std::vector<int> subtree_joints;  ///< joints below the palm, parents first (for hand FK)
  std::vector<int> arm_joints;      ///< joints from the root to the palm, root first
  std::vector<int> theta_index;     ///< per robot dof: its position in finger_dofs, or -1
  int finger_index_of_dof(int robot_dof) const;  ///< position in finger_dofs, or -1
};

struct ObjectModel {
  std::string name;
  Shape shape;            ///< in the object frame, origin at the centre of gravity
  double mass_kg = 0.1;
  Mat3 inertia_kg_m2 = Mat3::Zero();  ///< about the centre of gravity
  std::string mesh_path;  ///< for meshes: the source file
  std::vector<Vec3> render_vertices_m;           ///< for display (meshes)
  std::vector<Eigen::Vector3i> render_triangles;
  std::string color = "#d08a3c";
  double rho_m = 0.03;    ///< characteristic radius of the grasp map
};

struct TableModel {
  double height_m = 0.70;           ///< top surface z in the world frame
  Vec3 half_extents_m{0.4, 0.6, 0.02};
  Vec3 centre_xy_m{0.55, 0.0, 0.0}; ///< x, y of the centre (z unused)
};

/// The camera of the vision sensor: +z of the camera frame is the optical axis.
struct CameraModel {
  Pose world_T_camera;
  double fov_deg = 60.0;
};

struct Model {
  RobotModel robot;
  HandModel hand;
  std::vector<ObjectModel> objects;  ///< built-in objects (and any loaded mesh)
  TableModel table;
  double floor_height_m = 0.0;     ///< z of the floor plane under the table (scene "floor_height_m")
  CameraModel camera;
  Pose world_T_robot_base;
  Pose world_T_object_start;       ///< where the scene's object starts (on the table)
  std::string default_object;      ///< name of the object scenarios use unless told otherwise
  Params defaults;
  std::string config_path;
  std::vector<std::string> warnings;  ///< load-time warnings (non-convex mesh replaced by hull, ...)

  int object_index(const std::string& name) const;  ///< -1 when absent
  int pad_count() const { return static_cast<int>(hand.pads.size()); }
  int finger_dof_count() const { return static_cast<int>(hand.finger_dofs.size()); }
};

/// Loads a graspd hand/scene configuration (JSON) and the URDF, objects and meshes it names.
/// Every error is a std::runtime_error whose message names the file and the problem.
std::shared_ptr<const Model> load_model(const std::string& config_path);

/// Like load_model, then adds (or replaces) an object from a mesh file path or picks a built-in
/// object by name; see `object_from_spec`.
std::shared_ptr<const Model> load_model_with_object(const std::string& config_path,
                                                    const std::string& object_name_or_path);

/// Parses a URDF file into a RobotModel (urdfdom). Throws naming the file and the problem.
RobotModel load_urdf(const std::string& urdf_path);

/// Builds an object from a JSON description ({"name", "shape": {...} | "mesh": path, "mass_kg"}).
/// Relative mesh paths resolve against `base_dir`.
ObjectModel object_from_json(const std::string& json_text, const std::string& base_dir,
                             const std::string& origin_for_errors);

/// An object from a mesh file (mass default 0.15 kg); a closed non-convex mesh becomes its convex
/// parts (HACD); one that cannot be decomposed is replaced by its hull and a warning is appended
/// to `warnings`.
ObjectModel object_from_mesh(const std::string& path, double mass_kg, double scale,
                             std::vector<std::string>& warnings);

/// The directory holding the project's assets (GRASPD_ASSETS env var, else the build's default).
std::string asset_dir();

/// The default scene configuration path (assets/config/default.json).
std::string default_config_path();

}  // namespace graspd::engine
