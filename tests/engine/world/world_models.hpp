// Models for the world tests: tiny robots built in code (a pendulum, a chain with every joint
// kind, one-geom robots) and the default scene.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <string>

#include "engine/kinematics/kinematics.hpp"
#include "engine/model/model.hpp"
#include "engine/world/world.hpp"
#include "support/test_support.hpp"

namespace graspd::test {

inline engine::LinkModel make_link(const std::string& name, double mass_kg, const engine::Vec3& com_m,
                                   const engine::Mat3& inertia) {
  engine::LinkModel link;
  link.name = name;
  link.mass_kg = mass_kg;
  link.link_T_com = engine::Pose::from_translation(com_m);
  link.inertia_kg_m2 = inertia;
  return link;
}

/// Appends `child` to `robot` below `parent` through a joint; returns the child's link index.
inline int attach(engine::RobotModel& robot, int parent, engine::LinkModel child, engine::JointType type,
                  const engine::Pose& parent_T_joint, const engine::Vec3& axis = engine::Vec3::UnitY(),
                  double lower = -3.0, double upper = 3.0) {
  engine::JointModel joint;
  joint.name = child.name + "_joint";
  joint.type = type;
  joint.parent_link = parent;
  joint.child_link = static_cast<int>(robot.links.size());
  joint.parent_T_joint = parent_T_joint;
  joint.axis = axis.normalized();
  joint.lower_rad = lower;
  joint.upper_rad = upper;
  joint.effort_limit = 100.0;
  joint.velocity_limit = 10.0;
  if (type != engine::JointType::Fixed) {
    joint.dof = robot.dof_count();
    robot.dof_joints.push_back(static_cast<int>(robot.joints.size()));
  }
  child.parent_joint = static_cast<int>(robot.joints.size());
  robot.joints.push_back(joint);
  robot.links.push_back(std::move(child));
  return static_cast<int>(robot.links.size()) - 1;
}

/// A scene around `robot` with the test objects, the default table, and no hand.
inline std::shared_ptr<engine::Model> scene_around(engine::RobotModel robot) {
  auto model = std::make_shared<engine::Model>();
  model->robot = std::move(robot);
  model->objects = every_shape();
  model->default_object = model->objects.front().name;
  model->world_T_object_start = engine::Pose::from_translation({0.6, 0.2, 0.8});
  return model;
}

/// A root and one bob on a hinge about y at z = 1.5 m: mass m, centre of mass d below the axis.
inline std::shared_ptr<engine::Model> pendulum_model(double mass_kg, double distance_m, double inertia_com_kg_m2) {
  using namespace engine;
  RobotModel robot;
  robot.name = "pendulum";
  robot.links.push_back(make_link("root", 1.0, Vec3::Zero(), Mat3::Identity() * 0.01));
  attach(robot, 0, make_link("bob", mass_kg, Vec3(0, 0, -distance_m), Mat3::Identity() * inertia_com_kg_m2),
         JointType::Revolute, Pose::from_translation({0, 0, 1.5}));
  return scene_around(std::move(robot));
}

/// root -(hinge y)- upper -(slider z)- carriage -(fixed)- plate -(hinge x)- pin (massless) -(hinge z)- tip
inline std::shared_ptr<engine::Model> chain_model() {
  using namespace engine;
  RobotModel robot;
  robot.name = "chain";
  robot.links.push_back(make_link("root", 2.0, Vec3(0, 0, 0.05), Mat3::Identity() * 0.01));
  const int upper = attach(robot, 0, make_link("upper", 1.0, Vec3(0.1, 0, 0), Vec3(1e-3, 4e-3, 4e-3).asDiagonal().toDenseMatrix()),
                           JointType::Revolute, Pose::from_translation({0, 0, 1.2}), Vec3::UnitY(), -2.0, 2.0);
  const int carriage = attach(robot, upper, make_link("carriage", 0.5, Vec3(0, 0.01, 0), Mat3::Identity() * 2e-4),
                              JointType::Prismatic, Pose::from_translation({0.2, 0, 0}), Vec3::UnitZ(), -0.1, 0.1);
  Pose carriage_T_plate;
  carriage_T_plate.rotation = rotation_from_rpy(0.3, -0.2, 0.5);
  carriage_T_plate.translation_m = {0.05, 0.02, -0.01};
  LinkModel plate = make_link("plate", 0.3, Vec3(0.02, 0, 0.01), Vec3(1e-4, 2e-4, 3e-4).asDiagonal().toDenseMatrix());
  plate.link_T_com.rotation = rotation_from_rpy(0.1, 0.2, 0.3);
  const int plate_link = attach(robot, carriage, plate, JointType::Fixed, carriage_T_plate);
  const int pin = attach(robot, plate_link, make_link("pin", 0.0, Vec3::Zero(), Mat3::Zero()), JointType::Revolute,
                         Pose::from_translation({0.04, 0, 0}), Vec3::UnitX(), -1.0, 1.0);
  attach(robot, pin, make_link("tip", 0.1, Vec3(0.03, 0, 0), Mat3::Identity() * 1e-5), JointType::Revolute,
         Pose::from_translation({0.0, 0, 0.02}), Vec3(0, 1, 1), -3.0, 3.0);
  auto model = scene_around(std::move(robot));
  model->world_T_robot_base = Pose::from_translation({-0.5, 0.1, 0.0});
  return model;
}

/// A root carrying one link (on a hinge about y at `link_origin_m`) with one collision geom;
/// the link is a hand link (the palm) or an arm link.
inline std::shared_ptr<engine::Model> single_geom_model(const engine::Shape& shape, bool hand, const engine::Vec3& link_origin_m) {
  using namespace engine;
  RobotModel robot;
  robot.name = "single";
  robot.links.push_back(make_link("root", 1.0, Vec3::Zero(), Mat3::Identity() * 0.01));
  LinkModel link = make_link("link", 0.2, Vec3::Zero(), Mat3::Identity() * 1e-4);
  LinkGeometry geometry;
  geometry.shape = shape;
  link.collisions.push_back(geometry);
  const int l = attach(robot, 0, link, JointType::Revolute, Pose::from_translation(link_origin_m));
  auto model = scene_around(std::move(robot));
  if (hand) model->hand.palm_link = l;
  return model;
}

inline std::string arm_hand_urdf() { return source_path("assets/robots/graspd_arm_hand.urdf"); }

/// The arm posture that puts the palm face down over the table, fingers along +x.
inline std::map<std::string, double> palm_down_posture() {
  const double half_pi = std::numbers::pi / 2;
  return {{"shoulder_yaw", 0.0}, {"shoulder_pitch", half_pi}, {"shoulder_roll", 0.0}, {"elbow", half_pi},
          {"wrist_roll", 0.0},   {"wrist_pitch", -half_pi},   {"wrist_yaw", 0.0}};
}

/// The graspd arm and hand from its URDF with a hand description written here (the distal
/// pads of the three fingers), the test objects, and the default table.
inline std::shared_ptr<engine::Model> arm_hand_model() {
  using namespace engine;
  auto model = std::make_shared<Model>();
  model->robot = load_urdf(arm_hand_urdf());
  const RobotModel& robot = model->robot;
  HandModel& hand = model->hand;
  hand.palm_link = robot.link_index("palm");
  for (int link = hand.palm_link; robot.links[link].parent_joint >= 0;) {
    const JointModel& joint = robot.joints[robot.links[link].parent_joint];
    if (joint.dof >= 0) hand.arm_dofs.insert(hand.arm_dofs.begin(), joint.dof);
    link = joint.parent_link;
  }
  for (int d = 0; d < robot.dof_count(); ++d)
    if (std::find(hand.arm_dofs.begin(), hand.arm_dofs.end(), d) == hand.arm_dofs.end()) hand.finger_dofs.push_back(d);
  for (const char* finger : {"left", "middle", "right"}) {
    PadModel pad;
    pad.name = std::string(finger) + "_tip";
    pad.link = robot.link_index(std::string(finger) + "_distal");
    pad.position_link_m = {0.025, 0.0, 0.009};
    pad.normal_link = {0, 0, 1};
    pad.radius_m = 0.008;
    hand.pads.push_back(pad);
  }
  const auto posture = palm_down_posture();
  for (int d : hand.arm_dofs) hand.home_arm_rad.push_back(posture.at(robot.joints[robot.dof_joints[d]].name));
  for (size_t i = 0; i < hand.finger_dofs.size(); ++i) hand.home_finger_rad.push_back(0.0);
  model->objects = every_shape();
  model->default_object = "sphere";
  model->world_T_object_start = Pose::from_translation({0.6, 0.0, 0.70 + 0.03});
  return model;
}

/// The default scene when its configuration exists, else the arm-hand model above.
inline std::shared_ptr<const engine::Model> scene_model() {
  if (std::filesystem::exists(default_config())) return engine::load_model(default_config());
  return arm_hand_model();
}

/// The arm palm down over the table (by joint name), the fingers straight.
inline Eigen::VectorXd palm_down_joints(const engine::Model& model) {
  Eigen::VectorXd q = engine::home_joint_positions_rad(model);
  for (const auto& [name, value] : palm_down_posture()) {
    const int j = model.robot.joint_index(name);
    if (j >= 0 && model.robot.joints[j].dof >= 0) q[model.robot.joints[j].dof] = value;
  }
  for (int d : model.hand.finger_dofs) {
    const engine::JointModel& joint = model.robot.joints[model.robot.dof_joints[d]];
    q[d] = std::clamp(0.0, joint.lower_rad, joint.upper_rad);
  }
  return q;
}

/// PD torques towards `target` for every dof into `tau` (sized), with gains per joint that
/// explicit torques at 1 ms keep stable (the wrist and finger joints move small inertias).
inline void pd_torques(const engine::Model& model, const engine::WorldState& s, const Eigen::VectorXd& target,
                       Eigen::VectorXd& tau) {
  for (int d = 0; d < target.size(); ++d) {
    const bool arm = std::find(model.hand.arm_dofs.begin(), model.hand.arm_dofs.end(), d) != model.hand.arm_dofs.end();
    const bool wrist = arm && model.robot.joints[model.robot.dof_joints[d]].name.rfind("wrist", 0) == 0;
    const double kp = !arm ? 3.0 : wrist ? 60.0 : 400.0;
    const double kd = !arm ? 0.002 : wrist ? 0.5 : 8.0;
    tau[d] = kp * (target[d] - s.joint_position_rad[d]) - kd * s.joint_velocity_rad_s[d];
  }
}

inline Eigen::VectorXd pd_torques(const engine::Model& model, const engine::WorldState& s, const Eigen::VectorXd& target) {
  Eigen::VectorXd tau(target.size());
  pd_torques(model, s, target, tau);
  return tau;
}

/// The scene with the palm down and `object` (placed with its top 1 mm below the middle
/// finger's distal pad) on a table raised to carry it.
struct PressScene {
  std::shared_ptr<engine::Model> model;
  Eigen::VectorXd q;           ///< the posture
  int pad = 0;                 ///< the pad over the object
  int joint = -1;              ///< the movable joint that presses it
  double direction = 1;        ///< sign of the torque that moves the pad along its outward normal
  engine::Vec3 pad_point_world_m;
  engine::Vec3 pad_normal_world;
};

inline PressScene press_scene(const engine::ObjectModel& object) {
  using namespace engine;
  PressScene scene;
  scene.model = std::make_shared<Model>(*scene_model());
  Model& model = *scene.model;
  scene.q = palm_down_joints(model);
  KinematicsData kin;
  resize_kinematics(model.robot, kin);
  forward_kinematics(model.robot, model.world_T_robot_base, scene.q, kin);
  for (int k = 0; k < model.pad_count(); ++k)
    if (model.robot.links[model.hand.pads[k].link].name.find("middle") != std::string::npos) scene.pad = k;
  const PadModel& pad = model.hand.pads[scene.pad];
  scene.pad_point_world_m = pad_point_world(model, kin, scene.pad);
  const Vec3& x_k = scene.pad_point_world_m;
  scene.pad_normal_world = pad_normal_world(model, kin, scene.pad);
  // The object's top 1 mm below x_k: its support distances along +z and -z from its centre.
  double top = 0, bottom = 0;
  for (const Vec3& dir : {Vec3(Vec3::UnitZ()), Vec3(-Vec3::UnitZ())}) {
    double reach = 0;
    std::visit([&](const auto& s) {
      using S = std::decay_t<decltype(s)>;
      if constexpr (std::is_same_v<S, Box>) reach = s.half_extents_m.z();
      else if constexpr (std::is_same_v<S, Sphere>) reach = s.radius_m;
      else if constexpr (std::is_same_v<S, ConvexHull>) {
        for (const Vec3& v : s.vertices_m) reach = std::max(reach, v.dot(dir));
      } else reach = bounding_radius_m(s);
    }, object.shape);
    (dir.z() > 0 ? top : bottom) = reach;
  }
  model.objects = {object};
  model.table.height_m = x_k.z() - 0.001 - top - bottom;
  model.world_T_object_start = Pose::from_translation({x_k.x(), x_k.y(), model.table.height_m + bottom});
  scene.joint = pad.chain.empty() ? model.robot.links[pad.link].parent_joint : pad.chain.back().first;
  const Vec3 axis = kin.joint_axis_world[scene.joint];
  scene.direction = axis.cross(x_k - kin.joint_origin_world_m[scene.joint]).dot(scene.pad_normal_world) > 0 ? 1 : -1;
  return scene;
}

}  // namespace graspd::test
