// fuzz_seeds OUT: writes the seed corpora of the fuzz targets into OUT/<target>/ (tests/fuzz/corpus
// holds its output, committed), all made from the project's synthetic generator: a small
// synthetic character (a few hundred triangles, so that each execution stays fast) as npz, OBJ +
// weights and glTF/glb, short synthetic clips as BVH (the 22 joints and the 65-joint Mixamo rig),
// a small checkpoint and split files naming the synthetic characters and clips.
#include "formats/bvh_file.h"
#include "formats/character_fbx.h"
#include "formats/character_gltf.h"
#include "formats/character_obj.h"
#include "geometry/forward_kinematics.h"
#include "formats/gltf_writer.h"
#include "formats/motion_gltf.h"
#include "formats/mixamo_reduction.h"
#include "formats/motion_fbx.h"
#include "formats/npz.h"
#include "nn/checkpoint.h"
#include "nn/linear.h"
#include "synth/character_generator.h"
#include "synth/dataset.h"
#include "synth/motion_generator.h"
#include "synth/surface_anchor.h"
#include "train/split.h"

#define DOCTEST_CONFIG_DISABLE  // the test headers below are used for their model builders only
#include "fbx_synth.h"
#include "gltf_synth.h"
#include "mixamo_synth.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace fs = std::filesystem;

namespace {

void put(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << bytes;
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
  std::cout << path.string() << ": " << bytes.size() << " bytes\n";
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot read");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Every seed must load: a seed that fails early leaves the deep code out of the corpus.
void expect(bool ok, const std::string& what, const std::string& error) {
  if (!ok) throw std::runtime_error("seed " + what + " does not load: " + error);
}

std::string gltf_bytes(const geo::Character& c, bool binary) {
  tinygltf::Model m = geo_test::synth_model(c);
  std::ostringstream out;
  tinygltf::TinyGLTF w;
  if (!w.WriteGltfSceneToStream(&m, out, true, binary)) throw std::runtime_error("tinygltf could not write the model");
  return out.str();
}

std::string bvh_seed(const geo::Character& c, synth::ClipKind kind, uint64_t seed, const std::string& name) {
  const synth::AnchorRig rig(c);
  synth::ClipSpec spec = synth::random_clip_spec(seed, kind, name);
  spec.duration = 0.07;  // 2 frames: every feature of the format in little text
  const synth::Clip clip = synth::perform_clip(spec, rig);
  return geo::write_bvh_text(synth::make_clip_bvh(c.skeleton, clip.Q, clip.root, 1.0 / spec.fps), {.decimals = 3});
}

// The OBJ and weights files of write_character_obj, with fewer digits and only the weights above
// 1 %: the fuzzer's time per input grows with its length.
std::string compact_obj(const geo::Character& c) {
  std::ostringstream o;
  o.precision(1);
  o << std::fixed << "# synthetic character " << c.name << "\n";
  for (Eigen::Index v = 0; v < c.V.rows(); ++v) o << "v " << c.V(v, 0) << ' ' << c.V(v, 1) << ' ' << c.V(v, 2) << "\n";
  for (Eigen::Index f = 0; f < c.F.rows(); ++f) o << "f " << c.F(f, 0) + 1 << ' ' << c.F(f, 1) + 1 << ' ' << c.F(f, 2) + 1 << "\n";
  return o.str();
}

std::string compact_weights(const geo::Character& c) {
  std::ostringstream o;
  o.precision(1);
  o << std::fixed << "meshret_weights 1\n";
  const auto& names = geo::mixamo_joint_names();
  for (int k = 0; k < geo::kMixamoJoints; ++k) {
    const int p = geo::mixamo_parents()[k];
    o << "joint " << names[k] << ' ' << (p < 0 ? std::string("-") : names[p]);
    for (int a = 0; a < 3; ++a) o << ' ' << c.skeleton.offsets(k, a);
    o << "\n";
  }
  o << "vertices " << c.V.rows() << "\n";
  o.precision(2);
  for (Eigen::Index v = 0; v < c.V.rows(); ++v) {
    o << "w " << v;
    for (int k = 0; k < geo::kMixamoJoints; ++k)
      if (c.W(v, k) > 0.01) o << ' ' << names[k] << ' ' << c.W(v, k);
    o << "\n";
  }
  return o.str();
}

std::string checkpoint_seed(const std::string& tmp) {
  ag::Rng rng(5);
  nn::Linear<float> layer(4, 3, rng);
  nn::Checkpoint ck;
  ck.metadata["config"] = "preset tiny";
  ck.metadata["train.seed"] = "1";
  nn::save_module(ck, layer, "model.");
  ck.put("train.scale", ag::Tensor<double>::full({2}, 0.5));
  ck.put_int64("train.rng", {1, 2, 3, 4, 5, 6});
  const std::string path = tmp + "/seed.ckpt";
  nn::save_checkpoint(path, ck);
  return slurp(path);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds OUT (writes OUT/<target>/ seeds)\n";
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path tmp = fs::temp_directory_path() / ("meshret-fuzz-seeds-" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  try {
    synth::CharacterBuildOptions build;
    build.target_triangles = 250;
    build.min_triangles = 120;
    build.max_triangles = 500;
    const synth::GeneratedCharacter g =
        synth::generate_character(synth::random_character_params(3, synth::BodyType::Average, "Seed"), build);
    if (!g.ok()) throw std::runtime_error(g.error);
    const geo::Character& c = g.character;

    if (std::string e = synth::write_character_npz((tmp / "character.npz").string(), c); !e.empty())
      throw std::runtime_error(e);
    put(out / "npz" / "character.npz", slurp(tmp / "character.npz"));
    const geo::NpzReadResult z = geo::read_npz_bytes(slurp(tmp / "character.npz"), "character.npz");
    expect(z.ok() && z.arrays.size() == 5, "npz", z.error);
    std::map<std::string, geo::NpyArray> small{{"skeleton", geo::npy_from_matrix(c.skeleton.offsets)},
                                               {"joint_names", geo::npy_from_strings(c.skeleton.names)}};
    put(out / "npz" / "skeleton_stored.npz", geo::npz_bytes(small, false));
    put(out / "npz" / "skeleton_deflated.npz", geo::npz_bytes(small, true));

    const std::string obj = compact_obj(c);
    put(out / "obj" / "character_with_weights", obj + "\n%%weights%%\n" + compact_weights(c));
    put(tmp / "compact.obj", obj);
    put(tmp / "compact.weights", compact_weights(c));
    geo::ObjCharacterOptions with_weights;
    with_weights.weights_path = (tmp / "compact.weights").string();
    const geo::CharacterLoadResult o = geo::load_character_obj((tmp / "compact.obj").string(), with_weights);
    expect(o.ok(), "obj", o.error);
    put(out / "obj" / "character_without_weights", obj);

    put(out / "gltf" / "character.glb", gltf_bytes(c, true));
    put(out / "gltf" / "character.gltf", gltf_bytes(c, false));
    for (bool binary : {true, false}) {
      const geo::CharacterLoadResult r = geo::load_character_gltf_bytes(gltf_bytes(c, binary), "seed.glb");
      expect(r.ok(), "gltf", r.error);
    }
    // A character playing three frames, as `meshret retarget --out x.glb` writes it: the way into
    // the glTF motion reader (motion_gltf), which fuzz_gltf runs on every input too.
    geo::MixamoClip still;
    still.skeleton = c.skeleton;
    still.Q = geo::identity_rotations(3, 22);
    still.root = c.rest_joints.row(0).replicate(3, 1);
    still.root(2, 1) += 4;  // the hips rise: a translation channel that moves
    if (std::string e = geo::write_gltf((tmp / "animated.glb").string(), c, &still); !e.empty())
      throw std::runtime_error(e);
    put(out / "gltf" / "animated.glb", slurp(tmp / "animated.glb"));
    const geo::GltfMotionResult moving = geo::load_motion_gltf_bytes(slurp(tmp / "animated.glb"), "seed.glb");
    expect(moving.ok() && moving.clip.frame_count() == 3, "gltf motion", moving.error);

    // FBX (ASCII 7.5, as assimp writes it): the character with a skin and three frames, and the
    // skeleton with the take alone (Blender's binary FBX 7.4, tests/geometry/data, is a good third:
    // tools/fuzz_table can be given that folder too).
    for (const bool skin : {true, false}) {
      geo_test::FbxSynthOptions fbx;
      fbx.skin = skin;
      fbx.clip = &still;
      std::string error;
      const std::string written = geo_test::write_synth_fbx(c, fbx, skin ? "seed_skinned.fbx" : "seed_take.fbx", &error);
      if (written.empty()) throw std::runtime_error("fbx seed: " + error);
      const std::string bytes = slurp(written);
      put(out / "fbx" / (skin ? "skinned_take.fbx" : "take_only.fbx"), bytes);
      const geo::BvhReadResult take = geo::read_fbx_motion_bytes(bytes, "seed.fbx");
      expect(take.ok() && take.bvh.frame_count() == 3, "fbx motion", take.error);
      if (skin) {
        const geo::CharacterLoadResult r = geo::load_character_fbx_bytes(bytes, "seed.fbx");
        expect(r.ok(), "fbx character", r.error);
      }
    }

    geo_test::SynthOptions mixamo;
    mixamo.frames = 2;
    mixamo.pelvis = true;
    const std::map<std::string, std::string> bvhs{
        {"clap.bvh", bvh_seed(c, synth::ClipKind::Clap, 7, "clap")},
        {"walk.bvh", bvh_seed(c, synth::ClipKind::WalkInPlace, 8, "walk")},
        {"mixamo_65_joints.bvh", geo::write_bvh_text(geo_test::synth_mixamo_bvh(mixamo), {.decimals = 3})}};
    for (const auto& [name, text] : bvhs) {
      put(out / "bvh" / name, text);
      const geo::BvhReadResult b = geo::read_bvh_text(text, name);
      expect(b.ok(), name, b.error);
      const geo::MixamoReductionResult m = geo::reduce_to_mixamo(b.bvh, name);
      expect(m.ok(), name, m.error);
    }

    const std::string ckpt = checkpoint_seed(tmp.string());
    put(out / "checkpoint" / "linear.ckpt", ckpt);
    (void)nn::read_checkpoint_bytes(std::vector<uint8_t>(ckpt.begin(), ckpt.end()), "linear.ckpt");  // throws if bad

    const nlohmann::json split = {{"split",
                                   {{"train_characters", {"Seed", "Synth01"}},
                                    {"test_characters", {"Synth02"}},
                                    {"train_clips", {"clap", "walk"}},
                                    {"test_clips", {"hands_on_hips_002"}}}}};
    put(out / "split" / "split.json", split.dump(2));
    nlohmann::json manifest = {{"format", "meshret-synth"}, {"characters", {{{"name", "Seed"}, {"height", c.height}}}}};
    manifest["split"] = split["split"];
    put(out / "split" / "manifest.json", manifest.dump(2));
    for (const std::string& text : {split.dump(2), manifest.dump(2)}) {
      const meshret::data::SplitReadResult r = meshret::data::read_split_json(text, "split");
      expect(r.ok() && r.split.train_characters.size() == 2, "split", r.error);
    }
  } catch (const std::exception& e) {
    std::cerr << "fuzz_seeds: " << e.what() << "\n";
    fs::remove_all(tmp);
    return 1;
  }
  fs::remove_all(tmp);
  return 0;
}
