// World joint positions of a motion by the project's own forward kinematics, as JSON, for checks
// in other programs (tools/blender_check.sh compares them with what Blender imports).
//
//   joint_positions MOTION FRAME [FRAME ...]
//       MOTION: .bvh, .glb or .gltf (meshret::load_clip). Prints
//       {"frames": N, "frame_time": S, "height": H, "positions": {"FRAME": {"Joint": [x, y, z]}}}
//       in centimetres, Y up, facing +Z; "height" is the rest skeleton's Head-over-toes height.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "geometry/forward_kinematics.h"
#include "meshret/evaluate.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: joint_positions MOTION FRAME [FRAME ...]\n");
    return 2;
  }
  try {
    const geo::MixamoClip clip = meshret::load_clip(argv[1]);
    geo::Matrix3dList R;
    Eigen::MatrixX3d P;
    geo::forward_kinematics(clip.skeleton, clip.Q, clip.root, R, P);
    const Eigen::MatrixX3d rest = geo::rest_joint_positions(clip.skeleton);
    std::printf("{\"frames\": %d, \"frame_time\": %.9g, \"height\": %.6f, \"positions\": {", clip.frame_count(),
                clip.frame_time, rest(geo::Head, 1) - rest.col(1).minCoeff());
    for (int i = 2; i < argc; ++i) {
      const int t = std::atoi(argv[i]);
      if (t < 0 || t >= clip.frame_count()) {
        std::fprintf(stderr, "joint_positions: %s has %d frames; frame %d does not exist\n", argv[1],
                     clip.frame_count(), t);
        return 1;
      }
      std::printf("%s\"%d\": {", i > 2 ? ", " : "", t);
      for (int j = 0; j < clip.skeleton.joint_count(); ++j) {
        const Eigen::RowVector3d p = P.row(Eigen::Index(t) * clip.skeleton.joint_count() + j);
        std::printf("%s\"%s\": [%.6f, %.6f, %.6f]", j ? ", " : "", clip.skeleton.names[j].c_str(), p.x(), p.y(), p.z());
      }
      std::printf("}");
    }
    std::printf("}}\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "joint_positions: %s\n", e.what());
    return 1;
  }
  return 0;
}
