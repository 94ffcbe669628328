// A tiny in-code scene for the sensor tests: a camera 1 m above the world origin looking down,
// one "blocker" link with a box collision (parked far away unless a test moves it), and a
// pad link per pad (pads at their link origin, so a test places a pad by placing its link).
#pragma once

#include <memory>
#include <string>

#include "engine/kinematics/kinematics.hpp"
#include "engine/model/model.hpp"
#include "support/test_support.hpp"

namespace graspd::test {

constexpr int kBlockerLink = 1;
constexpr int kFirstPadLink = 2;

/// Camera at (0, 0, camera_height) with its +z optical axis along world -z.
inline engine::Pose downward_camera(double camera_height_m) {
  engine::Pose p;
  p.rotation.col(0) = engine::Vec3(1, 0, 0);
  p.rotation.col(1) = engine::Vec3(0, -1, 0);
  p.rotation.col(2) = engine::Vec3(0, 0, -1);
  p.translation_m = {0.0, 0.0, camera_height_m};
  return p;
}

inline std::shared_ptr<engine::Model> sensor_scene(int pad_count = 0,
                                                   engine::Vec3 blocker_half_extents_m = {0.05, 0.05, 0.01}) {
  using namespace engine;
  auto model = std::make_shared<Model>();
  model->robot.name = "sensor_test_robot";
  LinkModel base;
  base.name = "base";
  model->robot.links.push_back(base);
  LinkModel blocker;
  blocker.name = "blocker";
  LinkGeometry box;
  box.shape = Box{blocker_half_extents_m};
  blocker.collisions.push_back(box);
  model->robot.links.push_back(blocker);
  for (int k = 0; k < pad_count; ++k) {
    LinkModel pad_link;
    pad_link.name = "pad_link_" + std::to_string(k);
    model->robot.links.push_back(pad_link);
    PadModel pad;
    pad.name = "pad_" + std::to_string(k);
    pad.link = kFirstPadLink + k;
    pad.position_link_m = Vec3::Zero();
    pad.normal_link = Vec3::UnitZ();
    model->hand.pads.push_back(pad);
  }
  model->camera.world_T_camera = downward_camera(1.0);
  model->camera.fov_deg = 60.0;
  return model;
}

/// Link poses with every link at the identity and the blocker parked far from the camera's view.
inline engine::KinematicsData parked_links(const engine::Model& model) {
  engine::KinematicsData kin;
  engine::resize_kinematics(model.robot, kin);
  kin.world_T_link[kBlockerLink] = engine::Pose::from_translation({5.0, 5.0, -5.0});
  return kin;
}

}  // namespace graspd::test
