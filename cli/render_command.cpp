#include "cli/render_command.h"

#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "cli/args.h"
#include "formats/image.h"
#include "meshret/evaluate.h"
#include "meshret/metrics.h"
#include "train/dataset.h"
#include "train/pictures.h"

namespace meshret::cli {

namespace {

const char* kRenderHelp = R"(usage: meshret render --character FILE --motion FILE [--frames a,b,c] --out FILE.png

Draws a contact sheet of a motion on a character: the chosen frames side by side, seen from the
front (top row) and from the character's left (bottom row), each labelled with its frame, time
and the share of arm vertices inside the torso, which are painted red (the penetration metric's
own test). Body parts are coloured: torso grey, head beige, left arm blue, right arm green,
legs dark grey.

options:
  --character FILE   the character (.npz, .glb/.gltf, .obj)
  --motion FILE      the motion (.bvh, or a skinned .glb/.gltf's animation), played with the
                     character's own bone lengths; its root is scaled by the hip heights when
                     it was made on a taller or shorter character
  --frames a,b,c     0-based frames to show (default: four spread over the clip)
  --height PX        pixels per figure (default 360)
  --out FILE.png     the picture (written atomically)

example:
  meshret retarget --method copy --source a.npz --target b.npz --motion clap.bvh --out clap_b.bvh
  meshret render --character b.npz --motion clap_b.bvh --frames 0,40,80 --out clap_b.png
)";

std::vector<int> parse_frames(const std::string& text, int frame_count) {
  std::vector<int> frames;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    size_t used = 0;
    int f = -1;
    try {
      f = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    AG_CHECK(used == item.size() && !item.empty(), "--frames wants whole numbers separated by commas, not '", text, "'");
    AG_CHECK(f >= 0 && f < frame_count, "--frames: frame ", f, " does not exist; the motion has ", frame_count,
             " frames (0..", frame_count - 1, ")");
    frames.push_back(f);
  }
  AG_CHECK(!frames.empty(), "--frames names no frame");
  return frames;
}

}  // namespace

int run_render_command(int argc, char** argv) {
  try {
    Args args(argc, argv, 1, {"character", "motion", "frames", "height", "out"}, {});
    if (args.help()) return std::cout << kRenderHelp, 0;
    const std::string out = args.required("out");
    const long long height = args.integer("height", 360);
    AG_CHECK(height >= 60 && height <= 4000, "--height wants 60..4000 pixels, got ", height);
    const geo::CharacterLoadResult loaded = geo::read_character_file(args.required("character"));
    AG_CHECK(loaded.ok(), loaded.error);
    const geo::Character& c = loaded.character;
    geo::MixamoClip clip = load_clip(args.required("motion"));
    AG_CHECK(clip.frame_count() > 0, args.required("motion"), ": no frames");
    // The motion's rest hips height against the character's: a clip made on another character
    // would float or sink on this one.
    const double motion_hips = clip.skeleton.offsets(0, 1);
    if (motion_hips > 0 && std::abs(c.hip_height / motion_hips - 1) > 0.02) {
      clip.root *= c.hip_height / motion_hips;
      std::cout << "the motion's rest hips are " << motion_hips << " cm high, " << c.name << "'s " << c.hip_height
                << " cm: its root is scaled by " << c.hip_height / motion_hips << "\n";
    }
    clip.skeleton = c.skeleton;
    const int T = clip.frame_count();
    const std::vector<int> frames =
        args.has("frames") ? parse_frames(args.get("frames"), T)
                           : std::vector<int>{0, std::max(0, T / 3), std::max(0, 2 * T / 3), T - 1};
    std::vector<train::Panel> front, side;
    for (int f : frames) {
      // Only the shown frames are measured: the inside test is the expensive part.
      const geo::MixamoClip one = geo::clip_frames(clip, f, 1);
      const double inside = penetration_per_frame(c, one.Q, one.root)[0];
      char label[96];
      std::snprintf(label, sizeof label, "FRAME %d  %.2f S\n%.1f%% INSIDE", f, f * clip.frame_time, inside);
      front.push_back({&c, &clip, f, std::string(label) + "\nFRONT", true, false});
      side.push_back({&c, &clip, f, std::string(label) + "\nSIDE", true, true});
    }
    const std::string error = geo::write_png(out, train::draw_sheet({front, side}, int(height)));
    AG_CHECK(error.empty(), error);
    std::cout << "wrote " << out << ": " << frames.size() << " frames of " << T << " on " << c.name
              << ", front and side; red: arm vertices inside the torso\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "meshret render: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace meshret::cli
