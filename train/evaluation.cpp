#include "train/evaluation.h"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <ostream>

#include "geometry/bvh_file.h"
#include "train/progress.h"
#include "train/retarget.h"

namespace meshret::cli {

namespace fs = std::filesystem;

namespace {

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

std::string split_of(const data::Dataset& d, const std::string& target, const std::string& clip) {
  if (d.split.empty()) return "all";
  const bool seen_char = contains(d.split.train_characters, target);
  const bool seen_clip = d.split.train_clips.empty() || contains(d.split.train_clips, clip);
  return std::string(seen_char ? "seen" : "unseen") + " char / " + (seen_clip ? "seen" : "unseen") + " motion";
}

geo::MixamoClip truncated(const geo::MixamoClip& c, int max_frames) {
  if (max_frames <= 0 || c.frame_count() <= max_frames) return c;
  geo::MixamoClip out = c;
  out.Q.conservativeResize(max_frames * 22, 4);
  out.root.conservativeResize(max_frames, 3);
  return out;
}

}  // namespace

std::vector<EvalRow> evaluate_dataset(const data::Dataset& d, MeshRetModel<float>* model, const EvalOptions& o,
                                      std::ostream& log) {
  struct Job {
    int clip, target;
    std::string gt_file;
  };
  std::vector<Job> jobs;
  for (size_t c = 0; c < d.clips.size(); ++c)
    for (size_t t = 0; t < d.characters.size(); ++t) {
      const data::ClipData& clip = d.clips[c];
      if (int(t) == clip.character) continue;
      const std::string a = d.characters[clip.character].name, b = d.characters[t].name;
      const std::string split = split_of(d, b, clip.name);
      if (o.split == "test" && split.find("unseen") == std::string::npos && split != "all") continue;
      if (o.split == "train" && split.find("unseen") != std::string::npos) continue;
      fs::path gt = fs::path(d.dir) / "ground_truth" / (a + "__" + b) / (clip.name + ".bvh");
      if (!fs::exists(gt)) gt = fs::path(d.dir) / "motions" / b / (clip.name + ".bvh");
      if (!fs::exists(gt)) continue;
      jobs.push_back({int(c), int(t), gt.string()});
    }
  log << "evaluating " << jobs.size() << " source/target/clip triples (" << o.split << " split)\n";
  std::vector<EvalRow> rows;
  ProgressBar bar(int64_t(jobs.size()), "clips");
  int64_t done = 0;
  for (const Job& job : jobs) {
    const data::ClipData& clip = d.clips[job.clip];
    const data::CharacterData &a = d.characters[clip.character], &b = d.characters[job.target];
    geo::MixamoClip truth;
    try {
      truth = resample_clip(load_clip(job.gt_file), 30);
    } catch (const std::exception& e) {
      log << "  skipped " << job.gt_file << ": " << e.what() << "\n";
      continue;
    }
    // Not the same motion frame for frame (compared before --frames cuts both).
    if (truth.frame_count() != clip.clip.frame_count()) continue;
    truth = truncated(truth, o.max_frames);
    geo::MixamoClip input = truncated(clip.clip, o.max_frames);
    input.skeleton = a.character.skeleton;                     // the input plays on its character
    const std::string split = split_of(d, b.name, clip.name);
    std::vector<std::pair<std::string, geo::MixamoClip>> results{
        {"Copy", copy_retarget(input, a.character, b.character)}};
    if (model) results.push_back({"MeshRet", retarget_with_model(*model, a, b, input)});
    std::optional<double> source_penetration;
    for (auto& [method, result] : results) {
      EvalRow row{method, a.name, b.name, clip.name, split, {}};
      row.metrics = evaluate_retarget({&a.character, &a.sensors}, {&b.character, &b.sensors}, input, result, &truth, 20,
                                      source_penetration);
      source_penetration = row.metrics.source_penetration;
      rows.push_back(row);
      if (!o.out_dir.empty()) {
        const fs::path dir = fs::path(o.out_dir) / method / (a.name + "__" + b.name);
        fs::create_directories(dir);
        geo::write_bvh((dir / (clip.name + ".bvh")).string(),
                       geo::make_bvh(b.character.skeleton, result.Q, result.root, result.frame_time));
      }
    }
    bar.update(++done, a.name + " -> " + b.name + " " + clip.name);
  }
  if (!jobs.empty()) bar.finish();
  return rows;
}

void print_table(const std::vector<EvalRow>& rows, std::ostream& out) {
  // Means per (split, method) and per method over everything.
  struct Sum {
    double v[6] = {0, 0, 0, 0, 0, 0};
    int n = 0;
  };
  std::map<std::pair<std::string, std::string>, Sum> sums;
  for (const EvalRow& r : rows) {
    const RetargetMetrics& m = r.metrics;
    const double v[6] = {m.mse, m.mse_local, m.contact, m.contact_height, m.penetration, m.source_penetration};
    for (const std::string& split : {r.split, std::string("mean of all")}) {
      Sum& s = sums[{split, r.method}];
      for (int k = 0; k < 6; ++k) s.v[k] += v[k];
      ++s.n;
    }
  }
  out << std::left << std::setw(30) << "split" << std::setw(10) << "method" << std::right << std::setw(7) << "clips"
      << std::setw(11) << "MSE" << std::setw(11) << "MSE local" << std::setw(9) << "contact" << std::setw(11)
      << "contact/h" << std::setw(8) << "pen %" << std::setw(10) << "source %"
      << "\n";
  out << std::fixed;
  for (auto& [key, s] : sums) {
    out << std::left << std::setw(30) << key.first << std::setw(10) << key.second << std::right << std::setw(7) << s.n
        << std::setprecision(5) << std::setw(11) << s.v[0] / s.n << std::setw(11) << s.v[1] / s.n
        << std::setprecision(3) << std::setw(9) << s.v[2] / s.n << std::setprecision(5) << std::setw(11) << s.v[3] / s.n
        << std::setprecision(2) << std::setw(8) << s.v[4] / s.n << std::setw(10) << s.v[5] / s.n << "\n";
  }
  out.unsetf(std::ios::fixed);
}

void write_csv(const std::vector<EvalRow>& rows, const std::string& path) {
  std::ofstream f(path);
  AG_CHECK(f, "eval: cannot write ", path);
  f << "method,source,target,clip,split,mse,mse_local,contact,contact_height,contact_pairs,penetration,source_"
       "penetration\n";
  for (const EvalRow& r : rows) {
    const RetargetMetrics& m = r.metrics;
    f << r.method << ',' << r.source << ',' << r.target << ',' << r.clip << ',' << r.split << ',' << m.mse << ','
      << m.mse_local << ',' << m.contact << ',' << m.contact_height << ',' << m.contact_pairs << ',' << m.penetration
      << ',' << m.source_penetration << '\n';
  }
}

}  // namespace meshret::cli
