#pragma once
// A differentiable penetration term: how far the arms sink into the torso and head. A
// retarget-time refinement optimises joint rotations against it, so that arms stop passing
// through the body where the target's body is larger than the source's.
//
// Query points are a deterministic sample of each arm's vertices, skinned differentiably from the
// world transforms (ag::skin). Per frame and query v, the nearest point u of the posed torso and
// head surface and the outward normal n there are found without gradient (plain Eigen, a
// closest-point tree); the signed depth s = (u - v) . n is positive when v is behind the surface,
// and the penalty is
//   mean over frames and queries of counted * relu(s / R + margin)^2,
// R a length (the target's arm radius), so the term starts a margin before contact and grows
// with depth; `counted` leaves out the queries whose nearest point is on the obstacle's open rim
// (see ObstacleTargets). u, n and counted are data: refresh them (nearest_obstacles) every few
// steps as the pose moves. The winding-number inside test of the penetration metric (metrics.h)
// is the reference the sign of s is measured against (tools/penetration_agreement.cpp; the
// table, 98.8 % agreement on real copy-retargeted clips, is in docs/DESIGN.md section 9).
//
// Legend: [..] leading axes N (frames, batch x frames), J = 22 joints, Q query points,
// W influences per query point.

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <array>
#include <vector>

#include "autograd/kinematics.h"
#include "geometry/character.h"
#include "meshret/posing.h"

namespace meshret {

using ag::Tensor;

struct PenetrationOptions {
  // At most this many query points per arm, by farthest-point sampling of the arm's rest
  // vertices (even in space, where Mixamo meshes crowd vertices into the fingers).
  int points_per_arm = 256;
  // The shoulder/armpit junction is left out: its vertices touch or cross the torso in the rest
  // pose already, from the body's shape, whatever the pose. A vertex is left out when its rest
  // distance to the shoulder joint (LeftArm / RightArm) is below this fraction of the upper arm's
  // length (shoulder to elbow joint). Measured on 11 real characters
  // (tools/penetration_agreement --junction): from 0.8 on, no arm vertex is inside the torso in
  // the rest pose and at most 0.6 % per 0.1 band are within the margin, against 1.2 to 17 % in the
  // bands from 0.2 to 0.8. The skinning weight on Spine2 and the clavicles does not separate the
  // junction: Castle_Guard and Warrok have vertices inside the torso at rest with weights of 0 to
  // 0.05, and Ortiz's upper arm carries weights of 0.17 to 0.29 well clear of it. The cost: the
  // part of the metric's penetration that lies within 0.8 upper-arm lengths of the shoulder,
  // about 9 % of it on the real clips, is out of the term's reach.
  // Arm vertices that are corners of torso or head triangles are always left out: they lie on
  // the obstacle in every pose (depth 0, penalised by the margin alone).
  double min_shoulder_distance = 0.8;
};

// Farthest-point sampling of `count` of the candidate vertices (rows of V): start at the one
// farthest from `seed` (the fingertips, for the shoulder), then repeatedly take the candidate
// farthest from everything taken so far. Ties go to the earlier candidate, so the sample is
// deterministic. Stops early when only duplicates of taken positions are left (UV seams double
// vertices). Returns vertex indices in ascending order.
std::vector<int> farthest_point_sample(const Eigen::MatrixX3d& V, const std::vector<int>& candidates, int count,
                                       const Eigen::Vector3d& seed);

// The query points of a character: rest positions and skinning influences, as tensors.
template <typename Real>
struct PenetrationQueries : SkinnedPoints<Real> {  // rest_points [Q, 3], joints and weights [Q, W]
  std::vector<int> vertices;  // Q: rows of the character's V, the left arm's first
  int left_count = 0;         // how many of them belong to the left arm
  int size() const { return int(vertices.size()); }
};
template <typename Real>
PenetrationQueries<Real> make_penetration_queries(const geo::Character& c, const PenetrationOptions& options = {});

// The obstacle surface, ready to be posed: the torso and head triangles over their own vertices.
struct PenetrationObstacle {
  Eigen::MatrixX3i F;            // obstacle triangles, rows of the obstacle's vertices
  std::vector<int> faces;        // per obstacle triangle: its row in the character's F
  std::vector<uint8_t> on_head;  // per obstacle triangle: 1 for Head, 0 for Torso
  // The open rim (where the arms, legs or clothing hems were cut off): per obstacle triangle,
  // whether its edge k (corners k, k+1) belongs to no other obstacle triangle, and per obstacle
  // vertex whether it lies on such an edge.
  std::vector<std::array<uint8_t, 3>> rim_edge;
  std::vector<uint8_t> rim_vertex;
  Eigen::SparseMatrix<double, Eigen::RowMajor> lbs;  // obstacle vertices x 4J (geo::lbs_matrix_sparse)
  Eigen::MatrixX3d rest_joints;                      // J x 3
};
// The character's Torso and Head faces (face_part).
PenetrationObstacle make_penetration_obstacle(const geo::Character& c);
// Any triangles of a skinned mesh V (V x 3), F, W (V x J) with rest joints (J x 3); on_head
// marks triangles (rows of faces' order) that belong to the head.
PenetrationObstacle make_penetration_obstacle(const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F,
                                              const Eigen::MatrixXd& W, const Eigen::MatrixX3d& rest_joints,
                                              const std::vector<int>& faces, const std::vector<uint8_t>& on_head);

// The outward normal at a nearest point: interpolated from the posed vertex normals (angle
// weighted, of the obstacle's own triangles) with the nearest point's barycentric coordinates,
// or the nearest triangle's own normal. Interpolated is the default: on the real clips its sign
// agrees with the winding number for 98.8 % of the queries, the face normal's for 97.7 %
// (false insides 0.37 % against 1.28 %), for 0.9 ms more per frame.
enum class ObstacleNormal { Interpolated, Face };

// Per frame and query point, the nearest obstacle point and its normal, found on the mesh posed
// by transforms [.., J, 3, 4] (as pose_skeleton returns them), without gradient.
//
// Queries whose nearest point is on the obstacle's open rim are left out (counted = 0): there
// the query lies beyond the edge where an arm, leg or hem was cut off, and the normal says
// nothing about inside or outside (in the T-pose every arm query of a closed synthetic body is
// nearest to the rim of its arm opening). On the real clips 20 % of the queries are nearest to
// the rim; counting them, the normal's sign calls 6.4 % of all queries inside where the winding
// number says outside (0.37 % with them left out), while leaving them out misses 0.32 % that
// are inside.
template <typename Real>
struct ObstacleTargets {
  Tensor<Real> u, n;             // [.., Q, 3] nearest points and outward unit normals (leaves, no grad)
  Tensor<Real> counted;          // [.., Q] 1 where the query counts in the penalty, 0 on the rim
  std::vector<int> face;         // N*Q: the nearest triangle, a row of the obstacle's F
  std::vector<uint8_t> on_head;  // N*Q: the nearest triangle is on the head
  std::vector<uint8_t> on_rim;   // N*Q: the nearest point is on the obstacle's open rim (an edge or vertex)
};
//
// `hints` (empty, or N*Q rows of the obstacle's F: an earlier call's `face`, as the refinement's
// refreshes have) only speed the search up; the answers are the same without them (among
// equally near triangles the lowest row wins, geo::ClosestPointTree::nearest).
template <typename Real>
ObstacleTargets<Real> nearest_obstacles(const PenetrationObstacle& obstacle, const PenetrationQueries<Real>& queries,
                                        const Tensor<Real>& transforms,
                                        ObstacleNormal normal = ObstacleNormal::Interpolated,
                                        const std::vector<int>& hints = {});

// Signed depths s = (u - v) . n [.., Q] of the query points v skinned by transforms
// [.., J, 3, 4]; differentiable in the transforms, u and n held fixed.
template <typename Real>
Tensor<Real> penetration_depths(const PenetrationQueries<Real>& queries, const ObstacleTargets<Real>& targets,
                                const Tensor<Real>& transforms);

// mean over [..] and Q of counted * relu(s / R + margin)^2: a scalar, differentiable in the
// transforms (left-out queries count as zero, so the scale does not depend on how many there are).
template <typename Real>
Tensor<Real> penetration_penalty(const PenetrationQueries<Real>& queries, const ObstacleTargets<Real>& targets,
                                 const Tensor<Real>& transforms, double R, double margin = 0.05);

}  // namespace meshret
