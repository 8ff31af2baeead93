// Peer rows of `meshret eval` (train/peer_outputs.h) and its JSON output, on a small synthetic
// dataset with peer files written here, and on the real R2ET outputs when ../shared/data is present.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "formats/bvh_file.h"
#include "synth/dataset.h"
#include "tests/geometry/test_util.h"
#include "tests/train/temporary_dataset.h"
#include "train/evaluation.h"
#include "train/peer_outputs.h"

using namespace meshret;
using namespace meshret::train;
namespace fs = std::filesystem;

namespace {

std::string tmp(const std::string& name) { return (fs::path(MESHRET_TEST_TMP) / name).string(); }

// The clip the peers retarget: the first one, by A onto the other character B.
struct PeerCase {
  data::Dataset d;
  int clip = 0, a = 0, b = 0;
  std::string truth_file;
};

// The ground truth re-encoded as R2ET writes its outputs: 60 fps (each frame twice, so that
// 60 -> 30 fps gives it back), Z Y X rotation channels, 'mixamorig:' names.
void write_r2et_style(const std::string& truth_file, const std::string& path) {
  const geo::MixamoClip truth = load_clip(truth_file);
  const int T = truth.frame_count(), F = 2 * T - 1;
  Eigen::MatrixX4d Q(int64_t(F) * 22, 4);
  Eigen::MatrixX3d root(F, 3);
  for (int f = 0; f < F; ++f) {
    Q.middleRows(int64_t(f) * 22, 22) = truth.Q.middleRows(int64_t(f / 2) * 22, 22);
    root.row(f) = truth.root.row(f / 2);
  }
  geo::BvhFile bvh = synth::make_clip_bvh(truth.skeleton, Q, root, 1.0 / 60);
  Eigen::MatrixX4d Qf;
  Eigen::MatrixX3d Lf;
  geo::bvh_pose(bvh, Qf, Lf);
  for (geo::BvhJoint& j : bvh.joints) {
    j.name = "mixamorig:" + j.name;
    std::reverse(j.channels.end() - 3, j.channels.end());  // X Y Z -> Z Y X
  }
  geo::bvh_set_pose(bvh, Qf, Lf);
  REQUIRE(geo::write_bvh(path, bvh).empty());
}

const PeerCase& peer_case() {
  static const PeerCase c = [] {
    PeerCase c;
    const std::string out = meshret_test::temporary_dataset("peers_data", 2, 2, 7);
    // Load once to learn the names, then add the peers and load again.
    const data::Dataset names = data::load_dataset(out);
    REQUIRE(names.characters.size() == 2);
    REQUIRE(names.clips.size() == 2);
    const int a = names.clips[0].character, b = 1 - a;
    const std::string A = names.characters[a].name, B = names.characters[b].name, C = names.clips[0].name;
    const std::string truth = ground_truth_file(names, A, B, C);
    REQUIRE_MESSAGE(!truth.empty(), "no ground truth for ", C, " of ", A, " on ", B);
    const fs::path peers = fs::path(out) / "peers";
    for (const char* m : {"perfect", "zyx60", "broken"}) fs::create_directories(peers / m);
    // The ground truth itself, from a source that is not in the dataset.
    fs::copy_file(truth, peers / "perfect" / ("Ghost_to_" + B + "_" + C + ".bvh"));
    fs::copy_file(truth, peers / "perfect" / ("Ghost_to_Nobody_" + C + ".bvh"));
    fs::copy_file(truth, peers / "perfect" / "notes.bvh");
    std::ofstream(peers / "perfect" / "readme.txt") << "not a BVH, ignored\n";
    // The same from the real source, in R2ET's file conventions.
    write_r2et_style(truth, (peers / "zyx60" / (A + "_to_" + B + "_" + C + ".bvh")).string());
    std::ofstream(peers / "broken" / ("Ghost_to_" + B + "_" + C + ".bvh")) << "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 x\n";
    c.d = data::load_dataset(out);
    c.clip = 0;
    c.a = a;
    c.b = b;
    c.truth_file = truth;
    return c;
  }();
  return c;
}

struct Evaluated {
  std::vector<EvalRow> rows;
  std::string log;
};
const Evaluated& evaluated() {
  static const Evaluated e = [] {
    EvalOptions o;
    o.split = "all";
    o.max_frames = 20;
    std::ostringstream log;
    Evaluated e;
    e.rows = evaluate_dataset(peer_case().d, nullptr, o, log);
    e.log = log.str();
    return e;
  }();
  return e;
}

const EvalRow* find_row(const std::string& method) {
  for (const EvalRow& r : evaluated().rows)
    if (r.method == method) return &r;
  return nullptr;
}

geo::MixamoClip first_frames(geo::MixamoClip c, int frames) {
  c.Q.conservativeResize(int64_t(frames) * 22, 4);
  c.root.conservativeResize(frames, 3);
  return c;
}

}  // namespace

TEST_CASE("eval peers: a target token is a character's name or its first words") {
  data::Dataset d;
  for (const char* name : {"Big_Vegas", "Warrok_W_Kurniawan", "Ann", "Ann_Lee", "Kay_A", "Kay_B"}) {
    d.characters.emplace_back();
    d.characters.back().name = name;
  }
  std::string clip, error;
  auto target = [&](const std::string& rest) {
    clip.clear();
    error.clear();
    const int c = match_peer_target(d, rest, clip, error);
    return c < 0 ? std::string("-") : d.characters[c].name;
  };
  CHECK(target("Big_Vegas_Gangnam_Style") == "Big_Vegas");  // not "Big" as short for Big_Vegas
  CHECK(clip == "Gangnam_Style");
  CHECK(target("Warrok_Gangnam_Style") == "Warrok_W_Kurniawan");
  CHECK(clip == "Gangnam_Style");
  CHECK(target("Ann_Lee_clap_001") == "Ann_Lee");
  CHECK(clip == "clap_001");
  CHECK(target("Ann_clap_001") == "Ann");
  CHECK(target("Kay_clap") == "-");
  CHECK(error.find("ambiguous") != std::string::npos);
  CHECK(target("Nobody_clap") == "-");
  CHECK(error.find("no loaded character") != std::string::npos);
  CHECK(target("Ann") == "-");  // no clip left
}

TEST_CASE("eval peers: the ground truth as a peer scores zero error and the ground truth's own numbers") {
  const PeerCase& c = peer_case();
  const PreparedCharacter &A = c.d.characters[c.a], &B = c.d.characters[c.b];
  const Evaluated& e = evaluated();
  INFO(e.log);
  const geo::MixamoClip truth = first_frames(resample_clip(load_clip(c.truth_file), 30), 20);

  // From a source not in the dataset: measured against the ground truth itself.
  const EvalRow* perfect = find_row("PERFECT");
  REQUIRE(perfect);
  CHECK(perfect->source == "Ghost");
  CHECK_FALSE(perfect->source_in_dataset);
  CHECK(perfect->reference == "ground truth");
  CHECK(perfect->target == B.name);
  CHECK(perfect->clip == c.d.clips[c.clip].name);
  CHECK(perfect->frames == 20);
  CHECK(perfect->split == split_of(c.d, B.name, perfect->clip));
  CHECK(perfect->metrics.mse < 1e-12);
  CHECK(perfect->metrics.mse_local < 1e-12);
  CHECK(perfect->metrics.contact == 0);
  const double truth_penetration = penetration_percent(B.character, truth.Q, truth.root);
  CHECK(perfect->metrics.penetration == doctest::Approx(truth_penetration).epsilon(1e-12));
  CHECK(perfect->metrics.source_penetration == doctest::Approx(truth_penetration).epsilon(1e-12));

  // From the dataset's own source, 60 fps, Z Y X channels: what the ground truth scores as a result.
  const EvalRow* zyx = find_row("ZYX60");
  REQUIRE(zyx);
  CHECK(zyx->source == A.name);
  CHECK(zyx->source_in_dataset);
  CHECK(zyx->reference == "source");
  CHECK(zyx->frames == 20);
  CHECK(zyx->metrics.mse < 1e-10);
  geo::MixamoClip input = first_frames(c.d.clips[c.clip].clip, 20), as_result = truth;
  input.skeleton = A.character.skeleton;
  as_result.skeleton = B.character.skeleton;
  const RetargetMetrics expected =
      evaluate_retarget({&A.character, &A.sensors}, {&B.character, &B.sensors}, input, as_result, &truth);
  CHECK(zyx->metrics.contact == doctest::Approx(expected.contact).epsilon(1e-6));
  CHECK(zyx->metrics.contact_pairs == expected.contact_pairs);
  CHECK(zyx->metrics.penetration == doctest::Approx(expected.penetration).epsilon(1e-3));
  CHECK(zyx->metrics.source_penetration == doctest::Approx(expected.source_penetration).epsilon(1e-12));

  // Copy has the same (target, clip) pair, so the common-pairs table compares like with like.
  const std::vector<EvalRow> common = rows_on_common_pairs(e.rows);
  int copy_rows = 0;
  for (const EvalRow& r : common) {
    CHECK(r.target == B.name);
    CHECK(r.clip == perfect->clip);
    copy_rows += r.method == "Copy";
  }
  CHECK(copy_rows == 1);
  std::ostringstream table;
  print_table(e.rows, table);
  INFO(table.str());
  CHECK(table.str().find("PERFECT*") != std::string::npos);
  CHECK(table.str().find("ZYX60*") == std::string::npos);
  CHECK(table.str().find("Ghost (not in the dataset)") != std::string::npos);
  CHECK(table.str().find("the same on the 1 (target, clip) pair that every method has") != std::string::npos);
}

TEST_CASE("eval peers: an unknown target, a file not named for a peer and a malformed BVH are skipped") {
  const Evaluated& e = evaluated();
  INFO(e.log);
  CHECK(e.log.find("Ghost_to_Nobody_" + peer_case().d.clips[0].name + ".bvh: no loaded character") !=
        std::string::npos);
  CHECK(e.log.find("notes.bvh: not named SOURCE_to_TARGET_CLIP.bvh") != std::string::npos);
  const std::string broken = (fs::path("broken") / "Ghost_to_").string();
  const size_t at = e.log.find(broken);
  REQUIRE(at != std::string::npos);
  const std::string line = e.log.substr(e.log.rfind('\n', at) + 1, e.log.find('\n', at) - e.log.rfind('\n', at) - 1);
  CHECK(line.find("skipped peer") != std::string::npos);
  CHECK(find_row("BROKEN") == nullptr);
  CHECK(e.log.find("readme.txt") == std::string::npos);
  int peers = 0;
  for (const EvalRow& r : e.rows) peers += r.method != "Copy";
  CHECK(peers == 2);
}

TEST_CASE("eval peers: --targets, --sources and --clips choose the peer rows too") {
  const PeerCase& c = peer_case();
  EvalOptions o;
  o.max_frames = 20;
  o.targets = {c.d.characters[c.b].name};
  o.sources = {c.d.characters[c.a].name};  // not the peer whose source is the unknown Ghost
  std::ostringstream log;
  std::vector<std::string> methods;
  for (const EvalRow& r : evaluate_dataset(c.d, nullptr, o, log)) {
    CHECK(r.source == o.sources[0]);
    CHECK(r.target == o.targets[0]);
    if (r.method != "Copy") methods.push_back(r.method);
  }
  CHECK(methods == std::vector<std::string>{"ZYX60"});
  o.sources.clear();
  o.clips = {c.d.clips[1].name};
  for (const EvalRow& r : evaluate_dataset(c.d, nullptr, o, log)) CHECK(r.clip == c.d.clips[1].name);
}

TEST_CASE("eval json: every row and the means, read back") {
  const Evaluated& e = evaluated();
  const std::string path = tmp("peers_eval.json");
  write_json(e.rows, path);
  CHECK_FALSE(fs::exists(path + ".tmp"));
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["format"] == "meshret-eval");
  REQUIRE(j["rows"].size() == e.rows.size());
  double sum = 0, count = 0;
  for (const auto& row : j["rows"])
    if (row["method"] == "Copy") sum += row["mse"].get<double>(), ++count;
  REQUIRE(count > 0);
  bool found = false;
  for (const auto& mean : j["means"])
    if (mean["split"] == "mean of all" && mean["method"] == "Copy") {
      found = true;
      CHECK(mean["rows"] == int(count));
      CHECK(mean["mse"].get<double>() == doctest::Approx(sum / count).epsilon(1e-12));
    }
  CHECK(found);
  CHECK(j["common_pairs"].size() == 1);
  bool peer_row = false;
  for (const auto& row : j["rows"])
    if (row["method"] == "PERFECT") peer_row = row["reference"] == "ground truth" && row["source_in_dataset"] == false;
  CHECK(peer_row);

  // The CSV has the peer rows too.
  const std::string csv = tmp("peers_eval.csv");
  write_csv(e.rows, csv);
  std::ifstream f(csv);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  CHECK(std::count(text.begin(), text.end(), '\n') == int(e.rows.size()) + 1);
  CHECK(text.find("\nPERFECT,Ghost,") != std::string::npos);
}

TEST_CASE("eval peers: the R2ET outputs in the real data") {
  SKIP_WITHOUT_MIXAMO();
  const data::Dataset d = data::load_dataset(geo_test::mixamo_dir());
  const PeerSearch search = find_peer_outputs(d);
  std::map<std::string, const PeerOutput*> by_target;
  for (const PeerOutput& p : search.peers) by_target[p.target] = &p;
  REQUIRE(by_target.size() == 2);
  REQUIRE(by_target.count("Mousey"));
  REQUIRE(by_target.count("Ortiz"));
  for (const auto& [target, p] : by_target) {
    CHECK(p->method == "R2ET");
    CHECK(p->source == "Robot");
    CHECK(p->clip == "Gangnam_Style");
    CHECK(p->source_clip == -1);
    CHECK(fs::path(p->ground_truth) == fs::path(d.dir) / "motions" / target / "Gangnam_Style.bvh");
    // Copy rows exist for the same pair: another character performed the clip.
    const std::string other = target == "Mousey" ? "Ortiz" : "Mousey";
    CHECK(ground_truth_file(d, other, target, "Gangnam_Style") == p->ground_truth);
  }
  REQUIRE(search.skipped.size() == 2);
  CHECK(
      search.skipped[0].find("Robot_to_Big_Vegas_Gangnam_Style.bvh: no ground truth for Gangnam_Style on Big_Vegas") !=
      std::string::npos);
  CHECK(search.skipped[1].find("Robot_to_Warrok_Gangnam_Style.bvh: no ground truth for Gangnam_Style on "
                               "Warrok_W_Kurniawan") != std::string::npos);
  EvalOptions o;
  o.max_frames = 10;
  std::ostringstream log;
  const EvalRow row = evaluate_peer_output(d, *by_target["Mousey"], o, log);
  CHECK(row.frames == 10);
  CHECK(row.reference == "ground truth");
  CHECK_FALSE(row.source_in_dataset);
  // The manifest measures 3.70 cm mean joint error against Mixamo's own clip: a small MSE, not zero.
  CHECK(row.metrics.mse > 1e-6);
  CHECK(row.metrics.mse < 1e-3);
}
