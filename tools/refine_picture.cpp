// One real pair before and after the refinement, as a picture: a clip of the source character
// retargeted onto the target by Copy and by Copy+refine (`meshret retarget --method copy
// --refine N`), the first N frames at 30 fps, shown at the frame where Copy's penetration is
// worst: source | Copy | Copy+refine, labelled, the arm vertices inside the torso in red (the
// penetration metric's own test). Prints that frame's penetration for the source, Copy and
// Copy+refine, and their means over the frames. Defaults: Mousey onto Ortiz, Angry (of Mousey's
// nine clips the one whose Copy onto Ortiz penetrates most in its first 300 frames, 68 % of the
// arm vertices against 0.8 to 19 % for the others, `--survey`; its arms are crossed, and Mousey
// itself has 49 % inside), the picture to docs/refine_before_after.png.
//
//   refine_picture [--source A.npz] [--target B.npz] [--motion CLIP.bvh] [--frames N]
//                  [--refine STEPS] [--height PIXELS] [--out PNG]
//   refine_picture --survey [--source A.npz] [--target B.npz] [--frames N]
//       Copy's penetration of every clip in the source's motion folder (DATA/motions/NAME/, DATA
//       two folders above the source file), mean and worst frame; no refinement, no picture.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <numeric>
#include <string>
#include <vector>

#include "cli/args.h"
#include "meshret/evaluate.h"
#include "meshret/retarget.h"
#include "train/dataset.h"
#include "train/pictures.h"
#include "train/progress.h"

namespace fs = std::filesystem;
using namespace meshret;

namespace {

const char* kHelp = R"(usage: refine_picture [--source A.npz] [--target B.npz] [--motion CLIP.bvh] [--frames N]
                      [--refine STEPS] [--height PIXELS] [--out PNG]
       refine_picture --survey [--source A.npz] [--target B.npz] [--frames N]

Copy and Copy+refine of one clip from the source character onto the target (first N frames at
30 fps, default 300), pictured at the frame where Copy penetrates the most: source | Copy |
Copy+refine, the arm vertices inside the torso in red. Prints that frame's penetration.
Defaults: ../shared/data/mixamo/characters/test/Mousey.npz onto Ortiz.npz, the clip
../shared/data/mixamo/motions/Mousey/Angry.bvh, 40 refinement steps per window, a
picture 480 pixels high (figures) in docs/refine_before_after.png.
--survey lists Copy's penetration (mean and worst frame) of every clip of the source's folder.
)";

double mean(const std::vector<double>& v) { return std::accumulate(v.begin(), v.end(), 0.0) / double(v.size()); }

std::string upper(std::string s) {
  for (char& c : s) c = char(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  return cli::run_tool("refine_picture", [&] {
    const cli::Args args(argc, argv, 1, {"source", "target", "motion", "frames", "refine", "height", "out"},
                         {"survey"});
    if (args.help()) return std::cout << kHelp, 0;
    const std::string data = "../shared/data/mixamo";
    const std::string source_file = args.get("source", data + "/characters/test/Mousey.npz");
    const std::string target_file = args.get("target", data + "/characters/test/Ortiz.npz");
    const int frames = int(args.integer("frames", 300));
    AG_CHECK(frames > 0, "--frames must be positive, got ", frames);
    const PreparedCharacter a = data::load_character(source_file);
    const PreparedCharacter b = data::load_character(target_file);
    const auto prepared = [&](const std::string& file) {
      geo::MixamoClip clip = geo::clip_frames(resample_clip(load_clip(file), 30), 0, frames);
      clip.skeleton = a.character.skeleton;  // an input plays on its character
      return clip;
    };

    if (args.has("survey")) {
      const fs::path folder = fs::path(source_file).parent_path().parent_path().parent_path() / "motions" / a.name;
      std::vector<fs::path> files;
      for (const auto& entry : fs::directory_iterator(folder))
        if (entry.path().extension() == ".bvh") files.push_back(entry.path());
      std::sort(files.begin(), files.end());
      std::printf("Copy %s -> %s, first %d frames at 30 fps\n%-24s %7s %8s %6s\n", a.name.c_str(), b.name.c_str(),
                  frames, "clip", "pen %", "worst %", "frame");
      for (const fs::path& file : files) {
        const geo::MixamoClip input = prepared(file.string());
        const geo::MixamoClip copy = copy_retarget(input, a.character, b.character);
        const std::vector<double> per = penetration_per_frame(b.character, copy.Q, copy.root);
        const auto worst = std::max_element(per.begin(), per.end());
        std::printf("%-24s %7.2f %8.2f %6d\n", file.stem().string().c_str(), mean(per), *worst,
                    int(worst - per.begin()));
        std::fflush(stdout);
      }
      return 0;
    }

    const std::string motion = args.get("motion", data + "/motions/Mousey/Angry.bvh");
    const geo::MixamoClip input = prepared(motion);
    const geo::MixamoClip copy = copy_retarget(input, a.character, b.character);
    RetargetOptions o;
    o.refine = int(args.integer("refine", RefineOptions{}.iterations));
    AG_CHECK(o.refine > 0, "--refine wants a number of steps, 1 or more, not ", o.refine);
    o.progress = train::progress_bar_report("frames");
    const geo::MixamoClip refined = retarget_clip(a, b, input, o);

    const std::vector<double> per_source = penetration_per_frame(a.character, input.Q, input.root);
    const std::vector<double> per_copy = penetration_per_frame(b.character, copy.Q, copy.root);
    const std::vector<double> per_refined = penetration_per_frame(b.character, refined.Q, refined.root);
    const int frame = int(std::max_element(per_copy.begin(), per_copy.end()) - per_copy.begin());
    const std::string clip = fs::path(motion).stem().string();
    char pen[3][32];
    std::snprintf(pen[0], sizeof pen[0], "%.1f%% INSIDE", per_source[size_t(frame)]);
    std::snprintf(pen[1], sizeof pen[1], "%.1f%% INSIDE", per_copy[size_t(frame)]);
    std::snprintf(pen[2], sizeof pen[2], "%.1f%% INSIDE", per_refined[size_t(frame)]);
    const std::string where = upper(clip) + " FRAME " + std::to_string(frame);
    const std::vector<train::Panel> panels{
        {&a.character, &input, frame, "SOURCE\n" + upper(a.name) + "\n" + pen[0] + "\n" + where, true},
        {&b.character, &copy, frame, "COPY\n" + upper(b.name) + "\n" + pen[1], true},
        {&b.character, &refined, frame,
         "COPY+REFINE\n" + upper(b.name) + "\n" + pen[2] + "\n" + std::to_string(o.refine) + " STEPS", true}};
    const std::string out = args.get("out", "docs/refine_before_after.png");
    if (fs::path(out).has_parent_path()) fs::create_directories(fs::path(out).parent_path());
    const std::string error = train::render_panels(out, panels, int(args.integer("height", 480)));
    AG_CHECK(error.empty(), error);
    std::printf("%s -> %s, %s, first %d frames at 30 fps, %d refinement steps per window\n", a.name.c_str(),
                b.name.c_str(), clip.c_str(), input.frame_count(), o.refine);
    std::printf(
        "frame %d (Copy's worst): arm vertices inside the torso: source %.2f %%, Copy %.2f %%, Copy+refine "
        "%.2f %%\n",
        frame, per_source[size_t(frame)], per_copy[size_t(frame)], per_refined[size_t(frame)]);
    std::printf("mean over the %d frames: source %.2f %%, Copy %.2f %%, Copy+refine %.2f %%\n", input.frame_count(),
                mean(per_source), mean(per_copy), mean(per_refined));
    std::printf("wrote %s (%lld bytes)\n", out.c_str(), (long long)fs::file_size(out));
    return 0;
  });
}
