// libFuzzer target: the FBX character loader and the FBX motion reader (through assimp, the
// largest parser of outside files in the project), from bytes in memory. assimp is Debian's shared
// library, not instrumented: coverage counts the project's side only, though ASan still sees
// assimp's heap accesses through its allocator.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "formats/character_fbx.h"
#include "formats/motion_fbx.h"

// Debian's assimp 5.2 leaks what its FBX parser had built when a malformed file makes it throw
// (every frame of those reports is inside libassimp.so). It is not ours to fix, so LeakSanitizer
// is told to ignore allocations made there, and still reports any leak of the project's own.
extern "C" const char* __lsan_default_suppressions() { return "leak:libassimp.so\n"; }

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const std::string path = "/nonexistent-meshret-fuzz/fuzz.fbx";
  const geo::CharacterLoadResult r = geo::load_character_fbx_bytes(bytes, path);
  if (!r.ok() && r.error.rfind(path, 0) != 0) std::abort();  // the error must name the file
  if (r.ok() && (!r.character.V.allFinite() || !r.character.W.allFinite())) std::abort();
  const geo::BvhReadResult m = geo::read_fbx_motion_bytes(bytes, path);
  if (!m.ok() && m.error.rfind(path, 0) != 0) std::abort();
  if (m.ok() && !m.bvh.motion.allFinite()) std::abort();  // no silent bad numbers
  return 0;
}
