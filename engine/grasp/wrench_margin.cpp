#include "engine/grasp/wrench_margin.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace graspd::engine {
namespace {

constexpr int kDirections = 72;
using Direction = std::array<double, 6>;

/// The 12 signed unit axes of (force, moment) and the 60 signed unit diagonals of two axes.
constexpr std::array<Direction, kDirections> make_directions() {
  std::array<Direction, kDirections> u{};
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
constexpr std::array<Direction, kDirections> kObjectDirections = make_directions();

/// Contact k: outward normal, lever arm over rho (world frame).
struct LeverContact {
  Vec3 n, r;
};

/// The support of one cone (unit normal force) in direction (uf, ut): -n.v + mu |v_t| + g |n.ut|
/// with v = uf + ut x r, and its partials by n and r. The norms are smoothed by `eps2`.
struct ConeSupport {
  double h;
  Vec3 dn, dr;
};
ConeSupport cone_support(const LeverContact& c, const Vec3& uf, const Vec3& ut, double mu, double g, double eps2) {
  const Vec3 v = uf + ut.cross(c.r);
  const double a = c.n.dot(v);
  const double s = std::sqrt(std::max(v.squaredNorm() - a * a, 0.0) + eps2);
  const double b = c.n.dot(ut);
  const double abs_b = std::sqrt(b * b + eps2);
  ConeSupport out;
  out.h = -a + mu * s + g * abs_b;
  out.dn = -v * (1.0 + mu * a / s) + (g * b / abs_b) * ut;
  const Vec3 dv = -c.n + mu * (v - a * c.n) / s;
  out.dr = dv.cross(ut);  // d(dv . (ut x r)) / dr = dv x ut
  return out;
}

}  // namespace

WrenchMargin wrench_margin(const ContactState& contacts, const Pose& world_T_object, double rho_m,
                           const MarginModel& model, const MarginPartials* partials) {
  const Eigen::Index m_c = contacts.distance_m.size();
  WrenchMargin out;
  if (m_c == 0) return out;
  const Mat3& R = world_T_object.rotation;
  const double g = model.torsion_m / rho_m;
  constexpr double kSmoothing2 = 1e-12;  // squared: keeps |v_t| and |n.ut| differentiable at 0
  std::array<double, kDirections> support{};
  std::array<int, kDirections> arg{};
  // Hard maximum over the contacts (the hull of the union), then the soft minimum over directions.
  auto lever = [&](Eigen::Index k) {
    return LeverContact{contacts.object_normal_world.col(k),
                        (contacts.object_point_world_m.col(k) - world_T_object.translation_m) / rho_m};
  };
  auto world_direction = [&](int d, Vec3& uf, Vec3& ut) {
    const Direction& u = kObjectDirections[static_cast<size_t>(d)];
    uf = R * Vec3(u[0], u[1], u[2]);
    ut = R * Vec3(u[3], u[4], u[5]);
  };
  double lowest = std::numeric_limits<double>::infinity();
  for (int d = 0; d < kDirections; ++d) {
    Vec3 uf, ut;
    world_direction(d, uf, ut);
    support[static_cast<size_t>(d)] = -std::numeric_limits<double>::infinity();
    for (Eigen::Index k = 0; k < m_c; ++k) {
      const double h = cone_support(lever(k), uf, ut, model.mu, g, kSmoothing2).h;
      if (h > support[static_cast<size_t>(d)]) {
        support[static_cast<size_t>(d)] = h;
        arg[static_cast<size_t>(d)] = static_cast<int>(k);
      }
    }
    lowest = std::min(lowest, support[static_cast<size_t>(d)]);
  }
  const double tau = std::max(model.softness, 1e-9);
  double z = 0.0;
  for (double h : support) z += std::exp(-(h - lowest) / tau);
  out.hard_min = lowest;
  out.margin = lowest - tau * std::log(z);
  if (partials == nullptr) return out;
  constexpr double kNegligibleWeight = 1e-9;  // a direction this far above the minimum moves nothing
  for (int d = 0; d < kDirections; ++d) {
    const double weight = std::exp(-(support[static_cast<size_t>(d)] - lowest) / tau) / z;
    if (weight < kNegligibleWeight) continue;
    Vec3 uf, ut;
    world_direction(d, uf, ut);
    const Eigen::Index k = arg[static_cast<size_t>(d)];
    const ConeSupport c = cone_support(lever(k), uf, ut, model.mu, g, kSmoothing2);
    const double f = partials->scale * weight;
    partials->object_normal->col(k) += f * c.dn;
    partials->object_point->col(k) += f * c.dr / rho_m;
  }
  return out;
}

}  // namespace graspd::engine
