// `meshret eval`'s listed targets (triples without a ground truth), its means per target, and
// its ratios against Copy: on rows made by hand and on a small synthetic dataset.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "tests/train/temporary_dataset.h"
#include "train/evaluation.h"

using namespace meshret;
using namespace meshret::train;
namespace fs = std::filesystem;

namespace {

EvalRow row(const std::string& method, const std::string& target, double mse_local, double contact, double pen) {
  EvalRow r{method, "A", target, "clip", "unseen char / seen motion", {}};
  r.metrics.mse = std::isnan(mse_local) ? NAN : 2 * mse_local;
  r.metrics.mse_local = mse_local;
  r.metrics.shift_local = method == "Copy" ? 0 : 1;
  r.metrics.contact = contact;
  r.metrics.penetration = pen;
  return r;
}

const MethodMean& find_mean(const std::vector<MethodMean>& means, const std::string& group, const std::string& method) {
  for (const MethodMean& m : means)
    if (m.split == group && m.method == method) return m;
  FAIL("no mean for ", group, " ", method);
  throw 0;
}

}  // namespace

TEST_CASE("eval means per target: each metric over the rows that have it, ratios against Copy") {
  // On X a ground truth for one clip only (the other's MSE is NaN); Y has none at all.
  const std::vector<EvalRow> rows = {row("Copy", "X", 4, 2, 10),    row("Copy", "X", NAN, 4, 30),
                                     row("Refined", "X", 6, 1, 5),  row("Refined", "X", NAN, 2, 15),
                                     row("Copy", "Y", NAN, 1, 8),   row("Refined", "Y", NAN, 0.5, 2)};
  const std::vector<MethodMean> means = method_means(rows, "target");
  const MethodMean& copy_x = find_mean(means, "X", "Copy");
  CHECK(copy_x.rows == 2);
  CHECK(copy_x.metrics.mse_local == 4);  // the one row with a ground truth
  CHECK(copy_x.metrics.mse == 8);
  CHECK(copy_x.metrics.contact == 3);
  CHECK(copy_x.metrics.penetration == 20);
  CHECK(std::isnan(find_mean(means, "Y", "Copy").metrics.mse_local));
  CHECK(find_mean(means, "mean of all", "Refined").metrics.contact == doctest::Approx(3.5 / 3));
  CHECK(find_mean(means, "mean of all", "Refined").metrics.shift_local == 1);
  // Per split, all six rows are one group.
  CHECK(find_mean(method_means(rows, "split"), "unseen char / seen motion", "Copy").rows == 3);
  CHECK_THROWS_WITH_AS(method_means(rows, "clip"), doctest::Contains("per split or per target"), ag::Error);

  std::ostringstream table;
  print_table(rows, table, "target");
  const std::string text = table.str();
  INFO(text);
  // Refined over Copy on X: MSE local 6/4, contact 1.5/3, penetration 10/20; on Y 0.5/1 and 2/8.
  CHECK(text.find("against Copy on the same triples") != std::string::npos);
  std::istringstream lines(text);
  bool x_found = false, y_found = false;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("X ", 0) == 0 && line.find("Refined") != std::string::npos && line.find("x") != std::string::npos &&
        line.find("1.50x") != std::string::npos) {
      CHECK(line.find("0.50x") != std::string::npos);
      x_found = true;
    }
    if (line.rfind("Y ", 0) == 0 && line.find("0.25x") != std::string::npos) {
      CHECK(line.find("0.50x") != std::string::npos);
      CHECK(line.find(" - ") != std::string::npos);  // no MSE on Y: no ratio
      y_found = true;
    }
  }
  CHECK(x_found);
  CHECK(y_found);
}

TEST_CASE("eval --targets: every clip onto the listed character, with or without a ground truth") {
  const std::string dir = meshret_test::temporary_dataset("eval_targets", 2, 2, 7);
  fs::remove_all(fs::path(dir) / "ground_truth");  // as for Mixamo characters without clips
  const data::Dataset d = data::load_dataset(dir);
  REQUIRE(d.characters.size() == 2);
  std::ostringstream log;
  EvalOptions by_split;
  by_split.split = "all";
  by_split.peers = false;
  by_split.max_frames = 10;
  CHECK(evaluate_dataset(d, nullptr, by_split, log).empty());  // no ground truth, no triple

  EvalOptions listed = by_split;
  listed.targets = {d.characters[1].name};
  listed.refine.refine = 2;
  const std::vector<EvalRow> rows = evaluate_dataset(d, nullptr, listed, log);
  int copies = 0;
  for (const EvalRow& r : rows) {
    CHECK(r.target == d.characters[1].name);
    CHECK(r.source == d.characters[0].name);
    CHECK(std::isnan(r.metrics.mse_local));
    if (r.method == "Copy") {
      ++copies;
      CHECK(r.metrics.shift_local == 0);
    }
    if (r.method == "Copy+refine") CHECK(r.metrics.shift_local > 0);
  }
  int clips_of_a = 0;
  for (const data::ClipData& c : d.clips) clips_of_a += c.character == 0;
  CHECK(copies == clips_of_a);
  CHECK(rows.size() == size_t(2 * clips_of_a));

  EvalOptions one_clip = listed;
  one_clip.refine.refine = 0;
  one_clip.clips = {rows.front().clip};
  CHECK(evaluate_dataset(d, nullptr, one_clip, log).size() == 1);
  one_clip.targets = {"Nobody"};
  CHECK_THROWS_WITH_AS(evaluate_dataset(d, nullptr, one_clip, log), doctest::Contains("no character 'Nobody'"), ag::Error);
  one_clip.targets = listed.targets;
  one_clip.clips = {"no_such_clip"};
  CHECK_THROWS_WITH_AS(evaluate_dataset(d, nullptr, one_clip, log), doctest::Contains("no clip 'no_such_clip'"), ag::Error);
}
