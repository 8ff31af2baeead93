// World joint positions of a motion by the project's own forward kinematics, as JSON, for checks
// in other programs (tools/blender_check.sh compares them with what Blender imports).
//
//   joint_positions MOTION [--mesh CHARACTER] FRAME [FRAME ...]
//       MOTION: .bvh, .glb or .gltf (meshret::load_clip). Prints
//       {"frames": N, "frame_time": S, "height": H, "positions": {"FRAME": {"Joint": [x, y, z]}}}
//       in centimetres, Y up, facing +Z; "height" is the rest skeleton's Head-over-toes height.
//       With --mesh, also "vertices": {"FRAME": [[x, y, z], ...]}: every 20th vertex of the
//       character (any loader's file) posed by the clip with the project's skinning.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "geometry/forward_kinematics.h"
#include "geometry/skinning.h"
#include "meshret/evaluate.h"
#include "train/dataset.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: joint_positions MOTION [--mesh CHARACTER] FRAME [FRAME ...]\n");
    return 2;
  }
  try {
    geo::MixamoClip clip = meshret::load_clip(argv[1]);
    int first_frame_arg = 2;
    geo::Character character;
    const bool with_mesh = argc > 4 && std::string(argv[2]) == "--mesh";
    if (with_mesh) {
      const geo::CharacterLoadResult r = geo::read_character_file(argv[3]);
      if (!r.ok()) throw std::runtime_error(r.error);
      character = r.character;
      clip.skeleton = character.skeleton;
      first_frame_arg = 4;
    }
    geo::Matrix3dList R;
    Eigen::MatrixX3d P;
    geo::forward_kinematics(clip.skeleton, clip.Q, clip.root, R, P);
    const Eigen::MatrixX3d rest = geo::rest_joint_positions(clip.skeleton);
    std::printf("{\"frames\": %d, \"frame_time\": %.9g, \"height\": %.6f, \"positions\": {", clip.frame_count(),
                clip.frame_time, rest(geo::Head, 1) - rest.col(1).minCoeff());
    std::vector<int> frames;
    for (int i = first_frame_arg; i < argc; ++i) {
      const int t = std::atoi(argv[i]);
      if (t < 0 || t >= clip.frame_count()) {
        std::fprintf(stderr, "joint_positions: %s has %d frames; frame %d does not exist\n", argv[1],
                     clip.frame_count(), t);
        return 1;
      }
      frames.push_back(t);
      std::printf("%s\"%d\": {", i > first_frame_arg ? ", " : "", t);
      for (int j = 0; j < clip.skeleton.joint_count(); ++j) {
        const Eigen::RowVector3d p = P.row(Eigen::Index(t) * clip.skeleton.joint_count() + j);
        std::printf("%s\"%s\": [%.6f, %.6f, %.6f]", j ? ", " : "", clip.skeleton.names[j].c_str(), p.x(), p.y(), p.z());
      }
      std::printf("}");
    }
    std::printf("}");
    if (with_mesh) {
      std::printf(", \"vertices\": {");
      for (size_t k = 0; k < frames.size(); ++k) {
        const Eigen::MatrixX3d V = geo::linear_blend_skinning(character.V, character.W, character.rest_joints, R, P, frames[k]);
        std::printf("%s\"%d\": [", k ? ", " : "", frames[k]);
        for (Eigen::Index v = 0; v < V.rows(); v += 20)
          std::printf("%s[%.5f, %.5f, %.5f]", v ? ", " : "", V(v, 0), V(v, 1), V(v, 2));
        std::printf("]");
      }
      std::printf("}");
    }
    std::printf("}\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "joint_positions: %s\n", e.what());
    return 1;
  }
  return 0;
}
