// The penetration term: arm query points against the posed torso and head (see penetration.h).
#include "meshret/penetration.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <limits>
#include <map>

#include "geometry/closest_point.h"
#include "geometry/normals.h"
#include "geometry/skinning.h"
#include "meshret/posing.h"

namespace meshret {

namespace {

struct ArmJoints {
  geo::BodyPart part;
  int shoulder, elbow;  // the joints at the two ends of the upper arm
};
constexpr ArmJoints kArms[2] = {{geo::BodyPart::LeftArm, geo::LeftArm, geo::LeftForeArm},
                                {geo::BodyPart::RightArm, geo::RightArm, geo::RightForeArm}};

// The affine maps of one frame's world transforms [J, 3, 4] stacked for geo::lbs_matrix:
// rows 4j..4j+2 hold R_j^T, row 4j+3 holds (t_j - R_j r_j)^T (r_j the rest joint position).
template <typename Real>
Eigen::MatrixXd lbs_affine(const Real* G, const Eigen::MatrixX3d& rest_joints) {
  const Eigen::Index J = rest_joints.rows();
  Eigen::MatrixXd A(4 * J, 3);
  for (Eigen::Index j = 0; j < J; ++j) {
    const Eigen::Matrix<Real, 3, 4, Eigen::RowMajor> Gj =
        Eigen::Map<const Eigen::Matrix<Real, 3, 4, Eigen::RowMajor>>(G + j * 12);
    const Eigen::Matrix3d R = Gj.template leftCols<3>().template cast<double>();
    const Eigen::Vector3d t = Gj.col(3).template cast<double>();
    A.block(4 * j, 0, 3, 3) = R.transpose();
    A.row(4 * j + 3) = (t - R * rest_joints.row(j).transpose()).transpose();
  }
  return A;
}

// Whether a nearest point lies on the obstacle's rim: the closest-point regions give exact zero
// barycentric coordinates off the triangle's interior, so one zero is an edge, two a corner.
bool on_rim(const PenetrationObstacle& o, const geo::ClosestPoint& cp) {
  const int zeros = (cp.bary.array() == 0.0).count();
  if (zeros == 0) return false;
  for (int k = 0; k < 3; ++k) {
    if (zeros == 2 && cp.bary[k] != 0.0) return o.rim_vertex[o.F(cp.face, k)];
    if (zeros == 1 && cp.bary[(k + 2) % 3] == 0.0) return o.rim_edge[cp.face][k];  // edge k, k+1
  }
  return false;
}

}  // namespace

std::vector<int> farthest_point_sample(const Eigen::MatrixX3d& V, const std::vector<int>& candidates, int count,
                                       const Eigen::Vector3d& seed) {
  if (int(candidates.size()) <= count) return candidates;
  std::vector<double> d2(candidates.size());
  for (size_t i = 0; i < candidates.size(); ++i) d2[i] = (V.row(candidates[i]).transpose() - seed).squaredNorm();
  std::vector<int> taken;
  taken.reserve(count);
  std::vector<double> nearest(candidates.size(), std::numeric_limits<double>::infinity());
  size_t next = std::max_element(d2.begin(), d2.end()) - d2.begin();
  for (int k = 0; k < count; ++k) {
    taken.push_back(candidates[next]);
    const Eigen::RowVector3d p = V.row(candidates[next]);
    for (size_t i = 0; i < candidates.size(); ++i)
      nearest[i] = std::min(nearest[i], (V.row(candidates[i]) - p).squaredNorm());
    next = std::max_element(nearest.begin(), nearest.end()) - nearest.begin();
    if (nearest[next] == 0) break;
  }
  std::sort(taken.begin(), taken.end());
  return taken;
}

template <typename Real>
PenetrationQueries<Real> make_penetration_queries(const geo::Character& c, const PenetrationOptions& o) {
  AG_CHECK(o.points_per_arm > 0, "make_penetration_queries: points_per_arm is ", o.points_per_arm);
  // Arm vertices that are corners of torso or head triangles lie on the obstacle in every pose.
  std::vector<uint8_t> on_obstacle(c.V.rows(), 0);
  for (int f = 0; f < c.face_count(); ++f)
    if (c.face_part[f] == int(geo::BodyPart::Torso) || c.face_part[f] == int(geo::BodyPart::Head))
      for (int k = 0; k < 3; ++k) on_obstacle[c.F(f, k)] = 1;
  PenetrationQueries<Real> q;
  for (const ArmJoints& arm : kArms) {
    const Eigen::Vector3d shoulder = c.rest_joints.row(arm.shoulder).transpose();
    const double upper_arm = (c.rest_joints.row(arm.elbow).transpose() - shoulder).norm();
    std::vector<int> candidates;
    for (int v : c.vertices_of_part(arm.part)) {
      if (on_obstacle[v] || (c.V.row(v).transpose() - shoulder).norm() < o.min_shoulder_distance * upper_arm) continue;
      candidates.push_back(v);
    }
    const std::vector<int> taken = farthest_point_sample(c.V, candidates, o.points_per_arm, shoulder);
    q.vertices.insert(q.vertices.end(), taken.begin(), taken.end());
    if (arm.part == geo::BodyPart::LeftArm) q.left_count = int(taken.size());
  }
  AG_CHECK(!q.vertices.empty(), "make_penetration_queries: character ", c.name,
           " has no arm vertices outside the shoulder junction");
  static_cast<SkinnedPoints<Real>&>(q) = skinned_points<Real>(c, q.vertices);
  return q;
}

PenetrationObstacle make_penetration_obstacle(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F,
                                              const Eigen::MatrixXd& W, const Eigen::MatrixX3d& rest_joints,
                                              const std::vector<int>& faces, const std::vector<uint8_t>& on_head) {
  AG_CHECK(!faces.empty(), "make_penetration_obstacle: no obstacle triangles");
  AG_CHECK(on_head.size() == faces.size(), "make_penetration_obstacle: ", on_head.size(), " head flags for ",
           faces.size(), " triangles");
  AG_CHECK(W.rows() == V.rows() && W.cols() == rest_joints.rows(), "make_penetration_obstacle: weights ", W.rows(), "x",
           W.cols(), " for ", V.rows(), " vertices and ", rest_joints.rows(), " joints");
  PenetrationObstacle o;
  o.faces = faces;
  o.on_head = on_head;
  o.rest_joints = rest_joints;
  // The obstacle's own vertices, in the order the triangles first use them.
  std::vector<int> local(V.rows(), -1), used;
  o.F.resize(Eigen::Index(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) {
    AG_CHECK(faces[i] >= 0 && faces[i] < F.rows(), "make_penetration_obstacle: triangle ", faces[i], " of ", F.rows());
    for (int k = 0; k < 3; ++k) {
      const int v = F(faces[i], k);
      AG_CHECK(v >= 0 && v < V.rows(), "make_penetration_obstacle: triangle ", faces[i], " refers to vertex ", v,
               " of ", V.rows());
      if (local[v] < 0) local[v] = int(used.size()), used.push_back(v);
      o.F(Eigen::Index(i), k) = local[v];
    }
  }
  Eigen::MatrixX3d Vo(used.size(), 3);
  Eigen::MatrixXd Wo(used.size(), W.cols());
  for (size_t i = 0; i < used.size(); ++i) Vo.row(i) = V.row(used[i]), Wo.row(i) = W.row(used[i]);
  o.lbs = geo::lbs_matrix_sparse(Vo, Wo);
  std::map<std::pair<int, int>, int> edge_uses;
  for (Eigen::Index f = 0; f < o.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++edge_uses[std::minmax(o.F(f, k), o.F(f, (k + 1) % 3))];
  o.rim_edge.resize(o.F.rows());
  o.rim_vertex.assign(used.size(), 0);
  for (Eigen::Index f = 0; f < o.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = o.F(f, k), b = o.F(f, (k + 1) % 3);
      o.rim_edge[f][k] = edge_uses[std::minmax(a, b)] == 1;
      if (o.rim_edge[f][k]) o.rim_vertex[a] = o.rim_vertex[b] = 1;
    }
  return o;
}

PenetrationObstacle make_penetration_obstacle(const geo::Character& c) {
  std::vector<int> faces;
  std::vector<uint8_t> on_head;
  for (int f = 0; f < c.face_count(); ++f) {
    const auto part = geo::BodyPart(c.face_part[f]);
    if (part != geo::BodyPart::Torso && part != geo::BodyPart::Head) continue;
    faces.push_back(f);
    on_head.push_back(part == geo::BodyPart::Head);
  }
  AG_CHECK(!faces.empty(), "make_penetration_obstacle: character ", c.name, " has no torso or head triangles");
  return make_penetration_obstacle(c.V, c.F, c.W, c.rest_joints, faces, on_head);
}

template <typename Real>
ObstacleTargets<Real> nearest_obstacles(const PenetrationObstacle& obstacle, const PenetrationQueries<Real>& queries,
                                        const Tensor<Real>& transforms, ObstacleNormal normal,
                                        const std::vector<int>& hints) {
  const int64_t J = obstacle.rest_joints.rows(), Q = queries.size();
  AG_CHECK(transforms.rank() >= 3 && transforms.dim(-3) == J && transforms.dim(-2) == 3 && transforms.dim(-1) == 4,
           "nearest_obstacles: transforms of shape ", transforms.shape(), ", expected [.., ", J, ", 3, 4]");
  AG_CHECK(obstacle.F.rows() > 0, "nearest_obstacles: the obstacle has no triangles");
  const int64_t N = transforms.numel() / (J * 12);
  AG_CHECK(hints.empty() || int64_t(hints.size()) == N * Q, "nearest_obstacles: ", hints.size(), " hints for ", N,
           " frames of ", Q, " queries");
  Tensor<Real> v;
  {
    ag::NoGradGuard no_grad;
    v = ag::skin(transforms, queries.rest_points, queries.rest_joints, queries.joints, queries.weights, false);
  }
  ObstacleTargets<Real> out;
  out.u = Tensor<Real>::empty(v.shape());
  out.n = Tensor<Real>::empty(v.shape());
  std::vector<int64_t> dims = v.shape().dims();
  dims.pop_back();
  out.counted = Tensor<Real>::empty(ag::Shape(dims));
  out.face.resize(N * Q);
  out.on_head.resize(N * Q);
  out.on_rim.resize(N * Q);
  std::vector<int> all(obstacle.F.rows());
  for (size_t f = 0; f < all.size(); ++f) all[f] = int(f);
  // Vertex normals are needed only at the corners of the nearest triangles: per vertex, its
  // (face, corner) incidences in face order, so that a normal sums as geo::vertex_normals
  // does (angle-weighted face normals), for a fraction of the atan2 calls.
  const int64_t V = obstacle.lbs.rows();
  std::vector<int> first(V + 1, 0), incidence(obstacle.F.size());
  for (Eigen::Index f = 0; f < obstacle.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++first[obstacle.F(f, k) + 1];
  for (int64_t v = 0; v < V; ++v) first[v + 1] += first[v];
  {
    std::vector<int> at(first.begin(), first.end() - 1);
    for (Eigen::Index f = 0; f < obstacle.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) incidence[at[obstacle.F(f, k)]++] = int(f * 3 + k);
  }
  auto vertex_normal = [&](const Eigen::MatrixX3d& posed, int v) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int e = first[v]; e < first[v + 1]; ++e) {
      const int f = incidence[e] / 3, k = incidence[e] % 3;
      const Eigen::Vector3d p = posed.row(obstacle.F(f, k)).transpose();
      const Eigen::Vector3d e1 = posed.row(obstacle.F(f, (k + 1) % 3)).transpose() - p;
      const Eigen::Vector3d e2 = posed.row(obstacle.F(f, (k + 2) % 3)).transpose() - p;
      const Eigen::Vector3d c = e1.cross(e2);
      const double l = c.norm();
      if (l > 0) sum += std::atan2(l, e1.dot(e2)) * (c / l);
    }
    const double l = sum.norm();
    return l > 0 ? Eigen::Vector3d(sum / l) : sum;
  };
  // Frames are independent: each thread poses its frames and refits its own tree, built on frame
  // 0. The answers do not depend on the tree nor on the hints (the lowest row wins a tie), so
  // they are the same for any thread count; the last frame's answers are good hints because a
  // frame moves little from the one before.
  const Eigen::MatrixX3d posed0 = obstacle.lbs * lbs_affine(transforms.data(), obstacle.rest_joints);
#pragma omp parallel if (N >= 4)
  {
    geo::ClosestPointTree tree;
    tree.build(posed0, obstacle.F, all);
    std::vector<int> stamp(V, -1);
    Eigen::MatrixX3d vn(normal == ObstacleNormal::Interpolated ? V : 0, 3);
    int64_t previous = -1;  // the last frame this thread did: its answers are the next frame's hints
#pragma omp for schedule(static)
    for (int64_t t = 0; t < N; ++t) {
      const Eigen::MatrixX3d posed =
          t == 0 ? posed0 : Eigen::MatrixX3d(obstacle.lbs * lbs_affine(transforms.data() + t * J * 12, obstacle.rest_joints));
      tree.refit(posed);
      for (int64_t i = 0; i < Q; ++i) {
        const int64_t at = t * Q + i;
        const int hint = !hints.empty() ? hints[size_t(at)] : t > 0 && previous == t - 1 ? out.face[size_t(at - Q)] : -1;
        const geo::ClosestPoint cp =
            tree.nearest(Eigen::Map<const Eigen::Matrix<Real, 3, 1>>(v.data() + at * 3).template cast<double>(), hint);
        const Eigen::Vector3i tri = obstacle.F.row(cp.face).transpose();
        const Eigen::Vector3d face_normal =
            (posed.row(tri[1]) - posed.row(tri[0])).cross(posed.row(tri[2]) - posed.row(tri[0])).normalized().transpose();
        Eigen::Vector3d n = face_normal;
        if (normal == ObstacleNormal::Interpolated) {
          for (int k = 0; k < 3; ++k)
            if (stamp[tri[k]] != int(t)) {
              vn.row(tri[k]) = vertex_normal(posed, tri[k]).transpose();
              stamp[tri[k]] = int(t);
            }
          const Eigen::Vector3d m =
              cp.bary[0] * vn.row(tri[0]) + cp.bary[1] * vn.row(tri[1]) + cp.bary[2] * vn.row(tri[2]);
          if (m.norm() > 1e-9) n = m.normalized();  // opposite normals cancelling: keep the face's
        }
        for (int k = 0; k < 3; ++k) {
          out.u.data()[at * 3 + k] = Real(cp.point[k]);
          out.n.data()[at * 3 + k] = Real(n[k]);
        }
        out.face[at] = cp.face;
        out.on_head[at] = obstacle.on_head[cp.face];
        out.on_rim[at] = on_rim(obstacle, cp);
        out.counted.data()[at] = out.on_rim[at] ? Real(0) : Real(1);
      }
      previous = t;
    }
  }
  return out;
}

template <typename Real>
Tensor<Real> penetration_depths(const PenetrationQueries<Real>& queries, const ObstacleTargets<Real>& targets,
                                const Tensor<Real>& transforms) {
  const Tensor<Real> v =
      ag::skin(transforms, queries.rest_points, queries.rest_joints, queries.joints, queries.weights, false);
  AG_CHECK(targets.u.shape() == v.shape() && targets.n.shape() == v.shape(), "penetration_depths: targets of shape ",
           targets.u.shape(), " and ", targets.n.shape(), " for query points of shape ", v.shape());
  return ag::sum(ag::mul(ag::sub(targets.u, v), targets.n), -1);
}

template <typename Real>
Tensor<Real> penetration_penalty(const PenetrationQueries<Real>& queries, const ObstacleTargets<Real>& targets,
                                 const Tensor<Real>& transforms, double R, double margin) {
  AG_CHECK(R > 0, "penetration_penalty: the length R is ", R, ", expected > 0");
  const Tensor<Real> s = penetration_depths(queries, targets, transforms);
  const Tensor<Real> x = ag::relu(ag::add_scalar(ag::mul_scalar(s, Real(1 / R)), Real(margin)));
  AG_CHECK(targets.counted.shape() == s.shape(), "penetration_penalty: counted of shape ", targets.counted.shape(),
           " for depths of shape ", s.shape());
  return ag::mean(ag::mul(targets.counted, ag::mul(x, x)));
}

#define MESHRET_INSTANTIATE(Real)                                                                                     \
  template PenetrationQueries<Real> make_penetration_queries<Real>(const geo::Character&, const PenetrationOptions&); \
  template ObstacleTargets<Real> nearest_obstacles(const PenetrationObstacle&, const PenetrationQueries<Real>&,       \
                                                   const Tensor<Real>&, ObstacleNormal, const std::vector<int>&);                              \
  template Tensor<Real> penetration_depths(const PenetrationQueries<Real>&, const ObstacleTargets<Real>&,             \
                                           const Tensor<Real>&);                                                      \
  template Tensor<Real> penetration_penalty(const PenetrationQueries<Real>&, const ObstacleTargets<Real>&,            \
                                            const Tensor<Real>&, double, double);
MESHRET_INSTANTIATE(float)
MESHRET_INSTANTIATE(double)

}  // namespace meshret
