// `meshret retarget` on a real Mixamo BVH (the full 65-joint skeleton): the written file reads
// back through the project's BVH reader with the target's joint names and rest offsets and the
// input's frame count and frame time, for the model and for Copy. Skips without ../shared/data.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "formats/bvh_file.h"
#include "meshret/model.h"
#include "meshret/model_config.h"
#include "nn/checkpoint.h"
#include "train/dataset.h"

namespace fs = std::filesystem;
using namespace meshret;

namespace {

int run_retarget(std::vector<std::string> args) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return cli::run_retarget_command(int(argv.size()), argv.data());
}

// Checks an output file against the target character and the input clip.
void check_output(const std::string& path, const geo::Character& target, const geo::BvhFile& input) {
  const geo::BvhReadResult back = geo::read_bvh(path);
  REQUIRE_MESSAGE(back.ok(), back.error);
  CHECK(back.bvh.frame_count() == input.frame_count());
  CHECK(back.bvh.frame_time == doctest::Approx(input.frame_time));
  REQUIRE(back.bvh.joint_count() == 22);
  double worst = 0;
  for (int j = 0; j < 22; ++j) {
    const int k = target.skeleton.find(back.bvh.joints[j].name);
    REQUIRE_MESSAGE(k >= 0, "joint ", back.bvh.joints[j].name, " is not one of the target's");
    if (j > 0) worst = std::max(worst, (back.bvh.joints[j].offset - target.skeleton.offsets.row(k).transpose()).norm());
  }
  CHECK(worst < 1e-4);  // cm: the rest offsets are the target's (the root's OFFSET is its rest position)
}

}  // namespace

TEST_CASE("meshret retarget on a real Mixamo clip writes a BVH on the target's skeleton") {
  const fs::path data = fs::path(MESHRET_SHARED_DATA) / "mixamo";
  if (!fs::exists(data)) {
    MESSAGE("skipped: no real data at " << data.string());
    return;
  }
  const std::string source = (data / "characters/test/Ortiz.npz").string();
  const std::string target = (data / "characters/test/Mousey.npz").string();
  const std::string motion = (data / "motions/Ortiz/Thankful.bvh").string();
  const geo::BvhReadResult input = geo::read_bvh(motion);
  REQUIRE_MESSAGE(input.ok(), input.error);
  REQUIRE(input.bvh.joint_count() > 22);  // the full skeleton, reduced on the way in
  const PreparedCharacter b = data::load_character(target);

  // An untrained tiny model in a training checkpoint: the command's whole path, file to file.
  const ModelConfig config = ModelConfig::from_preset("tiny");
  ag::Rng rng(1);
  MeshRetModel<float> model(config, default_sensor_coords(), rng);
  nn::Checkpoint ckpt;
  ckpt.metadata["config"] = config.describe();
  ckpt.metadata["recipe"] = std::to_string(kRecipe);
  nn::save_module(ckpt, model, "model.");
  const std::string ckpt_path = (fs::path(MESHRET_TEST_TMP) / "retarget_real.ckpt").string();
  nn::save_checkpoint(ckpt_path, ckpt);

  const std::string out_model = (fs::path(MESHRET_TEST_TMP) / "retarget_real_model.bvh").string();
  const std::string out_copy = (fs::path(MESHRET_TEST_TMP) / "retarget_real_copy.bvh").string();
  fs::remove(out_model), fs::remove(out_copy);
  REQUIRE(run_retarget({"retarget", "--model", ckpt_path, "--source", source, "--target", target, "--motion", motion,
                        "--out", out_model}) == 0);
  check_output(out_model, b.character, input.bvh);
  REQUIRE(run_retarget({"retarget", "--method", "copy", "--source", source, "--target", target, "--motion", motion,
                        "--out", out_copy}) == 0);
  check_output(out_copy, b.character, input.bvh);
}

TEST_CASE("meshret retarget names the file when the motion is not a BVH") {
  const fs::path data = fs::path(MESHRET_SHARED_DATA) / "mixamo";
  if (!fs::exists(data)) {
    MESSAGE("skipped: no real data at " << data.string());
    return;
  }
  const std::string bad = (fs::path(MESHRET_TEST_TMP) / "not_a_motion.bvh").string();
  { std::ofstream(bad) << "HIERARCHY\nROOT Hips\n{\n"; }
  fs::remove(bad + ".out");
  const std::string c = (data / "characters/test/Mousey.npz").string();
  CHECK(run_retarget({"retarget", "--method", "copy", "--source", c, "--target", c, "--motion", bad, "--out",
                      bad + ".out"}) != 0);
  CHECK(!fs::exists(bad + ".out"));
}
