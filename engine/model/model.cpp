#include "engine/model/model.hpp"
#include "engine/model/loader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <urdf_parser/urdf_parser.h>

namespace graspd::engine {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& problem) {
  throw std::runtime_error(file + ": " + problem);
}

std::string limit_text(std::uint64_t bytes) {
  std::ostringstream s;
  if (bytes >= (1u << 20) && bytes % (1u << 20) == 0) s << (bytes >> 20) << " MiB";
  else s << bytes << " bytes";
  return s.str();
}

/// A mesh file must be a regular file within the limit (assimp reads it whole).
void check_mesh_file(const std::string& path, const LoadLimits& limits) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return;  // load_mesh names the problem
  if (!fs::is_regular_file(path, ec)) fail(path, "not a regular file (a mesh must be a file)");
  const auto size = fs::file_size(path, ec);
  if (!ec && size > limits.max_file_bytes)
    fail(path, "the mesh is larger than the limit of " + limit_text(limits.max_file_bytes) + " (--max-file-bytes)");
}

json parse_json_file(const std::string& path, const LoadLimits& limits) {
  const std::string text = read_text_file(path, limits.max_file_bytes);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    fail(path, std::string("malformed JSON: ") + e.what());
  }
}

std::string resolve(const std::string& base_dir, const std::string& relative) {
  fs::path p(relative);
  if (p.is_absolute()) return p.lexically_normal().string();
  return (fs::path(base_dir) / p).lexically_normal().string();
}

double finite_number(const json& j, const std::string& what, const std::string& file) {
  if (!j.is_number()) fail(file, what + " must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(file, what + " is not finite");
  return v;
}

Vec3 vec3_from(const json& j, const std::string& what, const std::string& file) {
  if (!j.is_array() || j.size() != 3) fail(file, what + " must be an array of 3 numbers");
  return {finite_number(j[0], what + "[0]", file), finite_number(j[1], what + "[1]", file),
          finite_number(j[2], what + "[2]", file)};
}

double positive(const json& parent, const char* key, const std::string& what, const std::string& file) {
  if (!parent.contains(key)) fail(file, what + ": missing \"" + key + "\"");
  const double v = finite_number(parent.at(key), what + "." + key, file);
  if (v <= 0.0) fail(file, what + "." + key + " must be positive");
  return v;
}

/// {"xyz": [..], "rpy": [..]} (either may be absent).
Pose pose_from(const json& j, const std::string& what, const std::string& file) {
  if (!j.is_object()) fail(file, what + " must be an object with xyz and rpy");
  Pose pose;
  if (j.contains("xyz")) pose.translation_m = vec3_from(j["xyz"], what + ".xyz", file);
  if (j.contains("rpy")) {
    const Vec3 rpy = vec3_from(j["rpy"], what + ".rpy", file);
    pose.rotation = rotation_from_rpy(rpy.x(), rpy.y(), rpy.z());
  }
  return pose;
}

Pose pose_from_urdf(const urdf::Pose& p) {
  Pose pose;
  pose.translation_m = {p.position.x, p.position.y, p.position.z};
  pose.rotation = Quat(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return pose;
}

std::optional<LinkGeometry> geometry_from_urdf(const urdf::GeometrySharedPtr& g, const urdf::Pose& origin,
                                               const std::string& urdf_dir, const std::string& file,
                                               const std::string& link_name, const LoadLimits& limits) {
  if (!g) return std::nullopt;
  LinkGeometry out;
  out.link_T_geometry = pose_from_urdf(origin);
  switch (g->type) {
    case urdf::Geometry::SPHERE:
      out.shape = Sphere{std::static_pointer_cast<urdf::Sphere>(g)->radius};
      break;
    case urdf::Geometry::BOX: {
      const auto& d = std::static_pointer_cast<urdf::Box>(g)->dim;
      out.shape = Box{Vec3(d.x, d.y, d.z) * 0.5};
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto c = std::static_pointer_cast<urdf::Cylinder>(g);
      out.shape = Cylinder{c->radius, 0.5 * c->length};
      break;
    }
    case urdf::Geometry::MESH: {
      const auto m = std::static_pointer_cast<urdf::Mesh>(g);
      std::string path = m->filename;
      const std::string pkg = "package://";
      if (path.rfind("file://", 0) == 0) path = path.substr(7);
      if (path.rfind(pkg, 0) == 0) fail(file, "link '" + link_name + "': package:// mesh URIs are not supported");
      out.mesh_path = resolve(urdf_dir, path);
      out.mesh_scale = {m->scale.x, m->scale.y, m->scale.z};
      try {
        check_mesh_file(out.mesh_path, limits);
        LoadedMesh mesh = load_mesh(out.mesh_path, m->scale.x, /*decompose=*/false, limits.mesh_import);
        out.shape = std::move(mesh.hull);
      } catch (const std::exception& e) {
        fail(file, "link '" + link_name + "': " + e.what());
      }
      break;
    }
  }
  return out;
}

Mat3 inertia_from_urdf(const urdf::Inertial& in) {
  Mat3 I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  return I;
}

}  // namespace

int RobotModel::link_index(const std::string& n) const {
  for (size_t i = 0; i < links.size(); ++i)
    if (links[i].name == n) return static_cast<int>(i);
  return -1;
}

int RobotModel::joint_index(const std::string& n) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == n) return static_cast<int>(i);
  return -1;
}

int HandModel::finger_index_of_dof(int robot_dof) const {
  if (robot_dof >= 0 && robot_dof < static_cast<int>(theta_index.size())) return theta_index[robot_dof];
  for (size_t i = 0; i < finger_dofs.size(); ++i)
    if (finger_dofs[i] == robot_dof) return static_cast<int>(i);
  return -1;
}

int Model::object_index(const std::string& n) const {
  for (size_t i = 0; i < objects.size(); ++i)
    if (objects[i].name == n) return static_cast<int>(i);
  return -1;
}

std::string read_text_file(const std::string& path, std::uint64_t max_bytes) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (!ec && (fs::is_character_file(status) || fs::is_block_file(status)))
    fail(path, "is a device, not a file");
  if (!ec && fs::is_regular_file(status)) {
    const auto size = fs::file_size(path, ec);
    if (!ec && size > max_bytes) fail(path, "larger than the limit of " + limit_text(max_bytes) + " (--max-file-bytes)");
  }
  // Pipes (--config <(...)) have no size: read at most the limit and one byte more.
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open file");
  std::string text;
  char chunk[64 * 1024];
  while (in) {
    in.read(chunk, sizeof chunk);
    const auto got = static_cast<std::size_t>(in.gcount());
    if (text.size() + got > max_bytes)
      fail(path, "larger than the limit of " + limit_text(max_bytes) + " (--max-file-bytes)");
    text.append(chunk, got);
  }
  if (in.bad()) fail(path, "read error");
  return text;
}

namespace {

/// Refuses a URDF with more links than the limit, counted on the text before urdfdom builds its
/// tree (urdfdom recurses along the chain), and one whose joints reach a link twice.
void check_urdf_shape(const std::string& xml, const std::string& urdf_path, const LoadLimits& limits) {
  std::size_t links = 0;
  for (std::size_t pos = xml.find("<link"); pos != std::string::npos; pos = xml.find("<link", pos + 5)) {
    const char next = pos + 5 < xml.size() ? xml[pos + 5] : ' ';
    if (next == ' ' || next == '>' || next == '\t' || next == '\n' || next == '\r' || next == '/') ++links;
  }
  if (links > limits.max_links)
    fail(urdf_path, "the URDF has " + std::to_string(links) + " links, more than the limit of " +
                        std::to_string(limits.max_links));
  // A link that is the child of two joints, before urdfdom builds its tree: with such a loop its
  // links hold each other through shared pointers and are never freed (found by fuzz_urdf).
  static const std::regex child_re(R"(<child\s+link\s*=\s*["']([^"']*)["'])");
  std::set<std::string> children;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), child_re); it != std::sregex_iterator(); ++it)
    if (!children.insert((*it)[1].str()).second)
      fail(urdf_path, "link '" + (*it)[1].str() + "' is the child of two joints: a URDF must be a tree, without loops");
}

void check_urdf_tree(const urdf::ModelInterface& m, const std::string& urdf_path) {
  std::map<std::string, std::string> parent_joint_of;  // child link -> the joint that reaches it
  for (const auto& [name, joint] : m.joints_) {
    if (!joint) continue;
    const auto [it, fresh] = parent_joint_of.emplace(joint->child_link_name, name);
    if (!fresh)
      fail(urdf_path, "link '" + joint->child_link_name + "' is the child of two joints ('" + it->second + "' and '" +
                          name + "'): a URDF must be a tree, without loops");
    if (joint->child_link_name == joint->parent_link_name)
      fail(urdf_path, "joint '" + name + "' connects link '" + joint->child_link_name + "' to itself");
  }
}

}  // namespace

namespace {

/// One URDF link: its inertial and its collision and visual geometry.
LinkModel link_from_urdf(const urdf::Link& ulink, int parent_joint, const std::string& dir,
                         const std::string& urdf_path, const LoadLimits& limits) {
  LinkModel link;
  link.name = ulink.name;
  link.parent_joint = parent_joint;
  if (ulink.inertial) {
    link.mass_kg = ulink.inertial->mass;
    link.link_T_com = pose_from_urdf(ulink.inertial->origin);
    link.inertia_kg_m2 = inertia_from_urdf(*ulink.inertial);
    if (!std::isfinite(link.mass_kg) || link.mass_kg < 0.0 || !link.inertia_kg_m2.allFinite() ||
        !link.link_T_com.all_finite())
      fail(urdf_path, "link '" + link.name + "' has a non-finite or negative inertial");
  }
  for (const auto& c : ulink.collision_array)
    if (auto g = geometry_from_urdf(c->geometry, c->origin, dir, urdf_path, link.name, limits)) link.collisions.push_back(*g);
  for (const auto& v : ulink.visual_array)
    if (auto g = geometry_from_urdf(v->geometry, v->origin, dir, urdf_path, link.name, limits)) link.visuals.push_back(*g);
  return link;
}

/// One URDF joint (the parent joint of a child link): type, origin, axis, limits and damping;
/// a movable joint gets the robot's next dof.
JointModel joint_from_urdf(const urdf::Joint& uj, int parent_link, RobotModel& robot, const std::string& urdf_path) {
  JointModel joint;
  joint.name = uj.name;
  joint.parent_link = parent_link;
  joint.parent_T_joint = pose_from_urdf(uj.parent_to_joint_origin_transform);
  if (!joint.parent_T_joint.all_finite()) fail(urdf_path, "joint '" + joint.name + "' has a non-finite origin");
  switch (uj.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS: joint.type = JointType::Revolute; break;
    case urdf::Joint::PRISMATIC: joint.type = JointType::Prismatic; break;
    case urdf::Joint::FIXED: joint.type = JointType::Fixed; break;
    default: fail(urdf_path, "joint '" + joint.name + "': only revolute, continuous, prismatic and fixed joints are supported");
  }
  if (joint.type == JointType::Fixed) return joint;
  const Vec3 axis(uj.axis.x, uj.axis.y, uj.axis.z);
  if (!axis.allFinite() || axis.norm() < 1e-9) fail(urdf_path, "joint '" + joint.name + "' has a zero or non-finite axis");
  joint.axis = axis.normalized();
  if (uj.limits) {
    joint.lower_rad = uj.limits->lower;
    joint.upper_rad = uj.limits->upper;
    joint.velocity_limit = uj.limits->velocity;
    joint.effort_limit = uj.limits->effort;
  }
  if (uj.type == urdf::Joint::CONTINUOUS) {
    joint.lower_rad = -M_PI * 4;
    joint.upper_rad = M_PI * 4;
  }
  if (!(joint.lower_rad <= joint.upper_rad)) fail(urdf_path, "joint '" + joint.name + "' has lower > upper limit");
  if (uj.dynamics) joint.damping = uj.dynamics->damping;
  joint.dof = robot.dof_count();
  robot.dof_joints.push_back(static_cast<int>(robot.joints.size()));
  return joint;
}

}  // namespace

RobotModel load_urdf(const std::string& urdf_path, const LoadLimits& limits) {
  if (!fs::exists(urdf_path)) fail(urdf_path, "URDF file not found");
  const std::string xml = read_text_file(urdf_path, limits.max_file_bytes);
  check_urdf_shape(xml, urdf_path, limits);
  urdf::ModelInterfaceSharedPtr urdf_model = urdf::parseURDF(xml);
  if (!urdf_model) fail(urdf_path, "malformed URDF (urdfdom could not parse it; see the message above)");
  check_urdf_tree(*urdf_model, urdf_path);
  const auto root = urdf_model->getRoot();
  if (!root) fail(urdf_path, "URDF has no root link");
  const std::string dir = fs::path(urdf_path).parent_path().string();

  RobotModel robot;
  robot.name = urdf_model->getName();
  robot.urdf_path = urdf_path;

  // Breadth-first from the root: parents come before children.
  std::vector<std::pair<urdf::LinkConstSharedPtr, int>> queue{{root, -1}};
  std::set<const urdf::Link*> reached{root.get()};
  for (size_t head = 0; head < queue.size(); ++head) {
    const auto [ulink, parent_joint] = queue[head];
    if (robot.links.size() >= limits.max_links)
      fail(urdf_path, "more than the limit of " + std::to_string(limits.max_links) + " links");
    LinkModel link = link_from_urdf(*ulink, parent_joint, dir, urdf_path, limits);
    const int link_index = static_cast<int>(robot.links.size());
    if (parent_joint >= 0) robot.joints[parent_joint].child_link = link_index;
    robot.links.push_back(std::move(link));

    for (const auto& child : ulink->child_links) {
      if (!child || !reached.insert(child.get()).second)
        fail(urdf_path, "link '" + (child ? child->name : std::string("?")) + "' is reached twice from the root: "
                        "a URDF must be a tree, without loops");
      const auto& uj = child->parent_joint;
      if (!uj) fail(urdf_path, "link '" + child->name + "' has no parent joint");
      robot.joints.push_back(joint_from_urdf(*uj, link_index, robot, urdf_path));
      queue.emplace_back(child, static_cast<int>(robot.joints.size()) - 1);
    }
  }
  return robot;
}

ObjectModel object_from_mesh(const std::string& path, double mass_kg, double scale,
                             std::vector<std::string>& warnings, const LoadLimits& limits) {
  check_mesh_file(path, limits);
  LoadedMesh mesh = load_mesh(path, scale, /*decompose=*/true, limits.mesh_import);
  ObjectModel obj;
  obj.name = fs::path(path).stem().string();
  obj.mesh_path = path;
  obj.mass_kg = mass_kg;
  obj.render_vertices_m = std::move(mesh.render_vertices_m);
  obj.render_triangles = std::move(mesh.render_triangles);
  if (!mesh.was_convex && mesh.parts.parts.empty()) {
    std::ostringstream w;
    w << path << ": mesh is not convex (its volume is " << std::round(mesh.hull_volume_ratio * 1000) / 10
      << "% of its hull's) and has no convex decomposition (" << mesh.decomposition_error
      << "); grasping uses its convex hull";
    warnings.push_back(w.str());
  }
  if (!mesh.parts.parts.empty()) obj.shape = std::move(mesh.parts);  // non-convex: its convex parts
  else obj.shape = std::move(mesh.hull);
  obj.inertia_kg_m2 = inertia_kg_m2(obj.shape, mass_kg);
  obj.rho_m = characteristic_radius_m(obj.shape);
  return obj;
}

namespace {

ObjectModel object_from_json_value(const json& j, const std::string& base_dir, const std::string& file,
                                   std::vector<std::string>& warnings, const LoadLimits& limits) {
  if (!j.is_object()) fail(file, "each object must be a JSON object");
  if (!j.contains("name") || !j["name"].is_string()) fail(file, "an object has no \"name\" string");
  const std::string name = j["name"].get<std::string>();
  const std::string what = "object '" + name + "'";
  const double mass = positive(j, "mass_kg", what, file);
  ObjectModel obj;
  if (j.contains("mesh")) {
    if (!j["mesh"].is_string()) fail(file, what + ".mesh must be a path string");
    const double scale = j.contains("scale") ? finite_number(j["scale"], what + ".scale", file) : 1.0;
    if (scale <= 0.0) fail(file, what + ".scale must be positive");
    try {
      obj = object_from_mesh(resolve(base_dir, j["mesh"].get<std::string>()), mass, scale, warnings, limits);
    } catch (const std::runtime_error& e) {
      fail(file, what + ": " + e.what());
    }
  } else if (j.contains("shape")) {
    const json& s = j["shape"];
    if (!s.is_object() || !s.contains("type") || !s["type"].is_string()) fail(file, what + ".shape needs a \"type\"");
    const std::string type = s["type"].get<std::string>();
    const std::string sw = what + ".shape";
    if (type == "sphere") obj.shape = Sphere{positive(s, "radius_m", sw, file)};
    else if (type == "box") {
      const Vec3 h = vec3_from(s.value("half_extents_m", json()), sw + ".half_extents_m", file);
      if ((h.array() <= 0).any()) fail(file, sw + ".half_extents_m must be positive");
      obj.shape = Box{h};
    } else if (type == "cylinder") obj.shape = Cylinder{positive(s, "radius_m", sw, file), positive(s, "half_length_m", sw, file)};
    else if (type == "capsule") obj.shape = Capsule{positive(s, "radius_m", sw, file), positive(s, "half_length_m", sw, file)};
    else if (type == "ellipsoid") {
      const Vec3 r = vec3_from(s.value("radii_m", json()), sw + ".radii_m", file);
      if ((r.array() <= 0).any()) fail(file, sw + ".radii_m must be positive");
      obj.shape = Ellipsoid{r};
    } else fail(file, sw + ": unknown type '" + type + "' (sphere, box, cylinder, capsule, ellipsoid)");
    obj.mass_kg = mass;
    obj.inertia_kg_m2 = inertia_kg_m2(obj.shape, mass);
    obj.rho_m = characteristic_radius_m(obj.shape);
  } else {
    fail(file, what + " needs a \"shape\" or a \"mesh\"");
  }
  obj.name = name;
  obj.mass_kg = mass;
  if (j.contains("color") && j["color"].is_string()) obj.color = j["color"].get<std::string>();
  return obj;
}

/// The movable joints (dofs) on the path from the root to the palm, root first.
std::vector<int> arm_dofs_of(const RobotModel& robot, int palm_link) {
  std::vector<int> dofs;
  for (int link = palm_link; robot.links[link].parent_joint >= 0;) {
    const JointModel& joint = robot.joints[robot.links[link].parent_joint];
    if (joint.dof >= 0) dofs.insert(dofs.begin(), joint.dof);
    link = joint.parent_link;
  }
  return dofs;
}

/// Which links lie below the palm (the palm included); links are in breadth-first order.
std::vector<bool> links_below(const RobotModel& robot, int palm_link) {
  std::vector<bool> below(robot.links.size(), false);
  below[palm_link] = true;
  for (size_t l = 1; l < robot.links.size(); ++l) {
    const int pj = robot.links[l].parent_joint;
    if (pj >= 0 && below[robot.joints[pj].parent_link]) below[l] = true;
  }
  return below;
}

/// The fingers as the hand file names them ("fingers": [{name, joints}]); each movable joint
/// below the palm exactly once.
void fingers_from_file(const json& fingers, const RobotModel& robot, const std::set<int>& finger_dof_set,
                       const std::string& file, HandModel& hand) {
  if (!fingers.is_array()) fail(file, "\"fingers\" must be an array");
  for (const json& f : fingers) {
    FingerModel finger;
    finger.name = f.value("name", std::string("finger") + std::to_string(hand.fingers.size()));
    if (!f.contains("joints") || !f["joints"].is_array()) fail(file, "finger '" + finger.name + "' needs \"joints\"");
    for (const json& jn : f["joints"]) {
      if (!jn.is_string()) fail(file, "finger '" + finger.name + "': joint names must be strings");
      const int ji = robot.joint_index(jn.get<std::string>());
      if (ji < 0) fail(file, "finger '" + finger.name + "': joint '" + jn.get<std::string>() + "' is not in the URDF");
      const int dof = robot.joints[ji].dof;
      if (dof < 0 || !finger_dof_set.count(dof))
        fail(file, "finger '" + finger.name + "': joint '" + jn.get<std::string>() + "' is not a movable joint below the palm");
      finger.dofs.push_back(dof);
      hand.finger_dofs.push_back(dof);
    }
    hand.fingers.push_back(std::move(finger));
  }
  if (hand.finger_dofs.size() != finger_dof_set.size())
    fail(file, "\"fingers\" must list every movable joint below the palm exactly once");
}

/// The fingers found in the tree: one per movable chain leaving the palm, named by its first link.
void fingers_from_tree(const RobotModel& robot, HandModel& hand) {
  for (const JointModel& joint : robot.joints) {
    if (joint.parent_link != hand.palm_link) continue;
    FingerModel finger;
    finger.name = robot.links[joint.child_link].name;
    std::function<void(int)> walk = [&](int link) {
      for (const JointModel& jj : robot.joints)
        if (jj.parent_link == link) {
          if (jj.dof >= 0) finger.dofs.push_back(jj.dof);
          walk(jj.child_link);
        }
    };
    if (joint.dof >= 0) finger.dofs.push_back(joint.dof);
    walk(joint.child_link);
    if (finger.dofs.empty()) continue;
    for (int d : finger.dofs) hand.finger_dofs.push_back(d);
    hand.fingers.push_back(std::move(finger));
  }
}

/// The finger owning the nearest movable joint above `link` (-1 when none, e.g. the palm's own).
int finger_of_link(const RobotModel& robot, const HandModel& hand, int link) {
  int finger = -1;
  for (int l = link; l != hand.palm_link && robot.links[l].parent_joint >= 0;) {
    const JointModel& joint = robot.joints[robot.links[l].parent_joint];
    if (joint.dof >= 0) {
      for (size_t f = 0; f < hand.fingers.size(); ++f)
        if (std::find(hand.fingers[f].dofs.begin(), hand.fingers[f].dofs.end(), joint.dof) != hand.fingers[f].dofs.end())
          finger = static_cast<int>(f);
      break;
    }
    l = joint.parent_link;
  }
  return finger;
}

/// One pad of the hand file: its link, point, normal and radius, its finger and its joint chain.
PadModel load_pad(const json& p, const RobotModel& robot, const HandModel& hand, const std::vector<bool>& below,
                  const std::string& file) {
  PadModel pad;
  pad.name = p.value("name", std::string());
  if (pad.name.empty()) fail(file, "a pad has no name");
  const std::string link = p.value("link", std::string());
  pad.link = robot.link_index(link);
  if (pad.link < 0) fail(file, "pad '" + pad.name + "' is on link '" + link + "', which is not in " + robot.urdf_path);
  pad.position_link_m = vec3_from(p.value("position_m", json()), "pad '" + pad.name + "'.position_m", file);
  const Vec3 n = vec3_from(p.value("normal", json()), "pad '" + pad.name + "'.normal", file);
  if (n.norm() < 1e-9) fail(file, "pad '" + pad.name + "' has a zero normal");
  pad.normal_link = n.normalized();
  if (p.contains("radius_m")) pad.radius_m = positive(p, "radius_m", "pad '" + pad.name + "'", file);
  pad.finger = finger_of_link(robot, hand, pad.link);
  if (pad.finger < 0 && pad.link != hand.palm_link)
    fail(file, "pad '" + pad.name + "' is on link '" + link + "', which is not on a finger below the palm");
  if (!below[pad.link]) fail(file, "pad '" + pad.name + "' is on link '" + link + "', which is not below the palm");
  for (int l = pad.link; l != hand.palm_link;) {
    const int ji = robot.links[l].parent_joint;
    const JointModel& joint = robot.joints[ji];
    if (joint.dof >= 0) pad.chain.insert(pad.chain.begin(), {ji, hand.finger_index_of_dof(joint.dof)});
    l = joint.parent_link;
  }
  return pad;
}

/// The enabled pads of the hand file (at least one).
void load_pads(const json& j, const RobotModel& robot, const std::vector<bool>& below, const std::string& file,
               HandModel& hand) {
  if (!j.contains("pads") || !j["pads"].is_array()) fail(file, "missing \"pads\" array");
  for (const json& p : j["pads"]) {
    if (!p.is_object()) fail(file, "each pad must be an object");
    if (p.contains("enabled") && p["enabled"].is_boolean() && !p["enabled"].get<bool>()) continue;
    hand.pads.push_back(load_pad(p, robot, hand, below, file));
  }
  if (hand.pads.empty()) fail(file, "no enabled pads: the hand needs at least one virtual contact point");
}

/// The home posture of the fingers and the arm (joints not named start at 0 clamped into their
/// limits), the joints of the palm's subtree and of the arm.
void load_home_posture(const json& j, const RobotModel& robot, const std::vector<bool>& below, const std::string& file,
                       HandModel& hand) {
  auto home_of = [&](int dof) {
    const JointModel& joint = robot.joints[robot.dof_joints[dof]];
    double v = std::clamp(0.0, joint.lower_rad, joint.upper_rad);
    if (j.contains("home") && j["home"].contains(joint.name)) {
      v = finite_number(j["home"][joint.name], "home." + joint.name, file);
      if (v < joint.lower_rad || v > joint.upper_rad) fail(file, "home." + joint.name + " is outside the joint limits");
    }
    return v;
  };
  for (int dof : hand.finger_dofs) hand.home_finger_rad.push_back(home_of(dof));
  for (size_t ji = 0; ji < robot.joints.size(); ++ji)
    if (below[robot.joints[ji].parent_link]) hand.subtree_joints.push_back(static_cast<int>(ji));
  for (int link = hand.palm_link; robot.links[link].parent_joint >= 0;) {
    const int ji = robot.links[link].parent_joint;
    hand.arm_joints.insert(hand.arm_joints.begin(), ji);
    link = robot.joints[ji].parent_link;
  }
  for (int dof : hand.arm_dofs) hand.home_arm_rad.push_back(home_of(dof));
}

HandModel load_hand(const json& j, const RobotModel& robot, const std::string& file) {
  HandModel hand;
  if (!j.contains("palm_link") || !j["palm_link"].is_string()) fail(file, "missing \"palm_link\"");
  const std::string palm = j["palm_link"].get<std::string>();
  hand.palm_link = robot.link_index(palm);
  if (hand.palm_link < 0) fail(file, "palm_link '" + palm + "' is not a link of " + robot.urdf_path);
  if (j.contains("grasp_centre_palm_m")) hand.grasp_centre_palm_m = vec3_from(j["grasp_centre_palm_m"], "grasp_centre_palm_m", file);
  hand.arm_dofs = arm_dofs_of(robot, hand.palm_link);
  const std::vector<bool> below = links_below(robot, hand.palm_link);
  std::set<int> finger_dof_set;
  for (const JointModel& joint : robot.joints)
    if (joint.dof >= 0 && below[joint.child_link]) finger_dof_set.insert(joint.dof);

  // Fingers: as named in the file, else one per movable chain leaving the palm.
  if (j.contains("fingers")) fingers_from_file(j["fingers"], robot, finger_dof_set, file, hand);
  else fingers_from_tree(robot, hand);
  if (hand.finger_dofs.empty()) fail(file, "the hand has no movable finger joints below '" + palm + "'");
  hand.theta_index.assign(static_cast<size_t>(robot.dof_count()), -1);
  for (size_t i = 0; i < hand.finger_dofs.size(); ++i) hand.theta_index[hand.finger_dofs[i]] = static_cast<int>(i);

  load_pads(j, robot, below, file, hand);
  load_home_posture(j, robot, below, file, hand);
  return hand;
}

std::vector<ObjectModel> load_objects(const std::string& path, std::vector<std::string>& warnings,
                                      const LoadLimits& limits) {
  const json j = parse_json_file(path, limits);
  if (!j.is_array()) fail(path, "the objects file must hold a JSON array");
  std::vector<ObjectModel> objects;
  const std::string dir = fs::path(path).parent_path().string();
  for (const json& o : j) objects.push_back(object_from_json_value(o, dir, path, warnings, limits));
  return objects;
}

}  // namespace

ObjectModel object_from_json(const std::string& json_text, const std::string& base_dir,
                             const std::string& origin_for_errors) {
  json j;
  try {
    j = json::parse(json_text);
  } catch (const json::exception& e) {
    fail(origin_for_errors, std::string("malformed JSON: ") + e.what());
  }
  std::vector<std::string> warnings;
  return object_from_json_value(j, base_dir, origin_for_errors, warnings, LoadLimits{});
}

std::shared_ptr<const Model> load_model(const std::string& config_path, const LoadLimits& limits) {
  auto model = std::make_shared<Model>();
  model->config_path = fs::absolute(config_path).lexically_normal().string();
  const std::string& file = model->config_path;
  if (!fs::exists(file)) fail(file, "scene configuration not found");
  const json scene = parse_json_file(file, limits);
  if (!scene.is_object()) fail(file, "the scene configuration must be a JSON object");
  const std::string dir = fs::path(file).parent_path().string();

  if (!scene.contains("hand") || !scene["hand"].is_string()) fail(file, "missing \"hand\" (path of the hand configuration)");
  const std::string hand_path = resolve(dir, scene["hand"].get<std::string>());
  if (!fs::exists(hand_path)) fail(hand_path, "hand configuration not found (named by " + file + ")");
  const json hand = parse_json_file(hand_path, limits);
  if (!hand.is_object() || !hand.contains("urdf") || !hand["urdf"].is_string()) fail(hand_path, "missing \"urdf\"");
  model->robot = load_urdf(resolve(fs::path(hand_path).parent_path().string(), hand["urdf"].get<std::string>()), limits);
  model->hand = load_hand(hand, model->robot, hand_path);

  if (scene.contains("objects")) {
    if (!scene["objects"].is_string()) fail(file, "\"objects\" must be a path");
    model->objects = load_objects(resolve(dir, scene["objects"].get<std::string>()), model->warnings, limits);
  }
  if (model->objects.empty()) fail(file, "the scene has no objects");
  model->default_object = scene.value("default_object", model->objects.front().name);
  if (model->object_index(model->default_object) < 0) fail(file, "default_object '" + model->default_object + "' is not among the objects");

  if (scene.contains("table")) {
    const json& t = scene["table"];
    model->table.height_m = finite_number(t.value("height_m", json(0.7)), "table.height_m", file);
    if (t.contains("half_extents_m")) model->table.half_extents_m = vec3_from(t["half_extents_m"], "table.half_extents_m", file);
    if (t.contains("centre_xy_m")) {
      const json& c = t["centre_xy_m"];
      if (!c.is_array() || c.size() != 2) fail(file, "table.centre_xy_m must be [x, y]");
      model->table.centre_xy_m = {finite_number(c[0], "table.centre_xy_m[0]", file), finite_number(c[1], "table.centre_xy_m[1]", file), 0.0};
    }
  }
  if (scene.contains("floor_height_m")) {
    model->floor_height_m = finite_number(scene["floor_height_m"], "floor_height_m", file);
    const double bottom = model->table.height_m - 2.0 * model->table.half_extents_m.z();
    if (model->floor_height_m > bottom) fail(file, "floor_height_m must be at or below the table's underside");
  }
  if (scene.contains("world_T_robot_base")) model->world_T_robot_base = pose_from(scene["world_T_robot_base"], "world_T_robot_base", file);
  if (scene.contains("object_pose")) model->world_T_object_start = pose_from(scene["object_pose"], "object_pose", file);
  if (scene.contains("camera")) {
    const json& c = scene["camera"];
    const Vec3 eye = vec3_from(c.value("xyz", json()), "camera.xyz", file);
    const Vec3 target = vec3_from(c.value("look_at", json()), "camera.look_at", file);
    const Vec3 z = (target - eye).normalized();
    if (!z.allFinite()) fail(file, "camera.look_at equals camera.xyz");
    Vec3 x = z.cross(Vec3::UnitZ());
    if (x.norm() < 1e-6) x = Vec3::UnitX();
    x.normalize();
    model->camera.world_T_camera.rotation.col(0) = x;
    model->camera.world_T_camera.rotation.col(1) = z.cross(x);
    model->camera.world_T_camera.rotation.col(2) = z;
    model->camera.world_T_camera.translation_m = eye;
    model->camera.fov_deg = finite_number(c.value("fov_deg", json(60.0)), "camera.fov_deg", file);
  }
  if (scene.contains("params")) {
    if (!scene["params"].is_object()) fail(file, "\"params\" must be an object of key: number");
    for (const auto& [key, value] : scene["params"].items()) {
      try {
        set_param(model->defaults, key, finite_number(value, "params." + key, file));
      } catch (const std::invalid_argument& e) {
        fail(file, e.what());
      }
    }
  }
  return model;
}

std::shared_ptr<const Model> load_model_with_object(const std::string& config_path,
                                                    const std::string& object_name_or_path,
                                                    const LoadLimits& limits) {
  auto loaded = load_model(config_path, limits);
  if (object_name_or_path.empty() || loaded->object_index(object_name_or_path) >= 0) {
    auto model = std::make_shared<Model>(*loaded);
    if (!object_name_or_path.empty()) model->default_object = object_name_or_path;
    return model;
  }
  if (!fs::exists(object_name_or_path)) {
    std::string names;
    for (const ObjectModel& o : loaded->objects) names += (names.empty() ? "" : ", ") + o.name;
    throw std::runtime_error("object '" + object_name_or_path + "' is neither a built-in object (" + names +
                             ") nor a mesh file that exists");
  }
  auto model = std::make_shared<Model>(*loaded);
  ObjectModel obj = object_from_mesh(fs::absolute(object_name_or_path).string(), 0.15, 1.0, model->warnings, limits);
  const int existing = model->object_index(obj.name);
  if (existing >= 0) model->objects[existing] = obj;
  else model->objects.push_back(obj);
  model->default_object = obj.name;
  return model;
}

// The bounded loaders with the default limits (model.hpp).
std::shared_ptr<const Model> load_model(const std::string& config_path) { return load_model(config_path, LoadLimits{}); }
std::shared_ptr<const Model> load_model_with_object(const std::string& config_path, const std::string& object_name_or_path) {
  return load_model_with_object(config_path, object_name_or_path, LoadLimits{});
}
RobotModel load_urdf(const std::string& urdf_path) { return load_urdf(urdf_path, LoadLimits{}); }
ObjectModel object_from_mesh(const std::string& path, double mass_kg, double scale, std::vector<std::string>& warnings) {
  return object_from_mesh(path, mass_kg, scale, warnings, LoadLimits{});
}

std::string asset_dir() {
  if (const char* env = std::getenv("GRASPD_ASSETS"); env != nullptr && *env != '\0') return env;
#ifdef GRASPD_DEFAULT_ASSET_DIR
  return GRASPD_DEFAULT_ASSET_DIR;
#else
  return "assets";
#endif
}

std::string default_config_path() { return (fs::path(asset_dir()) / "config" / "default.json").string(); }

}  // namespace graspd::engine
