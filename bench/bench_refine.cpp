// Benchmark of the per-frame work on a real Mixamo pair: the penetration metric (meshret/metrics.h)
// on Ortiz, the largest shared character, and the retarget-time refinement (meshret/refine.h):
// output frames per second of Copy+refine at several step counts, each on 1 and on all OpenMP
// threads. Prints a table of medians; asserts nothing. Needs
// ../shared/data/mixamo (or MESHRET_SHARED_DATA); says so and stops without it.
//
//   bench_refine [--repeats N] [--frames T] [--steps 10,20,40]
#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <sstream>

#include "cli/args.h"
#include "bench/timing.h"
#include "meshret/evaluate.h"
#include "meshret/retarget.h"
#include "train/dataset.h"

using namespace meshret;
namespace fs = std::filesystem;

int run(int argc, char** argv) {
  const meshret::cli::Args args(argc, argv, 1, {"repeats", "frames", "steps"}, {});
  if (args.help()) {
    std::printf("bench_refine [--repeats N] [--frames T] [--steps 10,20,40]\n");
    return 0;
  }
  const int repeats = int(args.integer_in("repeats", 3, 1, 1000000));
  const int frames = int(args.integer_in("frames", 90, 2, 100000000));
  const std::string steps_list = args.get("steps", "10,20,40");
  const fs::path data = fs::path(MESHRET_SHARED_DATA) / "mixamo";
  if (!fs::exists(data)) {
    std::printf("bench_refine: no real data at %s, nothing measured\n", data.string().c_str());
    return 0;
  }
  const PreparedCharacter a = data::load_character((data / "characters/test/Mousey.npz").string());
  const PreparedCharacter b = data::load_character((data / "characters/test/Ortiz.npz").string());
  geo::MixamoClip input = geo::clip_frames(resample_clip(load_clip((data / "motions/Mousey/Gangnam_Style.bvh").string()), 30), 0, frames);
  input.skeleton = a.character.skeleton;
  std::printf("%s; medians of %d runs\nMousey -> Ortiz, Gangnam_Style, %d frames at 30 fps, windows of 30 frames, hop 15\n\n",
              bench::cpu_model().c_str(), repeats, frames);
  const int all = omp_get_max_threads();
  const geo::MixamoClip copy = copy_retarget(input, a.character, b.character);
  std::printf("%-30s %8s %14s\n", "penetration metric on Ortiz", "threads", "frames/s");
  for (int threads : {1, all}) {
    omp_set_num_threads(threads);
    const double t = bench::median_seconds(repeats, [&] { penetration_percent(b.character, copy.Q, copy.root); });
    std::printf("%-30s %8d %14.1f\n", "", threads, frames / t);
    if (all == 1) break;
  }
  std::printf("\n%-8s %8s %14s\n", "steps", "threads", "frames/s");
  std::stringstream list(steps_list);
  std::string item;
  while (std::getline(list, item, ',')) {
    RetargetOptions o;
    o.refine = std::stoi(item);
    for (int threads : {1, all}) {
      if (threads == 1 && all == 1 && threads != all) continue;
      omp_set_num_threads(threads);
      const double t = bench::median_seconds(repeats, [&] { retarget_clip(a, b, input, o); }, 0);
      std::printf("%-8d %8d %14.1f\n", o.refine, threads, frames / t);
      if (all == 1) break;
    }
  }
  omp_set_num_threads(all);
  return 0;
}

int main(int argc, char** argv) {
  return meshret::cli::run_tool("bench_refine", [&] { return run(argc, argv); });
}
