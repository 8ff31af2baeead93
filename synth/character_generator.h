// Seeded synthetic humanoids on the 22-joint Mixamo skeleton (docs/DESIGN.md sections 3 and 4).
//
// A character is built from a handful of body parameters: the skeleton is laid out in the
// Mixamo rest convention (T-pose, Y up, facing +Z, centimetres, left side at +X, feet on the
// floor), the body is the zero set of a smooth union of capsules (limbs, neck, feet, shoulder
// caps, with radii varying linearly along them) and axis-aligned ellipsoids (pelvis, abdomen,
// belly, chest, head, hands) polygonised with synth/contour_grid.h, and the skinning weights fall
// off smoothly with the distance to each joint's bone (see skin_weights below).
//
// Legend: V vertices, F triangles, J = 22 joints.
#pragma once

#include "geometry/character.h"

#include <cstdint>
#include <string>
#include <vector>

namespace synth {

struct CharacterParams {
  std::string name = "Synth";
  double height = 170;          // target stature in cm (120 .. 200); the mesh's measured height is close
  double leg_ratio = 0.48;      // hip joint height / height (0.44 .. 0.52)
  double arm_ratio = 0.32;      // (upper arm + forearm) / height (0.28 .. 0.36)
  double shoulder_width = 0.11; // half the distance between the shoulder joints / height (0.10 .. 0.125)
  double torso_girth = 1.0;     // 0.8 thin .. 1 average .. 2 obese: torso widths and depths
  double belly = 0.2;           // 0 .. 1: how far the belly sticks out (scaled by the girth)
  double arm_thickness = 1.0;   // 0.7 .. 1.6
  double leg_thickness = 1.0;   // 0.8 .. 1.5
  double head_scale = 1.0;      // 0.9 .. 1.4 (1.4 is a large, cartoon-like head)
};

// Body types the dataset cycles through so that every dataset has thin and obese characters.
enum class BodyType : int { Thin = 0, Average, Heavy, Obese, Random };
const char* body_type_name(BodyType t);

// Parameters drawn from `seed` within the ranges above; the body type narrows the girth
// (Thin 0.8-0.95, Average 1-1.2, Heavy 1.3-1.6, Obese 1.7-2; Random draws over the whole range).
CharacterParams random_character_params(uint64_t seed, BodyType type = BodyType::Random, const std::string& name = "Synth");

struct CharacterBuildOptions {
  // Wanted triangle count: the grid spacing is adjusted (up to four tries) until the mesh has
  // between min_triangles and max_triangles.
  int target_triangles = 9000;
  int min_triangles = 3000;
  int max_triangles = 15000;
  double weight_falloff = 0.012;  // sigma of the weight falloff, as a fraction of the height
  int max_influences = 4;
};

struct GeneratedCharacter {
  geo::Character character;   // finalised (segments, parts, heights)
  CharacterParams params;
  double grid_spacing = 0;    // cm, of the final polygonisation
  std::string error;          // empty on success
  bool ok() const { return error.empty(); }
};

// The whole character. Fails (error set) only when no grid spacing gives one closed manifold
// genus-0 surface within the triangle range.
GeneratedCharacter generate_character(const CharacterParams& params, const CharacterBuildOptions& options = {});

// The parts of the generator, exposed for tests and pictures.
struct BodyPrimitive {
  enum Kind { Capsule, Ellipsoid } kind = Capsule;
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();  // capsule ends / ellipsoid centre (a)
  double ra = 1, rb = 1;                                                     // capsule radii at a and b
  Eigen::Vector3d axes = Eigen::Vector3d::Ones();                            // ellipsoid semi-axes
  double distance(const Eigen::Vector3d& p) const;  // approximate signed distance, negative inside
};
struct BodyLayout {
  Eigen::MatrixX3d joints;  // J x 3 rest world joint positions (before the floor shift)
  std::vector<BodyPrimitive> primitives;
  // Per joint, the segment its weight follows (joint to child, or the leaf's extent) with radii.
  std::vector<BodyPrimitive> skin_bones;  // J capsules
  double blend = 3;                       // smooth-union radius, cm
  double field(const Eigen::Vector3d& p) const;
};
BodyLayout body_layout(const CharacterParams& params);

// Skinning weights (V x J): for each vertex the joint whose bone is nearest (distance to the
// bone's capsule) dominates; it and its skeleton neighbours get exp(-(d_j - d_min) / sigma),
// the largest max_influences are kept and normalised to sum to one.
Eigen::MatrixXd skin_weights(const Eigen::MatrixX3d& V, const BodyLayout& layout, double sigma, int max_influences);

// The R2ET-style shape file the project's loader (formats/character_npz.h) reads:
// rest_vertices relative to the rest Hips, rest_faces, skinning_weights, skeleton, joint_names.
// Returns "" or an error naming the file.
std::string write_character_npz(const std::string& path, const geo::Character& c);

// The same character as an OBJ mesh and its companion weights file beside it (NAME.weights,
// with the skeleton's joint lines; format in formats/weights_file.h), which
// formats/character_obj.h reads back. Returns "" or an error naming the file.
std::string write_character_obj(const std::string& obj_path, const geo::Character& c);

}  // namespace synth
