#pragma once
// Semantically consistent sensors (MeshRet's Algorithm 1; docs/DESIGN.md sections 1 and 5).
//
// A sensor is named by a semantic coordinate (b, l, phi): bone b, a position l in [0, 1) along
// it, an angle phi around it. On a character, a ray leaves (1 - l) x_b + l x_end in direction
// cos(phi) f + sin(phi) (f x d), with d the bone direction and f the forward axis made
// orthogonal to it; its closest hit on the triangles of b's body part is the sensor: a location
// p, a tangent frame t = [t1 t2 n] and skinning weights interpolated from the hit triangle. The
// same coordinate names the "same" surface point on every character.
//
// Legend: S sensors, J = 22 joints.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "geometry/character.h"

namespace meshret {

inline constexpr int kSensorBones = 18;
// The 18 sensor bones (joint indices): torso, head, arms, legs; toe bases and shoulders carry
// none (their triangles join the foot and Spine2 segments).
const std::array<int, kSensorBones>& sensor_bones();
// A sensor bone's axis is geo::bone_axis (geometry/segment_axes.h).

struct SensorCoord {
  int bone;    // joint index, one of sensor_bones()
  double l;    // position along the bone, [0, 1)
  double phi;  // angle around the bone, radians
};

// The default set: the 18 bones x l in {0, .25, .5, .75} x phi in {0, .5 pi, pi, 1.5 pi} = 288,
// bone-major, then l, then phi.
std::vector<SensorCoord> default_sensor_coords();

struct SensorOptions {
  // d_forward is replaced by the up axis where |cos(forward, bone)| exceeds this (docs/DESIGN.md 5).
  double parallel_threshold = 0.95;
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();  // the Mixamo convention
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
};

// The sensors of one character in its rest pose.
struct SensorSet {
  std::vector<SensorCoord> coords;     // S
  std::vector<uint8_t> valid;          // S: the ray hit the bone's body part
  Eigen::MatrixX3d origin;             // S x 3 ray origins
  Eigen::MatrixX3d direction;          // S x 3 unit ray directions
  Eigen::MatrixX3d position;           // S x 3 hit points p (zero where invalid)
  std::vector<Eigen::Matrix3d> frame;  // S tangent frames [t1 t2 n] as columns (identity where invalid)
  Eigen::VectorXi face;                // S hit triangle (-1 where invalid)
  Eigen::MatrixX3d bary;               // S x 3 barycentric coordinates of the hit
  Eigen::MatrixXd weights;             // S x J skinning weights interpolated over the hit triangle
  double arm_radius = 0;               // mean ray length over the valid arm sensors (docs/DESIGN.md 5)
  // Per body part (indexed by geo::BodyPart), the limb "radius" of the released evaluation,
  // which is a diameter: the mean distance between opposite sensors (phi and phi + pi) over the
  // complete rings of the forearm (arms) or shin (legs); 0 for the torso and head, and where a
  // limb has no complete ring (see limb_diameter_of).
  std::array<double, geo::kBodyParts> limb_diameter{};

  int size() const { return int(coords.size()); }
  int valid_count() const;
};

// Casts every sensor's ray on the character's rest mesh. A character without arm sensors gets
// arm_radius 0 and a warning in `warnings` (if given).
SensorSet derive_sensors(const geo::Character& c, const std::vector<SensorCoord>& coords = default_sensor_coords(),
                         const SensorOptions& options = {}, std::vector<std::string>* warnings = nullptr);

// The limb diameter of the bone's sensors (see SensorSet::limb_diameter): 0 when the bone has no
// complete ring (every phi of one l valid) with opposite sensors.
double limb_diameter_of(const SensorSet& s, int bone);


}  // namespace meshret
