#include "train/distill.h"

#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "nn/checkpoint.h"
#include "train/progress.h"

namespace meshret::train {

namespace {

std::string teacher_name(int pick, bool mirrored, int target) {
  return "teacher." + std::to_string(pick) + (mirrored ? ".mirrored." : ".") + std::to_string(target);
}

}  // namespace

const Tensor<float>* DistillTargets::find(int pick, bool mirrored, int target) const {
  const auto it = teachers_.find({pick, mirrored, target});
  return it == teachers_.end() ? nullptr : &it->second;
}

DistillTargets make_distill_targets(const data::Dataset& d, const std::vector<const data::ClipData*>& clips,
                                    const std::vector<const data::ClipData*>& mirrored,
                                    const std::vector<int>& characters, const RetargetOptions& refine,
                                    const std::string& teacher, const std::string& cache_path, std::ostream& log,
                                    bool progress) {
  AG_CHECK(!refine.model == teacher.empty(), "distill: a teacher model needs its description, and only then");
  AG_CHECK(mirrored.empty() || mirrored.size() == clips.size(), "distill: ", mirrored.size(), " mirrored clips for ",
           clips.size());
  AG_CHECK(refine.refine > 0, "distill: the teachers need refinement steps (got ", refine.refine, ")");
  struct Job {
    int pick;
    bool mirrored;
    int target;
  };
  std::vector<Job> jobs;
  std::ostringstream key;
  key << "refinement " << describe_refinement(refine) << "; data " << d.dir << "; clips";
  for (size_t i = 0; i < clips.size(); ++i)
    key << ' ' << clips[i]->name << ':' << clips[i]->clip.frame_count() << ':'
        << d.characters[size_t(clips[i]->character)].name;
  key << "; targets";
  // Names and sizes: a re-proportioned copy's name says which copy, not its proportions.
  for (int c : characters) {
    const geo::Character& b = d.characters[size_t(c)].character;
    key << ' ' << d.characters[size_t(c)].name << ':' << std::setprecision(17) << b.height << ':' << b.hip_height << ':'
        << b.V.sum();
  }
  key << "; mirrored " << !mirrored.empty();
  if (!teacher.empty()) key << "; teacher model " << teacher;  // absent for Copy+refine: old caches stay valid
  for (size_t i = 0; i < clips.size(); ++i)
    for (const bool m : {false, true}) {
      if (m && mirrored.empty()) continue;
      for (int c : characters)
        if (c != clips[i]->character) jobs.push_back({int(i), m, c});
    }
  DistillTargets out;
  out.key = key.str();
  if (std::filesystem::exists(cache_path)) {
    const nn::Checkpoint cache = nn::load_checkpoint(cache_path);
    if (cache.metadata.count("key") && cache.metadata.at("key") == out.key) {
      for (const Job& j : jobs) {
        const data::ClipData& clip = *(j.mirrored ? mirrored : clips)[size_t(j.pick)];
        out.teachers_[{j.pick, j.mirrored, j.target}] = cache.tensor<float>(
            teacher_name(j.pick, j.mirrored, j.target), ag::Shape{clip.clip.frame_count(), kJoints, 6});
      }
      log << "distillation: " << jobs.size() << " teachers read from " << cache_path << "\n";
      return out;
    }
    log << "distillation: " << cache_path << " was made with other settings or data; computing the teachers again\n";
  }
  int64_t frames = 0;
  for (const Job& j : jobs) frames += (j.mirrored ? mirrored : clips)[size_t(j.pick)]->clip.frame_count();
  log << "distillation: computing " << jobs.size() << " teachers (" << frames << " frames of " << (refine.model ? "model+refine" : "Copy+refine") << ", "
      << refine.refine << " steps per window)" << std::endl;
  ProgressBar bar(frames, "frames");
  int64_t done = 0;
  nn::Checkpoint cache;
  cache.metadata["kind"] = "meshret-distill-targets";
  cache.metadata["key"] = out.key;
  for (const Job& j : jobs) {
    const data::ClipData& clip = *(j.mirrored ? mirrored : clips)[size_t(j.pick)];
    const PreparedCharacter &a = d.characters[size_t(clip.character)], &b = d.characters[size_t(j.target)];
    geo::MixamoClip input = clip.clip;
    input.skeleton = a.character.skeleton;
    const Tensor<float> q6 = clip_rot6d(retarget_clip(a, b, input, refine));
    out.teachers_[{j.pick, j.mirrored, j.target}] = q6;
    cache.put(teacher_name(j.pick, j.mirrored, j.target), q6);
    done += clip.clip.frame_count();
    if (progress) bar.update(done, clip.name + (j.mirrored ? " mirrored" : "") + " on " + b.name);
  }
  if (progress) bar.finish();
  nn::save_checkpoint(cache_path, cache);
  log << "distillation: " << jobs.size() << " teachers written to " << cache_path << "\n";
  return out;
}

}  // namespace meshret::train
