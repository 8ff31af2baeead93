#include "train/trainer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "geometry/mirror.h"
#include "nn/checkpoint.h"
#include "nn/optim.h"
#include "train/distill.h"
#include "train/distributed.h"
#include "train/loss_plot.h"
#include "train/progress.h"

namespace meshret::train {

namespace fs = std::filesystem;

namespace {

// The gradients of `params` summed over the ranks, through one flat buffer (one MPI_Allreduce per
// module and step, not one per tensor). Returns the seconds it took. Without MPI: nothing to do.
double sum_gradients(const std::vector<std::pair<std::string, Tensor<float>*>>& params) {
  if (distributed::size() == 1) return 0;
  const auto start = std::chrono::steady_clock::now();
  int64_t total = 0;
  for (const auto& [name, p] : params) total += p->numel();
  std::vector<float> flat(static_cast<size_t>(total));
  int64_t at = 0;
  for (const auto& [name, p] : params) {
    const float* g = p->grad_data();  // allocated (zero) where this rank's share sent no gradient
    std::copy_n(g, p->numel(), flat.data() + at);
    at += p->numel();
  }
  distributed::sum(flat);
  at = 0;
  for (const auto& [name, p] : params) {
    std::copy_n(flat.data() + at, p->numel(), p->grad_data());
    at += p->numel();
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Sum of squares in double: infinite or NaN exactly when some value is.
double squared_norm(const float* v, int64_t n) {
  double sum = 0;
  for (int64_t i = 0; i < n; ++i) sum += double(v[i]) * double(v[i]);
  return sum;
}

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted = true; }

template <typename V>
bool contains(const std::vector<V>& v, const V& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

// The characters and clips a run trains on.
struct TrainingSet {
  std::vector<int> characters, clips;
};
TrainingSet training_set(const data::Dataset& d, int window) {
  TrainingSet t;
  for (size_t i = 0; i < d.characters.size(); ++i)
    if (d.split.train_characters.empty() || contains(d.split.train_characters, d.characters[i].name))
      t.characters.push_back(int(i));
  for (size_t i = 0; i < d.clips.size(); ++i) {
    const data::ClipData& c = d.clips[i];
    const bool performer_ok = contains(t.characters, c.character);
    const bool clip_ok = d.split.train_clips.empty() || contains(d.split.train_clips, c.name);
    if (performer_ok && clip_ok && c.clip.frame_count() >= window) t.clips.push_back(int(i));
  }
  AG_CHECK(!t.characters.empty() && !t.clips.empty(), "train: ", d.dir, " has no training clip of at least ", window,
           " frames on a training character");
  return t;
}

// B windows of `frames` frames of one clip, from random starts; the same windows of its teacher
// [T, 22, 6] into q_teacher when there is one (else q_teacher is left undefined).
void draw_windows(const data::ClipData& clip, const Tensor<float>* teacher, int64_t B, int64_t frames, ag::Rng& rng,
                  Tensor<float>& q, Tensor<float>& root, Tensor<float>& q_teacher) {
  q = Tensor<float>::empty({B, frames, kJoints, 6});
  root = Tensor<float>::empty({B, frames, 3});
  if (teacher) q_teacher = Tensor<float>::empty({B, frames, kJoints, 6});
  const int64_t span = clip.clip.frame_count() - frames;
  for (int64_t b = 0; b < B; ++b) {
    const int64_t start = int64_t(rng.below(uint64_t(span + 1)));
    std::copy_n(clip.q6.data() + start * kJoints * 6, frames * kJoints * 6, q.data() + b * frames * kJoints * 6);
    if (teacher)
      std::copy_n(teacher->data() + start * kJoints * 6, frames * kJoints * 6, q_teacher.data() + b * frames * kJoints * 6);
    for (int64_t t = 0; t < frames; ++t)
      for (int k = 0; k < 3; ++k) root.data()[(b * frames + t) * 3 + k] = float(clip.clip.root(start + t, k));
  }
}

// The training clips mirrored left-right (same order as set.clips), for the augmentation.
std::vector<data::ClipData> mirrored_clips(const data::Dataset& d, const TrainingSet& set) {
  std::vector<data::ClipData> out;
  for (int i : set.clips) {
    data::ClipData m = d.clips[i];
    m.clip = geo::mirror_left_right(m.clip);
    m.q6 = clip_rot6d(m.clip);
    out.push_back(std::move(m));
  }
  return out;
}

void save_rng(nn::Checkpoint& c, const ag::Rng& rng) {
  const ag::Rng::State s = rng.state();
  int64_t spare;
  std::memcpy(&spare, &s.spare, 8);
  c.put_int64("train.rng", {int64_t(s.s[0]), int64_t(s.s[1]), int64_t(s.s[2]), int64_t(s.s[3]), spare, s.has_spare});
}
void load_rng(const nn::Checkpoint& c, ag::Rng& rng) {
  const std::vector<int64_t> v = c.int64_values("train.rng");
  AG_CHECK(v.size() == 6, "checkpoint ", c.source, ": 'train.rng' should hold 6 values");
  ag::Rng::State s;
  for (int i = 0; i < 4; ++i) s.s[i] = uint64_t(v[i]);
  std::memcpy(&s.spare, &v[4], 8);
  s.has_spare = v[5] != 0;
  rng.set_state(s);
}

}  // namespace

std::string checkpoint_path(const std::string& out) { return (fs::path(out) / "checkpoint.ckpt").string(); }

static void check_recipe(const nn::Checkpoint& c, const std::string& path) {
  const std::string recipe = c.metadata.count("recipe") ? c.metadata.at("recipe") : "1";
  AG_CHECK(recipe == std::to_string(kRecipe), "checkpoint ", path, " was made with an older recipe (", recipe,
           "; this version trains recipe ", kRecipe,
           ": the released code's interaction groups, pair features, head, losses and batches); train a new model");
}

LoadedModel load_model(const std::string& path) {
  const nn::Checkpoint ckpt = nn::load_checkpoint(path);
  AG_CHECK(ckpt.metadata.count("config"), "checkpoint ", path,
           ": no model configuration (not a meshret training checkpoint)");
  check_recipe(ckpt, path);
  LoadedModel m;
  m.config = ModelConfig::from_description(ckpt.metadata.at("config"));
  ag::Rng rng(0);
  m.model = std::make_unique<MeshRetModel<float>>(m.config, default_sensor_coords(), rng);
  nn::load_module(ckpt, *m.model, "model.");
  m.model->eval();
  if (ckpt.metadata.count("step")) m.step = std::stoll(ckpt.metadata.at("step"));
  return m;
}

std::string shipped_model_path() {
  if (const char* path = std::getenv("MESHRET_MODEL"); path && *path) return path;
  return (fs::path(MESHRET_SOURCE_DIR) / "models" / "meshret_small.ckpt").string();
}

LoadedModel load_shipped_model(std::ostream& log) {
  const std::string path = shipped_model_path();
  AG_CHECK(fs::exists(path), "the shipped model ", path,
           " is missing: pass --model CKPT (a checkpoint of `meshret train`), or --method copy (Copy followed by the "
           "refinement; no model needed)",
           std::getenv("MESHRET_MODEL") ? " (MESHRET_MODEL names it)" : "");
  LoadedModel m = load_model(path);
  log << "model: " << path << " (the shipped " << m.config.preset << " model, " << m.step
      << " training steps; --model CKPT uses another)\n";
  return m;
}

void export_model(const std::string& checkpoint, const std::string& out) {
  const nn::Checkpoint c = nn::load_checkpoint(checkpoint);
  check_recipe(c, checkpoint);
  AG_CHECK(c.metadata.count("config"), "checkpoint ", checkpoint, ": no model configuration");
  nn::Checkpoint weights;
  weights.metadata = c.metadata;
  weights.metadata["kind"] = "meshret-model";
  for (const nn::StoredTensor& t : c.tensors())
    if (t.name.rfind("model.", 0) == 0) weights.add(t);
  nn::save_checkpoint(out, weights);
}

namespace {

// The network a run trains: the preset, with the --head, --extra-inputs and --as-released overrides.
ModelConfig training_config(const TrainOptions& o) {
  ModelConfig config = ModelConfig::from_preset(o.preset);
  if (!o.head.empty()) config.head = o.head;
  if (o.extra_inputs >= 0) config.extra_inputs = o.extra_inputs == 1;
  if (o.as_released >= 0) config.as_released = o.as_released == 1;
  config.check();
  return config;
}

// What identifies a teacher model by its content, not its path: preset, step, and every weight
// summed (17 digits), so that a moved file still resumes and a changed one does not.
std::string model_identity(const LoadedModel& m) {
  double sum = 0;
  for (const auto& [name, p] : m.model->named_parameters())
    for (int64_t i = 0; i < p->numel(); ++i) sum += double(p->data()[i]);
  std::ostringstream text;
  text << std::setprecision(17) << m.config.preset << " step " << m.step << " parameters "
       << m.model->parameter_count() << " sum " << sum;
  return text.str();
}

// What else must match for a resumed run to continue the same sequence of steps.
std::string sampling_description(const TrainOptions& o) {
  std::ostringstream text;
  text << "seed " << o.seed << " batch " << o.batch << (o.shared_sample ? " shared" : " independent") << " lr " << o.lr
       << " adversarial " << o.adversarial << " disc " << o.disc_every << ',' << o.disc_margin << " warmup " << o.warmup
       << " self " << o.self_fraction << " mirror " << o.mirror << " weights";
  for (const double w : o.weights.values()) text << ' ' << w;
  // Said only when on, so that runs from before these options existed still resume.
  if (o.augment_bodies > 0) text << " bodies " << o.augment_bodies << " spread " << o.augment_spread;
  if (o.weights.distill > 0) text << " distill " << o.weights.distill << " teachers " << describe_refinement(o.distill_refinement);
  if (o.weights.distill > 0 && !o.distill_teacher.empty()) text << " teacher-model " << model_identity(load_model(o.distill_teacher));
  return text.str();
}

// What a run learns and draws with, saved to and restored from its checkpoint together: the
// network and the discriminator (initialised in that order from `init`), their optimisers, the
// sampler's generator and the step count.
struct Learner {
  Learner(const ModelConfig& config, const TrainOptions& o, ag::Rng& init)
      : model(config, default_sensor_coords(), init),
        disc(kJoints * 6, config.discriminator_channels, init),
        adam_g(model.named_parameters(), nn::AdamOptions{.lr = o.lr}),
        adam_d(disc.named_parameters(), nn::AdamOptions{.lr = o.lr}),
        rng(o.seed * 7919 + 1) {}
  MeshRetModel<float> model;
  nn::TemporalDiscriminator<float> disc;
  nn::Adam<float> adam_g, adam_d;
  ag::Rng rng;
  int64_t step = 0;
};

// The learner as the run's checkpoint holds it, with what a resume checks.
nn::Checkpoint learner_checkpoint(Learner& l, const ModelConfig& config, const TrainOptions& o,
                                  const std::string& sampling, const std::string& data_dir) {
  nn::Checkpoint c;
  c.metadata["kind"] = "meshret-train";
  c.metadata["recipe"] = std::to_string(kRecipe);
  c.metadata["config"] = config.describe();
  c.metadata["preset"] = config.preset;
  c.metadata["parameters"] = std::to_string(l.model.parameter_count());
  c.metadata["step"] = std::to_string(l.step);
  c.metadata["seed"] = std::to_string(o.seed);
  c.metadata["sampling"] = sampling;
  c.metadata["distill"] = std::to_string(o.weights.distill);
  c.metadata["data"] = data_dir;
  nn::save_module(c, l.model, "model.");
  nn::save_module(c, l.disc, "disc.");
  l.adam_g.save_state(c, "adam_g.");
  l.adam_d.save_state(c, "adam_d.");
  save_rng(c, l.rng);
  return c;
}

// The learner read back from the run's checkpoint; one made with another recipe, configuration or
// options is refused, since it would not continue the same sequence of steps.
void resume_learner(Learner& l, const std::string& ckpt_path, const ModelConfig& config, const std::string& sampling,
                    std::ostream& log) {
  const nn::Checkpoint c = nn::load_checkpoint(ckpt_path);
  check_recipe(c, ckpt_path);
  // Read back and described again: a checkpoint written before a key existed (extra_inputs) holds its default.
  AG_CHECK(c.metadata.count("config") &&
               ModelConfig::from_description(c.metadata.at("config")).describe() == config.describe(),
           "train --resume: ", ckpt_path,
           " was trained with another configuration (", c.metadata.count("config") ? c.metadata.at("config") : "none",
           ")");
  AG_CHECK(!c.metadata.count("sampling") || c.metadata.at("sampling") == sampling, "train --resume: ", ckpt_path,
           " was trained with other options (", c.metadata.at("sampling"), "; now ", sampling, ")");
  nn::load_module(c, l.model, "model.");
  nn::load_module(c, l.disc, "disc.");
  l.adam_g.load_state(c, "adam_g.");
  l.adam_d.load_state(c, "adam_d.");
  load_rng(c, l.rng);
  l.step = std::stoll(c.metadata.at("step"));
  log << "resuming " << ckpt_path << " at step " << l.step << "\n";
}

// The distillation teachers of the training clips and their mirrors, computed once: rank 0 makes
// and caches them in the run folder, the other ranks read that cache.
DistillTargets distillation_teachers(const data::Dataset& d, const TrainingSet& set,
                                     const std::vector<data::ClipData>& mirrored, const TrainOptions& o,
                                     std::ostream& log) {
  std::vector<const data::ClipData*> clips, mirrors;
  for (int i : set.clips) clips.push_back(&d.clips[size_t(i)]);
  for (const data::ClipData& m : mirrored) mirrors.push_back(&m);
  const bool root = distributed::is_root();
  // The iteration: teachers made by a model followed by the refinement, instead of Copy+refine.
  LoadedModel teacher_model;
  RetargetOptions refine = o.distill_refinement;
  std::string teacher;
  if (!o.distill_teacher.empty()) {
    teacher_model = load_model(o.distill_teacher);
    refine.model = teacher_model.model.get();
    teacher = model_identity(teacher_model);  // the file is read once here
    log << "distillation: the teachers are " << o.distill_teacher << " (" << teacher << ") + the refinement\n";
  }
  const auto make = [&] {
    return make_distill_targets(d, clips, mirrors, set.characters, refine, teacher,
                                (fs::path(o.out) / "distill_targets.ckpt").string(), log, o.progress && root);
  };
  DistillTargets teachers;
  if (root) teachers = make();
  distributed::barrier();
  if (!root) teachers = make();
  return teachers;
}

// One step of the per-frame discriminator: the batch's source windows are real, the generator's
// output (detached) fake. It is updated only while it scores some fake frame above the margin
// (a logit), so that it does not run away from the generator. Under MPI the loss is this share's
// part and the gradients are summed over the ranks.
struct DiscriminatorStep {
  double loss = 0;
  bool updated = false;
  double allreduce_seconds = 0;
};
DiscriminatorStep discriminator_step(Learner& l, const std::vector<Sample<float>>& batch, const Tensor<float>& q_pred,
                                     int64_t all_windows, float margin_logit) {
  DiscriminatorStep out;
  l.disc.zero_grad();  // the generator's adversarial term reached the discriminator too
  const int64_t windows = q_pred.dim(0), T = q_pred.dim(1);
  std::vector<Tensor<float>> sources;
  for (const Sample<float>& s : batch) sources.push_back(s.q_source);
  const Tensor<float> real = ag::reshape(ag::concat(sources, 0), {windows, T, kJoints * 6});
  const Tensor<float> fake_scores = l.disc.forward(ag::reshape(q_pred.detach(), {windows, T, kJoints * 6}));
  Tensor<float> loss = loss_adv_discriminator(l.disc.forward(real), fake_scores);
  if (distributed::size() > 1) loss = ag::mul_scalar(loss, float(double(windows) / double(all_windows)));  // this share's part
  out.loss = loss.item();
  const std::vector<float> scores = fake_scores.to_vector();
  if (distributed::max(*std::max_element(scores.begin(), scores.end())) > margin_logit) {
    loss.backward();
    out.allreduce_seconds = sum_gradients(l.disc.named_parameters());
    l.adam_d.step();
    out.updated = true;
  }
  l.adam_d.zero_grad();
  return out;
}

// log.csv: a header naming the columns, then per step the total, the terms (kLossTermNames), the
// discriminator's loss, whether it was updated, the DMI pairs and, with distillation, its term.
void write_log_header(std::ostream& csv, bool distill) {
  csv << "step,total";
  for (const char* name : kLossTermNames) csv << ',' << name;
  csv << ",discriminator,disc_updated,dmi_pairs" << (distill ? ",distill" : "") << "\n";
}
// `logged` in that order: total, the terms, the discriminator, the pairs, distill.
void write_log_row(std::ostream& csv, int64_t step, const std::vector<double>& logged, bool d_updated, bool distill) {
  csv << step << ',' << logged[0];
  for (int k = 1; k <= kLossTerms; ++k) csv << ',' << float(logged[k]);
  csv << ',' << logged[kLossTerms + 1] << ',' << d_updated << ',' << int64_t(logged[kLossTerms + 2]);
  if (distill) csv << ',' << float(logged[kLossTerms + 3]);
  csv << '\n';
}

// The run's files on rank 0: log.csv (a row per step), the checkpoint and OUT/loss.png, redrawn
// with every checkpoint. The picture is a convenience: a failure to draw it is reported once and
// never stops training.
class RunFiles {
 public:
  RunFiles(const TrainOptions& o, bool distill, int64_t resumed_step)
      : root_(distributed::is_root()),
        distill_(distill),
        ckpt_path_(checkpoint_path(o.out)),
        csv_path_((fs::path(o.out) / "log.csv").string()),
        plot_path_((fs::path(o.out) / "loss.png").string()),
        saved_step_(o.resume ? resumed_step : 0) {
    if (root_) {
      csv_.open(csv_path_, o.resume ? std::ios::app : std::ios::trunc);
      AG_CHECK(csv_, "train: cannot write ", csv_path_);
    }
    if (root_ && !o.resume) write_log_header(csv_, distill_);
    csv_ << std::setprecision(9);
  }
  void row(int64_t step, const std::vector<double>& logged, bool d_updated) {
    if (root_) write_log_row(csv_, step, logged, d_updated, distill_);
  }
  void checkpoint(const nn::Checkpoint& c, int64_t step, std::ostream& log) {
    if (!root_) return;
    nn::save_checkpoint(ckpt_path_, c);
    saved_step_ = step;
    csv_.flush();
    if (std::string e = write_loss_plot(csv_path_, plot_path_); !e.empty() && !plot_failed_)
      log << "no loss plot: " << e << "\n", plot_failed_ = true;
  }
  void flush() { csv_.flush(); }
  // What is kept when a run stops on an error, for its message.
  std::string kept() const {
    return saved_step_ > 0 ? "the last checkpoint (" + ckpt_path_ + ", step " + std::to_string(saved_step_) + ") is kept"
                           : std::string("no checkpoint was written yet");
  }
  const std::string& log_file() const { return csv_path_; }

 private:
  bool root_, distill_;
  std::string ckpt_path_, csv_path_, plot_path_;
  int64_t saved_step_;
  std::ofstream csv_;  // rank 0's alone
  bool plot_failed_ = false;
};

// What the run is, said once at its start.
void log_run(const ModelConfig& config, const TrainOptions& o, Learner& l, const TrainingSet& set,
             const std::string& sampling, std::ostream& log) {
  log << "model " << config.describe() << "\n"
      << "parameters: " << l.model.parameter_count() << " (discriminator " << l.disc.parameter_count() << ")\n"
      << "training on " << set.characters.size() << " characters and " << set.clips.size() << " clips; batch "
      << o.batch << (o.shared_sample ? " windows of one clip and target, " : " independent windows of ")
      << config.window << " frames"
      << (o.mirror ? ", half of them mirrored left-right" : "") << "\noptions: " << sampling << "\n";
  if (distributed::size() > 1)
    log << "data-parallel over " << distributed::size() << " ranks: each computes its share of the batch of "
        << o.batch << " windows, the gradients are summed (MPI_Allreduce), every rank takes the same Adam step\n";
  log << std::flush;  // a log file shows it before the run ends
}

// Draws the samples of a step: a clip (mirrored half of the time), a target and windows of the
// clip, with the teacher's same windows under distillation.
struct Sampler {
  const data::Dataset& d;
  const TrainingSet& set;
  const std::vector<data::ClipData>& mirrored;
  const DistillTargets& teachers;
  const TrainOptions& o;
  int64_t window;

  Sample<float> draw(ag::Rng& rng, int64_t windows, bool& self) const {
    const size_t pick = rng.below(set.clips.size());
    const bool mirror = o.mirror && rng.uniform() < 0.5;
    const data::ClipData& clip = mirror ? mirrored[pick] : d.clips[set.clips[pick]];
    int target = clip.character;
    if (rng.uniform() >= o.self_fraction && set.characters.size() > 1) {
      do target = set.characters[rng.below(set.characters.size())];
      while (target == clip.character);
    }
    self = target == clip.character;
    Sample<float> s = sample_of(d.characters[clip.character], d.characters[target]);
    const Tensor<float>* teacher = o.weights.distill > 0 ? teachers.find(int(pick), mirror, target) : nullptr;
    draw_windows(clip, teacher, windows, window, rng, s.q_source, s.root_source, s.q_teacher);
    return s;
  }
};

// A step's whole batch as every rank draws it, so that the sampler's sequence is the same on all
// of them and a run resumes on any number of ranks; each then computes its share.
struct DrawnBatch {
  std::vector<Sample<float>> samples;
  int self_count = 0;
  BatchTotals totals;
};
DrawnBatch draw_batch(const Sampler& sampler, ag::Rng& rng, const TrainOptions& o) {
  DrawnBatch b;
  for (int64_t k = 0; k < (o.shared_sample ? 1 : o.batch); ++k) {
    bool self = false;
    b.samples.push_back(sampler.draw(rng, o.shared_sample ? o.batch : 1, self));
    b.self_count += self;
  }
  for (const Sample<float>& s : b.samples) {
    b.totals.windows += s.q_source.dim(0);
    if (s.q_teacher.defined()) b.totals.taught += s.q_source.dim(0);
  }
  return b;
}

// Whether each term can move the model: the gradient it sends into the network's output, logged
// at a run's first step.
void log_output_gradients(const LossTerms<float>& terms, const PreparedBatch<float>& prepared,
                          const std::vector<Sample<float>>& batch, const DrawnBatch& drawn, const TrainOptions& o,
                          nn::TemporalDiscriminator<float>* disc, std::ostream& log) {
  const std::array<double, LossWeights::kTerms> g = output_gradient_norms(terms.q_pred, prepared, batch, disc, o.weights);
  log << "gradient norms at the network's output, first step (" << drawn.self_count << " of " << drawn.samples.size()
      << " samples self-retargeting):";
  for (int k = 0; k < LossWeights::kTerms; ++k) log << (k ? ", " : " ") << kLossTermNames[k] << ' ' << g[k];
  if (o.weights.distill > 0) log << ", distill " << distill_gradient_norm(terms.q_pred, prepared, batch, o.weights.distill);
  log << "\n";
}

// The generator's step on this rank's share: forward, losses, backward, the gradients summed over
// the ranks, Adam. A non-finite output, loss or gradient would poison the weights and every later
// step, so the run stops before the optimiser moves, keeping the last checkpoint written.
struct GeneratorStep {
  LossTerms<float> terms;
  double allreduce_seconds = 0;
};
GeneratorStep generator_step(Learner& l, const std::vector<Sample<float>>& batch, const DrawnBatch& drawn,
                             const TrainOptions& o, bool first_of_run, RunFiles& files, std::ostream& log) {
  PreparedBatch<float> prepared;
  prepare_batch(batch, l.model.layout(), prepared);
  const auto stop_if_not_finite = [&](const std::string& what, double value) {
    if (std::isfinite(value)) return;
    files.flush();
    ag::fail("training stopped at step ", l.step + 1, ": ", what, " is ", value, "; the weights were not updated, and ",
             files.kept());
  };
  nn::TemporalDiscriminator<float>* disc = o.adversarial ? &l.disc : nullptr;
  const Tensor<float> q_pred = l.model.forward(prepared.in);
  stop_if_not_finite("the network's output (its squared norm)", squared_norm(q_pred.data(), q_pred.numel()));
  GeneratorStep out{prediction_loss(q_pred, prepared, batch, disc, o.weights, drawn.totals)};
  LossTerms<float>& terms = out.terms;
  if (first_of_run) log_output_gradients(terms, prepared, batch, drawn, o, disc, log);
  for (int k = 0; k < kLossTerms; ++k)
    stop_if_not_finite(std::string("the loss term '") + kLossTermNames[k] + "'", terms.values()[k]->item());
  stop_if_not_finite("the loss term 'distill'", terms.distill.item());
  stop_if_not_finite("the loss term 'total'", terms.total.item());
  terms.total.backward();
  out.allreduce_seconds = sum_gradients(l.model.named_parameters());
  for (const auto& [name, p] : l.model.named_parameters()) {
    if (p->has_grad())
      stop_if_not_finite("the gradient of " + name + " (its squared norm)", squared_norm(p->grad_data(), p->numel()));
  }
  l.adam_g.step();
  l.adam_g.zero_grad();
  return out;
}

// The logged terms: this rank's parts, summed over the ranks into the batch's means. In log.csv's
// order: total, the terms, the discriminator, the pairs, distill.
std::vector<double> logged_terms(LossTerms<float>& terms, const DiscriminatorStep& d_step) {
  std::vector<double> logged = {terms.total.item()};
  for (const Tensor<float>* term : terms.values()) logged.push_back(term->item());
  logged.insert(logged.end(), {d_step.loss, double(terms.dmi_pairs), terms.distill.item()});
  distributed::sum(logged);
  return logged;
}

}  // namespace

TrainResult train(const data::Dataset& dataset, const TrainOptions& o, std::ostream& log) {
  data::Dataset augmented;
  if (o.augment_bodies > 0) augmented = data::with_reproportioned(dataset, o.augment_bodies, o.augment_spread, o.seed, log);
  const data::Dataset& d = o.augment_bodies > 0 ? augmented : dataset;
  const ModelConfig config = training_config(o);
  const TrainingSet set = training_set(d, config.window);
  AG_CHECK(distributed::size() == 1 || !o.shared_sample, "train: --shared-sample draws one sample a step, which "
           "cannot be shared out over ", distributed::size(), " ranks; data-parallel training takes independent samples");
  AG_CHECK(o.batch >= distributed::size(), "train: a batch of ", o.batch, " windows cannot be shared out over ",
           distributed::size(), " ranks (give --batch at least the number of ranks)");
  const bool root = distributed::is_root();  // the rank that writes the log, the plot and the checkpoints
  fs::create_directories(o.out);
  ag::Rng init(o.seed);
  Learner l(config, o, init);
  const std::string sampling = sampling_description(o);
  const std::string ckpt_path = checkpoint_path(o.out);
  // A run killed while writing its checkpoint leaves the temporary file of that write behind.
  if (root)
    for (const std::string& f : nn::remove_stale_checkpoint_temps(ckpt_path))
      log << "removed " << f << ", the unfinished checkpoint write of a run that was stopped\n";
  if (o.resume) resume_learner(l, ckpt_path, config, sampling, log);
  log_run(config, o, l, set, sampling, log);

  const bool distill = o.weights.distill > 0;
  RunFiles files(o, distill, l.step);
  const auto checkpoint = [&] {
    if (root) files.checkpoint(learner_checkpoint(l, config, o, sampling, d.dir), l.step, log);
  };
  g_interrupted = false;
  auto previous_handler = std::signal(SIGINT, on_interrupt);
  ProgressBar bar(o.steps, "steps");
  TrainResult result;
  std::vector<double> recent;
  const uint64_t reseed_base = o.seed * 1000003ull;
  const nn::LrSchedule schedule{.kind = o.warmup > 0 ? nn::LrSchedule::Kind::warmup : nn::LrSchedule::Kind::constant,
                                .base_lr = o.lr,
                                .warmup_steps = o.warmup};
  const std::vector<data::ClipData> mirrored = o.mirror ? mirrored_clips(d, set) : std::vector<data::ClipData>{};
  const DistillTargets teachers = distill ? distillation_teachers(d, set, mirrored, o, log) : DistillTargets{};
  const Sampler sampler{d, set, mirrored, teachers, o, config.window};
  // A discriminator that scores some fake frame above the margin (a probability) still has work.
  const float margin_logit = float(std::log(o.disc_margin / (1 - o.disc_margin)));
  const bool parallel = distributed::size() > 1;
  // This rank's samples of each step's batch (all of them in a single process).
  const distributed::Share share = distributed::share_of(o.shared_sample ? 1 : o.batch);
  double allreduce_seconds = 0;
  bool interrupted = false;
  while (l.step < o.steps && !interrupted) {
    const DrawnBatch drawn = draw_batch(sampler, l.rng, o);
    const std::vector<Sample<float>> batch(drawn.samples.begin() + share.first,
                                           drawn.samples.begin() + share.first + share.count);
    const double lr = schedule.lr_at(l.step);
    l.adam_g.set_lr(lr);
    l.adam_d.set_lr(lr);
    // Dropout differs per rank (its own windows); one process keeps the seeds it always had.
    l.model.reseed(reseed_base + uint64_t(l.step) +
                   (parallel ? uint64_t(distributed::rank()) * 0x9E3779B97F4A7C15ull : 0));
    GeneratorStep g = generator_step(l, batch, drawn, o, result.steps_done == 0 && !o.resume, files, log);
    const DiscriminatorStep d_step = o.adversarial && l.step % o.disc_every == 0
                                         ? discriminator_step(l, batch, g.terms.q_pred, drawn.totals.windows, margin_logit)
                                         : DiscriminatorStep{};
    allreduce_seconds += g.allreduce_seconds + d_step.allreduce_seconds;
    ++l.step;
    const std::vector<double> logged = logged_terms(g.terms, d_step);
    const double total = logged[0];
    if (result.steps_done == 0) result.first_loss = total;
    recent.push_back(total);
    if (recent.size() > 10) recent.erase(recent.begin());
    ++result.steps_done;
    files.row(l.step, logged, d_step.updated);
    if (o.progress && root) {
      std::ostringstream text;
      text << std::setprecision(4) << "loss " << total << " rec " << float(logged[1]) << " dmi " << float(logged[2])
           << " adv " << float(logged[3]);
      bar.update(l.step, text.str());
    }
    if (o.checkpoint_every > 0 && l.step % o.checkpoint_every == 0) checkpoint();
    // Every rank stops at the same step when one of them was interrupted (Ctrl-C reaches all).
    interrupted = distributed::max(g_interrupted ? 1.0 : 0.0) > 0;
  }
  std::signal(SIGINT, previous_handler);
  checkpoint();
  if (o.progress && root) bar.finish();
  result.interrupted = interrupted;
  if (parallel && result.steps_done > 0)
    log << "allreduce of the gradients: " << 1e3 * allreduce_seconds / double(result.steps_done) << " ms per step on rank "
        << distributed::rank() << "\n";
  result.checkpoint = ckpt_path;
  double sum = 0;
  for (double v : recent) sum += v;
  result.last_loss = recent.empty() ? 0 : sum / double(recent.size());
  log << (result.interrupted ? "interrupted at step " : "finished at step ") << l.step << "; checkpoint " << ckpt_path
      << ", losses " << files.log_file() << "\n";
  return result;
}

}  // namespace meshret::train
