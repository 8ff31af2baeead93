// A skinned character in the project's rest-pose convention: T-pose, Y up, facing +Z,
// centimetres, feet on the floor (lowest vertex near y = 0), on the 22-joint Mixamo skeleton.
//
// Legend: V vertices, F triangles, J = 22 joints.
//   V  V x 3  rest vertices      F  F x 3  triangles (0-based, counter-clockwise seen from outside)
//   W  V x J  skinning weights (rows sum to one after finalize_character)
//
// Segments and body parts (docs/DESIGN.md section 5): a segment is the mesh dominated by one joint
// after merging the toe bases into the feet and the shoulders into Spine2; a triangle belongs to
// the segment with the largest summed weight over its three vertices, and to that segment's part.
#pragma once

#include "geometry/rest_pose.h"
#include "geometry/skeleton.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace geo {

enum class BodyPart : int { Torso = 0, Head, LeftArm, RightArm, LeftLeg, RightLeg };
constexpr int kBodyParts = 6;
const char* body_part_name(BodyPart p);

// The segment joint a joint's weight counts for (toe bases -> feet, shoulders -> Spine2).
int segment_of_joint(int joint);
BodyPart body_part_of_joint(int joint);

struct Character {
  std::string name;
  std::string source;  // the file it came from
  Eigen::MatrixX3d V;
  Eigen::MatrixX3i F;
  Eigen::MatrixXd W;
  Skeleton skeleton;  // 22 joints; offsets[0] is the rest Hips position

  // Derived by finalize_character.
  Eigen::MatrixX3d rest_joints;                  // J x 3 rest world joint positions
  Eigen::VectorXi vertex_joint;                  // V: argmax of W's row
  Eigen::VectorXi vertex_segment;                // V: argmax after the merges
  Eigen::VectorXi vertex_part;                   // V: BodyPart of vertex_segment
  Eigen::VectorXi face_segment;                  // F: segment with the largest summed weight
  Eigen::VectorXi face_part;                     // F: BodyPart of face_segment
  std::vector<std::vector<int>> joint_vertices;  // J: vertices whose vertex_joint is j
  double floor_y = 0;     // lowest vertex
  double height = 0;      // top of the Head vertices (or of the mesh) minus floor_y
  double hip_height = 0;  // rest Hips joint height above floor_y

  // Defects found while checking; later stages can refuse or degrade knowingly.
  std::vector<int> joints_without_weight;    // weight column all zero
  std::vector<int> joints_without_vertices;  // dominate no vertex
  bool partial_mesh = false;                 // the mesh does not cover the body (e.g. XBot.npz)
  std::vector<std::string> warnings;
  std::string assumed;  // what the loader took for up, facing and units, and from where
  RestPoseChange rest_change;  // how the file's rest pose was turned into the T-pose (if it was)
  std::vector<std::string> file_joint_names;  // 22 or empty: the file's own names of the 22 joints

  int vertex_count() const { return static_cast<int>(V.rows()); }
  int face_count() const { return static_cast<int>(F.rows()); }
  // Triangles of one body part / one segment (indices into F).
  std::vector<int> faces_of_part(BodyPart p) const;
  std::vector<int> vertices_of_part(BodyPart p) const;
};

struct CharacterCheckOptions {
  // Rows whose weight sum is within this of one are renormalised quietly (Mixamo rows sum to
  // 0.997); rows further off are renormalised with a warning.
  double weight_sum_tolerance = 0.01;
  // Joints may lie outside the mesh bounding box by this fraction of its diagonal.
  double bbox_margin = 0.05;
};

struct CharacterLoadResult {
  Character character;
  std::string error;
  std::vector<std::string> warnings;  // the same as character.warnings
  bool ok() const { return error.empty(); }
};

// Validates sizes, indices, finite numbers and weights; renormalises weights; computes the
// derived data; records defects as warnings (prefixed with c.source). Returns an error message
// (empty when the character is usable).
std::string finalize_character(Character& c, const CharacterCheckOptions& options = {});

// A character whose arms are off the T-pose (an A-pose) is posed into it: the arm chains are
// rotated to horizontal (rest_pose.h), the rest mesh re-derived by skinning with that pose, the
// skeleton replaced by the posed one and the change kept in c.rest_change (so that output can be
// written back on the file's rig). Needs V, W and the skeleton in the project's axes; a warning
// says by how much.
void to_t_pose(Character& c, std::vector<std::string>& warnings, double tolerance_deg = kTPoseToleranceDeg);

// The character as a file saved in another rest pose would hold it: its rest mesh skinned by the
// local rotations Q (22 x 4) and that pose made its rest skeleton, then finalised. For making
// A-posed copies of a character (tests, tools/rest_pose_table). Returns finalize_character's
// error, or "".
std::string pose_into_rest(Character& c, const Eigen::MatrixX4d& Q);

// The local rotations (22 x 4) of an A-pose: both upper arms turned down by `degrees` about the
// forward axis, every other joint at rest.
Eigen::MatrixX4d arms_lowered(double degrees);

// The character as its file holds it, for output only: the rest mesh and skeleton from before
// to_t_pose (when it changed them) and the file's own joint names (when the loader kept them).
// The labels derived from weights and faces still hold; height, floor and sensors-to-be are the
// T-pose's. The method itself (sensors, losses) wants the T-posed character, never this one.
Character character_as_in_file(const Character& c);

}  // namespace geo
