#include "train/evaluation.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>
#include <sstream>
#include <tuple>

#include "files/atomic_file.h"
#include "formats/bvh_file.h"
#include "meshret/retarget.h"
#include "train/distributed.h"
#include "train/peer_outputs.h"
#include "train/progress.h"

namespace meshret::train {

namespace fs = std::filesystem;

namespace {

const char* kOverall = "mean of all";

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

// The first max_frames frames (all of them when max_frames <= 0).
geo::MixamoClip truncated(const geo::MixamoClip& c, int max_frames) {
  return max_frames > 0 ? geo::clip_frames(c, 0, max_frames) : c;
}

// Written beside `path`, then renamed over it, so that a reader never sees half a file.
void write_table_file(const std::string& path, const std::string& text) {
  const std::string error = files::write_file_atomically(path, text);
  AG_CHECK(error.empty(), "eval: ", error);
}

// The averaged metrics (the pair counts are summed instead).
constexpr int kMeans = 12;
std::array<double*, kMeans> averaged(RetargetMetrics& m) {
  return {&m.mse,
          &m.mse_local,
          &m.shift_local,
          &m.contact,
          &m.contact_2r,
          &m.contact_2r_height,
          &m.penetration,
          &m.source_penetration,
          &m.foot_skating,
          &m.foot_skating_per_foot[0],
          &m.foot_skating_per_foot[1],
          &m.floor_penetration};
}

// "R2ET*" for a method with rows measured against the ground truth (see the footnote).
std::string method_label(const std::vector<EvalRow>& rows, const std::string& method) {
  for (const EvalRow& r : rows)
    if (r.method == method && r.reference != "source") return method + "*";
  return method;
}

void print_means(const std::vector<EvalRow>& rows, const std::string& group, std::ostream& out) {
  size_t width = 10;
  for (const EvalRow& r : rows) width = std::max(width, r.method.size() + 3);
  out << std::left << std::setw(30) << group << std::setw(int(width)) << "method" << std::right << std::setw(7)
      << "clips" << std::setw(11) << "MSE" << std::setw(11) << "MSE local" << std::setw(11) << "shift" << std::setw(9)
      << "contact" << std::setw(7) << "close" << std::setw(12) << "contact 2R" << std::setw(8) << "pen %"
      << std::setw(10) << "source %" << std::setw(9) << "skate" << std::setw(10) << "floor" << "\n";
  out << std::fixed;
  for (const MethodMean& mean : method_means(rows, group)) {
    const RetargetMetrics& m = mean.metrics;
    out << std::left << std::setw(30) << mean.split << std::setw(int(width)) << method_label(rows, mean.method)
        << std::right << std::setw(7) << mean.rows << std::setprecision(5) << std::setw(11) << m.mse << std::setw(11)
        << m.mse_local << std::setw(11) << m.shift_local << std::setprecision(3) << std::setw(9) << m.contact
        << std::setw(7) << m.contact_pairs << std::setw(12) << m.contact_2r << std::setprecision(2) << std::setw(8)
        << m.penetration << std::setw(10) << m.source_penetration << std::setprecision(4) << std::setw(9)
        << m.foot_skating << std::setprecision(5) << std::setw(10) << m.floor_penetration << "\n";
  }
  out.unsetf(std::ios::fixed);
}

// Each method's means over Copy's on the same rows, per group: the numbers the goals are stated in.
void print_ratios(const std::vector<EvalRow>& rows, const std::string& group, std::ostream& out) {
  const std::vector<MethodMean> means = method_means(rows, group);
  std::map<std::string, const RetargetMetrics*> copy;  // per group
  for (const MethodMean& m : means)
    if (m.method == "Copy") copy[m.split] = &m.metrics;
  bool header = false;
  const auto ratio = [](double a, double b) { return b > 0 ? a / b : NAN; };
  for (const MethodMean& mean : means) {
    if (mean.method == "Copy" || !copy.count(mean.split)) continue;
    if (!header) {
      out << "\nagainst Copy on the same triples (each mean over Copy's):\n"
          << std::left << std::setw(30) << group << std::setw(18) << "method" << std::right << std::setw(11)
          << "MSE local" << std::setw(9) << "contact" << std::setw(12) << "contact 2R" << std::setw(8) << "pen"
          << std::setw(9) << "skate" << std::setw(9) << "floor" << "\n";
      header = true;
    }
    const RetargetMetrics &m = mean.metrics, &c = *copy.at(mean.split);
    const auto cell = [&](int w, double v) {
      std::ostringstream text;
      text << std::fixed << std::setprecision(2) << v << "x";
      out << std::setw(w) << (std::isnan(v) ? std::string("-") : text.str());
    };
    out << std::left << std::setw(30) << mean.split << std::setw(18) << method_label(rows, mean.method) << std::right;
    cell(11, ratio(m.mse_local, c.mse_local));
    cell(9, ratio(m.contact, c.contact));
    cell(12, ratio(m.contact_2r, c.contact_2r));
    cell(8, ratio(m.penetration, c.penetration));
    cell(9, ratio(m.foot_skating, c.foot_skating));
    cell(9, ratio(m.floor_penetration, c.floor_penetration));
    out << "\n";
  }
}

nlohmann::json metrics_json(const RetargetMetrics& m) {
  return {{"mse", m.mse},
          {"mse_local", m.mse_local},
          {"shift_local", m.shift_local},
          {"contact", m.contact},
          {"contact_pairs", m.contact_pairs},
          {"contact_2r", m.contact_2r},
          {"contact_2r_height", m.contact_2r_height},
          {"contact_2r_pairs", m.contact_2r_pairs},
          {"penetration", m.penetration},
          {"source_penetration", m.source_penetration},
          {"foot_skating", m.foot_skating},
          {"foot_skating_left", m.foot_skating_per_foot[0]},
          {"foot_skating_right", m.foot_skating_per_foot[1]},
          {"foot_contact_frames", m.foot_contact_frames},
          {"floor_penetration", m.floor_penetration}};
}

nlohmann::json means_json(const std::vector<EvalRow>& rows) {
  nlohmann::json out = nlohmann::json::array();
  for (const MethodMean& mean : method_means(rows)) {
    nlohmann::json j = {{"split", mean.split}, {"method", mean.method}, {"rows", mean.rows}};
    j.update(metrics_json(mean.metrics));
    out.push_back(j);
  }
  return out;
}

}  // namespace

std::string split_of(const data::Dataset& d, const std::string& target, const std::string& clip) {
  if (d.split.empty()) return "all";
  const bool seen_char = contains(d.split.train_characters, target);
  const bool seen_clip = d.split.train_clips.empty() || contains(d.split.train_clips, clip);
  return std::string(seen_char ? "seen" : "unseen") + " char / " + (seen_clip ? "seen" : "unseen") + " motion";
}

bool split_wanted(const std::string& option, const std::string& split) {
  const bool unseen = split.find("unseen") != std::string::npos;
  if (option == "test") return unseen || split == "all";
  if (option == "train") return !unseen;
  return true;
}

std::string ground_truth_file(const data::Dataset& d, const std::string& a, const std::string& b,
                              const std::string& clip) {
  fs::path gt = fs::path(d.dir) / "ground_truth" / (a + "__" + b) / (clip + ".bvh");
  if (!fs::exists(gt)) gt = fs::path(d.dir) / "motions" / b / (clip + ".bvh");
  return fs::exists(gt) ? gt.string() : "";
}

namespace {

// Rows as JSON text and back, to gather them from the ranks (NaN, which JSON lacks, as null).
nlohmann::json number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }
double number(const nlohmann::json& j) { return j.is_null() ? NAN : j.get<double>(); }

nlohmann::json row_record(const EvalRow& r, size_t job) {
  const RetargetMetrics& m = r.metrics;
  return {{"job", job},
          {"text", {r.method, r.source, r.target, r.clip, r.split, r.reference}},
          {"in_dataset", r.source_in_dataset},
          {"frames", r.frames},
          {"counts", {m.contact_pairs, m.contact_2r_pairs, m.foot_contact_frames}},
          {"values",
           {number(m.mse), number(m.mse_local), number(m.shift_local), number(m.contact), number(m.contact_2r),
            number(m.contact_2r_height), number(m.penetration), number(m.source_penetration), number(m.foot_skating),
            number(m.foot_skating_per_foot[0]), number(m.foot_skating_per_foot[1]), number(m.floor_penetration)}}};
}

EvalRow row_of_record(const nlohmann::json& j) {
  EvalRow r;
  const auto& t = j.at("text");
  r.method = t[0], r.source = t[1], r.target = t[2], r.clip = t[3], r.split = t[4], r.reference = t[5];
  r.source_in_dataset = j.at("in_dataset");
  r.frames = j.at("frames");
  RetargetMetrics& m = r.metrics;
  const auto& c = j.at("counts");
  m.contact_pairs = c[0], m.contact_2r_pairs = c[1], m.foot_contact_frames = c[2];
  double* values[] = {&m.mse,         &m.mse_local,          &m.shift_local,          &m.contact,
                      &m.contact_2r,  &m.contact_2r_height,  &m.penetration,          &m.source_penetration,
                      &m.foot_skating, &m.foot_skating_per_foot[0], &m.foot_skating_per_foot[1], &m.floor_penetration};
  for (size_t k = 0; k < std::size(values); ++k) *values[k] = number(j.at("values")[k]);
  return r;
}

// Every rank's rows at rank 0, in the order of their jobs (one process's order).
std::vector<EvalRow> gathered_rows(const std::vector<EvalRow>& mine, const std::vector<size_t>& jobs) {
  nlohmann::json records = nlohmann::json::array();
  for (size_t k = 0; k < mine.size(); ++k) records.push_back(row_record(mine[k], jobs[k]));
  std::vector<std::pair<size_t, EvalRow>> all;
  for (const std::string& text : distributed::gather_at_root(records.dump()))
    for (const nlohmann::json& j : nlohmann::json::parse(text)) all.push_back({j.at("job").get<size_t>(), row_of_record(j)});
  std::stable_sort(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<EvalRow> rows;
  for (auto& [job, row] : all) rows.push_back(std::move(row));
  return rows;
}

}  // namespace

std::vector<EvalRow> evaluate_dataset(const data::Dataset& d, MeshRetModel<float>* model, const EvalOptions& o,
                                      std::ostream& log) {
  struct Job {
    int clip, target;
    std::string gt_file;
  };
  const bool listed = !o.targets.empty();
  for (const std::vector<std::string>* names : {&o.targets, &o.sources})
    for (const std::string& name : *names)
      AG_CHECK(d.find_character(name) >= 0, "eval: no character '", name, "' in ", d.dir);
  for (const std::string& name : o.clips) {
    bool found = false;
    for (const data::ClipData& c : d.clips) found = found || c.name == name;
    AG_CHECK(found, "eval: no clip '", name, "' in ", d.dir);
  }
  std::vector<Job> jobs;
  for (size_t c = 0; c < d.clips.size(); ++c)
    for (size_t t = 0; t < d.characters.size(); ++t) {
      const data::ClipData& clip = d.clips[c];
      if (int(t) == clip.character) continue;
      const std::string a = d.characters[clip.character].name, b = d.characters[t].name;
      if (!o.sources.empty() && !contains(o.sources, a)) continue;
      if (!o.clips.empty() && !contains(o.clips, clip.name)) continue;
      if (listed ? !contains(o.targets, b) : !split_wanted(o.split, split_of(d, b, clip.name))) continue;
      const std::string gt = ground_truth_file(d, a, b, clip.name);
      if (listed || !gt.empty()) jobs.push_back({int(c), int(t), gt});
    }
  if (listed)
    log << "evaluating " << jobs.size() << " source/target/clip triples (every clip onto the listed targets)\n";
  else
    log << "evaluating " << jobs.size() << " source/target/clip triples (" << o.split << " split)\n";
  std::vector<EvalRow> rows;
  std::vector<size_t> job_of_row;  // which job made each row, to put the ranks' rows in order
  // Under MPI every rank takes every size()-th triple, and rank 0 gathers the rows; its bar
  // counts its own share.
  const int rank = distributed::rank(), ranks = distributed::size();
  ProgressBar bar(int64_t((jobs.size() + size_t(ranks) - 1 - size_t(rank)) / size_t(ranks)), "clips");
  int64_t done = 0;
  for (size_t j = size_t(rank); j < jobs.size(); j += size_t(ranks)) {
    const Job& job = jobs[j];
    const data::ClipData& clip = d.clips[job.clip];
    const PreparedCharacter &a = d.characters[clip.character], &b = d.characters[job.target];
    geo::MixamoClip truth;
    bool has_truth = !job.gt_file.empty();
    if (has_truth) {
      try {
        truth = resample_clip(load_clip(job.gt_file), 30);
      } catch (const std::exception& e) {
        log << "  skipped " << job.gt_file << ": " << e.what() << "\n";
        continue;
      }
      // Not the same motion frame for frame (compared before --frames cuts both): no ground
      // truth, and without listed targets no row.
      has_truth = truth.frame_count() == clip.clip.frame_count();
      if (!has_truth && !listed) continue;
      if (has_truth) truth = truncated(truth, o.max_frames);
    }
    geo::MixamoClip input = truncated(clip.clip, o.max_frames);
    input.skeleton = a.character.skeleton;  // the input plays on its character
    const std::string split = split_of(d, b.name, clip.name);
    std::vector<std::pair<std::string, geo::MixamoClip>> results{
        {"Copy", copy_retarget(input, a.character, b.character)}};
    if (model) {
      RetargetOptions alone = o.refine;  // its model guard (model_shift_cap), no refinement
      alone.model = model;
      alone.refine = 0;
      results.push_back({"MeshRet", retarget_clip(a, b, input, alone)});
    }
    if (o.refine.refine > 0) {
      RetargetOptions ro = o.refine;
      results.push_back({"Copy+refine", retarget_clip(a, b, input, ro)});
      ro.model = model;
      if (model && o.refine_model) results.push_back({"MeshRet+refine", retarget_clip(a, b, input, ro)});
    }
    std::optional<double> source_penetration;
    for (auto& [method, result] : results) {
      EvalRow row{method, a.name, b.name, clip.name, split, {}};
      row.metrics = evaluate_retarget(subject_of(a), subject_of(b), input, result,
                                      has_truth ? &truth : nullptr, 20, source_penetration);
      row.metrics.shift_local = local_shift(b.character, result, results.front().second);
      row.frames = input.frame_count();
      source_penetration = row.metrics.source_penetration;
      rows.push_back(row);
      job_of_row.push_back(j);
      if (!o.out_dir.empty()) {
        const fs::path dir = fs::path(o.out_dir) / method / (a.name + "__" + b.name);
        fs::create_directories(dir);
        const std::string error =
            geo::write_bvh((dir / (clip.name + ".bvh")).string(),
                           geo::make_bvh(b.character.skeleton, result.Q, result.root, result.frame_time));
        AG_CHECK(error.empty(), "eval --out: ", error);
      }
    }
    if (distributed::is_root()) bar.update(++done, a.name + " -> " + b.name + " " + clip.name);
  }
  if (!jobs.empty() && distributed::is_root()) bar.finish();
  if (ranks > 1) {
    rows = gathered_rows(rows, job_of_row);
    if (!distributed::is_root()) return rows;  // empty: rank 0 has the table
  }

  if (!o.peers || !fs::is_directory(fs::path(d.dir) / "peers")) return rows;
  const PeerSearch search = find_peer_outputs(d);
  // Peer files that cannot be used are said when every peer is wanted; with --targets, --sources
  // or --clips most of them are outside the choice anyway.
  const bool filtered = listed || !o.sources.empty() || !o.clips.empty();
  if (!filtered)
    for (const std::string& s : search.skipped) log << "  skipped peer " << s << "\n";
  int outside = 0;
  for (const PeerOutput& peer : search.peers) {
    // A peer's source may be a character the dataset lacks; --sources keeps only the listed ones.
    const bool filtered_out = (listed && !contains(o.targets, peer.target)) ||
                              (!o.sources.empty() && !contains(o.sources, peer.source)) ||
                              (!o.clips.empty() && !contains(o.clips, peer.clip));
    if (filtered_out) continue;
    if (!listed && !split_wanted(o.split, split_of(d, peer.target, peer.clip))) {
      ++outside;
      continue;
    }
    try {
      rows.push_back(evaluate_peer_output(d, peer, o, log));
      log << "  peer " << peer.method << ": " << peer.source << " -> " << peer.target << " " << peer.clip << "\n";
    } catch (const std::exception& e) {
      log << "  skipped peer " << e.what() << "\n";
    }
  }
  if (outside) log << "  " << outside << " peer outputs are outside the " << o.split << " split\n";
  return rows;
}

std::vector<MethodMean> method_means(const std::vector<EvalRow>& rows, const std::string& group) {
  AG_CHECK(group == "split" || group == "target", "eval: the means are taken per split or per target, not '", group, "'");
  // Keyed (overall?, group, method): the overall means come last. Each metric is averaged over
  // the rows that have it (not NaN): the MSE needs a ground truth, the shift a Copy row.
  struct Sum {
    MethodMean mean;
    std::array<int, kMeans> counted{};
  };
  std::map<std::tuple<bool, std::string, std::string>, Sum> sums;
  for (const EvalRow& r : rows)
    for (const std::string& key : {group == "split" ? r.split : r.target, std::string(kOverall)}) {
      Sum& sum = sums[{key == kOverall, key, r.method}];
      MethodMean& s = sum.mean;
      if (s.rows == 0) {
        s.split = key;
        s.method = r.method;
        for (double* v : averaged(s.metrics)) *v = 0;
      }
      RetargetMetrics m = r.metrics;
      const auto from = averaged(m);
      const auto to = averaged(s.metrics);
      for (int k = 0; k < kMeans; ++k)
        if (!std::isnan(*from[k])) *to[k] += *from[k], ++sum.counted[size_t(k)];
      s.metrics.contact_pairs += m.contact_pairs;
      s.metrics.contact_2r_pairs += m.contact_2r_pairs;
      s.metrics.foot_contact_frames += m.foot_contact_frames;
      ++s.rows;
    }
  std::vector<MethodMean> out;
  for (auto& [key, sum] : sums) {
    MethodMean& s = sum.mean;
    const auto values = averaged(s.metrics);
    for (int k = 0; k < kMeans; ++k) {
      const int n = sum.counted[size_t(k)];
      *values[k] = n > 0 ? *values[k] / n : NAN;
    }
    out.push_back(s);
  }
  return out;
}

std::vector<EvalRow> rows_on_common_pairs(const std::vector<EvalRow>& rows) {
  using Pair = std::pair<std::string, std::string>;
  std::map<std::string, std::set<Pair>> pairs;  // per method
  for (const EvalRow& r : rows) pairs[r.method].insert({r.target, r.clip});
  std::set<Pair> common = pairs.empty() ? std::set<Pair>{} : pairs.begin()->second;
  for (const auto& [method, p] : pairs) {
    std::set<Pair> both;
    std::set_intersection(common.begin(), common.end(), p.begin(), p.end(), std::inserter(both, both.end()));
    common = both;
  }
  std::vector<EvalRow> out;
  for (const EvalRow& r : rows)
    if (common.count({r.target, r.clip})) out.push_back(r);
  return out;
}

void print_table(const std::vector<EvalRow>& rows, std::ostream& out, const std::string& group) {
  print_means(rows, group, out);
  print_ratios(rows, group, out);
  const std::vector<EvalRow> common = rows_on_common_pairs(rows);
  if (common.size() != rows.size()) {
    std::set<std::pair<std::string, std::string>> pairs;
    for (const EvalRow& r : common) pairs.insert({r.target, r.clip});
    out << "\nthe same on the " << pairs.size() << " (target, clip) pair" << (pairs.size() == 1 ? "" : "s")
        << " that every method has:\n";
    if (common.empty())
      out << "  (none)\n";
    else
      print_means(common, group, out);
  }
  std::vector<const EvalRow*> against_truth;
  for (const EvalRow& r : rows)
    if (r.reference != "source") against_truth.push_back(&r);
  if (against_truth.empty()) return;
  out << "\n* rows whose source clip is not in the dataset: their contact error and source % use the ground\n"
         "  truth on the target as the reference (contacts lost against the ground truth, the ground truth's\n"
         "  own penetration), not the source clip as Copy's do; compare their contact with Copy's only\n"
         "  loosely. Peer files are compared with the ground truth over their common length at 30 fps:\n";
  for (const EvalRow* r : against_truth)
    out << "  " << r->method << ": " << r->source << (r->source_in_dataset ? "" : " (not in the dataset)") << " -> "
        << r->target << ", " << r->clip << ", " << r->frames << " frames, " << r->split << "\n";
}

void write_csv(const std::vector<EvalRow>& rows, const std::string& path) {
  std::ostringstream f;
  f << "method,source,target,clip,split,mse,mse_local,shift_local,contact,contact_pairs,contact_2r,contact_2r_height,contact_2r_"
       "pairs,penetration,source_penetration,foot_skating,foot_skating_left,foot_skating_right,foot_contact_frames,floor_"
       "penetration,frames,source_in_dataset,reference\n";
  for (const EvalRow& r : rows) {
    const RetargetMetrics& m = r.metrics;
    f << r.method << ',' << r.source << ',' << r.target << ',' << r.clip << ',' << r.split << ',' << m.mse << ','
      << m.mse_local << ',' << m.shift_local << ',' << m.contact << ',' << m.contact_pairs << ',' << m.contact_2r << ',' << m.contact_2r_height
      << ',' << m.contact_2r_pairs << ',' << m.penetration
      << ',' << m.source_penetration << ',' << m.foot_skating << ',' << m.foot_skating_per_foot[0] << ','
      << m.foot_skating_per_foot[1] << ',' << m.foot_contact_frames << ',' << m.floor_penetration << ',' << r.frames << ',' << (r.source_in_dataset ? 1 : 0) << ',' << r.reference
      << '\n';
  }
  write_table_file(path, f.str());
}

void write_json(const std::vector<EvalRow>& rows, const std::string& path) {
  nlohmann::json j = {{"format", "meshret-eval"}, {"version", 4}};
  nlohmann::json& out_rows = j["rows"] = nlohmann::json::array();
  for (const EvalRow& r : rows) {
    nlohmann::json row = {{"method", r.method}, {"source", r.source},      {"source_in_dataset", r.source_in_dataset},
                          {"target", r.target}, {"clip", r.clip},          {"split", r.split},
                          {"frames", r.frames}, {"reference", r.reference}};
    row.update(metrics_json(r.metrics));
    out_rows.push_back(row);
  }
  j["means"] = means_json(rows);
  const std::vector<EvalRow> common = rows_on_common_pairs(rows);
  std::set<std::pair<std::string, std::string>> pairs;
  for (const EvalRow& r : common) pairs.insert({r.target, r.clip});
  j["common_pairs"] = nlohmann::json::array();
  for (const auto& [target, clip] : pairs) j["common_pairs"].push_back({{"target", target}, {"clip", clip}});
  j["common_means"] = means_json(common);
  write_table_file(path, j.dump(2) + "\n");
}

}  // namespace meshret::train
