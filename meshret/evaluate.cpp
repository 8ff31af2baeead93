#include "meshret/evaluate.h"

#include <cmath>

#include "formats/file_formats.h"
#include "geometry/forward_kinematics.h"
#include "geometry/resample.h"
#include "geometry/rotation.h"

namespace meshret {

geo::MixamoClip load_clip(const std::string& path, std::vector<std::string>* warnings,
                          const geo::JointNameMap& joint_map) {
  geo::ClipReadResult read = geo::read_clip_file(path, joint_map);
  AG_CHECK(read.ok(), read.error);
  if (warnings) warnings->insert(warnings->end(), read.warnings.begin(), read.warnings.end());
  return std::move(read.clip);
}

void write_clip(const std::string& path, const geo::Character& target, const geo::MixamoClip& clip) {
  const std::string error = geo::write_clip_file(path, target, clip);
  AG_CHECK(error.empty(), error);
}

geo::MixamoClip resample_clip(const geo::MixamoClip& clip, double fps) {
  geo::MixamoClip out = clip;
  out.frame_time = 1.0 / fps;
  geo::resample_clip(clip.Q, clip.root, kJoints, clip.frame_time, out.frame_time, out.Q, out.root);
  return out;
}

namespace {

// Posed sensors of a clip on a character (plain values in tensors, no graph).
PosedSensors<double> posed_sensors(const Rig<double>& rig, const geo::MixamoClip& clip) {
  ag::NoGradGuard no_grad;
  const int64_t T = clip.frame_count();
  Tensor<double> root = Tensor<double>::empty({T, 3});
  for (int64_t t = 0; t < T; ++t)
    for (int k = 0; k < 3; ++k) root.at({t, k}) = clip.root(t, k);
  return pose_sensors(rig, pose_skeleton(rig, quaternions_to_matrices<double>(clip.Q, {T, kJoints}), root));
}

}  // namespace

RetargetMetrics evaluate_retarget(const Subject& a, const Subject& b, const geo::MixamoClip& source,
                                  const geo::MixamoClip& result, const geo::MixamoClip* ground_truth,
                                  int pairs_per_part, std::optional<double> source_penetration) {
  AG_CHECK(source.frame_count() == result.frame_count(), "evaluate: the source has ", source.frame_count(),
           " frames, the result ", result.frame_count());
  RetargetMetrics m;
  const geo::Character &ca = *a.character, &cb = *b.character;
  const Rig<double> rig_a = make_rig<double>(ca, *a.sensors), rig_b = make_rig<double>(cb, *b.sensors);
  const PosedSensors<double> pa = posed_sensors(rig_a, source), pb = posed_sensors(rig_b, result);
  const DmiPairs pairs = select_pairs(pa.p, a.sensors->valid, make_dmi_layout(a.sensors->coords, pairs_per_part));
  const DmiPairs target_pairs = restrict_to_target(pairs, b.sensors->valid);
  std::array<Tensor<double>, kGroups> da, db;
  {
    ag::NoGradGuard no_grad;
    for (int g = 0; g < kGroups; ++g) {
      da[g] = pair_vectors(pa, target_pairs.groups[g]);
      db[g] = pair_vectors(pb, target_pairs.groups[g]);
    }
  }
  const PaperContactError paper = paper_contact_error(da, db, target_pairs, *a.sensors, *b.sensors, ca.height, cb.height);
  m.contact = paper.value;
  m.contact_pairs = paper.pairs;
  const ContactError ce =
      contact_error(da, db, target_pairs, a.sensors->arm_radius, a.sensors->arm_radius, b.sensors->arm_radius);
  m.contact_2r = ce.value;
  m.contact_2r_pairs = ce.pairs;
  m.contact_2r_height = contact_error(da, db, target_pairs, a.sensors->arm_radius, ca.height, cb.height).value;
  m.penetration = penetration_percent(cb, result.Q, result.root);
  m.source_penetration = source_penetration ? *source_penetration : penetration_percent(ca, source.Q, source.root);
  const FootMetrics feet = foot_metrics(foot_track(ca, source.Q, source.root, source.frame_time),
                                        foot_track(cb, result.Q, result.root, result.frame_time));
  m.foot_skating = feet.skating;
  m.foot_skating_per_foot = feet.skating_per_foot;
  m.floor_penetration = feet.floor_penetration;
  m.foot_contact_frames = feet.contact_frames;
  if (ground_truth) {
    AG_CHECK(ground_truth->frame_count() == result.frame_count(), "evaluate: the ground truth has ",
             ground_truth->frame_count(), " frames, the result ", result.frame_count());
    geo::Matrix3dList R;
    Eigen::MatrixX3d P_pred, P_true;
    geo::forward_kinematics(cb.skeleton, result.Q, result.root, R, P_pred);
    geo::forward_kinematics(ground_truth->skeleton, ground_truth->Q, ground_truth->root, R, P_true);
    m.mse = mse_global(P_pred, P_true, cb.height);
    m.mse_local = mse_local(P_pred, P_true, cb.height);
  }
  return m;
}

double local_shift(const geo::Character& character, const geo::MixamoClip& a, const geo::MixamoClip& b) {
  AG_CHECK(a.frame_count() == b.frame_count(), "local_shift: the clips have ", a.frame_count(), " and ",
           b.frame_count(), " frames");
  geo::Matrix3dList R;
  Eigen::MatrixX3d P_a, P_b;
  geo::forward_kinematics(character.skeleton, a.Q, a.root, R, P_a);
  geo::forward_kinematics(character.skeleton, b.Q, b.root, R, P_b);
  return mse_local(P_a, P_b, character.height);
}

}  // namespace meshret
