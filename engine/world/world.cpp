#include "engine/world/world.hpp"

#include <ode/ode.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <variant>

#include "engine/kinematics/kinematics.hpp"

static_assert(std::is_same_v<dReal, double>, "graspd needs ODE built in double precision");

namespace graspd::engine {
namespace {

// Collision categories. ODE tests (a.category & b.collide) || (b.category & a.collide), so a
// pair collides when either side lists the other: robot links never list robot links.
constexpr unsigned long kTable = 1ul << 0;
constexpr unsigned long kObject = 1ul << 1;
constexpr unsigned long kHand = 1ul << 2;  ///< the palm and every link below it
constexpr unsigned long kArm = 1ul << 3;   ///< links between the root and the palm
constexpr unsigned long kRoot = 1ul << 4;  ///< the root body (kinematic)
constexpr unsigned long kFloor = 1ul << 5; ///< the floor plane under the table (static)

unsigned long collide_bits(unsigned long category) {
  switch (category) {
    case kTable: return kObject | kHand | kArm;
    case kFloor: return kObject | kHand | kArm;
    case kObject: return kTable | kHand | kRoot | kFloor;
    case kHand: return kObject | kTable | kFloor;
    case kArm: return kTable | kFloor;
    case kRoot: return kObject;
    default: return 0;
  }
}

/// Order of the two geoms handed to dCollide: the first one receives the contact normal
/// (ODE's normal points out of the second geom into the first), so hand < object < table.
int category_rank(unsigned long category) {
  switch (category) {
    case kHand: return 0;
    case kArm: return 1;
    case kObject: return 2;
    case kRoot: return 3;
    default: return 4;
  }
}

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr int kContactsPerCollide = 16;         ///< asked of dCollide, before keeping max_contacts_per_pair
constexpr double kMinBodyMass_kg = 1e-3;        ///< floor for massless links on movable joints
constexpr double kMinPrincipalInertia = 1e-12;  ///< kg m^2, keeps ODE's positive-definite check happy
constexpr double kContactSurfaceLayer_m = 1e-4;
constexpr double kDampingStability = 0.25;  ///< explicit joint damping: b dt <= this * reduced inertia
constexpr unsigned kStepMemoryReserve_bytes = 1u << 20;
constexpr double kMaxLinearSpeed_m_s = 100.0;
constexpr double kMaxAngularSpeed_rad_s = 1000.0;

/// ODE's process-wide initialisation, shared by every World: dInitODE2 when the first World is
/// made, dCloseODE when the last one goes. The mutex serialises the calls (ODE's own counter is
/// not thread-safe); it and the weak handle are the only process-wide state of this part.
class OdeLibrary {
 public:
  static std::shared_ptr<OdeLibrary> acquire() {
    std::lock_guard<std::mutex> lock(mutex());
    if (auto existing = current().lock()) return existing;
    dInitODE2(0);
    std::shared_ptr<OdeLibrary> library(new OdeLibrary, [](OdeLibrary* l) {
      std::lock_guard<std::mutex> close_lock(mutex());
      dCloseODE();
      delete l;
    });
    current() = library;
    return library;
  }

 private:
  OdeLibrary() = default;
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  static std::weak_ptr<OdeLibrary>& current() {
    static std::weak_ptr<OdeLibrary> w;
    return w;
  }
};

void to_ode(const Mat3& rotation, dMatrix3 out) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[4 * r + c] = rotation(r, c);
    out[4 * r + 3] = 0.0;
  }
}

Mat3 from_ode_rotation(const dReal* m) {
  Mat3 rotation;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) rotation(r, c) = m[4 * r + c];
  return rotation;
}

Vec3 from_ode(const dReal* v) { return {v[0], v[1], v[2]}; }

Pose body_pose(dBodyID body) { return {from_ode_rotation(dBodyGetRotation(body)), from_ode(dBodyGetPosition(body))}; }

void set_body_pose(dBodyID body, const Pose& world_T_body) {
  dMatrix3 r;
  to_ode(world_T_body.rotation, r);
  dBodySetRotation(body, r);
  const Vec3& t = world_T_body.translation_m;
  dBodySetPosition(body, t.x(), t.y(), t.z());
}

void stop_body(dBodyID body) {
  dBodySetLinearVel(body, 0, 0, 0);
  dBodySetAngularVel(body, 0, 0, 0);
  dBodySetForce(body, 0, 0, 0);
  dBodySetTorque(body, 0, 0, 0);
}

/// Sets an ODE mass with the body frame at the centre of mass; `inertia` about it, body axes.
void set_mass(dBodyID body, double mass_kg, const Mat3& inertia) {
  dMass m;
  dMassSetZero(&m);
  dMassSetParameters(&m, mass_kg, 0, 0, 0, inertia(0, 0), inertia(1, 1), inertia(2, 2), inertia(0, 1), inertia(0, 2),
                     inertia(1, 2));
  dBodySetMass(body, &m);
}

/// Makes an inertia tensor symmetric and strictly positive definite (tiny floor only).
Mat3 regularised(const Mat3& inertia) {
  Mat3 sym = 0.5 * (inertia + inertia.transpose());
  Eigen::SelfAdjointEigenSolver<Mat3> eig(sym);
  const double floor = std::max(kMinPrincipalInertia, 1e-9 * eig.eigenvalues().cwiseAbs().maxCoeff());
  if (eig.eigenvalues().minCoeff() >= floor) return sym;
  const Vec3 clamped = eig.eigenvalues().cwiseMax(floor);
  return eig.eigenvectors() * clamped.asDiagonal() * eig.eigenvectors().transpose();
}

/// A fine lat-long sampling of the ellipsoid surface, with the six axis points included.
ConvexHull ellipsoid_hull(const Ellipsoid& e) {
  constexpr int kRings = 16;      // polar angle steps (the equator is ring 8)
  constexpr int kMeridians = 32;  // azimuth steps (the x and y axes are meridians 0, 8, 16, 24)
  std::vector<Vec3> points;
  points.reserve(2 + (kRings - 1) * kMeridians);
  points.emplace_back(0, 0, e.radii_m.z());
  points.emplace_back(0, 0, -e.radii_m.z());
  for (int i = 1; i < kRings; ++i) {
    const double theta = std::numbers::pi * i / kRings;
    for (int j = 0; j < kMeridians; ++j) {
      const double phi = kTwoPi * j / kMeridians;
      points.emplace_back(e.radii_m.x() * std::sin(theta) * std::cos(phi), e.radii_m.y() * std::sin(theta) * std::sin(phi),
                          e.radii_m.z() * std::cos(theta));
    }
  }
  return convex_hull(points);
}

}  // namespace

struct World::Impl {
  /// What a geom is, reached through dGeomGetData.
  struct GeomTag {
    unsigned long category = 0;
    int link = -1;  ///< robot link, -1 for the object and the table
  };
  /// Vertex and index buffers of a triangle mesh: ODE keeps pointers to them.
  struct TriMesh {
    std::vector<dReal> vertices;
    std::vector<dTriIndex> indices;
    dTriMeshDataID data = nullptr;
  };
  struct Body {
    dBodyID id = nullptr;
    int primary_link = -1;  ///< the link whose frame orients the body
    Pose primary_T_body;    ///< body frame: the primary link's axes, origin at the centre of mass
    bool kinematic = false;
  };
  struct Dof {
    dJointID joint = nullptr;
    JointType type = JointType::Revolute;
    double lower = 0, upper = 0;
    double effort_limit = 0;  ///< <= 0: unlimited
    double damping = 0;       ///< N m s/rad (N s/m)
    double offset_rad = 0;    ///< multiple of 2 pi added to ODE's hinge angle (wrapped to (-pi, pi])
    double last_raw_rad = 0;
    double reduced_inertia = 0;  ///< kg m^2 (kg for sliders): child and parent about the joint axis
  };
  struct HandContact {
    int link = -1;
    int index = -1;  ///< into contacts / feedback
  };
  struct PadAccumulator {
    Vec3 weighted_point = Vec3::Zero();
    Vec3 weighted_normal = Vec3::Zero();
    Vec3 plain_point = Vec3::Zero();
    Vec3 plain_normal = Vec3::Zero();
    double weight = 0;
    int count = 0;
  };

  // Held first, released last.
  std::shared_ptr<OdeLibrary> library;
  std::shared_ptr<const Model> model;
  int object = -1;
  Params params;

  dWorldID world = nullptr;
  dSpaceID space = nullptr;
  dJointGroupID contact_group = nullptr;
  /// This world's own (self-threaded) stepping implementation: without one, every world steps on
  /// ODE's one process-wide default, whose job list is not safe for worlds stepped on two threads
  /// at once (two physical sessions aborted in ReleaseAJob).
  dThreadingImplementationID threading = nullptr;
  std::thread::id stepping_thread;

  std::vector<Body> bodies;            ///< robot bodies; bodies[0] carries the root
  std::vector<int> body_of_link;       ///< index into bodies
  std::vector<Pose> body_T_link;
  std::vector<Dof> dofs;               ///< RobotModel::dof_joints order
  dBodyID object_body = nullptr;
  dGeomID table_geom = nullptr;
  std::vector<GeomTag> tags;           ///< reserved up front: geoms point into it
  std::vector<std::unique_ptr<TriMesh>> meshes;

  Eigen::VectorXd torque_command;      ///< clamped, per dof
  Vec3 pending_impulse_N_s = Vec3::Zero();
  Vec3 pending_angular_impulse_N_m_s = Vec3::Zero();

  unsigned long solver_seed = 0;       ///< this world's state of ODE's random sequence
  dSurfaceParameters surface{};
  int max_contacts_per_pair = 4;

  // Per-step contact scratch.
  std::array<dContact, kMaxContacts> contacts{};
  std::array<dJointFeedback, kMaxContacts> feedback{};
  std::array<HandContact, kMaxContacts> hand_contacts{};
  int contact_count = 0;
  int hand_contact_count = 0;
  long invalid_contact_count = 0;  ///< contacts ODE produced with NaN or non-unit normals, dropped
  bool object_on_table = false;
  std::vector<PadContactReading> pads;
  std::vector<PadAccumulator> pad_scratch;
  KinematicsData kinematics;

  ~Impl() {
    if (contact_group) dJointGroupDestroy(contact_group);
    if (space) dSpaceDestroy(space);  // destroys its geoms (cleanup mode 1)
    for (auto& mesh : meshes)
      if (mesh->data) dGeomTriMeshDataDestroy(mesh->data);
    if (world) dWorldDestroy(world);  // destroys bodies and joints
    if (threading) dThreadingFreeImplementation(threading);
  }

  void build(std::shared_ptr<const Model> m, int object_index, const Params& p) {
    library = OdeLibrary::acquire();
    model = std::move(m);
    object = object_index;
    dAllocateODEDataForThread(dAllocateMaskAll);
    stepping_thread = std::this_thread::get_id();

    world = dWorldCreate();
    threading = dThreadingAllocateSelfThreadedImplementation();
    dWorldSetStepThreadingImplementation(world, dThreadingImplementationGetFunctions(threading), threading);
    space = dSimpleSpaceCreate(nullptr);
    contact_group = dJointGroupCreate(0);
    dWorldStepReserveInfo reserve{};
    reserve.struct_size = sizeof(reserve);
    reserve.reserve_factor = 1.5f;
    reserve.reserve_minimum = kStepMemoryReserve_bytes;
    dWorldSetStepMemoryReservationPolicy(world, &reserve);
    // Contacts may sink this deep without correction: a resting contact then persists from step
    // to step instead of flickering at zero depth (a standing cylinder chattered without it).
    dWorldSetContactSurfaceLayer(world, kContactSurfaceLayer_m);

    const RobotModel& robot = model->robot;
    size_t geom_count = 2;  // table and floor
    geom_count += object_geom_count(model->objects[object].shape);
    for (const LinkModel& link : robot.links) geom_count += link.collisions.size();
    tags.reserve(geom_count);
    resize_kinematics(robot, kinematics);

    build_robot();
    build_object();
    build_table();
    build_floor();

    pads.assign(model->hand.pads.size(), PadContactReading{});
    pad_scratch.assign(model->hand.pads.size(), PadAccumulator{});
    torque_command = Eigen::VectorXd::Zero(robot.dof_count());
    set_params(p);
    reset(home_joint_positions_rad(*model), model->world_T_object_start);
  }

  GeomTag* new_tag(unsigned long category, int link) {
    if (tags.size() == tags.capacity()) throw std::logic_error("World: geom tag storage exhausted");
    tags.push_back({category, link});
    return &tags.back();
  }

  dGeomID make_trimesh(const ConvexHull& hull) {
    auto mesh = std::make_unique<TriMesh>();
    mesh->vertices.reserve(3 * hull.vertices_m.size());
    for (const Vec3& v : hull.vertices_m) mesh->vertices.insert(mesh->vertices.end(), {v.x(), v.y(), v.z()});
    mesh->indices.reserve(3 * hull.triangles.size());
    for (const Eigen::Vector3i& t : hull.triangles)
      for (int k = 0; k < 3; ++k) mesh->indices.push_back(static_cast<dTriIndex>(t[k]));
    mesh->data = dGeomTriMeshDataCreate();
    dGeomTriMeshDataBuildDouble(mesh->data, mesh->vertices.data(), 3 * sizeof(dReal),
                                static_cast<int>(hull.vertices_m.size()), mesh->indices.data(),
                                static_cast<int>(mesh->indices.size()), 3 * sizeof(dTriIndex));
    dGeomID g = dCreateTriMesh(space, mesh->data, nullptr, nullptr, nullptr);
    meshes.push_back(std::move(mesh));
    return g;
  }

  /// An ODE geom for a shape. Cylinders of hand links long enough to be phalanges become
  /// capsules of the same radius and length (smooth finger contacts); ellipsoids and convex
  /// hulls become triangle meshes (ODE's convex geom yields one contact per pair through
  /// libccd, and an object resting on the table on it spins and drifts; the mesh rests).
  dGeomID make_geom(const Shape& shape, bool hand_link) {
    return std::visit(
        [&](const auto& s) -> dGeomID {
          using S = std::decay_t<decltype(s)>;
          if constexpr (std::is_same_v<S, Sphere>) {
            return dCreateSphere(space, s.radius_m);
          } else if constexpr (std::is_same_v<S, Box>) {
            return dCreateBox(space, 2 * s.half_extents_m.x(), 2 * s.half_extents_m.y(), 2 * s.half_extents_m.z());
          } else if constexpr (std::is_same_v<S, Cylinder>) {
            if (hand_link && s.half_length_m >= s.radius_m) return dCreateCapsule(space, s.radius_m, 2 * s.half_length_m);
            return dCreateCylinder(space, s.radius_m, 2 * s.half_length_m);
          } else if constexpr (std::is_same_v<S, Capsule>) {
            return dCreateCapsule(space, s.radius_m, 2 * s.half_length_m);
          } else if constexpr (std::is_same_v<S, Ellipsoid>) {
            return make_trimesh(ellipsoid_hull(s));
          } else if constexpr (std::is_same_v<S, ConvexParts>) {
            return make_trimesh(s.hull);  // one geom: the hull (build_object places the parts)
          } else {
            return make_trimesh(s);
          }
        },
        shape);
  }

  void tag_geom(dGeomID g, unsigned long category, int link) {
    dGeomSetData(g, new_tag(category, link));
    dGeomSetCategoryBits(g, category);
    dGeomSetCollideBits(g, collide_bits(category));
  }

  void build_robot() {
    const RobotModel& robot = model->robot;
    const int n_links = static_cast<int>(robot.links.size());
    if (n_links == 0) throw std::invalid_argument("World: the robot has no links");
    const std::vector<Pose> primary_T_link = assign_bodies();
    create_bodies(primary_T_link);
    body_T_link.resize(n_links);
    for (int l = 0; l < n_links; ++l) body_T_link[l] = bodies[body_of_link[l]].primary_T_body.inverse() * primary_T_link[l];

    // Bodies at q = 0, where ODE's joint coordinates are zero.
    forward_kinematics(robot, model->world_T_robot_base, Eigen::VectorXd::Zero(robot.dof_count()), kinematics);
    for (Body& body : bodies) set_body_pose(body.id, kinematics.world_T_link[body.primary_link] * body.primary_T_body);
    create_joints();
    compute_reduced_inertias();
    create_link_geoms();
  }

  /// Bodies: the root, and every link on a movable joint; links on fixed joints are merged into
  /// their parent's body. Fills body_of_link and `bodies` (without ODE ids); returns each link's
  /// pose in its body's primary link.
  std::vector<Pose> assign_bodies() {
    const RobotModel& robot = model->robot;
    const int n_links = static_cast<int>(robot.links.size());
    body_of_link.assign(n_links, -1);
    std::vector<Pose> primary_T_link(n_links);
    for (int l = 0; l < n_links; ++l) {
      const int pj = robot.links[l].parent_joint;
      if (pj >= 0 && robot.joints[pj].type == JointType::Fixed) {
        const JointModel& joint = robot.joints[pj];
        body_of_link[l] = body_of_link[joint.parent_link];
        primary_T_link[l] = primary_T_link[joint.parent_link] * joint.parent_T_joint;
      } else {
        body_of_link[l] = static_cast<int>(bodies.size());
        bodies.push_back({nullptr, l, Pose{}, l == 0});
      }
    }
    return primary_T_link;
  }

  /// The ODE bodies with the mass properties of the links each carries, in the primary link's
  /// frame (the root kinematic).
  void create_bodies(const std::vector<Pose>& primary_T_link) {
    const RobotModel& robot = model->robot;
    double lightest_link_mass_kg = std::numeric_limits<double>::infinity();
    for (const LinkModel& link : robot.links)
      if (link.mass_kg > 0) lightest_link_mass_kg = std::min(lightest_link_mass_kg, link.mass_kg);
    if (!std::isfinite(lightest_link_mass_kg)) lightest_link_mass_kg = kMinBodyMass_kg;
    for (size_t b = 0; b < bodies.size(); ++b) {
      Vec3 com = Vec3::Zero();
      Mat3 inertia = Mat3::Zero();
      const double mass = body_mass_properties(static_cast<int>(b), primary_T_link, lightest_link_mass_kg, com, inertia);
      Body& body = bodies[b];
      body.primary_T_body = Pose::from_translation(com);
      body.id = dBodyCreate(world);
      set_mass(body.id, mass, regularised(inertia));
      if (body.kinematic) {
        dBodySetKinematic(body.id);
        dBodyDisable(body.id);  // fixed in the world: not an island of its own each step (see step)
      }
    }
  }

  /// The mass (returned), centre of mass and inertia about it of body `b`, in its primary link's
  /// frame.
  double body_mass_properties(int b, const std::vector<Pose>& primary_T_link, double lightest_link_mass_kg, Vec3& com,
                              Mat3& inertia) const {
    const RobotModel& robot = model->robot;
    const int n_links = static_cast<int>(robot.links.size());
    double mass = 0;
    Vec3 moment = Vec3::Zero();
    for (int l = 0; l < n_links; ++l)
      if (body_of_link[l] == b) {
        mass += robot.links[l].mass_kg;
        moment += robot.links[l].mass_kg * (primary_T_link[l] * robot.links[l].link_T_com.translation_m);
      }
    if (mass > 0) {
      com = moment / mass;
      for (int l = 0; l < n_links; ++l) {
        if (body_of_link[l] != b) continue;
        const LinkModel& link = robot.links[l];
        const Mat3 r = primary_T_link[l].rotation * link.link_T_com.rotation;
        const Vec3 d = primary_T_link[l] * link.link_T_com.translation_m - com;
        inertia += r * link.inertia_kg_m2 * r.transpose() + link.mass_kg * (d.squaredNorm() * Mat3::Identity() - d * d.transpose());
      }
    } else {
      // A massless link on a movable joint: a light body keeps its dof (a tenth of the lightest
      // link, so that the mass ratios stay within what dWorldQuickStep handles).
      mass = std::max(kMinBodyMass_kg, 0.1 * lightest_link_mass_kg);
      inertia = Mat3::Identity() * (0.4 * mass * 0.02 * 0.02);
    }
    return mass;
  }

  /// The ODE joints, one per dof, at the bodies' q = 0 poses: body 1 is the child, so ODE's
  /// positive angle is the URDF's.
  void create_joints() {
    const RobotModel& robot = model->robot;
    dofs.assign(robot.dof_count(), Dof{});
    for (int d = 0; d < robot.dof_count(); ++d) {
      const int ji = robot.dof_joints[d];
      const JointModel& joint = robot.joints[ji];
      Dof& dof = dofs[d];
      dof.type = joint.type;
      dof.lower = joint.lower_rad;
      dof.upper = joint.upper_rad;
      dof.effort_limit = joint.effort_limit;
      dof.damping = joint.damping;
      const Body& child = bodies[body_of_link[joint.child_link]];
      const Body& parent = bodies[body_of_link[joint.parent_link]];
      const dBodyID parent_id = parent.kinematic ? nullptr : parent.id;
      const Vec3& anchor = kinematics.joint_origin_world_m[ji];
      const Vec3& axis = kinematics.joint_axis_world[ji];
      if (joint.type == JointType::Revolute) {
        dof.joint = dJointCreateHinge(world, nullptr);
        dJointAttach(dof.joint, child.id, parent_id);
        dJointSetHingeAnchor(dof.joint, anchor.x(), anchor.y(), anchor.z());
        dJointSetHingeAxis(dof.joint, axis.x(), axis.y(), axis.z());
        if (joint.upper_rad - joint.lower_rad < kTwoPi) {
          dJointSetHingeParam(dof.joint, dParamLoStop, std::max(joint.lower_rad, -std::numbers::pi));
          dJointSetHingeParam(dof.joint, dParamHiStop, std::min(joint.upper_rad, std::numbers::pi));
        }
      } else {
        dof.joint = dJointCreateSlider(world, nullptr);
        dJointAttach(dof.joint, child.id, parent_id);
        dJointSetSliderAxis(dof.joint, axis.x(), axis.y(), axis.z());
        dJointSetSliderParam(dof.joint, dParamLoStop, joint.lower_rad);
        dJointSetSliderParam(dof.joint, dParamHiStop, joint.upper_rad);
      }
    }
  }

  /// The links' collision geoms, placed on their link's body and tagged hand, arm or root.
  void create_link_geoms() {
    const RobotModel& robot = model->robot;
    const int n_links = static_cast<int>(robot.links.size());
    std::vector<bool> below_palm(n_links, false);
    if (model->hand.palm_link >= 0 && model->hand.palm_link < n_links) below_palm[model->hand.palm_link] = true;
    for (int l = 1; l < n_links; ++l) {
      const int pj = robot.links[l].parent_joint;
      if (pj >= 0 && below_palm[robot.joints[pj].parent_link]) below_palm[l] = true;
    }
    for (int l = 0; l < n_links; ++l) {
      const unsigned long category = below_palm[l] ? kHand : body_of_link[l] == 0 ? kRoot : kArm;
      for (const LinkGeometry& geometry : robot.links[l].collisions) {
        dGeomID g = make_geom(geometry.shape, category == kHand);
        tag_geom(g, category, l);
        dGeomSetBody(g, bodies[body_of_link[l]].id);
        const Pose body_T_geom = body_T_link[l] * geometry.link_T_geometry;
        dMatrix3 r;
        to_ode(body_T_geom.rotation, r);
        dGeomSetOffsetRotation(g, r);
        dGeomSetOffsetPosition(g, body_T_geom.translation_m.x(), body_T_geom.translation_m.y(),
                               body_T_geom.translation_m.z());
      }
    }
  }

  void build_object() {
    const ObjectModel& o = model->objects[object];
    if (!(o.mass_kg > 0) || !std::isfinite(o.mass_kg))
      throw std::invalid_argument("World: object '" + o.name + "' needs a positive mass");
    object_body = dBodyCreate(world);
    set_mass(object_body, o.mass_kg, regularised(o.inertia_kg_m2));
    // A non-convex object: one triangle mesh per convex part, all on the one body.
    const auto* parts = std::get_if<ConvexParts>(&o.shape);
    if (parts != nullptr && !parts->parts.empty()) {
      for (const ConvexHull& part : parts->parts) {
        dGeomID g = make_trimesh(part);
        tag_geom(g, kObject, -1);
        dGeomSetBody(g, object_body);
      }
      return;
    }
    dGeomID g = make_geom(o.shape, false);
    tag_geom(g, kObject, -1);
    dGeomSetBody(g, object_body);
  }

  /// ODE geoms the object needs: one per convex part, else one.
  static size_t object_geom_count(const Shape& shape) {
    const auto* parts = std::get_if<ConvexParts>(&shape);
    return parts != nullptr && !parts->parts.empty() ? parts->parts.size() : 1;
  }

  /// The floor: a static plane at Model::floor_height_m, so that nothing falls forever.
  void build_floor() {
    dGeomID floor = dCreatePlane(space, 0, 0, 1, model->floor_height_m);
    tag_geom(floor, kFloor, -1);
  }

  void build_table() {
    const TableModel& t = model->table;
    table_geom = dCreateBox(space, 2 * t.half_extents_m.x(), 2 * t.half_extents_m.y(), 2 * t.half_extents_m.z());
    dGeomSetPosition(table_geom, t.centre_xy_m.x(), t.centre_xy_m.y(), t.height_m - t.half_extents_m.z());
    tag_geom(table_geom, kTable, -1);
  }

  void set_params(const Params& p) {
    params = p;
    dWorldSetGravity(world, 0, 0, -p.gravity_m_s2);
    dWorldSetQuickStepNumIterations(world, std::max(1, static_cast<int>(std::lround(p.quickstep_iterations))));
    max_contacts_per_pair = std::clamp(static_cast<int>(std::lround(p.max_contacts_per_pair)), 1, 64);
    surface = dSurfaceParameters{};
    surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
    surface.mu = p.friction;
    surface.soft_erp = p.contact_erp;
    surface.soft_cfm = p.contact_cfm;
  }

  double raw_position(const Dof& dof) const {
    return dof.type == JointType::Revolute ? dJointGetHingeAngle(dof.joint) : dJointGetSliderPosition(dof.joint);
  }
  double velocity(const Dof& dof) const {
    return dof.type == JointType::Revolute ? dJointGetHingeAngleRate(dof.joint) : dJointGetSliderPositionRate(dof.joint);
  }

  void reset(const Eigen::VectorXd& q_in, const Pose& world_T_object) {
    const RobotModel& robot = model->robot;
    if (q_in.size() != robot.dof_count())
      throw std::invalid_argument("World::reset: " + std::to_string(q_in.size()) + " joint positions for " +
                                  std::to_string(robot.dof_count()) + " dofs");
    if (!q_in.allFinite() || !world_T_object.all_finite())
      throw std::invalid_argument("World::reset: non-finite joint positions or object pose");
    Eigen::VectorXd q = q_in;
    for (int d = 0; d < q.size(); ++d) q[d] = std::clamp(q[d], dofs[d].lower, dofs[d].upper);
    forward_kinematics(robot, model->world_T_robot_base, q, kinematics);
    for (Body& body : bodies) {
      set_body_pose(body.id, kinematics.world_T_link[body.primary_link] * body.primary_T_body);
      stop_body(body.id);
      if (!body.kinematic) dBodyEnable(body.id);
    }
    set_body_pose(object_body, world_T_object);
    stop_body(object_body);
    dBodyEnable(object_body);
    for (int d = 0; d < q.size(); ++d) {
      Dof& dof = dofs[d];
      dof.last_raw_rad = raw_position(dof);
      dof.offset_rad = dof.type == JointType::Revolute ? kTwoPi * std::round((q[d] - dof.last_raw_rad) / kTwoPi) : 0.0;
    }
    torque_command.setZero();
    solver_seed = 0;
    pending_impulse_N_s.setZero();
    pending_angular_impulse_N_m_s.setZero();
    contact_count = 0;
    hand_contact_count = 0;
    object_on_table = false;
    std::fill(pads.begin(), pads.end(), PadContactReading{});
  }

  /// Inertia of a body about a world axis through `point` (kg m^2), or its mass for a slider.
  static double inertia_about(dBodyID body, JointType type, const Vec3& point, const Vec3& axis) {
    dMass m;
    dBodyGetMass(body, &m);
    if (type == JointType::Prismatic) return m.mass;
    const Pose world_T_body = body_pose(body);
    Mat3 inertia;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) inertia(r, c) = m.I[4 * r + c];
    const Vec3 a = world_T_body.rotation.transpose() * axis;
    return a.dot(inertia * a) + m.mass * axis.cross(world_T_body.translation_m - point).squaredNorm();
  }

  void compute_reduced_inertias() {
    for (Dof& dof : dofs) {
      const dBodyID child = dJointGetBody(dof.joint, 0);
      const dBodyID parent = dJointGetBody(dof.joint, 1);
      dVector3 anchor{0, 0, 0, 0}, axis{0, 0, 1, 0};
      if (dof.type == JointType::Revolute) {
        dJointGetHingeAnchor(dof.joint, anchor);
        dJointGetHingeAxis(dof.joint, axis);
      } else {
        dJointGetSliderAxis(dof.joint, axis);
      }
      const double ic = inertia_about(child, dof.type, from_ode(anchor), from_ode(axis));
      const double ip = parent ? inertia_about(parent, dof.type, from_ode(anchor), from_ode(axis)) : 0.0;
      dof.reduced_inertia = parent ? ic * ip / (ic + ip) : ic;
    }
  }

  static void near_callback(void* data, dGeomID a, dGeomID b) { static_cast<Impl*>(data)->collide(a, b); }

  void collide(dGeomID a, dGeomID b) {
    const auto* ta = static_cast<const GeomTag*>(dGeomGetData(a));
    const auto* tb = static_cast<const GeomTag*>(dGeomGetData(b));
    if (category_rank(ta->category) > category_rank(tb->category)) {
      std::swap(a, b);
      std::swap(ta, tb);
    }
    dBodyID ba = dGeomGetBody(a);
    dBodyID bb = dGeomGetBody(b);
    const bool a_moves = ba && !dBodyIsKinematic(ba);
    const bool b_moves = bb && !dBodyIsKinematic(bb);
    if (!a_moves && !b_moves) return;
    const int room = kMaxContacts - contact_count;
    if (room <= 0) return;
    int n = dCollide(a, b, std::min(room, kContactsPerCollide), &contacts[contact_count].geom, sizeof(dContact));
    n = drop_invalid_contacts(contact_count, n);
    if (n > max_contacts_per_pair) n = keep_spread_contacts(contact_count, n, max_contacts_per_pair);
    const bool hand_object = ta->category == kHand && tb->category == kObject;
    if (ta->category == kObject && tb->category == kTable && n > 0) object_on_table = true;
    for (int i = contact_count; i < contact_count + n; ++i) {
      contacts[i].surface = surface;
      dJointID j = dJointCreateContact(world, contact_group, &contacts[i]);
      dJointAttach(j, ba, bb);
      if (hand_object) {
        dJointSetFeedback(j, &feedback[i]);
        hand_contacts[hand_contact_count++] = {ta->link, i};
      }
    }
    contact_count += n;
  }

  /// Removes contacts with a non-finite or non-unit normal, point or depth: ODE's cylinder-sphere
  /// collider divides by zero when the sphere's centre lies on the cylinder's axis (deep inside),
  /// and a NaN in a contact makes dWorldQuickStep abort the process.
  int drop_invalid_contacts(int first, int n) {
    int kept = 0;
    for (int i = 0; i < n; ++i) {
      const dContactGeom& g = contacts[first + i].geom;
      const Vec3 normal = from_ode(g.normal);
      const bool valid = normal.allFinite() && std::abs(normal.squaredNorm() - 1.0) < 1e-6 && from_ode(g.pos).allFinite() &&
                         std::isfinite(g.depth);
      if (!valid) continue;
      if (kept != i) contacts[first + kept] = contacts[first + i];
      ++kept;
    }
    invalid_contact_count += n - kept;
    return kept;
  }

  /// Keeps `keep` of the `n` contacts starting at `first`: the deepest, then each time the one
  /// farthest from those kept (ODE lists contacts in a fixed order, and the first few of a
  /// cylinder's rim lie on one side, which would rock the object).
  int keep_spread_contacts(int first, int n, int keep) {
    dContact* c = &contacts[first];
    int deepest = 0;
    for (int i = 1; i < n; ++i)
      if (c[i].geom.depth > c[deepest].geom.depth) deepest = i;
    std::swap(c[0], c[deepest]);
    for (int k = 1; k < keep; ++k) {
      int best = k;
      double best_distance = -1;
      for (int i = k; i < n; ++i) {
        double nearest = std::numeric_limits<double>::infinity();
        for (int j = 0; j < k; ++j) nearest = std::min(nearest, (from_ode(c[i].geom.pos) - from_ode(c[j].geom.pos)).squaredNorm());
        if (nearest > best_distance) {
          best_distance = nearest;
          best = i;
        }
      }
      std::swap(c[k], c[best]);
    }
    return keep;
  }

  void ensure_thread_data() {
    const std::thread::id id = std::this_thread::get_id();
    if (id == stepping_thread) return;
    dAllocateODEDataForThread(dAllocateMaskAll);
    stepping_thread = id;
  }

  void step(double dt_s) {
    if (!(dt_s > 0) || !std::isfinite(dt_s)) throw std::invalid_argument("World::step: dt_s must be positive and finite");
    ensure_thread_data();
    if (!all_finite()) return;  // ODE aborts on non-finite states: a faulted world waits for reset()

    // Joint torques (held commands) and the URDF's viscous damping, explicit, each capped where
    // it would make the step unstable: b dt <= 0.25 mu, mu the reduced inertia of the joint's two
    // bodies about its axis. (The fingers' distal-versus-proximal mode has an inertia of a few
    // 1e-6 kg m^2, so their URDF damping is mostly capped away at 1 ms. ODE's alternative, a
    // velocity motor with CFM 1/b, is stable but spoils dWorldQuickStep's convergence when the
    // fingers touch the table: they then chatter at tens of rad/s.)
    for (size_t d = 0; d < dofs.size(); ++d) {
      const Dof& dof = dofs[d];
      const double damping = std::min(dof.damping, kDampingStability * dof.reduced_inertia / dt_s);
      const double tau = torque_command[static_cast<Eigen::Index>(d)] - damping * velocity(dof);
      if (dof.type == JointType::Revolute) dJointAddHingeTorque(dof.joint, tau);
      else dJointAddSliderForce(dof.joint, tau);
    }
    if (!pending_impulse_N_s.isZero(0.0) || !pending_angular_impulse_N_m_s.isZero(0.0)) {
      const Vec3 f = pending_impulse_N_s / dt_s;
      const Vec3 t = pending_angular_impulse_N_m_s / dt_s;
      dBodyAddForce(object_body, f.x(), f.y(), f.z());
      dBodyAddTorque(object_body, t.x(), t.y(), t.z());
      pending_impulse_N_s.setZero();
      pending_angular_impulse_N_m_s.setZero();
    }

    contact_count = 0;
    hand_contact_count = 0;
    object_on_table = false;
    dSpaceCollide(space, this, &Impl::near_callback);
    // dWorldQuickStep shuffles its constraint rows with ODE's one process-wide random seed: each
    // World keeps its own sequence, so a world stepped alone repeats itself exactly. (Worlds
    // stepped at the same time on other threads interleave their draws: race-free, since ODE
    // updates the seed atomically, but then not bit-reproducible.)
    dRandSetSeed(solver_seed);
    // The fixed root stays disabled, so that dWorldQuickStep does not step it as an island of
    // its own (it did: 2.5 islands a step in a lift, one of them the root alone). A contact of
    // the object with it pulls it into the object's island, which enables it again.
    if (bodies[0].kinematic && dBodyIsEnabled(bodies[0].id)) dBodyDisable(bodies[0].id);
    dWorldQuickStep(world, dt_s);
    solver_seed = dRandGetSeed();
    read_pads();
    dJointGroupEmpty(contact_group);

    // Follow the hinges across +-pi.
    for (Dof& dof : dofs) {
      if (dof.type != JointType::Revolute) continue;
      const double raw = raw_position(dof);
      dof.offset_rad -= kTwoPi * std::round((raw - dof.last_raw_rad) / kTwoPi);
      dof.last_raw_rad = raw;
    }
  }

  void read_pads() {
    const auto& pad_models = model->hand.pads;
    for (size_t k = 0; k < pad_models.size(); ++k) pad_scratch[k] = PadAccumulator{};
    for (int c = 0; c < hand_contact_count; ++c) {
      const HandContact& hc = hand_contacts[c];
      const dContactGeom& geom = contacts[hc.index].geom;
      const Vec3 point = from_ode(geom.pos);
      const Vec3 normal = from_ode(geom.normal);  // out of the object into the hand
      const double force = from_ode(feedback[hc.index].f1).dot(normal);
      for (size_t k = 0; k < pad_models.size(); ++k) {
        const PadModel& pad = pad_models[k];
        if (pad.link != hc.link) continue;
        const Vec3 x_k = world_T_link(pad.link) * pad.position_link_m;
        if ((point - x_k).norm() > 2.0 * pad.radius_m) continue;
        PadAccumulator& acc = pad_scratch[k];
        const double w = std::max(force, 0.0);
        acc.weighted_point += w * point;
        acc.weighted_normal += w * normal;
        acc.plain_point += point;
        acc.plain_normal += normal;
        acc.weight += w;
        acc.count += 1;
      }
    }
    for (size_t k = 0; k < pad_models.size(); ++k) {
      const PadAccumulator& acc = pad_scratch[k];
      PadContactReading& r = pads[k];
      r = PadContactReading{};
      if (acc.count == 0) continue;
      r.in_contact = true;
      r.normal_force_N = acc.weight;
      if (acc.weight > 0) {
        r.point_world_m = acc.weighted_point / acc.weight;
        r.normal_world = acc.weighted_normal.normalized();
      } else {
        r.point_world_m = acc.plain_point / acc.count;
        r.normal_world = acc.plain_normal.normalized();
      }
    }
  }

  static bool body_ok(dBodyID b) {
    const Vec3 p = from_ode(dBodyGetPosition(b));
    const dReal* q = dBodyGetQuaternion(b);
    const Vec3 v = from_ode(dBodyGetLinearVel(b));
    const Vec3 w = from_ode(dBodyGetAngularVel(b));
    return p.allFinite() && std::isfinite(q[0]) && std::isfinite(q[1]) && std::isfinite(q[2]) && std::isfinite(q[3]) &&
           v.allFinite() && w.allFinite() && v.norm() < kMaxLinearSpeed_m_s && w.norm() < kMaxAngularSpeed_rad_s;
  }
  bool all_finite() const {
    for (const Body& body : bodies)
      if (!body_ok(body.id)) return false;
    return body_ok(object_body);
  }

  Pose world_T_link(int link) const { return body_pose(bodies[body_of_link[link]].id) * body_T_link[link]; }
};

World::World(std::shared_ptr<const Model> model, int object_index, const Params& params) : impl_(std::make_unique<Impl>()) {
  if (!model) throw std::invalid_argument("World: null model");
  if (object_index < 0 || object_index >= static_cast<int>(model->objects.size()))
    throw std::invalid_argument("World: object index " + std::to_string(object_index) + " is out of range (the model has " +
                                std::to_string(model->objects.size()) + " objects)");
  impl_->build(std::move(model), object_index, params);
}

World::~World() = default;

void World::reset(const Eigen::VectorXd& joint_position_rad, const Pose& world_T_object) {
  impl_->reset(joint_position_rad, world_T_object);
}

void World::set_joint_torques(const Eigen::VectorXd& torque_Nm) {
  if (torque_Nm.size() != impl_->torque_command.size())
    throw std::invalid_argument("World::set_joint_torques: " + std::to_string(torque_Nm.size()) + " torques for " +
                                std::to_string(impl_->torque_command.size()) + " dofs");
  for (Eigen::Index d = 0; d < torque_Nm.size(); ++d) {
    const double limit = impl_->dofs[static_cast<size_t>(d)].effort_limit;
    double tau = std::isfinite(torque_Nm[d]) ? torque_Nm[d] : 0.0;
    if (limit > 0) tau = std::clamp(tau, -limit, limit);
    impl_->torque_command[d] = tau;
  }
}

void World::add_object_force(const Vec3& force_N, const Vec3& point_world_m) {
  if (!force_N.allFinite() || !point_world_m.allFinite()) return;
  dBodyAddForceAtPos(impl_->object_body, force_N.x(), force_N.y(), force_N.z(), point_world_m.x(), point_world_m.y(),
                     point_world_m.z());
}

void World::add_object_impulse(const Vec3& impulse_N_s, const Vec3& point_world_m) {
  if (!impulse_N_s.allFinite() || !point_world_m.allFinite()) return;
  const Vec3 com = from_ode(dBodyGetPosition(impl_->object_body));
  impl_->pending_impulse_N_s += impulse_N_s;
  impl_->pending_angular_impulse_N_m_s += (point_world_m - com).cross(impulse_N_s);
}

void World::set_object_pose(const Pose& world_T_object, const Vec6& twist) {
  if (!world_T_object.all_finite() || !twist.allFinite()) return;
  dBodyID b = impl_->object_body;
  set_body_pose(b, world_T_object);
  dBodySetLinearVel(b, twist[0], twist[1], twist[2]);
  dBodySetAngularVel(b, twist[3], twist[4], twist[5]);
  dBodyEnable(b);
}

void World::set_params(const Params& params) { impl_->set_params(params); }

void World::step(double dt_s) { impl_->step(dt_s); }

void World::read(WorldState& out) const {
  const Impl& w = *impl_;
  const Eigen::Index n = static_cast<Eigen::Index>(w.dofs.size());
  if (out.joint_position_rad.size() != n) out.joint_position_rad.resize(n);
  if (out.joint_velocity_rad_s.size() != n) out.joint_velocity_rad_s.resize(n);
  if (out.joint_torque_Nm.size() != n) out.joint_torque_Nm.resize(n);
  for (Eigen::Index d = 0; d < n; ++d) {
    const Impl::Dof& dof = w.dofs[static_cast<size_t>(d)];
    out.joint_position_rad[d] = dof.offset_rad + w.raw_position(dof);
    out.joint_velocity_rad_s[d] = w.velocity(dof);
    out.joint_torque_Nm[d] = w.torque_command[d];
  }
  out.world_T_object = body_pose(w.object_body);
  out.object_twist.head<3>() = from_ode(dBodyGetLinearVel(w.object_body));
  out.object_twist.tail<3>() = from_ode(dBodyGetAngularVel(w.object_body));
  if (out.pads.size() != w.pads.size()) out.pads.resize(w.pads.size());
  std::copy(w.pads.begin(), w.pads.end(), out.pads.begin());
  out.object_on_table = w.object_on_table;
  out.contact_count = w.contact_count;
}

bool World::finite() const { return impl_->all_finite(); }

Pose World::world_T_link(int link) const {
  if (link < 0 || link >= static_cast<int>(impl_->body_of_link.size()))
    throw std::out_of_range("World::world_T_link: no link " + std::to_string(link));
  return impl_->world_T_link(link);
}

namespace {
BodyMassProperties mass_of(dBodyID body) {
  dMass m;
  dBodyGetMass(body, &m);
  const Pose world_T_body = body_pose(body);
  Mat3 inertia;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) inertia(r, c) = m.I[4 * r + c];
  return {m.mass, world_T_body * from_ode(m.c), world_T_body.rotation * inertia * world_T_body.rotation.transpose()};
}
}  // namespace

BodyMassProperties World::link_body_mass(int link) const {
  if (link < 0 || link >= static_cast<int>(impl_->body_of_link.size()))
    throw std::out_of_range("World::link_body_mass: no link " + std::to_string(link));
  return mass_of(impl_->bodies[impl_->body_of_link[link]].id);
}

BodyMassProperties World::object_body_mass() const { return mass_of(impl_->object_body); }

long World::invalid_contact_count() const { return impl_->invalid_contact_count; }

int World::body_count() const { return static_cast<int>(impl_->bodies.size()) + 1; }

const Model& World::model() const { return *impl_->model; }

int World::object_index() const { return impl_->object; }

void resize_world_state(const Model& model, WorldState& state) {
  const int n = model.robot.dof_count();
  state.joint_position_rad = Eigen::VectorXd::Zero(n);
  state.joint_velocity_rad_s = Eigen::VectorXd::Zero(n);
  state.joint_torque_Nm = Eigen::VectorXd::Zero(n);
  state.pads.assign(model.hand.pads.size(), PadContactReading{});
  state.world_T_object = Pose{};
  state.object_twist.setZero();
  state.object_on_table = false;
  state.contact_count = 0;
}

ObjectLoss object_lost(const Model& model, int object, const Pose& world_T_object, bool in_hand) {
  if (in_hand || object < 0 || object >= static_cast<int>(model.objects.size())) return ObjectLoss::None;
  const double size_m = bounding_radius_m(model.objects[static_cast<size_t>(object)].shape);
  const Vec3& p = world_T_object.translation_m;
  const TableModel& t = model.table;
  if (p.z() < t.height_m - size_m) return ObjectLoss::BelowTable;
  const double off_x = std::abs(p.x() - t.centre_xy_m.x()) - t.half_extents_m.x();
  const double off_y = std::abs(p.y() - t.centre_xy_m.y()) - t.half_extents_m.y();
  if (std::max(off_x, off_y) > size_m || p.z() > t.height_m + kWorkspaceHeight_m || !p.allFinite())
    return ObjectLoss::OutsideWorkspace;
  return ObjectLoss::None;
}

const char* object_loss_name(ObjectLoss loss) {
  switch (loss) {
    case ObjectLoss::BelowTable: return "below_table";
    case ObjectLoss::OutsideWorkspace: return "outside_workspace";
    case ObjectLoss::None: break;
  }
  return "none";
}

}  // namespace graspd::engine
