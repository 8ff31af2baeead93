// World joint positions of a motion by the project's own forward kinematics, as JSON, for checks
// in other programs (tools/blender_check.sh compares them with what Blender imports).
//
//   joint_positions MOTION [--mesh CHARACTER] FRAME [FRAME ...]   (--mesh may stand anywhere)
//       MOTION: .bvh, .glb or .gltf (meshret::load_clip). Prints
//       {"frames": N, "frame_time": S, "height": H, "positions": {"FRAME": {"Joint": [x, y, z]}}}
//       in centimetres, Y up, facing +Z; "height" is the rest skeleton's Head-over-toes height.
//       With --mesh, also "vertices": {"FRAME": [[x, y, z], ...]}: every 20th vertex of the
//       character (any loader's file) posed by the clip with the project's skinning.
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli/args.h"
#include "geometry/forward_kinematics.h"
#include "geometry/skinning.h"
#include "meshret/evaluate.h"
#include "train/dataset.h"

int main(int argc, char** argv) {
  const char* usage = "usage: joint_positions MOTION [--mesh CHARACTER] FRAME [FRAME ...]\n";
  return meshret::cli::run_tool("joint_positions", [&] {
    const meshret::cli::Args args(argc, argv, 1, {"mesh"}, {}, meshret::cli::Args::kAnyNumber);
    if (args.help()) return std::printf("%s", usage), 0;
    const std::vector<std::string>& given = args.positional();
    if (given.size() < 2) return std::fprintf(stderr, "%s", usage), 2;
    const std::string& motion = given[0];
    geo::MixamoClip clip = meshret::load_clip(motion);
    geo::Character character;
    const bool with_mesh = args.has("mesh");
    if (with_mesh) {
      const geo::CharacterLoadResult r = geo::read_character_file(args.get("mesh"));
      if (!r.ok()) throw std::runtime_error(r.error);
      character = r.character;
      clip.skeleton = character.skeleton;
    }
    std::vector<int> frames;
    for (size_t i = 1; i < given.size(); ++i) {
      const long long t = meshret::cli::parse_integer(given[i], "a frame");
      if (t < 0 || t >= clip.frame_count()) {
        std::fprintf(stderr, "joint_positions: %s has %d frames; frame %lld does not exist\n", motion.c_str(),
                     clip.frame_count(), t);
        return 1;
      }
      frames.push_back(int(t));
    }
    geo::Matrix3dList R;
    Eigen::MatrixX3d P;
    geo::forward_kinematics(clip.skeleton, clip.Q, clip.root, R, P);
    const Eigen::MatrixX3d rest = geo::rest_joint_positions(clip.skeleton);
    std::printf("{\"frames\": %d, \"frame_time\": %.9g, \"height\": %.6f, \"positions\": {", clip.frame_count(),
                clip.frame_time, rest(geo::Head, 1) - rest.col(1).minCoeff());
    for (size_t k = 0; k < frames.size(); ++k) {
      const int t = frames[k];
      std::printf("%s\"%d\": {", k ? ", " : "", t);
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
    return 0;
  });
}
