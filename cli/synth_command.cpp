#include "cli/synth_command.h"

#include "train/pictures.h"

#include <chrono>
#include <cstdio>
#include <cstring>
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

bool parse_int(const char* s, long long lo, long long hi, long long& out) {
  char* end = nullptr;
  const long long v = std::strtoll(s, &end, 10);
  if (!end || *end || end == s || v < lo || v > hi) return false;
  out = v;
  return true;
}

}  // namespace

int run_synth_command(int argc, char** argv) {
  synth::DatasetOptions opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* what) -> const char* {
      if (i + 1 >= argc) {
        std::cerr << "meshret synth: " << a << " needs " << what << "; meshret synth --help\n";
        return nullptr;
      }
      return argv[++i];
    };
    long long v = 0;
    if (a == "--help" || a == "-h") {
      std::cout << kSynthUsage;
      return 0;
    } else if (a == "--out") {
      const char* s = value("a folder");
      if (!s) return 2;
      opt.out = s;
    } else if (a == "--characters" || a == "--clips" || a == "--triangles" || a == "--seed") {
      const char* s = value("a number");
      if (!s) return 2;
      const long long lo = a == "--characters" ? 1 : (a == "--triangles" ? 3000 : 0);
      const long long hi =
          a == "--characters" ? 99 : (a == "--triangles" ? 15000 : (a == "--clips" ? 100000 : (1ll << 62)));
      if (!parse_int(s, lo, hi, v)) {
        std::cerr << "meshret synth: " << a << " takes a whole number in " << lo << ".." << hi << ", not '" << s
                  << "'\n";
        return 2;
      }
      if (a == "--characters") opt.characters = int(v);
      if (a == "--clips") opt.clips = int(v);
      if (a == "--triangles") opt.build.target_triangles = int(v);
      if (a == "--seed") opt.seed = uint64_t(v);
    } else if (a == "--no-ground-truth") {
      opt.ground_truth = false;
    } else {
      std::cerr << "meshret synth: unknown option '" << a << "'; meshret synth --help lists them\n";
      return 2;
    }
  }
  if (opt.out.empty()) {
    std::cerr << "meshret synth: --out DIR is required; meshret synth --help\n";
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  int last_width = -1;
  auto progress = [&](int done, int total, const std::string& what) {
    const int width = 30, filled = total ? width * done / total : width;
    if (filled == last_width && done != total && done % 10) return;
    last_width = filled;
    std::string bar(size_t(filled), '#');
    bar.resize(width, '.');
    std::string label = what;
    if (label.size() > 48) label.replace(0, label.size() - 45, "...");
    std::fprintf(stderr, "\rsynth [%s] %4d/%d  %-48s", bar.c_str(), done, total, label.c_str());
    if (done == total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  };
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
    for (const std::string& picture : meshret::cli::write_dataset_pictures(opt.out))
      std::printf("picture: %s\n", picture.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "meshret synth: no pictures: %s\n", e.what());
  }
  return 0;
}

}  // namespace meshret::cli
