#include "geometry/mixamo_clip.h"

#include <algorithm>
#include <cstdint>

namespace geo {

MixamoClip clip_frames(const MixamoClip& clip, int start, int count) {
  const int T = clip.frame_count();
  const int n = std::max(0, std::min(count, T - start));
  MixamoClip out;
  out.skeleton = clip.skeleton;
  out.frame_time = clip.frame_time;
  out.Q = clip.Q.middleRows(int64_t(start) * kMixamoJoints, int64_t(n) * kMixamoJoints);
  out.root = clip.root.middleRows(start, n);
  return out;
}

}  // namespace geo
