// How the feet of the real Mixamo clips meet the floor, to choose and check the thresholds of the
// foot contact (meshret/feet.h): every clip of Mousey and Ortiz on its own character at 30 fps,
// per clip the lowest foot vertex's height above the floor (percentiles, cm and in heights), the
// horizontal speed of the frames whose foot is within the height band, the share of (foot, frame)
// entries in contact, and the clip's own floor penetration. Then, per character of the data, its
// feet in the rest pose: the lowest foot vertex above the floor, and the lowest of the points the
// refinement's feet term samples (meshret/foot_term.h).
//
//   foot_survey [DATA_DIR] [--height-band X] [--speed-limit X] [--frames N]
//       (default ../shared/data/mixamo, the FootContactOptions defaults, all frames)
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "cli/args.h"
#include "formats/character_npz.h"
#include "meshret/evaluate.h"
#include "meshret/foot_term.h"

namespace fs = std::filesystem;
using namespace meshret;

namespace {

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[size_t(p * double(v.size() - 1) + 0.5)];
}

}  // namespace

int main(int argc, char** argv) {
  return cli::run_tool("foot_survey", [&] {
    const cli::Args args(argc, argv, 1, {"height-band", "speed-limit", "frames"}, {}, 1);
    if (args.help()) {
      std::printf("foot_survey [DATA_DIR] [--height-band X] [--speed-limit X] [--frames N]: how the real clips' feet "
                  "meet the floor\n");
      return 0;
    }
    const std::string dir = args.positional().empty() ? "../shared/data/mixamo" : args.positional()[0];
    FootContactOptions o;
    o.height_band = args.number("height-band", o.height_band);
    o.speed_limit = args.number("speed-limit", o.speed_limit);
    const int max_frames = int(args.integer("frames", 0));
    std::printf("contact: lowest foot vertex within %.3f h of the floor, slower than %.3f h/s\n\n", o.height_band,
                o.speed_limit);
    std::printf("%-8s %-22s %6s %28s %22s %9s %11s\n", "char", "clip", "frames", "lowest cm p5 / p25 / p50",
                "speed low, h/s p50/p90", "contact", "floor pen h");
    std::vector<double> all_slow;  // speeds in the height band, every clip, h/s
    for (const std::string name : {"Mousey", "Ortiz"}) {
      const geo::CharacterLoadResult r = geo::load_character_npz(dir + "/characters/test/" + name + ".npz");
      if (!r.ok()) throw std::runtime_error(r.error);
      const geo::Character& c = r.character;
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(dir + "/motions/" + name)) files.push_back(e.path());
      std::sort(files.begin(), files.end());
      for (const fs::path& file : files) {
        geo::MixamoClip clip = resample_clip(load_clip(file.string()), 30);
        if (max_frames > 0) clip = geo::clip_frames(clip, 0, std::min(max_frames, clip.frame_count()));
        clip.skeleton = c.skeleton;  // an input plays on its character
        const FootTrack track = foot_track(c, clip.Q, clip.root, clip.frame_time);
        std::vector<double> lowest, slow;
        for (int f = 0; f < kFeet; ++f)
          for (int t = 0; t < track.frames(); ++t) {
            lowest.push_back(track.lowest[f][t]);
            if (t + 1 < track.frames() && track.lowest[f][t] < o.height_band * c.height)
              slow.push_back(track.speed[f][t] / c.height);
          }
        all_slow.insert(all_slow.end(), slow.begin(), slow.end());
        const FootMetrics self = foot_metrics(track, track, o);
        std::printf("%-8s %-22s %6d %8.2f / %6.2f / %6.2f %12.3f / %6.3f %8.1f%% %11.5f\n", name.c_str(),
                    file.stem().string().c_str(), track.frames(), percentile(lowest, 0.05),
                    percentile(lowest, 0.25), percentile(lowest, 0.5), percentile(slow, 0.5), percentile(slow, 0.9),
                    100.0 * double(self.contact_frames) / double(kFeet * (track.frames() - 1)),
                    self.floor_penetration);
      }
      std::printf("%s: height %.1f cm, so the band is %.1f cm and the speed limit %.1f cm/s\n", name.c_str(), c.height,
                  o.height_band * c.height, o.speed_limit * c.height);
    }
    // Where a planted foot's speed ends and a swinging or sliding one's begins.
    std::printf("\nspeeds of the (foot, frame) entries within the height band, every clip (%zu):\n", all_slow.size());
    const double edges[] = {0, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 1e9};
    for (size_t k = 0; k + 1 < std::size(edges); ++k) {
      const auto n = std::count_if(all_slow.begin(), all_slow.end(),
                                   [&](double v) { return v >= edges[k] && v < edges[k + 1]; });
      std::printf("  %6.3f to %6.3g h/s: %5.1f%%\n", edges[k], edges[k + 1], 100.0 * double(n) / double(all_slow.size()));
    }
    std::printf("\nrest feet (cm above the floor): lowest vertex / lowest sampled point, left and right\n");
    for (const std::string split : {"train", "test"}) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(dir + "/characters/" + split)) files.push_back(e.path());
      std::sort(files.begin(), files.end());
      for (const fs::path& file : files) {
        const geo::CharacterLoadResult r = geo::load_character_npz(file.string());
        if (!r.ok() || r.character.partial_mesh) continue;
        const geo::Character& c = r.character;
        const FootPoints<double> feet = make_foot_points<double>(c);
        std::printf("%-6s %-20s floor %7.2f cm, height %6.1f cm:", split.c_str(), c.name.c_str(), c.floor_y, c.height);
        for (int f = 0; f < kFeet; ++f) {
          double lowest = 1e30, sampled = 1e30;
          for (int v : foot_vertices(c, f)) lowest = std::min(lowest, c.V(v, 1));
          const int begin = f == 0 ? 0 : feet.left_count, end = f == 0 ? feet.left_count : feet.size();
          for (int k = begin; k < end; ++k) sampled = std::min(sampled, c.V(feet.vertices[size_t(k)], 1));
          std::printf("  %6.2f / %6.2f", lowest - c.floor_y, sampled - c.floor_y);
        }
        std::printf("\n");
      }
    }
    return 0;
  });
}
