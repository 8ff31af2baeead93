#include "formats/character_fbx.h"
#include "formats/motion_fbx.h"

#include "formats/bvh_file.h"
#include "geometry/forward_kinematics.h"
#include "formats/mixamo_reduction.h"

#include "fbx_synth.h"
#include "random_clip.h"
#include "synth_character.h"
#include "test_util.h"

#include <Eigen/Geometry>

#include <filesystem>
#include <fstream>
#include <iterator>

using namespace geo;

namespace {

Character synth() {
  Character c = geo_test::synth_character();
  REQUIRE(finalize_character(c).empty());
  return c;
}

MixamoClip random_clip(const Character& c, int frames) { return geo_test::random_clip(c.skeleton, frames); }
using geo_test::joints_of;

MixamoClip fbx_clip(const std::string& path, const FbxMotionOptions& o = {}) {
  const BvhReadResult r = read_fbx_motion(path, o);
  REQUIRE_MESSAGE(r.ok(), r.error);
  const MixamoReductionResult red = reduce_to_mixamo(r.bvh, path, {o.joint_map});
  REQUIRE_MESSAGE(red.ok(), red.error);
  return red.clip;
}

// Every loaded vertex is a source vertex (after the loader's floor/hips shift) with its weights.
void check_same_character(const Character& got, const Character& src, double tol) {
  REQUIRE(got.vertex_count() == src.vertex_count());
  REQUIRE(got.face_count() == src.face_count());
  const Eigen::RowVector3d shift(-src.rest_joints(Hips, 0), -src.floor_y, -src.rest_joints(Hips, 2));
  double worst_v = 0, worst_w = 0;
  std::vector<int> matched(size_t(src.vertex_count()), 0);
  for (int v = 0; v < got.vertex_count(); ++v) {
    int best = -1;
    double bd = 1e30;
    for (int u = 0; u < src.vertex_count(); ++u) {
      const double d = (got.V.row(v) - (src.V.row(u) + shift)).squaredNorm() +
                       (got.W.row(v) - src.W.row(u)).squaredNorm() * 1e4;  // weights tell twins apart
      if (d < bd) bd = d, best = u;
    }
    ++matched[size_t(best)];
    worst_v = std::max(worst_v, (got.V.row(v) - (src.V.row(best) + shift)).norm());
    worst_w = std::max(worst_w, (got.W.row(v) - src.W.row(best)).cwiseAbs().maxCoeff());
  }
  CHECK(worst_v < tol);
  CHECK(worst_w < 1e-5);
  CHECK(std::count(matched.begin(), matched.end(), 1) == src.vertex_count());  // one to one
  CHECK((got.rest_joints.rowwise() - got.rest_joints.row(Hips) -
         (src.rest_joints.rowwise() - src.rest_joints.row(Hips)))
            .cwiseAbs()
            .maxCoeff() < tol);
  CHECK(got.height == doctest::Approx(src.height).epsilon(1e-5));
}

bool has(const std::vector<std::string>& warnings, const std::string& text) {
  for (const auto& w : warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("FBX round trip through assimp's exporter: mesh, weights, rest joints and the animation") {
  const Character src = synth();
  const MixamoClip clip = random_clip(src, 7);
  geo_test::FbxSynthOptions o;
  o.clip = &clip;
  std::string err;
  const std::string path = geo_test::write_synth_fbx(src, o, "synth_anim.fbx", &err);
  REQUIRE_MESSAGE(!path.empty(), err);

  const CharacterLoadResult r = load_character_fbx(path);
  REQUIRE_MESSAGE(r.ok(), r.error);
  check_same_character(r.character, src, 1e-4 * src.height);
  CHECK(has(r.warnings, "extra bone(s) moved"));  // the finger's half of LeftHand is back
  CHECK(r.character.assumed.find("UnitScaleFactor") != std::string::npos);

  // The animation: the same world joint positions as the BVH path on every frame.
  const MixamoClip got = fbx_clip(path);
  REQUIRE(got.frame_count() == clip.frame_count());
  CHECK(got.frame_time == doctest::Approx(1.0 / 30));
  const BvhReadResult bvh = read_bvh_text(write_bvh_text(make_bvh(src.skeleton, clip.Q, clip.root, clip.frame_time)), "x.bvh");
  REQUIRE(bvh.ok());
  const MixamoReductionResult via_bvh = reduce_to_mixamo(bvh.bvh, "x.bvh");
  REQUIRE(via_bvh.ok());
  const Eigen::MatrixX3d a = joints_of(got), b = joints_of(via_bvh.clip);
  REQUIRE(a.rows() == b.rows());
  CHECK((a - b).cwiseAbs().maxCoeff() < 1e-4 * src.height);
  // And the rest offsets agree with the character read from the same file.
  CHECK((got.skeleton.offsets.bottomRows(21) - r.character.skeleton.offsets.bottomRows(21)).cwiseAbs().maxCoeff() < 1e-3);
}

TEST_CASE("FBX in metres and Z up: the file's UnitScaleFactor and UpAxis are applied") {
  const Character src = synth();
  const MixamoClip clip = random_clip(src, 4);
  geo_test::FbxSynthOptions o;
  o.clip = &clip;
  o.unit_scale_factor = 100;  // 1 unit = 1 m
  // Z up, the character's left along +X (Blender's frame): Rx(90) maps +Y to +Z.
  o.axes = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  o.up_axis = 2, o.front_axis = 1, o.front_sign = -1;
  const std::string path = geo_test::write_synth_fbx(src, o, "synth_m_zup.fbx");
  REQUIRE(!path.empty());
  const CharacterLoadResult r = load_character_fbx(path);
  REQUIRE_MESSAGE(r.ok(), r.error);
  check_same_character(r.character, src, 1e-4 * src.height);
  CHECK_FALSE(has(r.warnings, "rotated by"));       // the file's axes did it, not the skeleton
  CHECK_FALSE(has(r.warnings, "taken as metres"));  // nor the height heuristic
  CHECK(r.character.assumed.find("100 cm per unit") != std::string::npos);
  CHECK(r.character.assumed.find("UpAxis +Z") != std::string::npos);
  const MixamoClip got = fbx_clip(path);
  const Eigen::MatrixX3d a = joints_of(got), b = joints_of(clip);
  CHECK((a - b).cwiseAbs().maxCoeff() < 1e-4 * src.height);

  // --units overrides the file: taken as cm the character is 100 times too small (and refused
  // or tiny), so the override is really used.
  FbxCharacterOptions cm;
  cm.convention.unit_scale = 1;
  const CharacterLoadResult small = load_character_fbx(path, cm);
  if (small.ok()) CHECK(small.character.height < src.height / 50);
}

TEST_CASE("FBX whose metadata says Y up but the character lies along Z: the skeleton decides, with a warning") {
  const Character src = synth();
  geo_test::FbxSynthOptions o;
  o.axes = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const std::string path = geo_test::write_synth_fbx(src, o, "synth_lying.fbx");
  const CharacterLoadResult r = load_character_fbx(path);
  REQUIRE_MESSAGE(r.ok(), r.error);
  check_same_character(r.character, src, 1e-4 * src.height);
  CHECK(has(r.warnings, "degrees into the Y-up, +Z-facing convention (up +Z (Hips->Head), facing -Y"));
}

TEST_CASE("FBX facing +X: found from the arms, or given with --forward") {
  const Character src = synth();
  geo_test::FbxSynthOptions o;
  o.axes = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();  // +Z -> +X
  const std::string path = geo_test::write_synth_fbx(src, o, "synth_facing_x.fbx");
  const CharacterLoadResult r = load_character_fbx(path);
  REQUIRE_MESSAGE(r.ok(), r.error);
  check_same_character(r.character, src, 1e-4 * src.height);
  CHECK(r.character.assumed.find("facing +X (from the arms)") != std::string::npos);
  FbxCharacterOptions given;
  given.convention.forward = "+X";
  const CharacterLoadResult g = load_character_fbx(path, given);
  REQUIRE_MESSAGE(g.ok(), g.error);
  check_same_character(g.character, src, 1e-4 * src.height);
  CHECK(g.character.assumed.find("facing +X (given)") != std::string::npos);
  // Told the wrong way round, the loader does it but says the arms disagree.
  given.convention.forward = "-X";
  const CharacterLoadResult w = load_character_fbx(path, given);
  REQUIRE_MESSAGE(w.ok(), w.error);
  CHECK(has(w.warnings, "mirrored"));
}

TEST_CASE("FBX with other joint names: a joint map, a guessed convention, or an error listing the missing joints") {
  const Character src = synth();
  geo_test::FbxSynthOptions o;
  o.rename = {{"LeftForeArm", "mixamorig:LeftElbow"}};
  const std::string path = geo_test::write_synth_fbx(src, o, "synth_elbow.fbx");
  CharacterLoadResult r = load_character_fbx(path);
  REQUIRE_FALSE(r.ok());
  CHECK(r.error.find("synth_elbow.fbx") != std::string::npos);
  CHECK(r.error.find("not found: LeftForeArm") != std::string::npos);
  FbxCharacterOptions mapped;
  mapped.joint_map = {{"LeftElbow", "LeftForeArm"}};
  r = load_character_fbx(path, mapped);
  REQUIRE_MESSAGE(r.ok(), r.error);
  check_same_character(r.character, src, 1e-4 * src.height);

  // Unreal mannequin names throughout: guessed, with a warning.
  geo_test::FbxSynthOptions ue;
  ue.prefix = "";
  ue.rename = {{"Hips", "pelvis"},           {"Spine", "spine_01"},      {"Spine1", "spine_02"},
               {"Spine2", "spine_03"},       {"Neck", "neck_01"},        {"Head", "head"},
               {"LeftUpLeg", "thigh_l"},     {"LeftLeg", "calf_l"},      {"LeftFoot", "foot_l"},
               {"LeftToeBase", "ball_l"},    {"RightUpLeg", "thigh_r"},  {"RightLeg", "calf_r"},
               {"RightFoot", "foot_r"},      {"RightToeBase", "ball_r"}, {"LeftShoulder", "clavicle_l"},
               {"LeftArm", "upperarm_l"},    {"LeftForeArm", "lowerarm_l"}, {"LeftHand", "hand_l"},
               {"RightShoulder", "clavicle_r"}, {"RightArm", "upperarm_r"}, {"RightForeArm", "lowerarm_r"},
               {"RightHand", "hand_r"}};
  const MixamoClip clip = random_clip(src, 3);
  ue.clip = &clip;
  const std::string upath = geo_test::write_synth_fbx(src, ue, "synth_unreal.fbx");
  r = load_character_fbx(upath);
  REQUIRE_MESSAGE(r.ok(), r.error);
  CHECK(has(r.warnings, "taken as unreal names"));
  check_same_character(r.character, src, 1e-4 * src.height);
  const MixamoClip got = fbx_clip(upath);  // the motion is guessed the same way
  CHECK((joints_of(got) - joints_of(clip)).cwiseAbs().maxCoeff() < 1e-4 * src.height);
}

TEST_CASE("FBX bad input: no skin, no mesh, no animation, truncated, not FBX, missing file: errors naming the file") {
  const Character src = synth();
  geo_test::FbxSynthOptions o;
  o.skin = false;
  o.mesh_without_bones = true;
  CharacterLoadResult r = load_character_fbx(geo_test::write_synth_fbx(src, o, "noskin.fbx"));
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("noskin.fbx: no skinned mesh") != std::string::npos);

  o.mesh_without_bones = false;  // a skeleton only
  r = load_character_fbx(geo_test::write_synth_fbx(src, o, "skeleton_only.fbx"));
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("skeleton_only.fbx: no triangle mesh") != std::string::npos);

  BvhReadResult m = read_fbx_motion(geo_test::tmp_path("skeleton_only.fbx"));
  CHECK_FALSE(m.ok());
  CHECK(m.error.find("skeleton_only.fbx: no animation") != std::string::npos);

  // Truncated: the first half of a good file.
  const MixamoClip clip = random_clip(src, 3);
  geo_test::FbxSynthOptions good;
  good.clip = &clip;
  const std::string full = geo_test::write_synth_fbx(src, good, "full.fbx");
  std::ifstream in(full, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (double keep : {0.5, 0.9}) {
    const std::string cut = geo_test::tmp_path("truncated.fbx");
    std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() * keep));
    r = load_character_fbx(cut);
    CHECK_FALSE(r.ok());
    CHECK(r.error.find("truncated.fbx") != std::string::npos);
    m = read_fbx_motion(cut);
    if (m.ok()) {  // a cut after the animation section leaves a readable skeleton and take
      CHECK(m.bvh.frame_count() >= 1);
    } else {
      CHECK(m.error.find("truncated.fbx") != std::string::npos);
    }
  }
  const std::string junk = geo_test::tmp_path("junk.fbx");
  std::ofstream(junk) << "Kaydara FBX Binary  \x00 this is not an FBX file";
  r = load_character_fbx(junk);
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("junk.fbx") != std::string::npos);
  r = load_character_fbx(geo_test::tmp_path("does_not_exist.fbx"));
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("does_not_exist.fbx: cannot open") != std::string::npos);
}

TEST_CASE("assimp 5.2's binary FBX writer: its files are unreadable (assimp issue 4686), and say so") {
  // Kept as a check of the claim in fbx_synth.h: when a fixed assimp reads them, the round trip
  // must hold for binary files too.
  const Character src = synth();
  geo_test::FbxSynthOptions o;
  o.format = "fbx";
  const std::string path = geo_test::write_synth_fbx(src, o, "synth_binary.fbx");
  REQUIRE(!path.empty());
  const CharacterLoadResult r = load_character_fbx(path);
  if (r.ok()) {
    MESSAGE("this assimp reads its own binary FBX: checking the round trip on it");
    check_same_character(r.character, src, 1e-4 * src.height);
  } else {
    CHECK(r.error.find("synth_binary.fbx: assimp cannot read it") != std::string::npos);
  }
}

TEST_CASE("a binary FBX 7.4 from Blender 3.4 (a skeleton and a take, no skin) plays as Blender's own BVH of the take") {
  // Made by tools/blender_mixamo_fbx.py from a `meshret synth` character: 'mixamorig:' bones,
  // Blender's "Armature" node (Z up -> Y up and the 100x scale live there, UnitScaleFactor is 1),
  // '_end' leaf bones, 6 frames of random poses. The BVH is Blender's export of the same take,
  // in Blender's frame (metres, Z up).
  const std::string fbx = std::string(MESHRET_TEST_ASSETS) + "/blender_take_noskin.fbx";
  const std::string bvh = std::string(MESHRET_TEST_ASSETS) + "/blender_take.bvh";
  const BvhReadResult f = read_fbx_motion(fbx);
  REQUIRE_MESSAGE(f.ok(), f.error);
  CHECK(has(f.warnings, "rest pose: the node transforms (no skin)"));
  CHECK(f.bvh.joint_count() == 27);  // the 22 and 5 leaf bones
  CHECK(f.bvh.frame_time == doctest::Approx(1.0 / 30));
  const MixamoReductionResult a = reduce_to_mixamo(f.bvh, fbx);
  REQUIRE_MESSAGE(a.ok(), a.error);
  const BvhReadResult b = read_bvh(bvh);
  REQUIRE_MESSAGE(b.ok(), b.error);
  const MixamoReductionResult c = reduce_to_mixamo(b.bvh, bvh);
  REQUIRE_MESSAGE(c.ok(), c.error);
  REQUIRE(a.clip.frame_count() == 6);
  REQUIRE(c.clip.frame_count() == 6);
  const Eigen::MatrixX3d P = joints_of(a.clip), Q = joints_of(c.clip);
  double worst = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i)  // Blender's metres, Z up -> cm, Y up
    worst = std::max(worst, (P.row(i) - 100 * Eigen::RowVector3d(Q(i, 0), Q(i, 2), -Q(i, 1))).norm());
  CHECK(worst < 1e-3);  // cm; the character is 121 cm tall
  CHECK(P.col(1).maxCoeff() > 100);  // really in cm
}

TEST_CASE("an FBX read from memory is read as from its file; bad bytes are an error naming it") {
  const Character src = synth();
  const MixamoClip clip = random_clip(src, 5);
  geo_test::FbxSynthOptions o;
  o.clip = &clip;
  std::string err;
  const std::string path = geo_test::write_synth_fbx(src, o, "synth_memory.fbx", &err);
  REQUIRE_MESSAGE(!path.empty(), err);
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  const CharacterLoadResult from_file = load_character_fbx(path), from_memory = load_character_fbx_bytes(bytes, path);
  REQUIRE_MESSAGE(from_memory.ok(), from_memory.error);
  CHECK(from_memory.character.V == from_file.character.V);
  CHECK(from_memory.character.W == from_file.character.W);
  CHECK(from_memory.character.skeleton.offsets == from_file.character.skeleton.offsets);
  const BvhReadResult m_file = read_fbx_motion(path), m_memory = read_fbx_motion_bytes(bytes, path);
  REQUIRE_MESSAGE(m_memory.ok(), m_memory.error);
  CHECK(m_memory.bvh.motion == m_file.bvh.motion);

  const std::string name = "/nowhere/broken.fbx";
  const CharacterLoadResult bad = load_character_fbx_bytes(bytes.substr(0, bytes.size() / 3), name);
  CHECK_FALSE(bad.ok());
  CHECK(bad.error.rfind(name + ":", 0) == 0);
  CHECK(read_fbx_motion_bytes("Kaydara FBX Binary  \x00 nonsense", name).error.rfind(name + ":", 0) == 0);
}
