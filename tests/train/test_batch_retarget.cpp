// `meshret retarget` over a folder of clips and several targets (train/batch_retarget.h): the
// outputs, a bad file reported and skipped, the summary, and a rerun that keeps what is up to date.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "formats/bvh_file.h"
#include "meshret/evaluate.h"
#include "tests/train/run_command.h"
#include "tests/train/synthetic_pair.h"
#include "train/batch_retarget.h"

using namespace meshret;
namespace fs = std::filesystem;
using meshret_test::run;

namespace {

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("retarget a folder of clips onto two characters, skip a broken file, resume") {
  const fs::path root = fs::path(MESHRET_TEST_TMP) / "batch";
  fs::remove_all(root);
  const fs::path clips = root / "clips", out = root / "out";
  fs::create_directories(clips);
  const PreparedCharacter thin = meshret_test::generated(synth::BodyType::Thin, 100, "BatchThin");
  const PreparedCharacter obese = meshret_test::generated(synth::BodyType::Obese, 101, "BatchObese");
  const geo::MixamoClip belly = meshret_test::hands_on_belly(thin, 1);
  write_clip((clips / "belly.bvh").string(), thin.character, belly);
  write_clip((clips / "short.bvh").string(), thin.character, geo::clip_frames(belly, 0, 12));
  std::ofstream(clips / "broken.bvh") << "HIERARCHY\nROOT Hips\n{\n";
  std::ofstream(clips / "notes.txt") << "not a clip: ignored\n";

  const std::vector<std::string> args = {"retarget", "--method", "copy", "--refine", "0", "--source", thin.file,
                                         "--target", obese.file + "," + thin.file, "--motion", clips.string(),
                                         "--out", out.string()};
  std::string printed;
  CHECK(run(cli::run_retarget_command, args, printed) == 1);  // one clip failed
  CHECK(printed.find("4 retargeted, 0 up to date (kept), 2 failed") != std::string::npos);
  CHECK(count(printed, "broken.bvh:") == 2);  // reported with its file and place, on both targets

  // The outputs, on each target's skeleton, with the input's frames.
  for (const char* target : {"BatchObese", "BatchThin"}) {
    const geo::BvhReadResult r = geo::read_bvh((out / target / "belly.bvh").string());
    REQUIRE_MESSAGE(r.ok(), r.error);
    CHECK(r.bvh.frame_count() == belly.frame_count());
    CHECK(geo::read_bvh((out / target / "short.bvh").string()).bvh.frame_count() == 12);
    CHECK_FALSE(fs::exists(out / target / "broken.bvh"));
  }

  // The summary: every (target, clip), failures with their reason, and the numbers that
  // evaluate_retarget gives for the same Copy (the belly clip sinks into the obese body).
  const std::vector<std::string> csv = lines_of((out / "summary.csv").string());
  REQUIRE(csv.size() == 7);
  CHECK(csv[0] == "target,clip,status,frames,seconds,penetration_pct,source_penetration_pct,contact,output,reason");
  std::ifstream json_in(out / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(json_in);
  CHECK(summary["failed"] == 2);
  geo::MixamoClip read_back = load_clip((clips / "belly.bvh").string());  // as the batch read it (6 decimals)
  read_back.skeleton = thin.character.skeleton;
  const geo::MixamoClip copy = copy_retarget(read_back, thin.character, obese.character);
  const RetargetMetrics m = evaluate_retarget(subject_of(thin), subject_of(obese),
                                              read_back, copy, nullptr);
  REQUIRE(m.penetration > 2);
  int checked = 0;
  for (const nlohmann::json& row : summary["clips"]) {
    if (row["status"] == "failed") {
      CHECK(row["reason"].get<std::string>().find("broken.bvh:") != std::string::npos);
      continue;
    }
    CHECK(row["status"] == "retargeted");
    if (row["target"] == "BatchObese" && row["clip"] == "belly") {
      CHECK(row["frames"] == belly.frame_count());
      CHECK(row["penetration"].get<double>() == doctest::Approx(m.penetration).epsilon(1e-9));
      CHECK(row["contact"].get<double>() == doctest::Approx(m.contact).epsilon(1e-9));
      CHECK(row["source_penetration"].get<double>() == doctest::Approx(m.source_penetration).epsilon(1e-9));
      ++checked;
    }
  }
  CHECK(checked == 1);

  // A rerun redoes nothing that is up to date: the files stay as they were.
  const auto written = fs::last_write_time(out / "BatchObese" / "belly.bvh");
  CHECK(run(cli::run_retarget_command, args, printed) == 1);
  CHECK(printed.find("0 retargeted, 4 up to date (kept), 2 failed") != std::string::npos);
  CHECK(fs::last_write_time(out / "BatchObese" / "belly.bvh") == written);

  // An interrupted batch (an output without its record) and a changed clip are redone, the rest kept.
  fs::remove(out / "BatchThin" / "belly.bvh.meshret.json");
  write_clip((clips / "short.bvh").string(), thin.character, geo::clip_frames(belly, 0, 10));
  CHECK(run(cli::run_retarget_command, args, printed) == 1);
  CHECK(printed.find("3 retargeted, 1 up to date (kept), 2 failed") != std::string::npos);
  CHECK(geo::read_bvh((out / "BatchObese" / "short.bvh").string()).bvh.frame_count() == 10);

  // Other settings redo everything; a fixed folder exits 0.
  fs::remove(clips / "broken.bvh");
  std::vector<std::string> refined = args;
  refined[4] = "1";  // --refine 1
  CHECK(run(cli::run_retarget_command, refined, printed) == 0);
  CHECK(printed.find("4 retargeted, 0 up to date (kept), 0 failed") != std::string::npos);
}

TEST_CASE("a batch refuses an output that is a file, and names clashing clips") {
  const fs::path root = fs::path(MESHRET_TEST_TMP) / "batch_refusals";
  fs::remove_all(root);
  fs::create_directories(root / "clips");
  // Its own file: ctest runs the cases at once, and the first one checks its inputs stay unchanged.
  const PreparedCharacter thin = meshret_test::generated(synth::BodyType::Thin, 100, "BatchRefusalThin");
  const geo::MixamoClip belly = meshret_test::hands_on_belly(thin, 0.5);
  write_clip((root / "clips" / "walk.bvh").string(), thin.character, belly);
  std::string printed;
  const std::vector<std::string> base = {"retarget", "--method", "copy", "--refine", "0", "--source", thin.file,
                                         "--target", thin.file + "," + thin.file, "--motion", (root / "clips").string()};
  std::vector<std::string> to_file = base;
  to_file.insert(to_file.end(), {"--out", (root / "walk.glb").string()});
  CHECK(run(cli::run_retarget_command, to_file, printed) == 1);
  CHECK_FALSE(fs::exists(root / "walk.glb"));
  // The same character twice would write one folder twice.
  std::vector<std::string> twice = base;
  twice.insert(twice.end(), {"--out", (root / "out").string()});
  train::BatchOptions into_out;
  into_out.out_dir = (root / "out").string();
  CHECK_THROWS_WITH_AS(train::retarget_batch(thin, {}, {(root / "clips" / "walk.bvh").string()}, {thin.file, thin.file},
                                             {}, into_out, std::cout),
                       doctest::Contains("would both be written as 'BatchRefusalThin'"), std::exception);
  CHECK(train::character_files(thin.file + "," + thin.file).size() == 2);
  CHECK(train::motion_files((root / "clips").string()) ==
        std::vector<std::string>{(root / "clips" / "walk.bvh").string()});
}
