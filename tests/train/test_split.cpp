// The split reader (train/split.h): what manifest.json and --split-file files may hold, and the errors
// for what they may not (each naming the file and the place).
#include <doctest/doctest.h>

#include <fstream>
#include <iostream>
#include <sstream>

#include "cli/commands.h"
#include "tests/train/run_command.h"
#include "train/split.h"

using meshret::data::read_split_json;
using meshret::data::SplitReadResult;

TEST_CASE("split files: the lists of a split object, other keys ignored, no split object is no split") {
  const SplitReadResult r = read_split_json(
      R"({"format": "meshret-synth", "characters": [{"name": "A"}],
          "split": {"train_characters": ["A", "B"], "test_characters": ["C"], "test_clips": ["clap_003"]}})",
      "manifest.json");
  REQUIRE_MESSAGE(r.ok(), r.error);
  CHECK(r.split.train_characters == std::vector<std::string>{"A", "B"});
  CHECK(r.split.test_characters == std::vector<std::string>{"C"});
  CHECK(r.split.train_clips.empty());
  CHECK(r.split.test_clips == std::vector<std::string>{"clap_003"});
  const SplitReadResult none = read_split_json(R"({"format": "meshret-synth"})", "manifest.json");
  CHECK(none.ok());
  CHECK(none.split.empty());
  // The split file shipped with the project.
  std::ifstream in(std::string(MESHRET_SOURCE_DIR) + "/tools/mixamo_split.json");
  std::stringstream text;
  text << in.rdbuf();
  const SplitReadResult mixamo = read_split_json(text.str(), "tools/mixamo_split.json");
  REQUIRE_MESSAGE(mixamo.ok(), mixamo.error);
  CHECK(mixamo.split.train_characters.size() == 7);
  CHECK(mixamo.split.test_characters.size() == 5);
}

TEST_CASE("split files: bad JSON and wrong types are errors naming the file and the place") {
  auto error = [](const std::string& text) { return read_split_json(text, "s.json").error; };
  CHECK(error("{\"split\": [").rfind("s.json: not valid JSON (", 0) == 0);
  CHECK(error("").rfind("s.json: not valid JSON (", 0) == 0);
  CHECK(error("[1, 2]") == "s.json: expected a JSON object at the top");
  CHECK(error(R"({"split": 3})") == "s.json: \"split\" is not an object");
  CHECK(error(R"({"split": {"test_clips": "clap"}})") == "s.json: \"split\".\"test_clips\" is not a list");
  CHECK(error(R"({"split": {"train_characters": ["A", 7]}})") ==
        "s.json: \"split\".\"train_characters\"[1] is not a string");
  // A failed read gives no partial split.
  CHECK(read_split_json(R"({"split": {"train_characters": ["A"], "test_clips": [1]}})", "s.json").split.empty());
}

TEST_CASE("one flag, one meaning: train takes --split-file, eval writes --csv-out and --json-out") {
  // The guarded commands print their error on stderr and return 1; capture it.
  std::ostringstream err;
  std::streambuf* old = std::cerr.rdbuf(err.rdbuf());
  std::string out;
  const int train = meshret_test::run(meshret::cli::run_train_command,
                                      {"train", "--data", "nowhere", "--split", "tools/mixamo_split.json"}, out);
  const int eval = meshret_test::run(meshret::cli::run_eval_command, {"eval", "--data", "nowhere", "--json", "x.json"}, out);
  std::cerr.rdbuf(old);
  CHECK(train == 1);
  CHECK(eval == 1);
  CHECK(err.str().find("the split file is given with --split-file FILE") != std::string::npos);
  CHECK(err.str().find("--csv-out FILE and --json-out FILE") != std::string::npos);
}
