#include "files/extension.h"

#include <doctest/doctest.h>

TEST_CASE("lower_extension: the extension with its dot, in lower case, whatever the case of the name") {
  CHECK(files::lower_extension("clip.bvh") == ".bvh");
  CHECK(files::lower_extension("CLIP.BVH") == ".bvh");
  CHECK(files::lower_extension("dir.v2/Char.Glb") == ".glb");
  CHECK(files::lower_extension("a/b/noext") == "");
  CHECK(files::lower_extension("archive.tar.GZ") == ".gz");
}
