#include "engine/grasp/wrench_margin.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace graspd::engine {
namespace {

constexpr int kFixedDirections = 72;
constexpr int kDirections = kFixedDirections + 1;  // and the tracked one, last
using Direction = std::array<double, 6>;

/// The 12 signed unit axes of (force, moment) and the 60 signed unit diagonals of two axes.
constexpr std::array<Direction, kFixedDirections> make_directions() {
  std::array<Direction, kFixedDirections> u{};
  int n = 0;
  for (int i = 0; i < 6; ++i)
    for (double s : {1.0, -1.0}) {
      u[n][i] = s;
      ++n;
    }
  constexpr double kHalfSqrt2 = 0.70710678118654752440;
  for (int i = 0; i < 6; ++i)
    for (int j = i + 1; j < 6; ++j)
      for (double si : {1.0, -1.0})
        for (double sj : {1.0, -1.0}) {
          u[n][i] = si * kHalfSqrt2;
          u[n][j] = sj * kHalfSqrt2;
          ++n;
        }
  return u;
}
constexpr std::array<Direction, kFixedDirections> kObjectDirections = make_directions();

constexpr double kSmoothing2 = 1e-12;     // squared: keeps |v_t| and |n.ut| differentiable at 0
constexpr double kNegligibleExponent = 40.0;  // exp(-40): a term this far from the extremum adds nothing

/// A wrench direction in the world frame: force part, moment part.
struct WorldDirection {
  Vec3 f, t;
};

WorldDirection to_world(const Mat3& R, const Vec6& u_object) {
  return {R * u_object.head<3>(), R * u_object.tail<3>()};
}

/// The support of one cone (unit normal force) in direction u: -n.v + mu |v_t| + g |n.ut| with
/// v = uf + ut x r, and its partials by n, r and u.
struct ConeSupport {
  double h;
  Vec3 dn, dr, duf, dut;
};
ConeSupport cone_support(const Vec3& n, const Vec3& r, const WorldDirection& u, double mu, double g) {
  const Vec3 v = u.f + u.t.cross(r);
  const double a = n.dot(v);
  const double s = std::sqrt(std::max(v.squaredNorm() - a * a, 0.0) + kSmoothing2);
  const double b = n.dot(u.t);
  const double abs_b = std::sqrt(b * b + kSmoothing2);
  ConeSupport out;
  out.h = -a + mu * s + g * abs_b;
  out.dn = -v * (1.0 + mu * a / s) + (g * b / abs_b) * u.t;
  const Vec3 dv = -n + mu * (v - a * n) / s;
  out.dr = dv.cross(u.t);  // d(dv . (ut x r)) / dr = dv x ut
  out.duf = dv;
  out.dut = r.cross(dv) + (g * b / abs_b) * n;
  return out;
}

/// The hull's support in u: a soft maximum (temperature tau) of the contacts' cone supports.
/// With `partials`, adds scale * d/dn_k, d/do_k; with `du`, the gradient by u (world).
struct SupportContext {
  const ContactState& c;
  const Pose& pose;
  double rho, mu, g, tau;
  Vec3 lever(Eigen::Index k) const { return (c.object_point_world_m.col(k) - pose.translation_m) / rho; }
};
double support(const SupportContext& x, const WorldDirection& u, const MarginPartials* partials = nullptr,
               double scale = 0.0, Vec6* du = nullptr) {
  const Eigen::Index m_c = x.c.distance_m.size();
  double top = -std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < m_c; ++k)
    top = std::max(top, cone_support(x.c.object_normal_world.col(k), x.lever(k), u, x.mu, x.g).h);
  double z = 0.0;
  for (Eigen::Index k = 0; k < m_c; ++k) {
    const double h = cone_support(x.c.object_normal_world.col(k), x.lever(k), u, x.mu, x.g).h;
    if ((top - h) / x.tau < kNegligibleExponent) z += std::exp((h - top) / x.tau);
  }
  if (partials != nullptr || du != nullptr) {
    if (du != nullptr) du->setZero();
    for (Eigen::Index k = 0; k < m_c; ++k) {
      const ConeSupport s = cone_support(x.c.object_normal_world.col(k), x.lever(k), u, x.mu, x.g);
      if ((top - s.h) / x.tau >= kNegligibleExponent) continue;
      const double w = std::exp((s.h - top) / x.tau) / z;
      if (partials != nullptr) {
        partials->object_normal->col(k) += scale * w * s.dn;
        partials->object_point->col(k) += scale * w * s.dr / x.rho;
      }
      if (du != nullptr) *du += w * (Vec6() << s.duf, s.dut).finished();
    }
  }
  return top + x.tau * std::log(z);
}

Vec6 fixed_direction(int d) {
  const Direction& u = kObjectDirections[static_cast<size_t>(d)];
  return (Vec6() << u[0], u[1], u[2], u[3], u[4], u[5]).finished();
}

}  // namespace

WrenchMargin wrench_margin(const ContactState& contacts, const Pose& world_T_object, double rho_m,
                           const MarginModel& model, const Vec6& tracked_object, const MarginPartials* partials) {
  WrenchMargin out;
  if (contacts.distance_m.size() == 0) return out;
  const double tau = std::max(model.softness, 1e-9);
  const SupportContext x{contacts, world_T_object, rho_m, model.mu, model.torsion_m / rho_m, tau};
  const Mat3& R = world_T_object.rotation;
  const int count = tracked_object.squaredNorm() > 0.0 ? kDirections : kFixedDirections;
  auto direction = [&](int d) { return to_world(R, d < kFixedDirections ? fixed_direction(d) : tracked_object); };
  std::array<double, kDirections> h{};
  double lowest = std::numeric_limits<double>::infinity();
  for (int d = 0; d < count; ++d) lowest = std::min(lowest, h[static_cast<size_t>(d)] = support(x, direction(d)));
  double z = 0.0;
  for (int d = 0; d < count; ++d) z += std::exp(-(h[static_cast<size_t>(d)] - lowest) / tau);
  out.hard_min = lowest;
  out.margin = lowest - tau * std::log(z);
  if (partials == nullptr) return out;
  for (int d = 0; d < count; ++d) {
    const double excess = (h[static_cast<size_t>(d)] - lowest) / tau;
    if (excess >= kNegligibleExponent) continue;
    support(x, direction(d), partials, partials->scale * std::exp(-excess) / z);
  }
  return out;
}

namespace {

/// `steps` steps of backtracking descent of the support on the unit sphere from `u` (object
/// frame), whose support is `h`: both are moved to where the descent ends.
void descend_support(const SupportContext& x, const Mat3& R, int steps, Vec6& u, double& h) {
  constexpr double kFirstStep = 0.2;  // radians on the unit sphere of wrench directions
  constexpr int kHalvings = 10;
  double step = kFirstStep;
  for (int i = 0; i < steps; ++i) {
    Vec6 gradient_world;
    support(x, to_world(R, u), nullptr, 0.0, &gradient_world);
    Vec6 g;
    g << R.transpose() * gradient_world.head<3>(), R.transpose() * gradient_world.tail<3>();
    g -= g.dot(u) * u;  // along the sphere
    if (g.norm() < 1e-12) return;
    bool moved = false;
    for (int halving = 0; halving <= kHalvings && !moved; ++halving, step *= 0.5) {
      const Vec6 trial = (u - step * g / g.norm()).normalized();
      const double h_trial = support(x, to_world(R, trial));
      if (h_trial < h) {
        h = h_trial;
        u = trial;
        moved = true;
      }
    }
    if (!moved) return;
    step = std::min(2.0 * step, kFirstStep);
  }
}

}  // namespace

namespace {

/// The fixed direction whose support is the `rank`-th lowest (0: the lowest).
int fixed_direction_of_rank(const std::array<double, kFixedDirections>& h, int rank) {
  std::array<int, kFixedDirections> order{};
  for (int d = 0; d < kFixedDirections; ++d) order[static_cast<size_t>(d)] = d;
  std::nth_element(order.begin(), order.begin() + rank, order.end(),
                   [&](int a, int b) { return h[static_cast<size_t>(a)] < h[static_cast<size_t>(b)]; });
  return order[static_cast<size_t>(rank)];
}

/// Restarts (when due) and descends explorer j; it takes the tracked direction's place when it
/// holds less.
void run_explorer(const SupportContext& x, const Mat3& R, const std::array<double, kFixedDirections>& h_fixed,
                  const MarginTracking& tracking, int j, const MarginTrackerState& state, double& current) {
  constexpr int kRanks = 12;  // restarts from the 2nd .. 13th lowest fixed direction
  const int explorers = std::min(tracking.explorers, kMarginExplorers);
  auto column = state.explorers.col(j);
  const int phase = (j * kMarginExplorerLife) / explorers;
  if (column.squaredNorm() == 0.0 || state.tick % kMarginExplorerLife == phase) {
    const int restart = state.tick / kMarginExplorerLife;
    column = fixed_direction(fixed_direction_of_rank(h_fixed, 1 + (restart * explorers + j) % kRanks));
  }
  Vec6 u = column;
  double h = support(x, to_world(R, u));
  descend_support(x, R, tracking.steps, u, h);
  column = u;
  if (h < current) {
    current = h;
    state.direction = u;
  }
}

}  // namespace

void track_margin_direction(const ContactState& contacts, const Pose& world_T_object, double rho_m,
                            const MarginModel& model, const MarginTracking& tracking, const MarginTrackerState& state) {
  if (contacts.distance_m.size() == 0) return;
  const double tau = std::max(model.softness, 1e-9);
  const SupportContext x{contacts, world_T_object, rho_m, model.mu, model.torsion_m / rho_m, tau};
  const Mat3& R = world_T_object.rotation;
  double current = state.direction.squaredNorm() > 0.0 ? support(x, to_world(R, state.direction))
                                                       : std::numeric_limits<double>::infinity();
  std::array<double, kFixedDirections> h_fixed{};
  for (int d = 0; d < kFixedDirections; ++d) {
    const double h = h_fixed[static_cast<size_t>(d)] = support(x, to_world(R, fixed_direction(d)));
    if (h < current) {
      current = h;
      state.direction = fixed_direction(d);
    }
  }
  descend_support(x, R, tracking.steps, state.direction, current);
  for (int j = 0; j < std::min(tracking.explorers, kMarginExplorers); ++j)
    run_explorer(x, R, h_fixed, tracking, j, state, current);
  ++state.tick;
}

}  // namespace graspd::engine
