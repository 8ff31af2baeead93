#include "formats/character_gltf.h"

#include "gltf_synth.h"
#include "synth_character.h"
#include "test_util.h"

#include <tiny_gltf.h>

#include <cstring>
#include <fstream>

using namespace geo;

using geo_test::synth_model;
using geo_test::write_model;

TEST_CASE("glTF character: .gltf and .glb, metres to cm without a warning, prefixed names, extra joints folded") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  for (bool binary : {false, true}) {
    const std::string p = write_model(synth_model(src), binary ? "synth.glb" : "synth.gltf", binary);
    const CharacterLoadResult r = load_character_gltf(p);
    REQUIRE_MESSAGE(r.ok(), r.error);
    const Character& c = r.character;
    CHECK(c.vertex_count() == src.vertex_count());
    CHECK(c.F == src.F);
    const Eigen::RowVector3d shift(-src.skeleton.offsets(0, 0), -src.V.col(1).minCoeff(), -src.skeleton.offsets(0, 2));
    CHECK((c.V - (src.V.rowwise() + shift)).cwiseAbs().maxCoeff() < 1e-3);
    CHECK((c.skeleton.offsets.bottomRows(21) - src.skeleton.offsets.bottomRows(21)).cwiseAbs().maxCoeff() < 1e-4);
    // The finger's half of the hand weight is back on LeftHand (top-3 weights were kept).
    for (int v : src.joint_vertices[LeftHand]) CHECK(c.W(v, LeftHand) == doctest::Approx(src.W(v, LeftHand)).epsilon(1e-5));
    bool metres = false, folded = false;
    for (const auto& w : r.warnings) {
      metres |= w.find("units tall") != std::string::npos;
      folded |= w.find("extra skin joint") != std::string::npos;
    }
    CHECK_FALSE(metres);  // glTF is in metres by its specification: nothing to warn about
    CHECK(c.assumed.find("units m (from the height") != std::string::npos);
    CHECK(folded);
  }
}

TEST_CASE("glTF character in a Z-up frame facing -Y is rotated into Y up, facing +Z") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  // Y up -> Z up: Rx(+90 degrees) maps +Y to +Z and +Z (facing) to -Y.
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const CharacterLoadResult r = load_character_gltf(write_model(synth_model(src, true, R), "zup.glb", true));
  REQUIRE_MESSAGE(r.ok(), r.error);
  const Eigen::RowVector3d shift(-src.skeleton.offsets(0, 0), -src.V.col(1).minCoeff(), -src.skeleton.offsets(0, 2));
  CHECK((r.character.V - (src.V.rowwise() + shift)).cwiseAbs().maxCoeff() < 1e-3);
  bool rotated = false;
  for (const auto& w : r.warnings) rotated |= w.find("rotated by 90") != std::string::npos;
  CHECK(rotated);
}

TEST_CASE("glTF bad input: no skin, missing joint, out-of-range joint index, truncated, not glTF") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  CharacterLoadResult r = load_character_gltf(write_model(synth_model(src, false), "noskin.gltf", false));
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("noskin.gltf") != std::string::npos);
  CHECK(r.error.find("no skinned mesh") != std::string::npos);

  tinygltf::Model m = synth_model(src);
  m.nodes[LeftForeArm].name = "mixamorig:LeftElbow";
  r = load_character_gltf(write_model(m, "nojoint.glb", true));
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("nojoint.glb") != std::string::npos);
  CHECK(r.error.find("lacks joint(s) LeftForeArm") != std::string::npos);

  m = synth_model(src);
  {
    // Point vertex 5's first joint at skin joint 40 (the skin has 23).
    const tinygltf::Accessor& a = m.accessors[m.meshes[0].primitives[0].attributes["JOINTS_0"]];
    const tinygltf::BufferView& bv = m.bufferViews[a.bufferView];
    uint16_t bad = 40;
    std::memcpy(m.buffers[0].data.data() + bv.byteOffset + 5 * 8, &bad, 2);
  }
  r = load_character_gltf(write_model(m, "badjoint.gltf", false));
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("vertex 5") != std::string::npos);
  CHECK(r.error.find("skin joint 40") != std::string::npos);

  // An inverse bind matrix flattened along x to 1e-11: its determinant (1e-11) passed the old
  // test |det| < 1e-12, yet it is singular for any purpose.
  m = synth_model(src);
  {
    const tinygltf::Accessor& a = m.accessors[m.skins[0].inverseBindMatrices];
    const tinygltf::BufferView& bv = m.bufferViews[a.bufferView];
    const float flat = 1e-11f;
    std::memcpy(m.buffers[0].data.data() + bv.byteOffset + a.byteOffset + LeftArm * 64, &flat, 4);  // M(0, 0)
  }
  r = load_character_gltf(write_model(m, "flat_bind.gltf", false));
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("flat_bind.gltf") != std::string::npos);
  CHECK(r.error.find("inverse bind matrix of joint 'mixamorig:LeftArm' is singular") != std::string::npos);

  // A byteStride so large that (count - 1) * stride wraps around.
  m = synth_model(src);
  m.bufferViews[m.accessors[m.meshes[0].primitives[0].attributes["POSITION"]].bufferView].byteStride =
      size_t(1) << 62;
  r = load_character_gltf(write_model(m, "stride.gltf", false));
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("stride.gltf") != std::string::npos);
  MESSAGE("huge byteStride: " << r.error);

  // Truncated binary file.
  const std::string glb = write_model(synth_model(src), "full.glb", true);
  std::string bytes;
  {
    std::ifstream in(glb, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const std::string cut = geo_test::tmp_path("cut.glb");
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  r = load_character_gltf(cut);
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("cut.glb") != std::string::npos);
  MESSAGE("truncated glb: " << r.error);

  const std::string junk = geo_test::tmp_path("junk.gltf");
  std::ofstream(junk) << "{ this is not json";
  r = load_character_gltf(junk);
  CHECK_FALSE(r.ok());
  CHECK(r.error.find("junk.gltf") != std::string::npos);
  CHECK(load_character_gltf(geo_test::tmp_path("none.glb")).error.find("cannot open") != std::string::npos);
}
