// libFuzzer target: the dataset split reader (the "split" object of manifest.json or --split).
// nlohmann-json is header-only, so its parser is instrumented too.
#include "train/split.h"

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const meshret::data::SplitReadResult r = meshret::data::read_split_json(text, "fuzz.json");
  if (!r.ok() && r.error.rfind("fuzz.json", 0) != 0) std::abort();  // the error must name the file
  if (!r.ok() && !r.split.empty()) std::abort();                     // a failed read gives no split
  return 0;
}
