#pragma once
// A small synthetic dataset written for one test process and removed when it ends.
#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "synth/dataset.h"

namespace meshret_test {

// MESHRET_TEST_TMP/PREFIX_PID: one folder per process, since ctest runs test cases as their own
// processes two at a time and a shared folder was once rebuilt under a running neighbour (a
// flaky failure). Removed when the process ends, so runs do not pile folders up in the build tree.
inline std::string temporary_dataset(const std::string& prefix, int characters, int clips, uint64_t seed) {
  namespace fs = std::filesystem;
  synth::DatasetOptions o;
  o.out = (fs::path(MESHRET_TEST_TMP) / (prefix + "_" + std::to_string(getpid()))).string();
  struct RemoveAtExit {
    std::vector<std::string> dirs;
    ~RemoveAtExit() {
      for (const std::string& d : dirs) fs::remove_all(d);
    }
  };
  static RemoveAtExit remove_at_exit;
  remove_at_exit.dirs.push_back(o.out);
  o.characters = characters;
  o.clips = clips;
  o.seed = seed;
  fs::remove_all(o.out);
  const synth::DatasetReport r = synth::write_dataset(o);
  REQUIRE_MESSAGE(r.ok(), r.error);
  return o.out;
}

}  // namespace meshret_test
