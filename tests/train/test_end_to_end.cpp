// End to end on a tiny synthetic dataset: train a few steps, save, resume bit-exactly,
// retarget (model and Copy) to BVH files that read back, and evaluate.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "formats/bvh_file.h"
#include "formats/mixamo_reduction.h"
#include "meshret/evaluate.h"
#include "meshret/retarget.h"
#include "nn/checkpoint.h"
#include "synth/dataset.h"
#include "train/evaluation.h"
#include "train/loss_plot.h"
#include "train/trainer.h"

using namespace meshret;
using namespace meshret::train;
namespace fs = std::filesystem;

namespace {
std::string tmp(const std::string& name) { return (fs::path(MESHRET_TEST_TMP) / name).string(); }
std::vector<char> bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
const data::Dataset& dataset() {
  static const data::Dataset d = [] {
    synth::DatasetOptions o;
    o.out = tmp("e2e_data");
    o.characters = 3;
    o.clips = 4;
    o.seed = 3;
    const synth::DatasetReport r = synth::write_dataset(o);
    REQUIRE_MESSAGE(r.ok(), r.error);
    return data::load_dataset(o.out);
  }();
  return d;
}
TrainOptions options(const std::string& out, int64_t steps) {
  TrainOptions o;
  o.out = tmp(out);
  o.preset = "tiny";
  o.steps = steps;
  o.batch = 2;
  o.lr = 3e-3;
  o.checkpoint_every = 0;
  o.progress = false;
  return o;
}
}  // namespace

TEST_CASE("a diverging run stops at the first non-finite loss or gradient, naming it, and keeps its checkpoint") {
  const data::Dataset& d = dataset();
  std::ostringstream log;
  fs::remove_all(tmp("e2e_diverge"));
  TrainOptions o = options("e2e_diverge", 40);
  o.lr = 1e30;  // the first Adam step moves every weight by about 1e30
  o.checkpoint_every = 1;
  std::string error;
  try {
    meshret::train::train(d, o, log);
  } catch (const ag::Error& e) {
    error = e.what();
  }
  MESSAGE("diverged: " << error);
  REQUIRE(!error.empty());
  CHECK(error.find("training stopped at step ") != std::string::npos);
  CHECK(error.find("is not finite") == std::string::npos);  // it names the value: nan or inf
  // What went wrong first: here the network's output (the weights are near 1e30 after one step);
  // a loss term or a parameter's gradient are named the same way.
  CHECK(error.find("the network's output") != std::string::npos);
  CHECK(error.find("the weights were not updated") != std::string::npos);
  CHECK(error.find("the last checkpoint (") != std::string::npos);
  // That checkpoint loads, and every weight in it is finite.
  const LoadedModel m = load_model(checkpoint_path(tmp("e2e_diverge")));
  CHECK(m.step >= 1);
  for (auto& [name, p] : m.model->named_parameters())
    for (int64_t i = 0; i < p->numel(); ++i) REQUIRE(std::isfinite(p->data()[i]));
  // A model with a NaN weight is refused at retargeting (and so in eval), not written out.
  m.model->parameter("head.weight").data()[0] = std::nanf("");
  const data::ClipData& clip = d.clips[0];
  geo::MixamoClip input = clip.clip;
  input.skeleton = d.characters[clip.character].character.skeleton;
  CHECK_THROWS_WITH(retarget_with_model(*m.model, d.characters[clip.character], d.characters[(clip.character + 1) % 3], input),
                    doctest::Contains("the model's output is not finite"));
}

TEST_CASE("train, resume bit-exactly, retarget and evaluate") {
  const data::Dataset& d = dataset();
  REQUIRE(d.characters.size() == 3);
  REQUIRE(d.clips.size() == 4);
  std::ostringstream log;
  fs::remove_all(tmp("e2e_straight"));
  fs::remove_all(tmp("e2e_resumed"));
  const TrainResult straight = meshret::train::train(d, options("e2e_straight", 12), log);
  CHECK(straight.steps_done == 12);
  CHECK(std::isfinite(straight.last_loss));
  // Each step draws another clip and target (self-retargeting steps have almost no DMI loss,
  // cross-character ones a lot), so the first and last step's losses of so short a run are not
  // comparable; that Adam steps lower the loss on a fixed window is checked in
  // tests/meshret/test_model.cpp ("Adam steps on one window ...").
  CHECK(std::isfinite(straight.first_loss));

  meshret::train::train(d, options("e2e_resumed", 6), log);
  TrainOptions rest = options("e2e_resumed", 12);
  rest.resume = true;
  const TrainResult resumed = meshret::train::train(d, rest, log);
  CHECK(resumed.steps_done == 6);
  // The loss plot is redrawn with each checkpoint, from every row of log.csv, resumed ones too.
  LossLog losses;
  REQUIRE(read_loss_log((fs::path(tmp("e2e_resumed")) / "log.csv").string(), losses).empty());
  CHECK(losses.steps.size() == 12);
  CHECK(fs::file_size(fs::path(tmp("e2e_resumed")) / "loss.png") > 1000);
  CHECK(bytes(checkpoint_path(tmp("e2e_straight"))) == bytes(checkpoint_path(tmp("e2e_resumed"))));
  // Resuming with another sampling option would silently leave the uninterrupted sequence.
  TrainOptions other = options("e2e_resumed", 14);
  other.resume = true;
  other.mirror = false;
  CHECK_THROWS_WITH(meshret::train::train(d, other, log), doctest::Contains("was trained with other options"));

  // Retarget a clip with the trained model and with Copy; both read back as BVH on the target.
  LoadedModel m = load_model(straight.checkpoint);
  CHECK(m.step == 12);
  // A checkpoint of the first recipe (four groups; no "recipe" entry) is refused, saying why.
  nn::Checkpoint old = nn::load_checkpoint(straight.checkpoint);
  old.metadata.erase("recipe");
  const std::string old_path = tmp("e2e_old_recipe.ckpt");
  nn::save_checkpoint(old_path, old);
  CHECK_THROWS_WITH(load_model(old_path), doctest::Contains("was made with an older recipe (1"));
  const data::ClipData& clip = d.clips[0];
  const PreparedCharacter& a = d.characters[clip.character];
  const PreparedCharacter& b = d.characters[(clip.character + 1) % 3];
  geo::MixamoClip input = clip.clip;
  input.skeleton = a.character.skeleton;
  const geo::MixamoClip out = retarget_with_model(*m.model, a, b, input);
  CHECK(out.frame_count() == input.frame_count());
  const std::string path = tmp("e2e_retargeted.bvh");
  REQUIRE(geo::write_bvh(path, geo::make_bvh(b.character.skeleton, out.Q, out.root, input.frame_time)).empty());
  const geo::BvhReadResult back = geo::read_bvh(path);
  REQUIRE_MESSAGE(back.ok(), back.error);
  CHECK(back.bvh.frame_count() == input.frame_count());
  CHECK(back.bvh.joint_count() == 22);
  const geo::MixamoReductionResult reduced = geo::reduce_to_mixamo(back.bvh, path);
  REQUIRE(reduced.ok());
  CHECK((reduced.clip.skeleton.offsets.bottomRows(21) - b.character.skeleton.offsets.bottomRows(21))
            .cwiseAbs()
            .maxCoeff() < 1e-4);

  EvalOptions eo;
  eo.split = "all";
  eo.max_frames = 20;
  const std::vector<EvalRow> rows = evaluate_dataset(d, m.model.get(), eo, log);
  CHECK(rows.size() >= 4);
  for (const EvalRow& r : rows) {
    CHECK(std::isfinite(r.metrics.mse));
    CHECK(r.metrics.penetration >= 0);
  }
  std::ostringstream table;
  print_table(rows, table);
  CHECK(table.str().find("MeshRet") != std::string::npos);
  CHECK(table.str().find("Copy") != std::string::npos);
}

TEST_CASE("--as-released trains the released layout, which its checkpoint keeps and a resume checks") {
  const data::Dataset& d = dataset();
  std::ostringstream log;
  fs::remove_all(tmp("e2e_released"));
  TrainOptions o = options("e2e_released", 2);
  o.as_released = 1;
  const TrainResult r = meshret::train::train(d, o, log);
  CHECK(r.steps_done == 2);
  CHECK(std::isfinite(r.last_loss));
  const LoadedModel m = load_model(r.checkpoint);
  CHECK(m.config.as_released);
  CHECK(m.model->parameter("bone_embedding.weight").dim(0) == geo::kBodyParts);
  TrainOptions other = options("e2e_released", 4);
  other.resume = true;  // without --as-released: tiny's own layout
  CHECK_THROWS_WITH(meshret::train::train(d, other, log), doctest::Contains("another configuration"));
}

TEST_CASE("distillation: teachers computed once, cached in the run folder, read back on resume, bit-exact") {
  const data::Dataset& d = dataset();
  std::ostringstream log;
  const auto distilled = [](const std::string& out, int64_t steps) {
    TrainOptions o = options(out, steps);
    o.weights.distill = 10;
    o.distill_refinement.refine = 1;  // one refinement step per window keeps the test short
    return o;
  };
  fs::remove_all(tmp("e2e_distill_straight"));
  fs::remove_all(tmp("e2e_distill_resumed"));
  meshret::train::train(d, distilled("e2e_distill_straight", 6), log);
  // 4 clips, each with its mirror, onto the 2 characters that did not perform it.
  CHECK(log.str().find("distillation: computing 16 teachers") != std::string::npos);
  CHECK(fs::exists(fs::path(tmp("e2e_distill_straight")) / "distill_targets.ckpt"));
  meshret::train::train(d, distilled("e2e_distill_resumed", 3), log);
  TrainOptions rest = distilled("e2e_distill_resumed", 6);
  rest.resume = true;
  std::ostringstream resumed_log;
  meshret::train::train(d, rest, resumed_log);
  INFO(resumed_log.str());
  CHECK(resumed_log.str().find("distillation: 16 teachers read from") != std::string::npos);
  CHECK(bytes(checkpoint_path(tmp("e2e_distill_straight"))) == bytes(checkpoint_path(tmp("e2e_distill_resumed"))));
  // The term is logged, and moves the total on cross-character steps.
  std::ifstream csv(fs::path(tmp("e2e_distill_straight")) / "log.csv");
  std::string header, row;
  std::getline(csv, header);
  CHECK(header.size() > 8);
  CHECK(header.substr(header.size() - 8) == ",distill");
  double largest = 0;
  while (std::getline(csv, row)) largest = std::max(largest, std::stod(row.substr(row.rfind(',') + 1)));
  CHECK(largest > 0);
  // Teachers of another refinement would be another run: resuming with them is refused.
  TrainOptions other = distilled("e2e_distill_resumed", 8);
  other.resume = true;
  other.distill_refinement.refine = 2;
  CHECK_THROWS_WITH(meshret::train::train(d, other, log), doctest::Contains("was trained with other options"));
}

TEST_CASE("distillation from a model: teachers by model+refine, not Copy+refine, keyed by the model's weights") {
  const data::Dataset& d = dataset();
  std::ostringstream log;
  fs::remove_all(tmp("e2e_teacher_model"));
  fs::remove_all(tmp("e2e_teacher_copy"));
  fs::remove_all(tmp("e2e_teacher_iterated"));
  const TrainResult teacher_run = meshret::train::train(d, options("e2e_teacher_model", 3), log);
  const auto distilled = [&](const std::string& out, int64_t steps, const std::string& teacher) {
    TrainOptions o = options(out, steps);
    o.weights.distill = 10;
    o.distill_refinement.refine = 1;
    o.distill_teacher = teacher;
    return o;
  };
  meshret::train::train(d, distilled("e2e_teacher_copy", 1, ""), log);
  std::ostringstream iterated_log;
  meshret::train::train(d, distilled("e2e_teacher_iterated", 1, teacher_run.checkpoint), iterated_log);
  INFO(iterated_log.str());
  CHECK(iterated_log.str().find("frames of model+refine") != std::string::npos);
  CHECK(iterated_log.str().find("the teachers are " + teacher_run.checkpoint) != std::string::npos);
  // The model moved the starts, so the refined teachers differ from Copy+refine's.
  const nn::Checkpoint copy = nn::load_checkpoint(tmp("e2e_teacher_copy/distill_targets.ckpt"));
  const nn::Checkpoint iterated = nn::load_checkpoint(tmp("e2e_teacher_iterated/distill_targets.ckpt"));
  CHECK(copy.metadata.at("key") != iterated.metadata.at("key"));
  CHECK(iterated.metadata.at("key").find("teacher model tiny step 3") != std::string::npos);
  double largest = 0;
  for (const nn::StoredTensor& stored : copy.tensors()) {
    REQUIRE(iterated.has(stored.name));
    const Tensor<float> a = copy.tensor<float>(stored.name), b = iterated.tensor<float>(stored.name);
    REQUIRE(a.numel() == b.numel());
    for (int64_t i = 0; i < a.numel(); ++i) largest = std::max(largest, std::abs(double(a.data()[i] - b.data()[i])));
  }
  CHECK(largest > 1e-3);
  // A resume must use the same teacher: another model's weights are another run.
  TrainOptions other = distilled("e2e_teacher_iterated", 2, checkpoint_path(tmp("e2e_teacher_copy")));
  other.resume = true;
  CHECK_THROWS_WITH(meshret::train::train(d, other, log), doctest::Contains("was trained with other options"));
  TrainOptions same = distilled("e2e_teacher_iterated", 2, teacher_run.checkpoint);
  same.resume = true;
  std::ostringstream same_log;
  meshret::train::train(d, same, same_log);
  CHECK(same_log.str().find("teachers read from") != std::string::npos);
}

TEST_CASE("a shipped model: the weights alone, read back as the checkpoint, and an error naming it when missing or damaged") {
  const data::Dataset& d = dataset();
  std::ostringstream log;
  fs::remove_all(tmp("e2e_ship"));
  const TrainResult run = meshret::train::train(d, options("e2e_ship", 2), log);
  const std::string shipped = tmp("e2e_ship/shipped.ckpt");
  export_model(run.checkpoint, shipped);
  const nn::Checkpoint weights = nn::load_checkpoint(shipped);
  CHECK(weights.metadata.at("kind") == "meshret-model");
  CHECK(weights.metadata.at("step") == "2");
  for (const nn::StoredTensor& t : weights.tensors()) CHECK(t.name.rfind("model.", 0) == 0);
  CHECK(fs::file_size(shipped) < fs::file_size(run.checkpoint) / 2);  // no Adam moments, no discriminator
  // The same network: the same output on a window.
  LoadedModel from_run = load_model(run.checkpoint), from_file = load_model(shipped);
  const data::ClipData& clip = d.clips[0];
  const PreparedCharacter &a = d.characters[clip.character], &b = d.characters[(clip.character + 1) % 3];
  geo::MixamoClip input = geo::clip_frames(clip.clip, 0, 30);
  input.skeleton = a.character.skeleton;
  CHECK(retarget_with_model(*from_run.model, a, b, input).Q == retarget_with_model(*from_file.model, a, b, input).Q);

  // MESHRET_MODEL names the shipped file: found, it is used and said so; missing, an error names
  // it and says what to do instead (never a silent Copy).
  setenv("MESHRET_MODEL", shipped.c_str(), 1);
  std::ostringstream said;
  CHECK(load_shipped_model(said).step == 2);
  CHECK(said.str().find("model: " + shipped + " (the shipped tiny model, 2 training steps") == 0);
  setenv("MESHRET_MODEL", tmp("e2e_ship/none.ckpt").c_str(), 1);
  const std::string missing = "the shipped model " + tmp("e2e_ship/none.ckpt") + " is missing: pass --model CKPT";
  CHECK_THROWS_WITH(load_shipped_model(said), doctest::Contains(missing.c_str()));
  // A damaged file: the checkpoint reader names it and the damage.
  std::vector<char> damaged = bytes(shipped);
  damaged[damaged.size() / 2] ^= 0x5a;
  const std::string broken = tmp("e2e_ship/damaged.ckpt");
  std::ofstream(broken, std::ios::binary).write(damaged.data(), std::streamsize(damaged.size()));
  setenv("MESHRET_MODEL", broken.c_str(), 1);
  CHECK_THROWS_WITH(load_shipped_model(said), doctest::Contains(broken.c_str()));
  unsetenv("MESHRET_MODEL");
  CHECK(shipped_model_path() == (fs::path(MESHRET_SOURCE_DIR) / "models" / "meshret_small.ckpt").string());
}

TEST_CASE("re-proportioned training bodies: named copies of each training character, seeded, trained on") {
  const data::Dataset& d = dataset();
  std::ostringstream log;
  const data::Dataset more = data::with_reproportioned(d, 2, 0.15, 5, log);
  REQUIRE(more.characters.size() == 3 * d.characters.size());
  CHECK(log.str().find("6 re-proportioned copies added") != std::string::npos);
  for (size_t i = 0; i < d.characters.size(); ++i) {
    const PreparedCharacter& copy = more.characters[d.characters.size() + 2 * i];
    CHECK(copy.name == d.characters[i].name + "~1");
    CHECK(copy.character.height != doctest::Approx(d.characters[i].character.height).epsilon(1e-6));
    CHECK(copy.sensors.arm_radius > 0);
  }
  // The same seed, the same bodies.
  const data::Dataset again = data::with_reproportioned(d, 2, 0.15, 5, log);
  CHECK(again.characters.back().character.V == more.characters.back().character.V);
  CHECK_THROWS_WITH(data::with_reproportioned(d, 1, 0.7, 5, log), doctest::Contains("a spread in [0, 0.5)"));
  TrainOptions o = options("e2e_bodies", 2);
  o.augment_bodies = 1;
  fs::remove_all(o.out);
  std::ostringstream train_log;
  const TrainResult r = meshret::train::train(d, o, train_log);
  CHECK(r.steps_done == 2);
  CHECK(train_log.str().find("training on 6 characters") != std::string::npos);
}

TEST_CASE("the model's guard: a window farther from Copy than the cap is moved toward Copy until it is within it") {
  const data::Dataset& d = dataset();
  std::ostringstream log;
  fs::remove_all(tmp("e2e_cap"));
  LoadedModel m = load_model(meshret::train::train(d, options("e2e_cap", 3), log).checkpoint);
  const data::ClipData& clip = d.clips[0];
  const PreparedCharacter &a = d.characters[clip.character], &b = d.characters[(clip.character + 1) % 3];
  geo::MixamoClip input = geo::clip_frames(clip.clip, 0, 30);  // one window of the model
  input.skeleton = a.character.skeleton;
  const geo::MixamoClip copy = copy_retarget(input, a.character, b.character);
  RetargetOptions o;
  o.model = m.model.get();
  o.model_shift_cap = 0;  // off
  const geo::MixamoClip free = retarget_clip(a, b, input, o);
  const double shift = local_shift(b.character, free, copy);
  REQUIRE(shift > 0);
  // A cap a quarter of the shift: the correction scaled by a half, so the shift a quarter (to
  // first order: the corrections are small).
  o.model_shift_cap = shift / 4;
  const double capped = local_shift(b.character, retarget_clip(a, b, input, o), copy);
  CHECK(capped == doctest::Approx(shift / 4).epsilon(0.05));
  // A cap above the shift changes nothing.
  o.model_shift_cap = 2 * shift;
  CHECK(retarget_clip(a, b, input, o).Q == free.Q);
}
