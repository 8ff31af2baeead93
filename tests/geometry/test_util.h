// Helpers shared by the geometry tests: deterministic random rotations, paths.
#pragma once

#include "geometry/rotation.h"

#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <random>
#include <string>

namespace geo_test {

inline Eigen::Quaterniond random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized();
}

// The compile-time MESHRET_SHARED_DATA, unless the environment variable of the same name is set
// (so the skip path can be checked without rebuilding: MESHRET_SHARED_DATA=/none test_geometry).
inline std::string shared_data() {
  const char* env = std::getenv("MESHRET_SHARED_DATA");
  return env ? std::string(env) : std::string(MESHRET_SHARED_DATA);
}
inline std::string mixamo_dir() { return shared_data() + "/mixamo"; }
inline bool have_mixamo() { return std::filesystem::exists(mixamo_dir() + "/characters"); }
inline std::string tmp_path(const std::string& name) { return std::string(MESHRET_TEST_TMP) + "/" + name; }

}  // namespace geo_test

#define SKIP_WITHOUT_MIXAMO()                                                                         \
  do {                                                                                                \
    if (!geo_test::have_mixamo()) {                                                                   \
      MESSAGE("skipped: no real Mixamo data at " << geo_test::mixamo_dir() << " (MESHRET_SHARED_DATA)"); \
      return;                                                                                         \
    }                                                                                                 \
  } while (0)
