// The Copy baseline on the real Mixamo data (../shared/data/mixamo): for every motion that both
// Mousey and Ortiz have frame-aligned, Copy from one onto the other, evaluated against Mixamo's
// own version on the target (ground truth). Prints one row per source/target/motion and the means.
//
//   copy_baseline_real [DATA_DIR] [--frames N] [--canonical-rest 0|1]
//   (default ../shared/data/mixamo, all frames; --canonical-rest 1 measures the rest-pose rule
//    issue 29 asked for, every rest straightened: docs/YOUR_CHARACTER.md, "A-pose")
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "cli/args.h"
#include "formats/character_npz.h"
#include "geometry/character.h"
#include "geometry/rest_pose.h"
#include "meshret/evaluate.h"

namespace fs = std::filesystem;
using namespace meshret;

int main(int argc, char** argv) {
  return cli::run_tool("copy_baseline_real", [&] {
    const cli::Args args(argc, argv, 1, {"frames", "canonical-rest"}, {}, 1);
    if (args.help()) {
      std::printf("copy_baseline_real [DATA_DIR] [--frames N] [--canonical-rest 0|1]: the Copy baseline on the real\n"
                  "Mousey/Ortiz pairs (--canonical-rest 1: with both rests' arms straightened to horizontal)\n");
      return 0;
    }
    const std::string dir = args.positional().empty() ? "../shared/data/mixamo" : args.positional()[0];
    const int max_frames = int(args.integer("frames", 0));
    // --canonical-rest 1: both characters' arms straightened to horizontal whatever their angle
    // (the loaders' rule with a tolerance of 0), Copy taken between those rests, the result
    // brought back to the target's own rest before it is scored.
    const bool canonical = args.integer("canonical-rest", 0) != 0;
    const std::string names[2] = {"Mousey", "Ortiz"};
    geo::Character chars[2], straight[2];
    SensorSet sensors[2];
    for (int k = 0; k < 2; ++k) {
      const geo::CharacterLoadResult r = geo::load_character_npz(dir + "/characters/test/" + names[k] + ".npz");
      if (!r.ok()) throw std::runtime_error(r.error);
      chars[k] = r.character;
      straight[k] = chars[k];
      if (canonical) {
        std::vector<std::string> warnings;
        geo::to_t_pose(straight[k], warnings, 0.0);
        AG_CHECK(geo::finalize_character(straight[k]).empty(), names[k], ": not a character after straightening");
      }
      sensors[k] = derive_sensors(chars[k]);
      std::printf("%s: height %.1f cm, hips %.1f cm, %d/%d valid sensors, arm radius %.2f cm\n", names[k].c_str(),
                  chars[k].height, chars[k].hip_height, sensors[k].valid_count(), sensors[k].size(), sensors[k].arm_radius);
    }
    std::printf("\n%-9s %-9s %-22s %7s %10s %10s %10s %10s %9s %9s\n", "source", "target", "motion", "frames", "MSE",
                "MSE local", "contact", "contact 2R", "pen. %", "src pen %");
    double sums[6] = {0, 0, 0, 0, 0, 0};
    int rows = 0;
    for (const auto& entry : fs::directory_iterator(dir + "/motions/Mousey")) {
      const std::string motion = entry.path().filename().string();
      const std::string other = dir + "/motions/Ortiz/" + motion;
      if (!fs::exists(other)) continue;
      geo::MixamoClip clips[2] = {resample_clip(load_clip(entry.path().string()), 30),
                                  resample_clip(load_clip(other), 30)};
      if (clips[0].frame_count() != clips[1].frame_count()) {
        std::printf("%-9s %-9s %-22s skipped: not frame-aligned (%d and %d frames)\n", "-", "-",
                    entry.path().stem().string().c_str(), clips[0].frame_count(), clips[1].frame_count());
        continue;
      }
      if (max_frames > 0)
        for (geo::MixamoClip& c : clips) c = geo::clip_frames(c, 0, max_frames);
      for (int s = 0; s < 2; ++s) {
        const int t = 1 - s;
        // The input plays on the source character's skeleton.
        geo::MixamoClip input = clips[s];
        input.skeleton = chars[s].skeleton;
        const geo::MixamoClip copy =
            canonical ? geo::clip_to_file_rest(copy_retarget(geo::clip_to_t_pose(input, straight[s].rest_change),
                                                             straight[s], straight[t]),
                                               straight[t].rest_change)
                      : copy_retarget(input, chars[s], chars[t]);
        const RetargetMetrics m =
            evaluate_retarget({&chars[s], &sensors[s]}, {&chars[t], &sensors[t]}, input, copy, &clips[t]);
        std::printf("%-9s %-9s %-22s %7d %10.5f %10.5f %10.3f %10.5f %9.2f %9.2f\n", names[s].c_str(), names[t].c_str(),
                    entry.path().stem().string().c_str(), copy.frame_count(), m.mse, m.mse_local, m.contact,
                    m.contact_2r, m.penetration, m.source_penetration);
        const double values[6] = {m.mse, m.mse_local, m.contact, m.contact_2r, m.penetration, m.source_penetration};
        for (int k = 0; k < 6; ++k) sums[k] += values[k];
        ++rows;
      }
    }
    if (rows)
      std::printf("%-9s %-9s %-22s %7s %10.5f %10.5f %10.3f %10.5f %9.2f %9.2f\n", "mean", "", "", "", sums[0] / rows,
                  sums[1] / rows, sums[2] / rows, sums[3] / rows, sums[4] / rows, sums[5] / rows);
    return 0;
  });
}
