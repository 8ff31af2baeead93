// libFuzzer target: the glTF/glb character loader and the glTF motion reader, from bytes in memory. tinygltf itself is
// Debian's shared library, not instrumented: coverage counts the project's loader only, though
// ASan still sees tinygltf's heap accesses through its allocator.
#include "formats/character_gltf.h"
#include "formats/motion_gltf.h"

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  // A folder that does not exist, so that external buffer URIs fail instead of reading files.
  const std::string path = "/nonexistent-meshret-fuzz/fuzz.glb";
  const geo::CharacterLoadResult r = geo::load_character_gltf_bytes(bytes, path);
  if (!r.ok() && r.error.rfind(path, 0) != 0) std::abort();  // the error must name the file
  if (r.ok() && (!r.character.V.allFinite() || !r.character.W.allFinite())) std::abort();
  const geo::GltfMotionResult m = geo::load_motion_gltf_bytes(bytes, path);
  if (!m.ok() && m.error.rfind(path, 0) != 0) std::abort();
  if (m.ok() && (!m.clip.Q.allFinite() || !m.clip.root.allFinite())) std::abort();  // no silent bad numbers
  return 0;
}
