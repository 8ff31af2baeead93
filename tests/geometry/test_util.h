// Helpers shared by the geometry tests: deterministic random rotations, paths.
#pragma once

#include "geometry/rotation.h"

#include <doctest/doctest.h>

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

inline std::string shared_data() { return MESHRET_SHARED_DATA; }
inline std::string mixamo_dir() { return std::string(MESHRET_SHARED_DATA) + "/mixamo"; }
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
