// libFuzzer target: the OBJ character loader with its companion weights file. One input holds
// both: the OBJ text, then a line "%%weights%%", then the weights file (no such line: no weights
// file, weights from bone distances). Both loaders take paths, so the two parts are written to
// files under /dev/shm (memory) first. tinyobjloader is Debian's shared library, not
// instrumented: coverage counts the project's code only.
#include "formats/character_obj.h"

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

namespace {

void write_file(const std::string& path, const char* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  if (!out) std::abort();  // the fuzz run itself is broken (/dev/shm full?)
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = "/dev/shm/meshret-fuzz-obj-" + std::to_string(::getpid());
  static const bool made = [] {
    std::atexit([] { (void)std::system(("rm -rf " + dir).c_str()); });
    return std::system(("mkdir -p " + dir).c_str()) == 0;
  }();
  if (!made) std::abort();
  const std::string input(reinterpret_cast<const char*>(data), size);
  const std::string mark = "\n%%weights%%\n";
  const size_t cut = input.find(mark);
  const std::string obj = dir + "/fuzz.obj", weights = dir + "/fuzz.weights";
  geo::ObjCharacterOptions options;
  if (cut == std::string::npos) {
    write_file(obj, input.data(), input.size());
  } else {
    write_file(obj, input.data(), cut + 1);
    write_file(weights, input.data() + cut + mark.size(), input.size() - cut - mark.size());
    options.weights_path = weights;
  }
  const geo::CharacterLoadResult r = geo::load_character_obj(obj, options);
  // The error must name one of the two files.
  if (!r.ok() && r.error.rfind(obj, 0) != 0 && r.error.rfind(weights, 0) != 0) std::abort();
  return 0;
}
