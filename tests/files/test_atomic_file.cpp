#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "files/atomic_file.h"

namespace fs = std::filesystem;

namespace {
std::string tmp_path(const std::string& name) { return std::string(MESHRET_TEST_TMP) + "/" + name; }

std::string contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Files in `folder` whose name starts with `prefix` (the writer's temporaries are NAME.tmp.PID).
int count_with_prefix(const std::string& folder, const std::string& prefix) {
  int n = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(folder))
    n += e.path().filename().string().rfind(prefix, 0) == 0;
  return n;
}
}  // namespace

TEST_CASE("write_file_atomically writes the bytes, zeros included, and replaces an older file") {
  const std::string folder = tmp_path("atomic_round_trip");
  fs::remove_all(folder);
  fs::create_directories(folder);
  const std::string path = folder + "/out.bin";
  const std::string first("a\0b\nc", 5);
  REQUIRE(files::write_file_atomically(path, first) == "");
  CHECK(contents(path) == first);
  REQUIRE(files::write_file_atomically(path, "second") == "");
  CHECK(contents(path) == "second");
  CHECK(count_with_prefix(folder, "out.bin") == 1);  // no temporary left beside it
}

TEST_CASE("a write that cannot happen names the file and leaves the old one as it was") {
  const std::string folder = tmp_path("atomic_failure");
  fs::remove_all(folder);
  fs::create_directories(folder);

  // The target is a folder: the rename fails, and nothing is left behind.
  const std::string blocked = folder + "/blocked";
  fs::create_directories(blocked + "/inside");
  const std::string rename_error = files::write_file_atomically(blocked, "x");
  CHECK(rename_error.find(blocked + ": cannot rename") == 0);
  CHECK(fs::is_directory(blocked));
  CHECK(count_with_prefix(folder, "blocked.tmp") == 0);

  // The folder does not exist: the temporary file cannot be created.
  const std::string missing = folder + "/no/such/dir/x.txt";
  const std::string create_error = files::write_file_atomically(missing, "x");
  CHECK(create_error.find(missing + ": cannot create") == 0);
  CHECK(create_error.find("No such file or directory") != std::string::npos);
  CHECK_FALSE(fs::exists(missing));
}
