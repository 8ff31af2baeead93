#include "train/dataset.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>

#include "geometry/reproportion.h"
#include "meshret/evaluate.h"
#include "meshret/model.h"

namespace meshret::data {

namespace fs = std::filesystem;

int Dataset::find_character(const std::string& name) const {
  for (size_t i = 0; i < characters.size(); ++i)
    if (characters[i].name == name) return int(i);
  return -1;
}


PreparedCharacter load_character(const std::string& path, const geo::CharacterReadOptions& options) {
  const geo::CharacterLoadResult r = geo::read_character_file(path, options);
  AG_CHECK(r.ok(), r.error);
  AG_CHECK(!r.character.partial_mesh, path,
           ": the mesh does not cover the body (a partial mesh), so its sensors and "
           "penetration would be meaningless");
  return prepare_character(r.character, fs::path(path).stem().string(), path);
}

Dataset with_reproportioned(const Dataset& d, int copies, double spread, uint64_t seed, std::ostream& log) {
  AG_CHECK(copies >= 0 && spread >= 0 && spread < 0.5, "reproportioned bodies: ", copies, " copies of spread ", spread,
           " (want copies >= 0 and a spread in [0, 0.5))");
  Dataset out = d;
  ag::Rng rng(seed * 2654435761ull + 17);
  const size_t originals = d.characters.size();
  for (size_t i = 0; i < originals; ++i) {
    const PreparedCharacter& c = d.characters[i];
    const bool trains = d.split.train_characters.empty() ||
                        std::find(d.split.train_characters.begin(), d.split.train_characters.end(), c.name) !=
                            d.split.train_characters.end();
    if (!trains) continue;
    for (int k = 1; k <= copies; ++k) {
      const geo::Proportions p = geo::random_proportions([&] { return rng.uniform(); }, spread);
      const std::string name = c.name + "~" + std::to_string(k);
      try {
        out.characters.push_back(prepare_character(geo::reproportion(c.character, p, "~" + std::to_string(k)), name,
                                                   c.file + " (" + name + ")"));
        if (!out.split.train_characters.empty()) out.split.train_characters.push_back(name);
      } catch (const std::exception& e) {
        log << "  reproportioned " << name << " left out: " << e.what() << "\n";
      }
    }
  }
  log << "training characters: " << out.characters.size() - originals << " re-proportioned copies added (spread "
      << spread << ")\n";
  return out;
}


Dataset load_dataset(const std::string& dir, const LoadOptions& options, std::ostream* log) {
  AG_CHECK(fs::is_directory(dir), dir, ": not a folder");
  AG_CHECK(fs::is_directory(fs::path(dir) / "characters"), dir,
           ": has no characters/ folder (see meshret train --help)");
  Dataset d;
  d.dir = dir;
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(dir) / "characters")) {
    if (e.is_regular_file() && geo::is_character_file(e.path().string())) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    const std::string name = f.stem().string();
    if (d.find_character(name) >= 0) continue;  // the same character in two split folders
    try {
      d.characters.push_back(load_character(f.string(), options.read));
      if (log) *log << "  character " << name << ": " << d.characters.back().sensors.valid_count() << "/"
                      << d.characters.back().sensors.size() << " sensors\n";
    } catch (const std::exception& e) {
      d.skipped.push_back(e.what());
    }
  }
  AG_CHECK(!d.characters.empty(), dir, ": no usable character (", d.skipped.size(), " skipped",
           d.skipped.empty() ? "" : ": " + d.skipped[0], ")");
  const fs::path motions = fs::path(dir) / "motions";
  if (fs::is_directory(motions))
    for (const auto& performer : fs::directory_iterator(motions)) {
      if (!performer.is_directory()) continue;
      const std::string who = performer.path().filename().string();
      const int index = d.find_character(who);
      std::vector<fs::path> bvhs;
      for (const auto& e : fs::directory_iterator(performer.path()))
        if (e.is_regular_file() && geo::is_motion_file(e.path().string())) bvhs.push_back(e.path());
      std::sort(bvhs.begin(), bvhs.end());
      for (const fs::path& f : bvhs) {
        if (index < 0) {
          d.skipped.push_back(f.string() + ": no character named " + who);
          continue;
        }
        try {
          ClipData c;
          c.file = f.string();
          c.name = f.stem().string();
          c.character = index;
          c.clip = resample_clip(load_clip(c.file, nullptr, options.read.joint_map), options.fps);
          AG_CHECK(c.clip.frame_count() >= options.min_frames, c.file, ": ", c.clip.frame_count(),
                   " frames at 30 fps, fewer than ", options.min_frames);
          c.q6 = clip_rot6d(c.clip);
          d.clips.push_back(std::move(c));
        } catch (const std::exception& e) {
          d.skipped.push_back(e.what());
        }
      }
    }
  const fs::path manifest = options.split_file.empty() ? fs::path(dir) / "manifest.json" : fs::path(options.split_file);
  AG_CHECK(options.split_file.empty() || fs::exists(manifest), options.split_file, ": no such split file");
  if (fs::exists(manifest)) {
    std::ifstream in(manifest, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const SplitReadResult r = read_split_json(text, manifest.string());
    if (r.ok()) d.split = r.split;
    else d.skipped.push_back(r.error + "; no split used");
  }
  if (log) {
    *log << "dataset " << dir << ": " << d.characters.size() << " characters, " << d.clips.size() << " clips";
    if (!d.skipped.empty()) *log << ", " << d.skipped.size() << " skipped:";
    *log << "\n";
    for (const std::string& s : d.skipped) *log << "  skipped " << s << "\n";
  }
  return d;
}

}  // namespace meshret::data
