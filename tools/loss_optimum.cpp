// What the training losses reward, without a network: for source/target pairs of a dataset,
// the target rotations of one window are optimised directly (Adam on Q^_B, starting at Copy)
// under the generator loss without its adversarial term, and the window's contact error and
// penetration are printed for Copy and for that optimum. If the optimum of the losses does not
// beat Copy on the metrics, no network trained on those losses will; if it does, the gap to a
// trained model is the network's. With --model PRESET the same window is fitted through a freshly
// initialised network of that preset instead (Adam on its weights, dropout off): how far the
// network gets when it has to learn only this one window.
//
//   loss_optimum --data DIR [--pairs N] [--frames T] [--steps K] [--lr X] [--weights r,d,a,v,s,p]
//                [--clip NAME] [--model PRESET]
//
// Pairs: the clips in order, each onto another character than its performer (cycling through them).
#include <cstdio>
#include <memory>
#include <string>

#include "cli/args.h"
#include "geometry/rotation.h"
#include "meshret/evaluate.h"
#include "meshret/losses.h"
#include "meshret/model_config.h"
#include "meshret/sensors.h"
#include "nn/optim.h"
#include "train/dataset.h"

using namespace meshret;

namespace {

geo::MixamoClip clip_from_rot6d(const Tensor<float>& q6, const geo::MixamoClip& like) {
  geo::MixamoClip out = like;
  for (int64_t i = 0; i < q6.numel() / 6; ++i) {
    Eigen::Matrix<double, 6, 1> r;
    for (int k = 0; k < 6; ++k) r[k] = q6.data()[i * 6 + k];
    out.Q.row(i) = geo::quat_to_row(geo::matrix_to_quat(geo::rot6d_to_matrix(r))).transpose();
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  return cli::run_tool("loss_optimum", [&] {
    const cli::Args args(argc, argv, 1, {"data", "pairs", "frames", "steps", "lr", "clip", "model", "weights"}, {});
    if (args.help()) {
      std::printf(
          "loss_optimum --data DIR [--pairs N] [--frames T] [--steps K] [--lr X] [--weights r,d,a,v,s,p] [--clip NAME] "
          "[--model PRESET]\n");
      return 0;
    }
    const std::string dir = args.get("data"), only_clip = args.get("clip"), preset = args.get("model");
    const int pairs = int(args.integer("pairs", 6)), frames = int(args.integer("frames", 30)),
              steps = int(args.integer("steps", 200));
    const double lr = args.number("lr", 1e-2);
    LossWeights weights;
    if (args.has("weights")) {
      const std::string w = args.get("weights");
      std::array<double*, LossWeights::kTerms> v = weights.values();
      if (std::sscanf(w.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", v[0], v[1], v[2], v[3], v[4], v[5]) != 6)
        cli::usage_fail("--weights wants rec,dmi,adv,velocity,spine,pose (e.g. 1,5,1,1,200,5), not '", w, "'");
    }
    if (dir.empty()) cli::usage_fail("--data DIR is required");
    const data::Dataset d = data::load_dataset(dir);
    const ModelConfig config = ModelConfig::from_preset(preset.empty() ? "small" : preset);
    const DmiLayout layout = make_dmi_layout(default_sensor_coords(), config.pairs_per_part);
    std::printf("weights rec %.3g dmi %.3g velocity %.3g spine %.3g pose %.3g; %d Adam steps at lr %.3g on windows of %d "
                "frames, on %s\n",
                weights.rec, weights.dmi, weights.ee_velocity, weights.spine, weights.global_pose, steps, lr, frames,
                preset.empty() ? "the target rotations" : ("the weights of a " + preset + " network").c_str());
    std::printf("%-28s %-18s %9s %9s %9s %9s %8s %8s %9s %9s %9s\n", "clip", "target", "loss Copy", "loss opt",
                "dmi Copy", "dmi opt", "contact", "opt", "pen% Copy", "opt", "source");
    double sum_c[2] = {0, 0}, sum_p[3] = {0, 0, 0};
    int done = 0;
    for (size_t c = 0; c < d.clips.size() && done < pairs; ++c) {
      const data::ClipData& clip = d.clips[c];
      if (!only_clip.empty() && clip.name != only_clip) continue;
      if (clip.clip.frame_count() < frames) continue;
      const int n = int(d.characters.size());
      if (n < 2) break;
      const int target = (clip.character + 1 + done % (n - 1)) % n;  // never the performer
      const PreparedCharacter &a = d.characters[clip.character], &b = d.characters[target];
      const int start = (clip.clip.frame_count() - frames) / 2;
      Sample<float> s = sample_of(a, b);
      s.q_source = ag::reshape(ag::slice(clip.q6, 0, start, start + frames), {1, frames, kJoints, 6});
      s.root_source = Tensor<float>::empty({1, frames, 3});
      for (int t = 0; t < frames; ++t)
        for (int k = 0; k < 3; ++k) s.root_source.data()[t * 3 + k] = float(clip.clip.root(start + t, k));
      const std::vector<Sample<float>> batch{s};
      PreparedBatch<float> p;
      prepare_batch(batch, layout, p);

      // The variables: the target rotations themselves, or a fresh network's weights.
      std::unique_ptr<MeshRetModel<float>> model;
      Tensor<float> q = s.q_source.detach();
      std::vector<std::pair<std::string, Tensor<float>*>> variables{{"q", &q}};
      if (!preset.empty()) {
        ag::Rng init(1);
        model = std::make_unique<MeshRetModel<float>>(config, default_sensor_coords(), init);
        model->eval();
        variables = model->named_parameters();
      } else {
        q.set_requires_grad(true);
      }
      nn::Adam<float> adam(variables, nn::AdamOptions{.lr = lr});
      double loss_copy = 0, dmi_copy = 0, loss_opt = 0, dmi_opt = 0;
      for (int k = 0; k <= steps; ++k) {
        const Tensor<float> prediction = model ? model->forward(p.in) : q;
        LossTerms<float> terms = prediction_loss<float>(prediction, p, batch, nullptr, weights);
        if (k == 0) {
          const LossTerms<float> copy_terms = prediction_loss<float>(s.q_source, p, batch, nullptr, weights);
          loss_copy = copy_terms.total.item(), dmi_copy = copy_terms.dmi.item();
        }
        loss_opt = terms.total.item(), dmi_opt = terms.dmi.item();
        if (k == steps) {
          q = prediction.detach();
          break;
        }
        terms.total.backward();
        adam.step();
        adam.zero_grad();
      }
      const geo::MixamoClip source = geo::clip_frames(clip.clip, start, frames);
      geo::MixamoClip copy = copy_retarget(source, a.character, b.character);
      const geo::MixamoClip optimum = clip_from_rot6d(q.detach(), copy);
      const Subject sa = subject_of(a), sb = subject_of(b);
      const RetargetMetrics mc = evaluate_retarget(sa, sb, source, copy, nullptr);
      const RetargetMetrics mo = evaluate_retarget(sa, sb, source, optimum, nullptr, 20, mc.source_penetration);
      std::printf("%-28s %-18s %9.4f %9.4f %9.4f %9.4f %8.3f %8.3f %9.2f %9.2f %9.2f\n", clip.name.c_str(),
                  b.name.c_str(), loss_copy, loss_opt, dmi_copy, dmi_opt, mc.contact, mo.contact, mc.penetration,
                  mo.penetration, mc.source_penetration);
      std::fflush(stdout);
      sum_c[0] += mc.contact, sum_c[1] += mo.contact, sum_p[0] += mc.penetration, sum_p[1] += mo.penetration,
          sum_p[2] += mc.source_penetration;
      ++done;
    }
    if (done > 0)
      std::printf(
          "mean over %d pairs: contact Copy %.3f, optimum %.3f; penetration Copy %.2f %%, optimum %.2f %%, the source "
          "clips on their own characters %.2f %%\n",
          done, sum_c[0] / done, sum_c[1] / done, sum_p[0] / done, sum_p[1] / done, sum_p[2] / done);
    return 0;
  });
}
