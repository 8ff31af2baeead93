// libFuzzer target: the BVH reader and what every loaded clip goes through next (pose decoding,
// the reduction to the 22 Mixamo joints). Any input must give a result or an error naming the
// file, never a crash or an escaped exception.
#include "formats/bvh_file.h"
#include "formats/mixamo_reduction.h"

#include <cstdint>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const geo::BvhReadResult r = geo::read_bvh_text(text, "fuzz.bvh");
  if (!r.ok()) {
    if (r.error.rfind("fuzz.bvh", 0) != 0) std::abort();  // the error must name the file
    return 0;
  }
  Eigen::MatrixX4d Q;
  Eigen::MatrixX3d L;
  geo::bvh_pose(r.bvh, Q, L);
  const geo::MixamoReductionResult m = geo::reduce_to_mixamo(r.bvh, "fuzz.bvh");
  if (!m.ok() && m.error.empty()) std::abort();
  return 0;
}
