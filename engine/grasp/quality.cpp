#include "engine/grasp/quality.hpp"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

// qhull last (qhull_run.hpp includes it): it defines macros such as True/False.
#include "engine/geometry/qhull_run.hpp"

namespace graspd::engine {
namespace {

using Wrenches = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// Relative rank tolerance of the wrench sets (singular values below it times the largest).
constexpr double kRankTolerance = 1e-9;
/// The most points handed to one qhull run of the L-infinity sum.
constexpr std::size_t kMaxMinkowskiPoints = 60000;


int wrench_rank(const Wrenches& W) {
  if (W.cols() == 0) return 0;
  const Eigen::JacobiSVD<Wrenches> svd(W);
  const auto& s = svd.singularValues();
  int r = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) r += s[i] > kRankTolerance * s[0] ? 1 : 0;
  return r;
}

/// The hull of full-rank points: the origin's depth (min over facets of -offset; negative when
/// outside), the volume, and the indices of the hull's vertices. False when qhull fails.
struct HullFigures {
  double depth = 0.0, volume = 0.0;
  std::vector<int> vertices;
};
bool hull_figures(const Wrenches& points, bool want_volume, bool want_vertices, HullFigures& out, bool joggle = false) {
  std::vector<coordT> coords(points.data(), points.data() + points.size());
  QhullRun run;
  qhT* qh = run.qh();
  // Qt triangulates merged facets; QJ joggles the input instead (simplicial facets, no merging:
  // much faster on the many coplanar points of a Minkowski sum, depth exact to ~1e-11).
  char exact[] = "qhull Qt", joggled[] = "qhull QJ";
  char* options = joggle ? joggled : exact;
  if (qh_new_qhull(qh, 6, static_cast<int>(points.cols()), coords.data(), False, options, nullptr, run.err()) != 0)
    return false;
  double depth = std::numeric_limits<double>::infinity();
  facetT* facet = nullptr;
  FORALLfacets depth = std::min(depth, -facet->offset);
  out.depth = depth;
  if (want_volume) {
    qh_getarea(qh, qh->facet_list);
    out.volume = qh->totvol;
  }
  if (want_vertices) {
    out.vertices.clear();
    vertexT* vertex = nullptr;
    FORALLvertices out.vertices.push_back(qh_pointid(qh, vertex->point));
  }
  return true;
}

/// The vertices of conv(points) (all of them while the points do not span 6 dimensions).
Wrenches prune_to_hull(const Wrenches& points) {
  if (points.cols() < 8 || wrench_rank(points) < 6) return points;
  HullFigures h;
  if (!hull_figures(points, false, true, h, true)) return points;
  Wrenches out(6, static_cast<Eigen::Index>(h.vertices.size()));
  for (std::size_t i = 0; i < h.vertices.size(); ++i) out.col(static_cast<Eigen::Index>(i)) = points.col(h.vertices[i]);
  return out;
}

/// Ferrari-Canny's L-infinity epsilon: the depth of the origin in the Minkowski sum over the
/// contacts of conv({0} and the contact's edge wrenches). NaN when the sum grows too large.
double epsilon_linf(const Wrenches& wrenches, int per_contact) {
  const Eigen::Index contacts = wrenches.cols() / per_contact;
  Wrenches sum = Wrenches::Zero(6, 1);
  for (Eigen::Index k = 0; k < contacts; ++k) {
    const Eigen::Index n = sum.cols() * (per_contact + 1);
    if (static_cast<std::size_t>(n) > kMaxMinkowskiPoints) return std::numeric_limits<double>::quiet_NaN();
    Wrenches next(6, n);
    Eigen::Index c = 0;
    for (Eigen::Index i = 0; i < sum.cols(); ++i) {
      next.col(c++) = sum.col(i);
      for (int j = 0; j < per_contact; ++j) next.col(c++) = sum.col(i) + wrenches.col(k * per_contact + j);
    }
    sum = prune_to_hull(next);
  }
  if (wrench_rank(sum) < 6) return 0.0;
  HullFigures h;
  if (!hull_figures(sum, false, false, h, true)) return 0.0;
  return std::max(0.0, h.depth);
}

/// Two unit tangents completing the unit normal n.
void tangents(const Vec3& n, Vec3& t1, Vec3& t2) {
  Eigen::Index axis = 0;
  n.cwiseAbs().minCoeff(&axis);
  t1 = n.cross(Vec3::Unit(axis)).normalized();
  t2 = n.cross(t1);
}

}  // namespace

Wrenches friction_cone_wrenches(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m,
                                const FrictionModel& friction) {
  const Eigen::Index m_c = contacts.distance_m.size();
  const int edges = std::max(3, friction.cone_edges);
  const int per_contact = friction.torsion_m > 0.0 ? 2 * edges : edges;
  Wrenches W(6, m_c * per_contact);
  for (Eigen::Index k = 0; k < m_c; ++k) {
    const Vec3 n = contacts.object_normal_world.col(k);
    const Vec3 r = (contacts.object_point_world_m.col(k) - object_origin_world_m) / rho_m;
    Vec3 t1, t2;
    tangents(n, t1, t2);
    for (int j = 0; j < edges; ++j) {
      const double a = 2.0 * M_PI * j / edges;
      const Vec3 f = -n + friction.mu * (std::cos(a) * t1 + std::sin(a) * t2);
      Vec6 w;
      w << f, r.cross(f);
      if (friction.torsion_m > 0.0) {
        const Vec3 twist = friction.torsion_m / rho_m * n;
        W.col(k * per_contact + 2 * j) << f, r.cross(f) + twist;
        W.col(k * per_contact + 2 * j + 1) << f, r.cross(f) - twist;
      } else {
        W.col(k * per_contact + j) = w;
      }
    }
  }
  return W;
}

GraspQuality grasp_quality_from_wrenches(const Wrenches& wrenches, int per_contact, const Wrenches& normals, bool linf) {
  GraspQuality q;
  WrenchColumns N = normals.leftCols(std::min<Eigen::Index>(normals.cols(), kMaxMinNormPoints));
  SimplexWeights f;
  q.net_wrench_residual = min_norm_point(N, f);
  q.wrench_rank = wrench_rank(wrenches);
  if (q.wrench_rank < 6 || wrenches.cols() < 7) return q;
  HullFigures h;
  if (!hull_figures(wrenches, true, false, h)) return q;
  q.volume = h.volume;
  q.force_closure = h.depth > kRankTolerance;
  if (!q.force_closure) return q;
  q.epsilon_l1 = h.depth;
  if (linf) q.epsilon_linf = epsilon_linf(wrenches, per_contact);
  return q;
}

GraspQuality grasp_quality(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m,
                           const FrictionModel& friction) {
  const Wrenches W = friction_cone_wrenches(contacts, object_origin_world_m, rho_m, friction);
  const Eigen::Index m_c = contacts.distance_m.size();
  WrenchColumns N;
  normal_wrenches(contacts, object_origin_world_m, rho_m, N);
  return grasp_quality_from_wrenches(W, m_c > 0 ? static_cast<int>(W.cols() / m_c) : 1, N, friction.linf);
}

void normal_wrenches(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m, WrenchColumns& W) {
  const Eigen::Index m_c = std::min<Eigen::Index>(contacts.distance_m.size(), kMaxMinNormPoints);
  W.resize(6, m_c);
  for (Eigen::Index k = 0; k < m_c; ++k) {
    const Vec3 f = -contacts.object_normal_world.col(k);
    const Vec3 r = (contacts.object_point_world_m.col(k) - object_origin_world_m) / rho_m;
    W.col(k) << f, r.cross(f);
  }
}

double net_wrench_residual(const ContactState& contacts, const Vec3& object_origin_world_m, double rho_m) {
  WrenchColumns W;
  normal_wrenches(contacts, object_origin_world_m, rho_m, W);
  SimplexWeights f;
  return min_norm_point(W, f);
}

namespace {

using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, 8, 8>;
using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, 8, 1>;
constexpr int kMaxSet = 7;  // affinely independent points of R^6

/// Wolfe's corral: the columns of P in use and their convex weights.
struct Corral {
  int set[kMaxSet] = {};
  double lambda[kMaxSet] = {};
  int s = 0;
};

/// The affine minimiser over the corral: [Q 1; 1^T 0] [a; mu] = [0; 1], Q_ij = p_i . p_j.
SmallVec affine_minimiser(const WrenchColumns& P, double scale, const Corral& c) {
  const int s = c.s;
  Small M(s + 1, s + 1);
  SmallVec rhs = SmallVec::Zero(s + 1);
  for (int a = 0; a < s; ++a) {
    for (int b = 0; b < s; ++b) M(a, b) = P.col(c.set[a]).dot(P.col(c.set[b]));
    M(a, a) += 1e-13 * scale;  // affinely dependent sets stay solvable
    M(a, s) = M(s, a) = 1.0;
  }
  M(s, s) = 0.0;
  rhs[s] = 1.0;
  return M.fullPivLu().solve(rhs);
}

/// The minor cycles after point j joined the corral: move towards the affine minimiser until it
/// lies inside the corral's hull, dropping the points whose weight reaches zero.
void minor_cycles(const WrenchColumns& P, double scale, Eigen::Index j, Corral& c) {
  for (int minor = 0; minor < 4 * kMaxSet; ++minor) {
    const SmallVec sol = affine_minimiser(P, scale, c);
    bool positive = true;
    for (int a = 0; a < c.s; ++a) positive = positive && sol[a] > 1e-15;
    if (positive) {
      for (int a = 0; a < c.s; ++a) c.lambda[a] = sol[a];
      break;
    }
    double theta = 1.0;
    for (int a = 0; a < c.s; ++a)
      if (sol[a] <= 1e-15) theta = std::min(theta, c.lambda[a] / (c.lambda[a] - sol[a]));
    int kept = 0;
    for (int a = 0; a < c.s; ++a) {
      const double l = c.lambda[a] + theta * (sol[a] - c.lambda[a]);
      if (l > 1e-15) {
        c.set[kept] = c.set[a];
        c.lambda[kept] = l;
        ++kept;
      }
    }
    if (kept == 0) {  // cannot happen in exact arithmetic: keep the newest point
      c.set[0] = static_cast<int>(j);
      c.lambda[0] = 1.0;
      kept = 1;
    }
    c.s = kept;
  }
}

}  // namespace

double min_norm_point(const WrenchColumns& P, SimplexWeights& f) {
  const Eigen::Index n = P.cols();
  f.setZero(n);
  if (n == 0) return 0.0;
  double scale = 0.0;
  Eigen::Index first = 0;
  double least = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double s = P.col(i).squaredNorm();
    scale = std::max(scale, s);
    if (s < least) least = s, first = i;
  }
  if (scale == 0.0) {
    f[0] = 1.0;
    return 0.0;
  }
  const double tol = 1e-14 * scale;
  Corral c;
  c.set[0] = static_cast<int>(first);
  c.lambda[0] = 1.0;
  c.s = 1;
  Vec6 x = P.col(first);
  for (int major = 0; major < 4 * kMaxMinNormPoints; ++major) {
    Eigen::Index j = 0;
    (P.transpose() * x).minCoeff(&j);
    if (x.squaredNorm() - x.dot(P.col(j)) <= tol) break;  // x is the nearest point
    bool in_set = false;
    for (int i = 0; i < c.s; ++i) in_set = in_set || c.set[i] == j;
    if (in_set || c.s == kMaxSet) break;  // rounding: no further progress
    c.set[c.s] = static_cast<int>(j);
    c.lambda[c.s] = 0.0;
    ++c.s;
    minor_cycles(P, scale, j, c);
    double sum = 0.0;
    for (int a = 0; a < c.s; ++a) sum += c.lambda[a];
    x.setZero();
    for (int a = 0; a < c.s; ++a) {
      c.lambda[a] /= sum;
      x += c.lambda[a] * P.col(c.set[a]);
    }
  }
  for (int a = 0; a < c.s; ++a) f[c.set[a]] = c.lambda[a];
  return x.norm();
}

}  // namespace graspd::engine
