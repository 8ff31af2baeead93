// libFuzzer target: the .npz reader (zip directory, zip64 fields, stored and deflated entries,
// the .npy headers and data inside), then the character loader on what it read. Any input must
// give arrays or an error naming the file; a character that loads must be finite.
#include "formats/character_npz.h"
#include "formats/npz.h"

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
  if (!r.ok()) return 0;
  const geo::CharacterLoadResult c = geo::load_character_npz_bytes(bytes, "fuzz.npz");
  if (!c.ok() && c.error.rfind("fuzz.npz", 0) != 0) std::abort();
  if (c.ok() && (!c.character.V.allFinite() || !c.character.W.allFinite() || !c.character.rest_joints.allFinite()))
    std::abort();  // no silent bad numbers
  return 0;
}
