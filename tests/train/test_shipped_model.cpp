// The shipped model (models/meshret_small.ckpt, models/README.md) reproduces the numbers recorded
// beside it: models/meshret_small.check.json is `meshret eval --json-out` for one real clip onto a
// character training never saw (its command is in models/README.md), and the same evaluation run
// here must give the same metrics. Skips without ../shared/data; fails when the model is missing.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "train/dataset.h"
#include "train/evaluation.h"
#include "train/trainer.h"

namespace fs = std::filesystem;
using namespace meshret;
using namespace meshret::train;

TEST_CASE("the shipped model reproduces its recorded numbers on one real clip") {
  const fs::path data = fs::path(MESHRET_SHARED_DATA) / "mixamo";
  if (!fs::exists(data)) {
    MESSAGE("skipped: no real data at " << data.string());
    return;
  }
  const fs::path models = fs::path(MESHRET_SOURCE_DIR) / "models";
  std::ifstream in(models / "meshret_small.check.json");
  REQUIRE_MESSAGE(in, "models/meshret_small.check.json is missing");
  const nlohmann::json recorded = nlohmann::json::parse(in);
  REQUIRE(recorded.at("rows").size() > 0);

  // The evaluation the recorded rows came from: their triples and frames, the default refinement.
  EvalOptions o;
  std::set<std::string> sources, targets, clips;
  for (const nlohmann::json& row : recorded["rows"]) {
    sources.insert(row.at("source").get<std::string>());
    targets.insert(row.at("target").get<std::string>());
    clips.insert(row.at("clip").get<std::string>());
    o.max_frames = row.at("frames").get<int>();
  }
  o.sources.assign(sources.begin(), sources.end());
  o.targets.assign(targets.begin(), targets.end());
  o.clips.assign(clips.begin(), clips.end());
  o.group = "target";
  o.refine.refine = 20;

  unsetenv("MESHRET_MODEL");
  std::ostringstream log;
  LoadedModel m = load_shipped_model(log);
  CHECK(log.str().find("the shipped small model") != std::string::npos);
  data::LoadOptions load;
  load.split_file = (fs::path(MESHRET_SOURCE_DIR) / "tools/mixamo_split.json").string();
  const data::Dataset d = data::load_dataset(data.string(), load);
  const nlohmann::json now = nlohmann::json::parse([&] {
    const std::string path = (fs::path(MESHRET_TEST_TMP) / "shipped_check.json").string();
    write_json(evaluate_dataset(d, m.model.get(), o, log), path);
    std::ifstream f(path);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }());

  // Row by row, method by method, every number recorded (a float model on another CPU may round
  // differently in the last bits; the metrics are means over hundreds of frames).
  REQUIRE(now.at("rows").size() == recorded["rows"].size());
  std::map<std::string, const nlohmann::json*> by_key;
  for (const nlohmann::json& row : now["rows"]) by_key[row.at("method").get<std::string>() + "/" + row.at("clip").get<std::string>()] = &row;
  int compared = 0;
  for (const nlohmann::json& want : recorded["rows"]) {
    const std::string key = want.at("method").get<std::string>() + "/" + want.at("clip").get<std::string>();
    REQUIRE_MESSAGE(by_key.count(key), "no row ", key);
    const nlohmann::json& got = *by_key[key];
    for (const auto& [name, value] : want.items()) {
      if (!value.is_number_float()) continue;
      const double w = value.get<double>(), g = got.at(name).get<double>();
      if (std::isnan(w)) continue;
      INFO(key << " " << name);
      CHECK(g == doctest::Approx(w).epsilon(1e-3).scale(1e-6));
      ++compared;
    }
  }
  CHECK(compared > 20);
}
