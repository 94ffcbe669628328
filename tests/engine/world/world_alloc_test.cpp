// World::step allocates nothing after warm-up. Every heap allocation of the process is counted
// here: malloc and its relatives are interposed (forwarding to glibc), which catches libstdc++'s
// operator new, Eigen and ODE alike; ODE's own allocations are also counted through its
// allocation handlers.
#include <ode/ode.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <cstddef>

#include "engine/world/world.hpp"
#include "world_models.hpp"

extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* ptr, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
void __libc_free(void* ptr);
}

namespace {
std::atomic<long> g_heap_allocations{0};
std::atomic<long> g_ode_allocations{0};
void count() { g_heap_allocations.fetch_add(1, std::memory_order_relaxed); }
}  // namespace

extern "C" void* malloc(size_t size) noexcept {
  count();
  return __libc_malloc(size);
}
extern "C" void* calloc(size_t n, size_t size) noexcept {
  count();
  return __libc_calloc(n, size);
}
extern "C" void* realloc(void* ptr, size_t size) noexcept {
  count();
  return __libc_realloc(ptr, size);
}
extern "C" void* memalign(size_t alignment, size_t size) noexcept {
  count();
  return __libc_memalign(alignment, size);
}
extern "C" void* aligned_alloc(size_t alignment, size_t size) noexcept {
  count();
  return __libc_memalign(alignment, size);
}
extern "C" int posix_memalign(void** out, size_t alignment, size_t size) noexcept {
  count();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}

namespace graspd::engine {
namespace {

void* ode_alloc(dsizeint size) {
  g_ode_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* ode_realloc(void* ptr, dsizeint, dsizeint size) {
  g_ode_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(ptr, size);
}
void ode_free(void* ptr, dsizeint) { __libc_free(ptr); }

/// ODE's allocation handlers count for the lifetime of this object.
struct CountOdeAllocations {
  CountOdeAllocations() {
    dSetAllocHandler(&ode_alloc);
    dSetReallocHandler(&ode_realloc);
    dSetFreeHandler(&ode_free);
  }
  ~CountOdeAllocations() {
    dSetAllocHandler(nullptr);
    dSetReallocHandler(nullptr);
    dSetFreeHandler(nullptr);
  }
};

TEST(WorldAllocation, TheCounterSeesAllocations) {
  const long before = g_heap_allocations.load();
  auto* p = new std::vector<double>(100);
  Eigen::VectorXd v = Eigen::VectorXd::Zero(1000);
  delete p;
  EXPECT_GE(g_heap_allocations.load() - before, 3) << "new, the vector's buffer, Eigen's buffer";
  EXPECT_EQ(v.size(), 1000);
}

struct Scenario {
  std::string name;
  std::shared_ptr<const Model> model;
  Eigen::VectorXd q;
  int press_dof = -1;  ///< a dof pressing a pad onto the object, or -1
  double press_torque = 0;
};

std::vector<Scenario> scenarios() {
  std::vector<Scenario> out;
  // The default scene: the arm held palm down, the object resting on the table.
  auto scene = test::scene_model();
  out.push_back({"default scene", scene, test::palm_down_joints(*scene)});
  // A pad pressed onto a box and onto a mesh object (hand-object contacts with feedback).
  const auto shapes = test::every_shape();
  for (const ObjectModel& object : {test::make_object("box", Box{Vec3(0.015, 0.01, 0.02)}, 0.1), shapes[5]}) {
    const test::PressScene press = test::press_scene(object);
    out.push_back({"press on " + object.name, press.model, press.q, press.model->robot.joints[press.joint].dof,
                   0.15 * press.direction});
  }
  // An ellipsoid (triangle mesh) dropped onto the table.
  auto drop = std::make_shared<Model>(*scene);
  drop->objects = {shapes[4]};
  drop->world_T_object_start = Pose::from_translation({0.65, 0.15, drop->table.height_m + 0.05});
  out.push_back({"ellipsoid drop", drop, test::palm_down_joints(*drop)});
  return out;
}

TEST(WorldAllocation, StepsReadsAndCommandsAllocateNothingAfterWarmUp) {
  CountOdeAllocations ode_counting;
  for (const Scenario& s : scenarios()) {
    World world(s.model, 0, s.model->defaults);
    world.reset(s.q, s.model->world_T_object_start);
    WorldState state;
    resize_world_state(*s.model, state);
    Eigen::VectorXd tau(s.q.size());
    auto tick = [&] {
      world.read(state);
      test::pd_torques(*s.model, state, s.q, tau);
      if (s.press_dof >= 0) tau[s.press_dof] = s.press_torque;
      world.set_joint_torques(tau);
      world.add_object_force(Vec3(0, 0, 0.01), state.world_T_object.translation_m);
      world.step(0.001);
    };
    for (int n = 0; n < 300; ++n) tick();
    const long heap_before = g_heap_allocations.load();
    const long ode_before = g_ode_allocations.load();
    int most_contacts = 0;
    bool pad_touched = false;
    for (int n = 0; n < 1000; ++n) {
      tick();
      world.read(state);
      most_contacts = std::max(most_contacts, state.contact_count);
      for (const PadContactReading& r : state.pads) pad_touched = pad_touched || r.in_contact;
    }
    EXPECT_EQ(g_heap_allocations.load() - heap_before, 0) << s.name;
    EXPECT_EQ(g_ode_allocations.load() - ode_before, 0) << s.name;
    EXPECT_GT(most_contacts, 0) << s.name << ": the window had contacts";
    if (s.press_dof >= 0) {
      EXPECT_TRUE(pad_touched) << s.name;
    }
    EXPECT_TRUE(world.finite()) << s.name;
  }
}

}  // namespace
}  // namespace graspd::engine
