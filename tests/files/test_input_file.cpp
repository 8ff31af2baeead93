#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "files/input_file.h"

namespace {
std::string tmp_path(const std::string& name) { return std::string(MESHRET_TEST_TMP) + "/" + name; }
}  // namespace

TEST_CASE("cannot_open_message tells a missing file from a folder") {
  const std::string missing = tmp_path("input_file_missing.bvh");
  std::filesystem::remove(missing);
  CHECK(files::cannot_open_message(missing) == missing + ": cannot open file (no such file)");

  const std::string folder = tmp_path("input_file_folder");
  std::filesystem::create_directories(folder);
  CHECK(files::cannot_open_message(folder) == folder + ": cannot open file (a folder, not a file)");
}

TEST_CASE("open_input_file refuses a folder, which std::ifstream would open and read as empty") {
  const std::string folder = tmp_path("input_file_clips");
  std::filesystem::create_directories(folder);
  CHECK_FALSE(files::open_input_file(folder));
  CHECK(files::cannot_open_message(folder) == folder + ": cannot open file (a folder, not a file)");
}

TEST_CASE("open_input_file reads a regular file") {
  const std::string path = tmp_path("input_file_text.txt");
  { std::ofstream(path) << "hello\n"; }
  std::ifstream in = files::open_input_file(path);
  std::string word;
  REQUIRE(in);
  in >> word;
  CHECK(word == "hello");
}
