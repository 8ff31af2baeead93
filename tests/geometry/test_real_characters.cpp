// Real Mixamo characters (R2ET shape files) from MESHRET_SHARED_DATA; skipped when absent.
#include "formats/character_npz.h"
#include "geometry/forward_kinematics.h"
#include "geometry/segment_axes.h"
#include "geometry/skinning.h"
#include "geometry/aabb_tree.h"
#include "geometry/winding_number.h"

#include "test_util.h"

#include <filesystem>

using namespace geo;

namespace {
std::vector<std::string> character_files() {
  std::vector<std::string> out;
  for (const std::string split : {"train", "test"})
    for (const auto& e : std::filesystem::directory_iterator(geo_test::mixamo_dir() + "/characters/" + split))
      if (e.path().extension() == ".npz") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}
bool has_warning(const Character& c, const std::string& word) {
  for (const auto& w : c.warnings)
    if (w.find(word) != std::string::npos) return true;
  return false;
}
}  // namespace

TEST_CASE("real characters: every npz loads, skeleton inside the mesh box, rest skinning is the rest mesh") {
  SKIP_WITHOUT_MIXAMO();
  const auto files = character_files();
  CHECK(files.size() == 18);
  for (const auto& path : files) {
    const CharacterLoadResult r = load_character_npz(path);
    REQUIRE_MESSAGE(r.ok(), r.error);
    const Character& c = r.character;
    const std::string name = c.name;
    // Units and placement: centimetres, feet within 2 cm of the floor, Y up, facing +Z, +X left.
    CHECK_MESSAGE(std::abs(c.floor_y) < 2.5, name, " floor ", c.floor_y);
    CHECK_MESSAGE((c.height > 100 && c.height < 260), name, " height ", c.height);
    CHECK(c.rest_joints(LeftArm, 0) > 0);
    CHECK(c.rest_joints(LeftToeBase, 2) > c.rest_joints(LeftFoot, 2));
    CHECK(c.rest_joints(Head, 1) > c.rest_joints(Hips, 1));
    CHECK((c.W.rowwise().sum().array() - 1.0).abs().maxCoeff() < 1e-12);
    // Rest pose: identity rotations, root at the rest hips -> the rest mesh, both LBS forms.
    const Eigen::MatrixX4d Q = identity_rotations(1, kMixamoJoints);
    Matrix3dList R;
    Eigen::MatrixX3d P;
    forward_kinematics(c.skeleton, Q, c.skeleton.offsets.topRows(1), R, P);
    CHECK((P - c.rest_joints).norm() < 1e-12);
    const Eigen::MatrixX3d Vp = linear_blend_skinning(c.V, c.W, c.rest_joints, R, P);
    CHECK_MESSAGE((Vp - c.V).cwiseAbs().maxCoeff() < 1e-9, name);
    const Eigen::MatrixXd M = lbs_matrix(c.V, c.W);
    CHECK_MESSAGE((M * lbs_transforms(c.rest_joints, R, P) - c.V).cwiseAbs().maxCoeff() < 1e-9, name);

    const bool xbot = name == "XBot", mutant = name == "Mutant";
    CHECK_MESSAGE(c.partial_mesh == xbot, name);
    if (xbot) {
      CHECK(has_warning(c, "partial mesh"));
      CHECK(has_warning(c, "no vertex is dominated by Spine1, Spine2, Head, LeftToeBase, RightToeBase"));
      CHECK(has_warning(c, "no skinning weight at all on Spine1, Spine2, Head, LeftToeBase, RightToeBase"));
      CHECK(c.warnings.size() == 2);
    }
    if (mutant) {
      CHECK(c.joints_without_weight == std::vector<int>{LeftHand});
      CHECK(has_warning(c, "no skinning weight at all on LeftHand"));
      CHECK(c.warnings.size() == 1);
    }
    // Leaf extents, from the leaf's segment, or its body part where the segment is empty
    // (Mutant's LeftHand: 0.37 h over its arm). (Mousey's cartoon head reaches 61 cm above its
    // head joint, 46 % of its height.)
    for (int j : {Head, LeftHand, RightHand}) {
      Eigen::Vector3d start, end;
      bone_axis(c, j, start, end);
      const double e = (end - start).norm();
      if (xbot && j == Head)
        CHECK(e == 0.0);  // a partial mesh: no head vertex at all (XBot is skipped for use)
      else
        CHECK_MESSAGE((e > 0.02 * c.height && e < 0.5 * c.height), name, " ", mixamo_joint_names()[j], " ", e);
    }
    CHECK((facing_direction(c.rest_joints) - Eigen::Vector3d::UnitZ()).norm() < 0.1);
    if (!xbot && !mutant) CHECK_MESSAGE(c.warnings.empty(), name, ": ", (c.warnings.empty() ? "" : c.warnings[0]));
    MESSAGE(name << ": V " << c.vertex_count() << ", F " << c.face_count() << ", height " << c.height << ", hips "
                 << c.hip_height << ", warnings " << c.warnings.size());
  }
}

TEST_CASE("real characters: joints inside the mesh by winding number - rays from the bones hit their part") {
  SKIP_WITHOUT_MIXAMO();
  for (const auto& path : character_files()) {
    if (path.find("/train/") != std::string::npos) continue;  // the train copies are the same meshes
    const CharacterLoadResult r = load_character_npz(path);
    REQUIRE(r.ok());
    const Character& c = r.character;
    const WindingNumberTree tree(c.V, c.F);
    std::string outside;
    int inside = 0;
    for (int j = 0; j < kMixamoJoints; ++j) {
      const double w = tree.query(Eigen::Vector3d(c.rest_joints.row(j).transpose()));
      if (w > 0.5) ++inside;
      else outside += std::string(outside.empty() ? "" : ", ") + mixamo_joint_names()[j] + " (" + std::to_string(w) + ")";
    }
    MESSAGE(c.name << ": " << inside << " of 22 joints inside the mesh"
                   << (outside.empty() ? std::string() : "; outside (w): " + outside));
    // Mutant's toe joints sit just below its sole and its hips in an opening (w = 0.41).
    if (!c.partial_mesh) CHECK_MESSAGE(inside >= 19, c.name, ": ", outside);

    // Rays from points on the arm bones, restricted to the arm part, agree with brute force.
    AabbTree rays(c.V, c.F, c.face_part);
    std::vector<uint8_t> left_arm(c.face_count());
    for (int f = 0; f < c.face_count(); ++f) left_arm[f] = c.face_part[f] == static_cast<int>(BodyPart::LeftArm);
    std::mt19937 rng(3);
    std::normal_distribution<double> n(0, 1);
    int hits = 0;
    for (int i = 0; i < 200; ++i) {
      const double l = (i % 10) / 10.0;
      const Eigen::Vector3d o = (1 - l) * c.rest_joints.row(LeftArm).transpose() + l * c.rest_joints.row(LeftForeArm).transpose();
      const Eigen::Vector3d d = Eigen::Vector3d(0, n(rng), n(rng)).normalized();
      const RayHit a = rays.closest_hit(o, d, uint64_t{1} << static_cast<int>(BodyPart::LeftArm));
      const RayHit b = closest_hit_brute_force(c.V, c.F, o, d, left_arm);
      CHECK(a.face == b.face);
      if (a.hit()) {
        ++hits;
        CHECK(c.face_part[a.face] == static_cast<int>(BodyPart::LeftArm));
        CHECK(a.t == doctest::Approx(b.t));
      }
    }
    // Near the shoulder the rays see torso triangles (the clavicle joins Spine2), so not all hit.
    if (!c.partial_mesh) CHECK_MESSAGE(hits > 120, c.name, " hits ", hits);
  }
}
