#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include "geometry/bvh_file.h"
#include "geometry/input_file.h"
#include "tests/geometry/test_util.h"

TEST_CASE("cannot_open_message tells a missing file from a folder") {
  const std::string missing = geo_test::tmp_path("file_error_missing.bvh");
  std::filesystem::remove(missing);
  CHECK(geo::cannot_open_message(missing) == missing + ": cannot open file (no such file)");

  const std::string folder = geo_test::tmp_path("file_error_folder");
  std::filesystem::create_directories(folder);
  CHECK(geo::cannot_open_message(folder) == folder + ": cannot open file (a folder, not a file)");
}

TEST_CASE("a loader given a folder says it is a folder") {
  const std::string folder = geo_test::tmp_path("file_error_clips");
  std::filesystem::create_directories(folder);
  const geo::BvhReadResult r = geo::read_bvh(folder);
  CHECK(r.error == folder + ": cannot open file (a folder, not a file)");
}
