// Does the result depend on the rest pose a target's file was saved in? One character saved in
// its own rest pose (T), and as copies A-posed by 20 and 40 degrees (its mesh skinned into the
// A-pose and that pose made the rest, as a DCC tool would export it), each read the way the FBX,
// glTF and OBJ loaders read a file (to_t_pose). A real Mixamo clip is retargeted onto each by
// Copy and by Copy+refine and written back on that file's own rest pose; the table gives, per
// variant, the largest world joint distance over the whole clip from the T file's result, over
// the character's height. Issue 29 asks for at most 0.001.
//
//   rest_pose_table [DATA_DIR] [--frames N] [--refine STEPS] [--clip NAME] [--targets A,B]
//   (default ../shared/data/mixamo, 300 frames, the default refinement, Mousey's Angry onto
//    Ortiz and a synthetic average body; "synthetic" names the latter in --targets)
#include <cstdio>
#include <string>
#include <vector>

#include "cli/args.h"
#include "geometry/forward_kinematics.h"
#include "geometry/resample.h"
#include "meshret/evaluate.h"
#include "meshret/retarget.h"
#include "synth/character_generator.h"
#include "train/dataset.h"

using namespace meshret;

namespace {

// The world joint positions (T*22 x 3) of a result on the file's own rest pose.
Eigen::MatrixX3d world_joints_on_file_rig(const PreparedCharacter& target, const geo::MixamoClip& result) {
  const geo::MixamoClip on_file = target.character.rest_change.active()
                                      ? geo::clip_to_file_rest(result, target.character.rest_change)
                                      : result;
  geo::Matrix3dList R;
  Eigen::MatrixX3d P;
  geo::forward_kinematics(on_file.skeleton, on_file.Q, on_file.root, R, P);
  return P;
}

geo::Character synthetic_average() {
  synth::CharacterBuildOptions o;
  o.target_triangles = 6000;
  const synth::GeneratedCharacter g =
      synth::generate_character(synth::random_character_params(21, synth::BodyType::Average, "Synthetic"), o);
  AG_CHECK(g.ok(), g.error);
  return g.character;
}

// The character as the loaders would read a file of it saved with its arms lowered by `degrees`
// (0: its own rest pose).
PreparedCharacter saved_in_rest(geo::Character c, double degrees, const std::string& name) {
  if (degrees != 0) AG_CHECK(geo::pose_into_rest(c, geo::arms_lowered(degrees)).empty(), name, ": cannot A-pose");
  std::vector<std::string> warnings;
  geo::to_t_pose(c, warnings);
  AG_CHECK(geo::finalize_character(c).empty(), name, ": not a character after to_t_pose");
  return prepare_character(c, name, name);
}

}  // namespace

int main(int argc, char** argv) {
  return cli::run_tool("rest_pose_table", [&] {
    const cli::Args args(argc, argv, 1, {"frames", "refine", "clip", "targets"}, {}, 1);
    if (args.help()) {
      std::printf("rest_pose_table [DATA_DIR] [--frames N] [--refine STEPS] [--clip NAME] [--targets A,B]\n");
      return 0;
    }
    const std::string dir = args.positional().empty() ? "../shared/data/mixamo" : args.positional()[0];
    const std::string clip_name = args.get("clip", "Angry");
    const std::vector<std::string> targets =
        args.has("targets") ? args.list("targets") : std::vector<std::string>{"Ortiz", "synthetic"};
    const int frames = int(args.integer("frames", 300)), steps = int(args.integer("refine", RefineOptions{}.iterations));
    const PreparedCharacter source = data::load_character(dir + "/characters/test/Mousey.npz");
    geo::MixamoClip input =
        geo::clip_frames(resample_clip(load_clip(dir + "/motions/Mousey/" + clip_name + ".bvh"), 30), 0, frames);
    input.skeleton = source.character.skeleton;
    RetargetOptions copy;
    copy.refine = 0;
    RetargetOptions refined = default_refinement();
    refined.refine = steps;
    std::printf("Mousey's %s (%d frames) onto each target saved in three rest poses, written back on each\n"
                "file's rest; largest world joint distance from the T file's result over the whole clip,\n"
                "over the target's height (issue 29: at most 0.001)\n\n",
                clip_name.c_str(), input.frame_count());
    std::printf("| target | arms in its own rest (deg) | saved as | Copy | Copy+refine (%d steps) |\n", steps);
    std::printf("| --- | ---: | --- | ---: | ---: |\n");
    for (const std::string& name : targets) {
      const geo::Character base = name == "synthetic"
                                      ? synthetic_average()
                                      : data::load_character(dir + "/characters/test/" + name + ".npz").character;
      const double own_angle = geo::t_pose_change(base.skeleton, 0).max_angle_deg;
      std::vector<Eigen::MatrixX3d> reference;  // Copy, Copy+refine on the T file
      for (const double degrees : {0.0, 20.0, 40.0}) {
        const PreparedCharacter target = saved_in_rest(base, degrees, name);
        double worst[2] = {0, 0};
        int k = 0;
        for (const RetargetOptions* o : {&copy, &refined}) {
          const Eigen::MatrixX3d joints =
              world_joints_on_file_rig(target, retarget_or_copy(source, target, input, *o));
          if (degrees == 0)
            reference.push_back(joints);
          else
            worst[k] = (joints - reference[size_t(k)]).rowwise().norm().maxCoeff() / base.height;
          ++k;
        }
        if (degrees == 0)
          std::printf("| %s | %.1f | T (its own) | - | - |\n", name.c_str(), own_angle);
        else
          std::printf("| %s | %.1f | A%.0f | %.4f | %.4f |\n", name.c_str(), own_angle, degrees, worst[0], worst[1]);
        std::fflush(stdout);
      }
    }
    return 0;
  });
}
