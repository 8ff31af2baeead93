// libFuzzer target: the .npz reader (zip directory, zip64 fields, stored and deflated entries,
// the .npy headers and data inside). Any input must give arrays or an error naming the file.
#include "geometry/npz.h"

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const geo::NpzReadResult r = geo::read_npz_bytes(bytes, "fuzz.npz");
  if (!r.ok() && r.error.rfind("fuzz.npz", 0) != 0) std::abort();  // the error must name the file
  if (r.ok())
    for (const auto& [name, a] : r.arrays)
      if (!a.is_string() && a.size() > 0 && a.shape.size() <= 2) (void)a.matrix();
  return 0;
}
