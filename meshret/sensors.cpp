#include "meshret/sensors.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "geometry/aabb_tree.h"
#include "geometry/normals.h"
#include "geometry/segment_axes.h"
#include "geometry/skeleton.h"
#include "geometry/surface_frame.h"

namespace meshret {

using Eigen::Vector3d;

const std::array<int, kSensorBones>& sensor_bones() {
  using namespace geo;
  static const std::array<int, kSensorBones> bones{
      Hips,     Spine,        Spine1,    Spine2,    Neck,    Head,     LeftArm,    LeftForeArm, LeftHand,
      RightArm, RightForeArm, RightHand, LeftUpLeg, LeftLeg, LeftFoot, RightUpLeg, RightLeg,    RightFoot};
  return bones;
}

std::vector<SensorCoord> default_sensor_coords() {
  std::vector<SensorCoord> coords;
  for (int bone : sensor_bones())
    for (double l : {0.0, 0.25, 0.5, 0.75})
      for (double phi : {0.0, 0.5 * M_PI, M_PI, 1.5 * M_PI}) coords.push_back({bone, l, phi});
  return coords;
}

int SensorSet::valid_count() const {
  int n = 0;
  for (uint8_t v : valid) n += v;
  return n;
}

SensorSet derive_sensors(const geo::Character& c, const std::vector<SensorCoord>& coords, const SensorOptions& options,
                         std::vector<std::string>* warnings) {
  const int S = int(coords.size()), J = int(c.W.cols());
  SensorSet s;
  s.coords = coords;
  s.valid.assign(S, 0);
  s.origin.setZero(S, 3);
  s.direction.setZero(S, 3);
  s.position.setZero(S, 3);
  s.frame.assign(S, Eigen::Matrix3d::Identity());
  s.face.setConstant(S, -1);
  s.bary.setZero(S, 3);
  s.weights.setZero(S, J);

  // Rays are cast against the triangles of the bone's body part (labels = face_part).
  const geo::AabbTree tree(c.V, c.F, c.face_part);
  const Eigen::MatrixX3d N = geo::vertex_normals(c.V, c.F);
  double radius_sum = 0;
  int radius_count = 0;
  for (int i = 0; i < S; ++i) {
    const SensorCoord& sc = coords[i];
    Vector3d start, end;
    geo::bone_axis(c, sc.bone, start, end);
    const Vector3d axis = end - start;
    if (axis.norm() < 1e-9) continue;  // a degenerate bone has no rays
    const Vector3d d = axis.normalized();
    Vector3d f = options.forward;
    if (std::abs(f.normalized().dot(d)) > options.parallel_threshold) f = options.up;
    f = (f - f.dot(d) * d).normalized();
    const Vector3d dir = std::cos(sc.phi) * f + std::sin(sc.phi) * f.cross(d);
    const Vector3d origin = (1 - sc.l) * start + sc.l * end;
    s.origin.row(i) = origin.transpose();
    s.direction.row(i) = dir.transpose();
    const uint64_t mask = uint64_t(1) << int(geo::body_part_of_joint(sc.bone));
    const geo::RayHit hit = tree.closest_hit(origin, dir, mask);
    if (!hit.hit()) continue;
    s.valid[i] = 1;
    s.face[i] = hit.face;
    s.bary.row(i) = hit.bary.transpose();
    s.position.row(i) = geo::surface_point(c.V, c.F, hit.face, hit.bary).transpose();
    s.frame[i] = geo::surface_frame(c.V, c.F, N, hit.face, hit.bary, d);
    for (int k = 0; k < 3; ++k) s.weights.row(i) += hit.bary[k] * c.W.row(c.F(hit.face, k));
    const geo::BodyPart part = geo::body_part_of_joint(sc.bone);
    if (part == geo::BodyPart::LeftArm || part == geo::BodyPart::RightArm) {
      radius_sum += hit.t;
      ++radius_count;
    }
  }
  s.arm_radius = radius_count ? radius_sum / radius_count : 0;
  if (!radius_count && warnings)
    warnings->push_back(c.source + ": no valid arm sensor, so the arm radius (for the contact error) is undefined");
  for (int bone : {geo::LeftForeArm, geo::RightForeArm, geo::LeftLeg, geo::RightLeg}) {
    const geo::BodyPart part = geo::body_part_of_joint(bone);
    s.limb_diameter[int(part)] = limb_diameter_of(s, bone);
    if (s.limb_diameter[int(part)] <= 0 && warnings)
      warnings->push_back(c.source + ": no complete sensor ring on " + geo::mixamo_joint_names()[bone] +
                          ", so the paper's contact metric is undefined for the " + geo::body_part_name(part));
  }
  return s;
}

double limb_diameter_of(const SensorSet& s, int bone) {
  // Rings: the sensors of the bone with the same l. A ring counts only when all its sensors are
  // valid; each sensor is paired with the one at phi + pi (each pair once).
  std::map<double, std::vector<int>> rings;
  for (int i = 0; i < s.size(); ++i)
    if (s.coords[i].bone == bone) rings[s.coords[i].l].push_back(i);
  double sum = 0;
  int count = 0;
  for (const auto& [l, ring] : rings) {
    if (!std::all_of(ring.begin(), ring.end(), [&](int i) { return s.valid[i] != 0; })) continue;
    for (int i : ring)
      for (int j : ring) {
        const double gap = std::remainder(s.coords[j].phi - s.coords[i].phi - M_PI, 2 * M_PI);
        if (s.coords[i].phi < s.coords[j].phi && std::abs(gap) < 1e-9) {
          sum += (s.position.row(i) - s.position.row(j)).norm();
          ++count;
        }
      }
  }
  return count ? sum / count : 0;
}

}  // namespace meshret
