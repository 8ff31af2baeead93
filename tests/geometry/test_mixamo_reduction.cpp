#include <filesystem>
#include <fstream>
#include <functional>

#include "geometry/forward_kinematics.h"
#include "formats/mixamo_reduction.h"
#include "mixamo_synth.h"
#include "test_util.h"

using namespace geo;

namespace {
// Largest world-position difference between the kept joints of the full file and the clip.
double reduction_error(const BvhFile& full, const MixamoReductionResult& r) {
  std::vector<Eigen::Matrix3d> R1, R2;
  Eigen::MatrixX3d P1, P2;
  bvh_forward_kinematics(full, R1, P1);
  forward_kinematics(r.clip.skeleton, r.clip.Q, r.clip.root, R2, P2);
  const int J = full.joint_count();
  double worst = 0;
  for (int t = 0; t < full.frame_count(); ++t)
    for (int k = 0; k < kMixamoJoints; ++k) {
      worst = std::max(worst, (P1.row(t * J + r.source_joint[k]) - P2.row(t * kMixamoJoints + k)).norm());
      // World rotations are kept too.
      worst = std::max(worst, (R1[t * J + r.source_joint[k]] - R2[t * kMixamoJoints + k]).norm());
    }
  return worst;
}
}  // namespace

TEST_CASE("Mixamo reduction of a synthetic 65-joint file keeps world poses") {
  for (const std::string prefix : {"mixamorig:", "", "mixamorig7:"}) {
    geo_test::SynthOptions o;
    o.prefix = prefix;
    const BvhFile full = geo_test::synth_mixamo_bvh(o);
    REQUIRE(full.joint_count() == 65);
    // Through text, as a file would come.
    const BvhReadResult rd = read_bvh_text(write_bvh_text(full), "synth65.bvh");
    REQUIRE(rd.ok());
    const MixamoReductionResult r = reduce_to_mixamo(rd.bvh, "synth65.bvh");
    REQUIRE_MESSAGE(r.ok(), r.error);
    CHECK(r.clip.skeleton.joint_count() == 22);
    CHECK(r.clip.frame_count() == 20);
    CHECK(r.clip.skeleton.names[LeftHand] == "LeftHand");
    CHECK(reduction_error(rd.bvh, r) < 1e-9);
    CHECK(r.max_position_error < 1e-9);
    CHECK(r.warnings.empty());
    // Root translation is the absolute hips position (not offset + channels).
    CHECK((r.clip.root.row(3) - Eigen::RowVector3d(9, 96.5, -3)).norm() < 1e-5);
    CHECK((r.clip.skeleton.offsets.row(LeftForeArm) - Eigen::RowVector3d(27, 0, 0)).norm() < 1e-9);
  }
}

TEST_CASE("Mixamo reduction folds a zero-OFFSET Pelvis into the UpLegs") {
  geo_test::SynthOptions o;
  o.pelvis = true;
  o.fingers = 3;
  BvhFile full = geo_test::synth_mixamo_bvh(o, 12);
  CHECK(full.joint_count() == 50);
  const int J = full.joint_count();
  int ipel = -1, iup = -1;
  for (int j = 0; j < J; ++j) {
    if (full.joints[j].name == "mixamorig:Pelvis") ipel = j;
    if (full.joints[j].name == "mixamorig:LeftUpLeg") iup = j;
  }
  REQUIRE(ipel >= 0);
  const int c0 = full.channel_offsets()[ipel];

  SUBCASE("Pelvis rotating: world rotations kept exactly, the leg offsets swing and are measured") {
    const MixamoReductionResult r = reduce_to_mixamo(full, "pelvis.bvh");
    REQUIRE_MESSAGE(r.ok(), r.error);
    // The UpLeg's new local rotation is Pelvis * UpLeg.
    Eigen::MatrixX4d Q;
    Eigen::MatrixX3d L;
    bvh_pose(full, Q, L);
    const Eigen::Matrix3d Rpel = quat_to_matrix(quat_from_row(Q.row(5 * J + ipel).transpose()));
    const Eigen::Matrix3d expect = Rpel * quat_to_matrix(quat_from_row(Q.row(5 * J + iup).transpose()));
    CHECK((quat_to_matrix(quat_from_row(r.clip.Q.row(5 * 22 + LeftUpLeg).transpose())) - expect).norm() < 1e-12);
    // A rotating Pelvis turns the UpLeg OFFSET with it, which fixed 22-joint offsets cannot
    // follow: the error is |(R_pelvis - I) offset| and the reduction reports it.
    double expect_err = 0;
    for (int t = 0; t < full.frame_count(); ++t) {
      const Eigen::Matrix3d Rp = quat_to_matrix(quat_from_row(Q.row(t * J + ipel).transpose()));
      for (int k : {LeftUpLeg, RightUpLeg})
        expect_err =
            std::max(expect_err, ((Rp - Eigen::Matrix3d::Identity()) * full.joints[r.source_joint[k]].offset).norm());
    }
    CHECK(r.max_position_error == doctest::Approx(expect_err).epsilon(1e-9));
    REQUIRE(r.warnings.size() == 2);
    CHECK(r.warnings[0].find("Pelvis") != std::string::npos);
  }
  SUBCASE("Pelvis with constant zero rotation: world poses kept exactly") {
    for (int t = 0; t < full.frame_count(); ++t) full.motion.block(t, c0, 1, 3).setZero();
    const MixamoReductionResult r = reduce_to_mixamo(full, "pelvis0.bvh");
    REQUIRE(r.ok());
    CHECK(reduction_error(full, r) < 1e-9);
    CHECK(r.warnings.size() == 1);
  }
}

TEST_CASE("Mixamo reduction: a rotating in-between joint with an OFFSET is measured and warned") {
  geo_test::SynthOptions o;
  o.pelvis = true;
  BvhFile full = geo_test::synth_mixamo_bvh(o, 13);
  for (auto& j : full.joints)
    if (j.name == "mixamorig:Pelvis") j.offset = Eigen::Vector3d(0, -4, 0);
  for (int j = 0; j < full.joint_count(); ++j)
    if (full.joints[j].name == "mixamorig:Pelvis")
      for (int t = 0; t < full.frame_count(); ++t) full.motion.block(t, full.channel_offsets()[j], 1, 3).setZero();
  // Even without Pelvis rotation the Hips->UpLeg offset now includes the Pelvis OFFSET: exact.
  MixamoReductionResult r = reduce_to_mixamo(full, "pelvis_off.bvh");
  REQUIRE(r.ok());
  CHECK(r.max_position_error < 1e-9);
  // With a rotating Pelvis that has an OFFSET, the swing is measured and warned about.
  full = geo_test::synth_mixamo_bvh(o, 13);
  for (auto& j : full.joints)
    if (j.name == "mixamorig:Pelvis") j.offset = Eigen::Vector3d(0, -4, 0);
  r = reduce_to_mixamo(full, "pelvis_off.bvh");
  REQUIRE(r.ok());
  CHECK(r.max_position_error > 0.1);
  CHECK(r.warnings.size() == 2);
}

TEST_CASE("Mixamo reduction: errors for missing joints, wrong hierarchy, duplicates - name maps") {
  geo_test::SynthOptions o;
  BvhFile full = geo_test::synth_mixamo_bvh(o);
  BvhFile renamed = full;
  for (auto& j : renamed.joints)
    if (j.name == "mixamorig:LeftForeArm") j.name = "mixamorig:LeftElbow";
  MixamoReductionResult r = reduce_to_mixamo(renamed, "renamed.bvh");
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("renamed.bvh") != std::string::npos);
  CHECK(r.error.find("LeftForeArm") != std::string::npos);
  // A name map fixes it.
  MixamoReductionOptions mo;
  mo.name_map["LeftElbow"] = "LeftForeArm";
  r = reduce_to_mixamo(renamed, "renamed.bvh", mo);
  CHECK_MESSAGE(r.ok(), r.error);
  // The map file reader.
  const std::string mp = geo_test::tmp_path("map.txt");
  {
    std::ofstream f(mp);
    f << "# map\nLeftElbow LeftForeArm\r\n\n";
  }
  std::map<std::string, std::string> m;
  CHECK(read_joint_name_map(mp, m).empty());
  CHECK(m.at("LeftElbow") == "LeftForeArm");
  {
    std::ofstream f(mp);
    f << "LeftElbow Elbow\n";
  }
  const std::string err = read_joint_name_map(mp, m);
  CHECK(err.find(":1:") != std::string::npos);
  CHECK(err.find("Elbow") != std::string::npos);

  BvhFile dup = full;
  dup.joints[40].name = "mixamorig:Head";
  r = reduce_to_mixamo(dup, "dup.bvh");
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("both map to Head") != std::string::npos);

  // LeftHand hanging under LeftArm instead of LeftForeArm.
  BvhFile wrong = full;
  int la = -1, lh = -1;
  for (int j = 0; j < wrong.joint_count(); ++j) {
    if (wrong.joints[j].name == "mixamorig:LeftArm") la = j;
    if (wrong.joints[j].name == "mixamorig:LeftHand") lh = j;
  }
  wrong.joints[lh].parent = la;
  r = reduce_to_mixamo(wrong, "tree.bvh");
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("'LeftArm'") != std::string::npos);
  CHECK(r.error.find("expected 'LeftForeArm'") != std::string::npos);
}

TEST_CASE("real Mixamo BVHs: every clip reads and reduces to 22 joints within 1e-4 of the height") {
  SKIP_WITHOUT_MIXAMO();
  namespace fs = std::filesystem;
  int files = 0;
  for (const std::string sub : {"motions/Mousey", "motions/Ortiz", "peers/r2et"}) {
    for (const auto& e : fs::directory_iterator(geo_test::mixamo_dir() + "/" + sub)) {
      if (e.path().extension() != ".bvh") continue;
      const std::string path = e.path().string();
      const BvhReadResult rd = read_bvh(path);
      REQUIRE_MESSAGE(rd.ok(), rd.error);
      CHECK(rd.bvh.frame_time == 1.0 / 60.0);
      const int J = rd.bvh.joint_count();
      CHECK((J == 57 || J == 65 || J == 81 || J == 86));
      const MixamoReductionResult r = reduce_to_mixamo(rd.bvh, path);
      REQUIRE_MESSAGE(r.ok(), r.error);
      // Height of the skeleton's rest pose (head joint to the lowest joint) as the scale.
      const Eigen::MatrixX3d P0 = rest_joint_positions(r.clip.skeleton);
      const double h = P0.col(1).maxCoeff() - P0.col(1).minCoeff();
      const double err = reduction_error(rd.bvh, r);
      CHECK_MESSAGE(err < 1e-4 * h, path, ": ", err);
      ++files;
    }
  }
  MESSAGE("reduced " << files << " real BVH files");
  CHECK(files == 26);
}

TEST_CASE("clip_frames cuts a window and stops at the clip's end") {
  geo::MixamoClip clip;
  clip.skeleton = geo::make_mixamo_skeleton(Eigen::MatrixX3d::Ones(22, 3));
  clip.frame_time = 1.0 / 60.0;
  clip.Q = Eigen::MatrixX4d::Zero(5 * 22, 4);
  clip.root.resize(5, 3);
  for (int t = 0; t < 5; ++t) {
    clip.root.row(t).setConstant(t);
    clip.Q.middleRows(t * 22, 22).col(0).setConstant(t);
  }
  const geo::MixamoClip w = geo::clip_frames(clip, 1, 3);
  REQUIRE(w.frame_count() == 3);
  CHECK(w.Q.rows() == 3 * 22);
  CHECK(w.root(0, 0) == 1);
  CHECK(w.root(2, 2) == 3);
  CHECK(w.Q(0, 0) == 1);
  CHECK(w.Q(3 * 22 - 1, 0) == 3);
  CHECK(w.frame_time == clip.frame_time);
  CHECK(w.skeleton.offsets == clip.skeleton.offsets);
  CHECK(geo::clip_frames(clip, 3, 10).frame_count() == 2);  // cut at the end
  CHECK(geo::clip_frames(clip, 0, 0).frame_count() == 0);
}
