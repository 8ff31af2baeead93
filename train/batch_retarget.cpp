#include "train/batch_retarget.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <sstream>

#include "files/atomic_file.h"
#include "files/input_file.h"
#include "meshret/evaluate.h"
#include "train/distributed.h"
#include "train/progress.h"

namespace meshret::train {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> sorted_files_of(const std::string& folder, bool (*wanted)(const std::string&)) {
  std::vector<std::string> found;
  for (const fs::directory_entry& e : fs::directory_iterator(folder))
    if (e.is_regular_file() && wanted(e.path().string())) found.push_back(e.path().string());
  std::sort(found.begin(), found.end());
  return found;
}

// What identifies an input file's content cheaply: its absolute path, size and modification time.
std::string file_identity(const std::string& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  const auto time = fs::last_write_time(path, ec).time_since_epoch().count();
  return fs::absolute(path).string() + " " + std::to_string(size) + " " + std::to_string(time);
}

// Output names are the files' stems; two inputs with one stem would write one file.
void check_unique_stems(const std::vector<std::string>& paths, const char* what) {
  std::map<std::string, std::string> seen;
  for (const std::string& p : paths) {
    const std::string stem = fs::path(p).stem().string();
    const auto [it, fresh] = seen.emplace(stem, p);
    AG_CHECK(fresh, "retarget: the ", what, " ", it->second, " and ", p, " would both be written as '", stem,
             "': rename one");
  }
}

std::string record_path(const std::string& output) { return output + ".meshret.json"; }

nlohmann::json row_numbers(const BatchRow& r) {
  return {{"frames", r.frames},
          {"seconds", r.seconds},
          {"penetration", r.penetration},
          {"source_penetration", r.source_penetration},
          {"contact", r.contact}};
}

// row_numbers read back (JSON has no NaN: nlohmann writes it as null).
void read_row_numbers(const nlohmann::json& j, BatchRow& r) {
  const auto number = [&](const char* name) { return j.at(name).is_null() ? NAN : j.at(name).get<double>(); };
  r.frames = j.at("frames").get<int64_t>();
  r.seconds = number("seconds"), r.penetration = number("penetration");
  r.source_penetration = number("source_penetration"), r.contact = number("contact");
}

// The earlier run's numbers for this output when it was written with the same key.
std::optional<BatchRow> up_to_date(const BatchRow& row, const std::string& key) {
  std::error_code ec;
  if (!fs::is_regular_file(row.output, ec)) return std::nullopt;
  std::ifstream in = files::open_input_file(record_path(row.output));
  if (!in) return std::nullopt;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.at("key").get<std::string>() != key) return std::nullopt;
    BatchRow kept = row;
    kept.status = "up to date";
    read_row_numbers(j, kept);
    return kept;
  } catch (const std::exception&) {
    return std::nullopt;  // an unreadable record: redo the clip
  }
}

void write_record(const BatchRow& row, const std::string& key) {
  nlohmann::json j = row_numbers(row);
  j["key"] = key;
  const std::string error = files::write_file_atomically(record_path(row.output), j.dump(2) + "\n");
  AG_CHECK(error.empty(), error);
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string quoted = "\"";
  for (char c : s) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

void write_summary(const std::string& out_dir, const BatchReport& report) {
  std::ostringstream csv;
  csv << "target,clip,status,frames,seconds,penetration_pct,source_penetration_pct,contact,output,reason\n";
  nlohmann::json rows = nlohmann::json::array();
  for (const BatchRow& r : report.rows) {
    const bool numbers = r.status != "failed";
    csv << csv_field(r.target) << ',' << csv_field(r.clip) << ',' << r.status << ',';
    if (numbers)
      csv << r.frames << ',' << r.seconds << ',' << r.penetration << ',' << r.source_penetration << ',' << r.contact;
    else
      csv << ",,,,";
    csv << ',' << csv_field(r.output) << ',' << csv_field(r.reason) << '\n';
    nlohmann::json j = {{"target", r.target}, {"clip", r.clip}, {"status", r.status}, {"output", r.output}};
    if (numbers) j.update(row_numbers(r));
    if (!r.reason.empty()) j["reason"] = r.reason;
    rows.push_back(j);
  }
  const nlohmann::json summary = {{"retargeted", report.retargeted},
                                  {"up_to_date", report.up_to_date},
                                  {"failed", report.failed},
                                  {"clips", rows}};
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"summary.csv", csv.str()},
                                   {"summary.json", summary.dump(2) + "\n"}}) {
    const std::string error = files::write_file_atomically((fs::path(out_dir) / name).string(), text);
    AG_CHECK(error.empty(), error);
  }
}

// One line of the log per clip: what happened to it, and its numbers or why it failed.
std::string row_line(const BatchRow& row) {
  std::ostringstream line;
  line << row.status << "  " << row.clip << " on " << row.target;
  if (row.status == "failed")
    line << ": " << row.reason;
  else
    line << ": " << row.frames << " frames, penetration " << row.penetration << " % (source "
         << row.source_penetration << " %), contact " << row.contact;
  line << "\n";
  return line.str();
}

// Every rank's rows at rank 0, in job order (one process's order); the other ranks get none.
std::vector<BatchRow> gathered_rows(const std::vector<BatchRow>& mine, const std::vector<size_t>& jobs) {
  nlohmann::json records = nlohmann::json::array();
  for (size_t k = 0; k < mine.size(); ++k) {
    const BatchRow& r = mine[k];
    nlohmann::json j = row_numbers(r);
    j.update({{"job", jobs[k]}, {"target", r.target}, {"clip", r.clip}, {"output", r.output},
              {"status", r.status}, {"reason", r.reason}});
    records.push_back(j);
  }
  std::vector<std::pair<size_t, BatchRow>> all;
  for (const std::string& text : distributed::gather_at_root(records.dump()))
    for (const nlohmann::json& j : nlohmann::json::parse(text)) {
      BatchRow r;
      r.target = j.at("target"), r.clip = j.at("clip"), r.output = j.at("output");
      r.status = j.at("status"), r.reason = j.at("reason");
      read_row_numbers(j, r);
      all.push_back({j.at("job").get<size_t>(), std::move(r)});
    }
  std::sort(all.begin(), all.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<BatchRow> rows;
  for (auto& [job, row] : all) rows.push_back(std::move(row));
  return rows;
}

}  // namespace

std::vector<std::string> motion_files(const std::string& file_or_folder) {
  std::error_code ec;
  if (!fs::is_directory(file_or_folder, ec)) return {file_or_folder};
  std::vector<std::string> found = sorted_files_of(file_or_folder, geo::is_motion_file);
  AG_CHECK(!found.empty(), file_or_folder, ": no motion files in this folder (.bvh, .fbx, .dae, .glb, .gltf)");
  return found;
}

std::vector<std::string> character_files(const std::string& list_or_folder) {
  std::error_code ec;
  if (fs::is_directory(list_or_folder, ec)) {
    std::vector<std::string> found = sorted_files_of(list_or_folder, geo::is_character_file);
    AG_CHECK(!found.empty(), list_or_folder, ": no character files in this folder (.npz, .glb, .gltf, .obj, .fbx)");
    return found;
  }
  std::vector<std::string> list;
  std::stringstream in(list_or_folder);
  for (std::string item; std::getline(in, item, ',');)
    if (!item.empty()) list.push_back(item);
  AG_CHECK(!list.empty(), "--target names no character file");
  return list;
}

BatchReport retarget_batch(const PreparedCharacter& source, const geo::CharacterReadOptions& source_read,
                           const std::vector<std::string>& clips, const std::vector<std::string>& targets,
                           const geo::CharacterReadOptions& target_read, const BatchOptions& options,
                           std::ostream& log) {
  check_unique_stems(clips, "clips");
  check_unique_stems(targets, "characters");
  std::string shared_key = options.settings + "\noutput " + options.extension;
  for (const std::string& f : options.inputs) shared_key += "\ninput " + file_identity(f);

  // Clips are read once for all targets; one that cannot be read fails on every target.
  struct Clip {
    std::string path, name, error;
    geo::MixamoClip clip;
  };
  std::vector<Clip> loaded;
  for (const std::string& path : clips) {
    Clip c{path, fs::path(path).stem().string(), "", {}};
    try {
      c.clip = load_clip(path, nullptr, source_read.joint_map);
      c.clip.skeleton = source.character.skeleton;
    } catch (const std::exception& e) {
      c.error = e.what();
    }
    loaded.push_back(std::move(c));
  }

  // Job j is clip j % clips onto target j / clips (targets outer, clips inner). Under mpirun
  // every rank takes every size()-th job and writes its outputs; rank 0 gathers the rows, prints
  // them in job order (one process prints each as it is done) and writes the summary.
  const int rank = distributed::rank(), ranks = distributed::size();
  const size_t job_count = targets.size() * loaded.size();
  const Subject source_subject = subject_of(source);
  std::map<std::string, double> source_penetration;  // by clip: the same on every target
  std::vector<BatchRow> mine;
  std::vector<size_t> job_of_mine;
  ProgressBar bar(int64_t((job_count + size_t(ranks) - 1 - size_t(rank)) / size_t(ranks)), "clips");
  const bool progress = options.progress && distributed::is_root();
  int64_t done = 0;
  std::optional<PreparedCharacter> target;
  std::string target_error;
  size_t target_index = targets.size();  // the one `target` holds
  for (size_t j = size_t(rank); j < job_count; j += size_t(ranks)) {
    const Clip& c = loaded[j % loaded.size()];
    const std::string& target_path = targets[j / loaded.size()];
    const std::string target_name = fs::path(target_path).stem().string();
    const fs::path folder = fs::path(options.out_dir) / target_name;
    if (j / loaded.size() != target_index) {
      target_index = j / loaded.size();
      target.reset(), target_error.clear();
      try {
        target = data::load_character(target_path, target_read);
        fs::create_directories(folder);
      } catch (const std::exception& e) {
        target_error = e.what();
      }
    }
    if (progress) bar.update(done, c.name + " on " + target_name);
    BatchRow row;
    row.target = target_name, row.clip = c.name;
    row.output = (folder / (c.name + options.extension)).string();
    const std::string key = shared_key + "\nclip " + file_identity(c.path) + "\ntarget " + file_identity(target_path);
    try {
      AG_CHECK(target_error.empty(), target_error);
      AG_CHECK(c.error.empty(), c.error);
      if (std::optional<BatchRow> kept = up_to_date(row, key)) {
        row = *kept;
      } else {
        const auto start = std::chrono::steady_clock::now();
        const geo::MixamoClip result = retarget_or_copy(source, *target, c.clip, options.retarget);
        row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        row.frames = result.frame_count();
        const Subject target_subject = subject_of(*target);
        const auto known = source_penetration.find(c.name);
        const RetargetMetrics m =
            evaluate_retarget(source_subject, target_subject, c.clip, result, nullptr, 20,
                              known == source_penetration.end() ? std::nullopt : std::optional(known->second));
        source_penetration[c.name] = m.source_penetration;
        row.penetration = m.penetration, row.source_penetration = m.source_penetration, row.contact = m.contact;
        write_on_file_rig(row.output, *target, result);
        write_record(row, key);  // after the output: a crash in between only redoes the clip
        row.status = "retargeted";
      }
    } catch (const std::exception& e) {
      row.status = "failed", row.reason = e.what(), row.output.clear();
    }
    ++done;
    if (ranks == 1) log << row_line(row);
    mine.push_back(std::move(row));
    job_of_mine.push_back(j);
  }
  if (progress) bar.finish();

  BatchReport report;
  report.rows = ranks > 1 ? gathered_rows(mine, job_of_mine) : std::move(mine);
  for (const BatchRow& row : report.rows) {
    if (ranks > 1) log << row_line(row);
    (row.status == "failed" ? report.failed : row.status == "up to date" ? report.up_to_date : report.retargeted)++;
  }
  if (distributed::is_root()) write_summary(options.out_dir, report);
  // Every rank returns rank 0's counts, so that all of them exit with the same status.
  std::vector<double> counts{double(report.retargeted), double(report.up_to_date), double(report.failed)};
  distributed::sum(counts);
  report.retargeted = int(counts[0]), report.up_to_date = int(counts[1]), report.failed = int(counts[2]);
  return report;
}

}  // namespace meshret::train
