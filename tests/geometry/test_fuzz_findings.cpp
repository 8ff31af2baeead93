// Regression tests for what the libFuzzer targets (tests/fuzz) found in the geometry loaders:
// each case holds the smallest input that showed the fault, which crashed before its fix.
#include "formats/character_gltf.h"
#include "formats/gltf_writer.h"
#include "formats/motion_gltf.h"

#include "gltf_synth.h"
#include "synth_character.h"
#include "test_util.h"

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <cstring>
#include <fstream>
#include <sstream>

using namespace geo;

namespace {

std::string gltf_bytes(const tinygltf::Model& m, bool binary) {
  std::ostringstream out;
  tinygltf::TinyGLTF w;
  REQUIRE(w.WriteGltfSceneToStream(&m, out, true, binary));
  return out.str();
}

}  // namespace

TEST_CASE("glTF from bytes in memory gives what the file gives") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  for (bool binary : {false, true}) {
    const tinygltf::Model m = geo_test::synth_model(src);
    const std::string path = geo_test::write_model(m, binary ? "bytes.glb" : "bytes.gltf", binary);
    const CharacterLoadResult from_file = load_character_gltf(path);
    REQUIRE_MESSAGE(from_file.ok(), from_file.error);
    const CharacterLoadResult from_bytes = load_character_gltf_bytes(gltf_bytes(m, binary), path);
    REQUIRE_MESSAGE(from_bytes.ok(), from_bytes.error);
    CHECK(from_bytes.character.V == from_file.character.V);
    CHECK(from_bytes.character.W == from_file.character.W);
  }
  const CharacterLoadResult empty = load_character_gltf_bytes("", "empty.glb");
  CHECK(empty.error == "empty.glb: empty file");
}

// fuzz_gltf, first minute: a skin whose joint list names node 29 of a 24-node file made the
// ancestor walk read parent[29], past the end of the node table (ASan heap-buffer-overflow).
TEST_CASE("glTF finding: a skin joint that is not a node is refused, naming the joint and the node") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  for (int bad : {-1, 0}) {
    tinygltf::Model m = geo_test::synth_model(src);
    const int node = bad < 0 ? -1 : static_cast<int>(m.nodes.size()) + 5;
    m.skins[0].joints.push_back(node);
    const std::string expected = "skin 0: joint " + std::to_string(m.skins[0].joints.size() - 1) + " is node " +
                                 std::to_string(node) + ", which does not exist (the file has " +
                                 std::to_string(m.nodes.size()) + " nodes)";
    const CharacterLoadResult r = load_character_gltf_bytes(gltf_bytes(m, true), "joint.glb");
    CHECK_FALSE(r.ok());
    CHECK_MESSAGE(r.error.find(expected) != std::string::npos, r.error);
    CHECK(r.error.rfind("joint.glb: ", 0) == 0);
  }
}

// fuzz_gltf, ten seconds in: an index accessor of floats holding 1.7e28 passed the "index >=
// vertex count" test's other side and was cast to long for the message (UBSan: value outside the
// range of long); -1 or 0.5 would have become vertex 0 without a word.
TEST_CASE("glTF finding: float triangle indices are refused, naming the accessor and its type") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  tinygltf::Model m = geo_test::synth_model(src);
  const int acc = m.meshes[0].primitives[0].indices;
  tinygltf::Accessor& a = m.accessors[acc];
  a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;  // same 4 bytes per index as the unsigned ints
  const tinygltf::BufferView& bv = m.bufferViews[a.bufferView];
  const float huge = 1.74431e28f;
  std::memcpy(m.buffers[bv.buffer].data.data() + bv.byteOffset + a.byteOffset, &huge, 4);
  const CharacterLoadResult r = load_character_gltf_bytes(gltf_bytes(m, true), "float_indices.glb");
  CHECK_FALSE(r.ok());
  CHECK_MESSAGE(r.error.find("float_indices.glb: mesh '") == 0, r.error);
  CHECK_MESSAGE(r.error.find("primitive 0: indices accessor " + std::to_string(acc) +
                             " has component type 5126; glTF indices are unsigned integers") != std::string::npos,
                r.error);
}

// fuzz_gltf with the motion reader, its first minute: finite keys and node transforms whose
// product is not (a joint scaled by about 1e38, under a degenerate bind) gave a clip of NaN
// rotations that load_motion_gltf returned as a success.
TEST_CASE("glTF finding: a motion whose transforms overflow is refused, naming the frame and the joint") {
  Character c = geo_test::synth_character();
  REQUIRE(finalize_character(c).empty());
  MixamoClip clip;
  clip.skeleton = c.skeleton;
  clip.frame_time = 1.0 / 30.0;
  clip.Q = Eigen::MatrixX4d::Zero(3 * 22, 4);
  clip.Q.col(3).setOnes();
  clip.root = c.rest_joints.row(0).replicate(3, 1);
  const std::string path = geo_test::tmp_path("overflow.gltf");
  REQUIRE(write_gltf(path, c, &clip).empty());
  REQUIRE(load_motion_gltf(path).ok());
  std::ifstream in(path);
  nlohmann::json j = nlohmann::json::parse(in);
  in.close();
  // Spine and Spine1 each scaled by 1e200: their product, and every joint below, is infinite.
  for (auto& node : j["nodes"])
    if (node.value("name", "") == "Spine" || node.value("name", "") == "Spine1") node["scale"] = {1e200, 1e200, 1e200};
  std::ofstream(path) << j.dump();
  const GltfMotionResult m = load_motion_gltf(path);
  CHECK_FALSE(m.ok());
  CHECK_MESSAGE(m.error.find(path + ": animation 0") == 0, m.error);
  CHECK_MESSAGE(m.error.find(": frame 0: joint '") != std::string::npos, m.error);
  CHECK_MESSAGE(m.error.find("has no finite rotation or position") != std::string::npos, m.error);
}
