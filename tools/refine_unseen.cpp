// Copy against Copy+refine on characters that have no ground truth: every Mousey and Ortiz clip
// of the real data (../shared/data/mixamo) retargeted onto each target character (default the
// unseen Castle_Guard, Man and Mutant), first N frames at 30 fps. Prints per clip and target the
// paper's contact error (with its close pairs), contact 2R, penetration, foot skating and floor
// penetration (meshret/feet.h), and the means.
// (Where a ground truth exists, `meshret eval --refine N` gives the same rows with the MSE.)
//
//   refine_unseen [DATA_DIR] [--frames N] [--refine STEPS] [--targets A,B,C] [--no-feet] [--no-guard]
//   (--no-feet: the refinement as it was before the feet term: no feet weight, the legs at the full step;
//    --no-guard: without the penetration guard of meshret/retarget.h, as before it existed)
// `meshret eval --model none --targets ... --sources Mousey,Ortiz --by target` gives the same
// comparison per target with the means over Copy's.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/args.h"
#include "meshret/evaluate.h"
#include "meshret/retarget.h"
#include "train/dataset.h"

namespace fs = std::filesystem;
using namespace meshret;

int main(int argc, char** argv) {
  return cli::run_tool("refine_unseen", [&] {
    const cli::Args args(argc, argv, 1, {"frames", "refine", "targets"}, {"no-feet", "no-guard"}, 1);
    if (args.help()) {
      std::printf("refine_unseen [DATA_DIR] [--frames N] [--refine STEPS] [--targets A,B,C] [--no-feet] [--no-guard]\n");
      return 0;
    }
    const std::string dir = args.positional().empty() ? "../shared/data/mixamo" : args.positional()[0];
    const std::vector<std::string> targets =
        args.has("targets") ? args.list("targets") : std::vector<std::string>{"Castle_Guard", "Man", "Mutant"};
    const int frames = int(args.integer("frames", 300)), steps = int(args.integer("refine", RefineOptions{}.iterations));
    const bool no_feet = args.has("no-feet"), no_guard = args.has("no-guard");
    const std::string sources[2] = {"Mousey", "Ortiz"};
    std::vector<PreparedCharacter> from, to;
    for (const std::string& s : sources) from.push_back(data::load_character(dir + "/characters/test/" + s + ".npz"));
    for (const std::string& t : targets) to.push_back(data::load_character(dir + "/characters/test/" + t + ".npz"));
    RetargetOptions o;
    o.refine = steps;
    if (no_feet) o.refine_options.weights.feet = 0, o.refine_options.leg_step = 1;
    if (no_guard) o.guard = false;
    std::printf("%d refinement steps per window, first %d frames at 30 fps\n", steps, frames);
    std::printf("%-7s %-13s %-22s %6s | %8s %6s %9s %7s %7s %8s | %8s %9s %7s %7s %8s\n", "source", "target", "clip",
                "frames", "contact", "close", "contact2R", "pen %", "skate", "floor", "contact", "contact2R", "pen %",
                "skate", "floor");
    constexpr int kSums = 10;
    double sum[kSums] = {};
    int rows = 0;
    for (int s = 0; s < 2; ++s)
      for (const auto& entry : fs::directory_iterator(dir + "/motions/" + sources[s])) {
        geo::MixamoClip input = geo::clip_frames(resample_clip(load_clip(entry.path().string()), 30), 0, frames);
        input.skeleton = from[s].character.skeleton;
        for (const PreparedCharacter& b : to) {
          const Subject sa = subject_of(from[s]), sb = subject_of(b);
          const RetargetMetrics mc =
              evaluate_retarget(sa, sb, input, copy_retarget(input, from[s].character, b.character), nullptr);
          const RetargetMetrics mr =
              evaluate_retarget(sa, sb, input, retarget_clip(from[s], b, input, o), nullptr, 20, mc.source_penetration);
          std::printf("%-7s %-13s %-22s %6d | %8.3f %6lld %9.3f %7.2f %7.4f %8.5f | %8.3f %9.3f %7.2f %7.4f %8.5f\n",
                      sources[s].c_str(), b.name.c_str(), entry.path().stem().string().c_str(), input.frame_count(),
                      mc.contact, (long long)mc.contact_pairs, mc.contact_2r, mc.penetration, mc.foot_skating,
                      mc.floor_penetration, mr.contact, mr.contact_2r, mr.penetration, mr.foot_skating,
                      mr.floor_penetration);
          std::fflush(stdout);
          const double v[kSums] = {mc.contact,     mc.contact_2r,   mc.penetration,      mc.foot_skating,
                                   mc.floor_penetration, mr.contact, mr.contact_2r, mr.penetration,
                                   mr.foot_skating, mr.floor_penetration};
          for (int k = 0; k < kSums; ++k) sum[k] += v[k];
          ++rows;
        }
      }
    if (rows)
      std::printf(
          "%-7s %-13s %-22s %6d | %8.3f %6s %9.3f %7.2f %7.4f %8.5f | %8.3f %9.3f %7.2f %7.4f %8.5f   (Copy | Copy+refine)\n",
          "mean", "", "", rows, sum[0] / rows, "", sum[1] / rows, sum[2] / rows, sum[3] / rows, sum[4] / rows,
          sum[5] / rows, sum[6] / rows, sum[7] / rows, sum[8] / rows, sum[9] / rows);
    return 0;
  });
}
