#include "cli/synth_command.h"

#include "cli/args.h"
#include "cli/command_common.h"
#include "train/pictures.h"
#include "train/progress.h"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>

#include "synth/dataset.h"

namespace meshret::cli {

namespace {

const char* kSynthUsage =
    R"(usage: meshret synth --out DIR [--characters N] [--clips N] [--seed S] [--triangles N] [--no-ground-truth]

Writes a synthetic dataset: N seeded characters on the 22-joint Mixamo skeleton (closed meshes
with smooth skinning weights, thin to obese), clips with real contacts solved on each clip's own
character (clap, hands on hips / belly / head, arms crossed, touching a forearm, scratching the
head; plus wave, arm swings, walk in place, idle sway), and for every clip and every other
character the contact-preserving ground truth. Same seed, same files.

options:
  --out DIR          the dataset folder (created)
  --characters N     number of characters (default 8)
  --clips N          number of clips in all, dealt round-robin over the characters (default 40)
  --seed S           seed of everything (default 1)
  --triangles N      wanted triangles per character mesh, 3000..15000 (default 9000)
  --no-ground-truth  skip the ground-truth clips on the other characters

layout (synth/README.md):
  DIR/characters/<Name>.npz                      R2ET-style shape files
  DIR/motions/<Name>/<clip>.bvh                  the clips, each on its own character
  DIR/ground_truth/<Source>__<Target>/<clip>.bvh the clip retargeted with its contacts kept
  DIR/manifest.json                              characters, clips, contact intervals, split

example:
  meshret synth --out /tmp/synth8 --characters 8 --clips 40 --seed 1
)";

// Writes the dataset with a progress bar, then its summary and pictures; the exit code.
int write_synth_dataset(const synth::DatasetOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto bar = train::progress_bar_report("files");
  const auto progress = [&](int done, int total, const std::string& what) { bar(done, total, what); };
  const synth::DatasetReport r = synth::write_dataset(opt, progress);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!r.ok()) {
    std::fprintf(stderr, "\nmeshret synth: %s\n", r.error.c_str());
    return 1;
  }
  for (const std::string& w : r.warnings) std::cerr << "meshret synth: warning: " << w << "\n";
  std::printf("wrote %s: %d characters, %d clips (%d with contacts), %d ground-truth clips in %.1f s\n",
              opt.out.c_str(), r.characters, r.clips, r.contact_clips, r.ground_truth_files, seconds);
  std::printf(
      "worst contact error: %.3f cm on the source characters, %.3f cm on the ground truth (%d ground-truth "
      "clips with a target out of reach)\n",
      r.max_source_contact_error, r.max_ground_truth_contact_error, r.ground_truth_unreached);
  try {
    for (const std::string& picture : meshret::train::write_dataset_pictures(opt.out))
      std::printf("picture: %s\n", picture.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "meshret synth: no pictures: %s\n", e.what());
  }
  return 0;
}

}  // namespace

int run_synth_command(int argc, char** argv) {
  return guarded("synth", [&] {
    const Args args(argc, argv, 1, {"out", "characters", "clips", "seed", "triangles"}, {"no-ground-truth"});
    if (args.help()) return std::cout << kSynthUsage, 0;
    synth::DatasetOptions opt;
    opt.out = args.required("out");
    opt.characters = int(args.integer_in("characters", opt.characters, 1, 99));
    opt.clips = int(args.integer_in("clips", opt.clips, 0, 100000));
    opt.build.target_triangles = int(args.integer_in("triangles", opt.build.target_triangles, 3000, 15000));
    opt.seed = uint64_t(args.integer_in("seed", int64_t(opt.seed), 0, 1ll << 62));
    opt.ground_truth = !args.has("no-ground-truth");
    return write_synth_dataset(opt);
  });
}

}  // namespace meshret::cli
