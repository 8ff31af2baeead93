// glTF output (formats/gltf_writer) read back by the project's own loaders: the character by
// load_character_gltf, the animation by load_motion_gltf.
#include "formats/bvh_file.h"
#include "formats/character_gltf.h"
#include "formats/character_npz.h"
#include "formats/file_formats.h"
#include "geometry/forward_kinematics.h"
#include "formats/gltf_writer.h"
#include "formats/mixamo_reduction.h"
#include "formats/motion_gltf.h"
#include "geometry/skinning.h"

#include "synth_character.h"
#include "test_util.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

using namespace geo;

namespace {

// T frames of moderate random local rotations (up to about 50 degrees) and a wandering root.
MixamoClip wavy_clip(const Character& c, int T, uint64_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  MixamoClip clip;
  clip.skeleton = c.skeleton;
  clip.frame_time = 1.0 / 30.0;
  clip.Q.resize(Eigen::Index(T) * 22, 4);
  clip.root.resize(T, 3);
  std::vector<Eigen::Vector3d> a(22), b(22);
  for (int j = 0; j < 22; ++j) a[j] = Eigen::Vector3d(u(rng), u(rng), u(rng)), b[j] = Eigen::Vector3d(u(rng), u(rng), u(rng));
  for (int t = 0; t < T; ++t) {
    const double s = double(t) / std::max(1, T - 1);
    for (int j = 0; j < 22; ++j)
      clip.Q.row(Eigen::Index(t) * 22 + j) = quat_to_row(axis_angle_to_quat((1 - s) * a[j] + s * b[j])).transpose();
    clip.root.row(t) = c.rest_joints.row(0) + Eigen::RowVector3d(20 * s, 5 * std::sin(3 * s), -30 * s);
  }
  return clip;
}

Eigen::MatrixX3d posed(const Character& c, const MixamoClip& clip, int frame) {
  Matrix3dList R;
  Eigen::MatrixX3d P;
  forward_kinematics(c.skeleton, clip.Q, clip.root, R, P);
  return linear_blend_skinning(c.V, c.W, c.rest_joints, R, P, frame);
}

// Writes c with clip, reads both back and compares: same triangles, weights, rest mesh (up to the
// loader's floor and hips placement), frame count and time, and posed meshes at a few frames.
void check_round_trip(const Character& c, const MixamoClip& clip, const std::string& file) {
  const std::string path = geo_test::tmp_path(file);
  REQUIRE(write_gltf(path, c, &clip).empty());
  const CharacterLoadResult r = load_character_gltf(path);
  REQUIRE_MESSAGE(r.ok(), r.error);
  const Character& back = r.character;
  const double tol = 1e-4 * c.height;
  CHECK(back.F == c.F);
  CHECK(back.skeleton.names == c.skeleton.names);
  CHECK((back.W - c.W).cwiseAbs().maxCoeff() < 1e-6);
  const Eigen::RowVector3d shift = back.rest_joints.row(0) - c.rest_joints.row(0);
  CHECK(std::abs(shift.y() + c.floor_y) < tol);
  CHECK((back.V - (c.V.rowwise() + shift)).cwiseAbs().maxCoeff() < tol);
  CHECK((back.skeleton.offsets.bottomRows(21) - c.skeleton.offsets.bottomRows(21)).cwiseAbs().maxCoeff() < tol);

  const GltfMotionResult m = load_motion_gltf(path);
  REQUIRE_MESSAGE(m.ok(), m.error);
  CHECK(m.clip.frame_count() == clip.frame_count());
  CHECK(m.clip.frame_time == doctest::Approx(clip.frame_time).epsilon(1e-6));
  CHECK(m.max_position_error < tol);
  const int T = clip.frame_count();
  for (int t : {0, T / 3, T - 1}) {
    const double d = (posed(back, m.clip, t) - posed(c, clip, t)).rowwise().norm().maxCoeff();
    CHECK_MESSAGE(d < tol, file, " frame ", t, ": posed meshes differ by ", d, " cm");
  }
}

}  // namespace

TEST_CASE("glTF writer: a synthetic character and its animation round trip as .glb and as .gltf") {
  Character c = geo_test::synth_character();
  REQUIRE(finalize_character(c).empty());
  const MixamoClip clip = wavy_clip(c, 17, 3);
  check_round_trip(c, clip, "written.glb");
  check_round_trip(c, clip, "written.gltf");
}

TEST_CASE("write_clip_file and read_clip_file tell formats apart whatever the case of the extension") {
  Character c = geo_test::synth_character();
  REQUIRE(finalize_character(c).empty());
  const MixamoClip clip = wavy_clip(c, 9, 5);
  for (const char* name : {"UPPER.BVH", "UPPER.GLB", "Mixed.GlTf"}) {
    const std::string path = geo_test::tmp_path(name);
    std::filesystem::remove(path);
    CHECK_MESSAGE(write_clip_file(path, c, clip) == "", name);
    const ClipReadResult read = read_clip_file(path);
    REQUIRE_MESSAGE(read.ok(), name, ": ", read.error);
    CHECK(read.clip.frame_count() == 9);
    CHECK((read.clip.root - clip.root).cwiseAbs().maxCoeff() < 1e-3);
  }
  CHECK(write_clip_file(geo_test::tmp_path("clip.txt"), c, clip).find("must be .bvh, .glb or .gltf") != std::string::npos);
}

TEST_CASE("glTF writer: a real Mixamo character with a real clip round trips") {
  SKIP_WITHOUT_MIXAMO();
  const CharacterLoadResult r = load_character_npz(geo_test::mixamo_dir() + "/characters/test/Ortiz.npz");
  REQUIRE_MESSAGE(r.ok(), r.error);
  const BvhReadResult bvh = read_bvh(geo_test::mixamo_dir() + "/motions/Mousey/Angry.bvh");
  REQUIRE_MESSAGE(bvh.ok(), bvh.error);
  const MixamoReductionResult reduced = reduce_to_mixamo(bvh.bvh, "Angry.bvh");
  REQUIRE_MESSAGE(reduced.ok(), reduced.error);
  MixamoClip clip = clip_frames(reduced.clip, 0, 40);
  clip.skeleton = r.character.skeleton;  // Mousey's rotations on Ortiz, as Copy does
  check_round_trip(r.character, clip, "ortiz_angry.glb");
}

TEST_CASE("glTF writer: the file layout is valid glTF 2.0 (header, chunks, alignment, bounds)") {
  Character c = geo_test::synth_character();
  REQUIRE(finalize_character(c).empty());
  const MixamoClip clip = wavy_clip(c, 5, 1);
  const std::string path = geo_test::tmp_path("layout.glb");
  REQUIRE(write_gltf(path, c, &clip).empty());
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int k = 3; k >= 0; --k) v = (v << 8) | uint8_t(bytes[at + k]);
    return v;
  };
  REQUIRE(bytes.size() > 28);
  CHECK(bytes.substr(0, 4) == "glTF");
  CHECK(u32(4) == 2);
  CHECK(u32(8) == bytes.size());
  const uint32_t json_length = u32(12);
  CHECK(json_length % 4 == 0);
  CHECK(bytes.substr(16, 4) == "JSON");
  const size_t bin_at = 20 + json_length;
  CHECK(u32(bin_at) % 4 == 0);
  CHECK(bytes.substr(bin_at + 4, 4) == std::string("BIN\0", 4));
  CHECK(bin_at + 8 + u32(bin_at) == bytes.size());
  const nlohmann::json j = nlohmann::json::parse(bytes.substr(20, json_length));
  CHECK(j["asset"]["version"] == "2.0");
  // One-element arrays stay arrays (a braced single json value is a copy for some compilers).
  for (const char* key : {"scenes", "meshes", "skins", "animations", "buffers"}) CHECK_MESSAGE(j[key].is_array(), key);
  CHECK(j["meshes"][0]["primitives"].is_array());
  for (const auto& v : j["bufferViews"]) CHECK(v["byteOffset"].get<size_t>() % 4 == 0);
  const auto& prim = j["meshes"][0]["primitives"][0];
  const auto& position = j["accessors"][prim["attributes"]["POSITION"].get<int>()];
  REQUIRE(position.contains("min"));
  CHECK(position["max"][1].get<double>() == doctest::Approx(c.V.col(1).maxCoeff() / 100).epsilon(1e-6));
  // The synthetic character's vertices have at most two influences: one set of four.
  CHECK(prim["attributes"].contains("JOINTS_0"));
  CHECK_FALSE(prim["attributes"].contains("JOINTS_1"));
  for (const auto& s : j["animations"][0]["samplers"]) {
    const auto& input = j["accessors"][s["input"].get<int>()];
    CHECK(input.contains("min"));
    CHECK(input["max"][0].get<double>() == doctest::Approx(4.0 / 30).epsilon(1e-6));
  }
  CHECK(j["animations"][0]["channels"].size() == 23);  // 22 rotations and the root translation
}

TEST_CASE("glTF writer and motion reader: bad input gives clear errors and no partial file") {
  Character c = geo_test::synth_character();
  REQUIRE(finalize_character(c).empty());
  MixamoClip clip = wavy_clip(c, 4, 2);
  const std::string dir = geo_test::tmp_path("no_such_dir");
  std::filesystem::remove_all(dir);
  std::string e = write_gltf(dir + "/x.glb", c, &clip);
  CHECK(e.find(dir + "/x.glb") != std::string::npos);
  CHECK(e.find("No such file") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir));
  CHECK(write_gltf(geo_test::tmp_path("x.fbx"), c, &clip).find("must end in .glb or .gltf") != std::string::npos);
  clip.Q(5, 0) = NAN;
  const std::string refused = geo_test::tmp_path("nan.glb");
  std::filesystem::remove(refused);
  CHECK(write_gltf(refused, c, &clip).find("non-finite") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(refused));
  // A character without an animation is not a motion.
  const std::string still = geo_test::tmp_path("still.glb");
  REQUIRE(write_gltf(still, c, nullptr).empty());
  CHECK(load_character_gltf(still).ok());
  const GltfMotionResult m = load_motion_gltf(still);
  CHECK(m.error.find("has 0 animation(s)") != std::string::npos);
  CHECK(load_motion_gltf(geo_test::tmp_path("missing.glb")).error.find("cannot open") != std::string::npos);
}
