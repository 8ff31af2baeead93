// A file's extension as every reader and writer compares it: lower case, with the dot, so that
// CLIP.BVH and clip.bvh are the same format ("" for a name without one).
#pragma once

#include <string>

namespace files {

std::string lower_extension(const std::string& path);

}  // namespace files
