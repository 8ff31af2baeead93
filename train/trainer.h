#pragma once
// `meshret train`: the training loop (docs/DESIGN.md section 1, item 5; issue 7).
//
// Each step draws a batch of B independent samples, as the authors' released code does: each a
// training clip, a random window of T frames from it and a target character (the source itself
// half of the time). (With shared_sample, the first recipe: one clip and one target for the
// whole step's B windows.) It runs the generator loss (reconstruction, DMI consistency,
// end-effector velocity, spine, global pose, adversarial; the released weights) and one Adam
// step. Every disc_every steps the per-frame discriminator is scored on the source windows
// (real) against the predictions (fake), and takes an Adam step only while some fake frame
// still scores above disc_margin (the released rule: a discriminator that already wins is not
// trained further). Every loss is logged to
// OUT/log.csv; OUT/checkpoint.ckpt is written atomically every checkpoint_every steps, at the
// end and on Ctrl-C, and OUT/loss.png (train/loss_plot.h) is redrawn with it. With mirror (the default), a step's windows are left-right mirrored with
// probability 1/2 (geometry/mirror.h), so a right-hand contact trains the left hand's too.
// With resume the run continues from it bit-exactly: the sampling generator,
// both optimisers and the step are in the checkpoint, and dropout is reseeded from (seed, step).

#include <iosfwd>
#include <string>

#include "meshret/losses.h"
#include "meshret/retarget.h"
#include "train/dataset.h"

namespace meshret::train {

struct TrainOptions {
  std::string out = "runs/meshret";
  std::string preset = "small";
  std::string head;  // the output head, if not the preset's: "absolute" or "residual"
  int extra_inputs = -1;  // the released code's extra encoder inputs: 0 off, 1 on, -1 the preset's
  int as_released = -1;   // the released network's layout (ModelConfig::as_released): 0, 1, -1 the preset's
  int64_t steps = 2000;
  int batch = 16;
  bool shared_sample = false;  // one clip and target per step (the first recipe) instead of independent samples
  double lr = 1e-4;
  int64_t warmup = 0;  // steps of linear learning-rate warm-up (0: constant, the paper's)
  uint64_t seed = 1;
  int64_t checkpoint_every = 250;
  bool resume = false;
  bool adversarial = true;
  int disc_every = 4;         // discriminator steps every this many generator steps (the released 4)
  double disc_margin = 0.3;   // ... only while max sigmoid(D(fake)) over the batch's frames exceeds this
  bool mirror = true;          // left-right mirroring augmentation
  double self_fraction = 0.5;  // share of steps whose target is the source character (the paper's half)
  int augment_bodies = 0;       // re-proportioned copies of each training character (data::with_reproportioned)
  double augment_spread = 0.15;  // ... their scales within 1 +- this (girths twice as far)
  LossWeights weights;  // weights.distill > 0: the distillation term, toward distill_refinement's teachers
  RetargetOptions distill_refinement = default_refinement();  // how the teachers are made (train/distill.h)
  // Empty: the teachers are Copy+refine. A checkpoint: they are that model followed by the
  // refinement (model+refine, as `meshret retarget` runs it), the iteration of issue 26.
  std::string distill_teacher;
  bool progress = true;
};

struct TrainResult {
  int64_t steps_done = 0;
  double first_loss = 0, last_loss = 0;  // generator loss of the first step and mean of the last 10
  std::string checkpoint;
  bool interrupted = false;
};

// Trains on the dataset's training characters and clips (its split, or all of them).
TrainResult train(const data::Dataset& dataset, const TrainOptions& options, std::ostream& log);

// The path of a run's checkpoint.
std::string checkpoint_path(const std::string& out);

// A model rebuilt from a training checkpoint (configuration and weights).
struct LoadedModel {
  ModelConfig config;
  std::unique_ptr<MeshRetModel<float>> model;
  int64_t step = 0;
};
LoadedModel load_model(const std::string& checkpoint);

// The model that ships with the source tree (models/meshret_small.ckpt, README "The shipped
// model"), which `retarget` and `eval` use when no --model is given; the MESHRET_MODEL
// environment variable names another file instead.
std::string shipped_model_path();
// load_model of it, saying so in one line on `log`. A missing file is an error that names it and
// says what to do; it never falls back to Copy.
LoadedModel load_shipped_model(std::ostream& log);

// A training checkpoint's weights alone (no optimiser, discriminator or sampler state) written to
// `out` with its metadata, for shipping: load_model reads it like the checkpoint it came from.
void export_model(const std::string& checkpoint, const std::string& out);

}  // namespace meshret::train
