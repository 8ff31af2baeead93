#include "train/peer_outputs.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <ostream>

#include "files/extension.h"

namespace meshret::train {

namespace fs = std::filesystem;

namespace {

// "r2et" -> "R2ET"; a folder name with capitals is kept as written ("MeshRet_v0").
std::string method_name(const std::string& folder) {
  if (std::any_of(folder.begin(), folder.end(), [](unsigned char c) { return std::isupper(c); })) return folder;
  std::string out = folder;
  for (char& c : out) c = char(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

}  // namespace

int match_peer_target(const data::Dataset& d, const std::string& rest, std::string& clip, std::string& error) {
  // Every '_' of `rest` splits it into a target token and a clip; see the header for the order.
  struct Reading {
    int character;
    size_t length;
    bool exact;
  };
  std::vector<Reading> readings;
  std::string ambiguous;
  for (size_t k = rest.find('_'); k != std::string::npos && k + 1 < rest.size(); k = rest.find('_', k + 1)) {
    const std::string token = rest.substr(0, k);
    if (const int c = d.find_character(token); c >= 0) {
      readings.push_back({c, k, true});
      continue;
    }
    std::vector<int> longer;
    for (size_t c = 0; c < d.characters.size(); ++c)
      if (starts_with(d.characters[c].name, token + "_")) longer.push_back(int(c));
    if (longer.size() == 1) readings.push_back({longer[0], k, false});
    if (longer.size() > 1 && ambiguous.empty())
      ambiguous = "'" + token + "' could be " + d.characters[longer[0]].name + " or " + d.characters[longer[1]].name;
  }
  const bool any_exact = std::any_of(readings.begin(), readings.end(), [](const Reading& r) { return r.exact; });
  const Reading* best = nullptr;
  for (const Reading& r : readings)
    if (r.exact == any_exact && (!best || r.length > best->length)) best = &r;
  if (!best) {
    error = ambiguous.empty() ? "no loaded character is named by the start of '" + rest +
                                    "' (TARGET_CLIP: TARGET is a character's name or its first words)"
                              : "the target is ambiguous: " + ambiguous;
    return -1;
  }
  clip = rest.substr(best->length + 1);
  return best->character;
}

PeerSearch find_peer_outputs(const data::Dataset& d) {
  PeerSearch out;
  const fs::path root = fs::path(d.dir) / "peers";
  if (!fs::is_directory(root)) return out;
  std::vector<fs::path> folders;
  for (const auto& e : fs::directory_iterator(root))
    if (e.is_directory()) folders.push_back(e.path());
  std::sort(folders.begin(), folders.end());
  for (const fs::path& folder : folders) {
    const std::string method = method_name(folder.filename().string());
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(folder))
      if (e.is_regular_file() && files::lower_extension(e.path().string()) == ".bvh") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      auto skip = [&](const std::string& why) { out.skipped.push_back(f.string() + ": " + why); };
      if (method == "Copy" || method == "MeshRet") {
        skip("the folder name '" + folder.filename().string() + "' is one of eval's own methods");
        continue;
      }
      const std::string stem = f.stem().string();
      const size_t to = stem.find("_to_");
      if (to == 0 || to == std::string::npos) {
        skip("not named SOURCE_to_TARGET_CLIP.bvh");
        continue;
      }
      PeerOutput p;
      p.file = f.string();
      p.method = method;
      p.source = stem.substr(0, to);
      std::string error;
      const int target = match_peer_target(d, stem.substr(to + 4), p.clip, error);
      if (target < 0) {
        skip(error);
        continue;
      }
      p.target = d.characters[target].name;
      const int source = d.find_character(p.source);
      for (size_t c = 0; c < d.clips.size(); ++c)
        if (source >= 0 && d.clips[c].character == source && d.clips[c].name == p.clip) p.source_clip = int(c);
      // The peer's own source first, then any dataset performer of the clip (not the target).
      p.ground_truth = ground_truth_file(d, p.source, p.target, p.clip);
      for (size_t c = 0; c < d.clips.size() && p.ground_truth.empty(); ++c)
        if (d.clips[c].name == p.clip && d.clips[c].character != target)
          p.ground_truth = ground_truth_file(d, d.characters[d.clips[c].character].name, p.target, p.clip);
      if (p.ground_truth.empty()) {
        skip("no ground truth for " + p.clip + " on " + p.target + " (neither " +
             (fs::path(d.dir) / "motions" / p.target / (p.clip + ".bvh")).string() + " nor a ground_truth/*__" +
             p.target + "/" + p.clip + ".bvh of a dataset clip)");
        continue;
      }
      out.peers.push_back(p);
    }
  }
  return out;
}

EvalRow evaluate_peer_output(const data::Dataset& d, const PeerOutput& peer, const EvalOptions& o, std::ostream& log) {
  const PreparedCharacter& b = d.characters[d.find_character(peer.target)];
  geo::MixamoClip result = resample_clip(load_clip(peer.file), 30);
  const geo::MixamoClip truth_full = resample_clip(load_clip(peer.ground_truth), 30);
  int frames = std::min(result.frame_count(), truth_full.frame_count());
  const data::ClipData* source = peer.source_clip >= 0 ? &d.clips[peer.source_clip] : nullptr;
  if (source) {
    // The table's rule: a ground truth is the same motion when it has the source's length.
    AG_CHECK(source->clip.frame_count() == truth_full.frame_count(), peer.file, ": the ground truth ",
             peer.ground_truth, " has ", truth_full.frame_count(), " frames at 30 fps, the source clip ", source->file,
             " ", source->clip.frame_count(), ": not the same motion");
  }
  AG_CHECK(frames > 0, peer.file, ": no frame at 30 fps");
  if (result.frame_count() != truth_full.frame_count())
    log << "  peer " << peer.file << ": " << result.frame_count() << " frames at 30 fps, the ground truth "
        << truth_full.frame_count() << ": compared over the first " << frames << "\n";
  // The peer's BVH may carry OFFSETs of its own; like Copy's result it plays on the target's skeleton.
  const double offset_gap =
      (result.skeleton.offsets.bottomRows(21) - b.character.skeleton.offsets.bottomRows(21)).cwiseAbs().maxCoeff();
  if (offset_gap > 0.5)
    log << "  peer " << peer.file << ": its OFFSETs differ from " << b.name << "'s skeleton by up to " << offset_gap
        << " (played on " << b.name << "'s)\n";
  if (o.max_frames > 0) frames = std::min(frames, o.max_frames);
  result = geo::clip_frames(result, 0, frames);
  result.skeleton = b.character.skeleton;
  const geo::MixamoClip truth = geo::clip_frames(truth_full, 0, frames);

  EvalRow row;
  row.method = peer.method;
  row.source = peer.source;
  row.target = b.name;
  row.clip = peer.clip;
  row.split = split_of(d, b.name, peer.clip);
  row.frames = frames;
  row.source_in_dataset = d.find_character(peer.source) >= 0;
  const Subject target = subject_of(b);
  if (source) {
    const PreparedCharacter& a = d.characters[source->character];
    geo::MixamoClip input = geo::clip_frames(source->clip, 0, frames);
    input.skeleton = a.character.skeleton;
    row.metrics = evaluate_retarget(subject_of(a), target, input, result, &truth);
  } else {
    row.reference = "ground truth";
    geo::MixamoClip reference = truth;
    reference.skeleton = b.character.skeleton;
    row.metrics = evaluate_retarget(target, target, reference, result, &truth);
  }
  return row;
}

}  // namespace meshret::train
