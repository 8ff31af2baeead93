#include "synth/dataset.h"

#include "files/atomic_file.h"
#include "formats/bvh_file.h"
#include "synth/motion_generator.h"
#include "synth/random.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <sstream>

namespace synth {

namespace fs = std::filesystem;

BodyType dataset_body_type(int i) {
  static const BodyType order[] = {BodyType::Thin, BodyType::Obese, BodyType::Average, BodyType::Heavy, BodyType::Random};
  return order[i % 5];
}

geo::BvhFile make_clip_bvh(const geo::Skeleton& s, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root,
                           double frame_time) {
  const int J = s.joint_count(), T = int(root.rows());
  const auto children = geo::joint_children(s.parents);
  std::vector<int> order, stack = {0};
  while (!stack.empty()) {
    const int j = stack.back();
    stack.pop_back();
    order.push_back(j);
    for (auto it = children[size_t(j)].rbegin(); it != children[size_t(j)].rend(); ++it) stack.push_back(*it);
  }
  std::vector<int> position(static_cast<size_t>(J));
  for (int k = 0; k < J; ++k) position[size_t(order[size_t(k)])] = k;
  geo::Skeleton d;
  d.offsets.resize(J, 3);
  Eigen::MatrixX4d Qd(Q.rows(), 4);
  for (int k = 0; k < J; ++k) {
    const int j = order[size_t(k)];
    d.names.push_back(s.names[size_t(j)]);
    d.parents.push_back(s.parents[size_t(j)] < 0 ? -1 : position[size_t(s.parents[size_t(j)])]);
    d.offsets.row(k) = s.offsets.row(j);
    for (int t = 0; t < T; ++t) Qd.row(Eigen::Index(t) * J + k) = Q.row(Eigen::Index(t) * J + j);
  }
  return geo::make_bvh(d, Qd, root, frame_time);
}

namespace {

std::string num(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}
std::string str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}
std::string two_digits(int i) {
  char b[16];
  std::snprintf(b, sizeof b, "%02d", i);
  return b;
}

struct GtEntry {
  std::string target, file;
  bool found = true, reached = true;
  double error = 0;
};

// The dataset's characters, with the anchor rigs their clips are performed on.
struct Cast {
  std::vector<GeneratedCharacter> chars;
  std::vector<std::unique_ptr<AnchorRig>> rigs;
  std::vector<std::string> names;
};

// Character i, drawn and written as characters/NAME.npz and export/NAME.obj; an error or "".
std::string add_character(const DatasetOptions& opt, const fs::path& root, int i, Cast& cast) {
  const std::string name = "Synth" + two_digits(i + 1);
  const BodyType type = dataset_body_type(i);
  GeneratedCharacter g = generate_character(random_character_params(mix_seed(opt.seed, uint64_t(i + 1)), type, name), opt.build);
  if (!g.ok()) return g.error;
  const std::string path = (root / "characters" / (name + ".npz")).string();
  if (std::string e = write_character_npz(path, g.character); !e.empty()) return e;
  // The same character as OBJ + weights, for other tools (outside characters/, so that a
  // dataset does not hold every character twice).
  std::error_code export_error;
  fs::create_directories(root / "export", export_error);
  const std::string obj = (root / "export" / (name + ".obj")).string();
  if (std::string e = write_character_obj(obj, g.character); !e.empty()) return e;
  cast.chars.push_back(std::move(g));
  cast.rigs.push_back(std::make_unique<AnchorRig>(cast.chars.back().character));
  cast.names.push_back(name);
  return "";
}

// Clip i on its performer: redrawn while its contacts miss on it, up to opt.source_attempts
// draws; a warning names a clip that still misses.
struct SourceClip {
  ClipSpec spec;
  Clip clip;
};
SourceClip perform_source_clip(const DatasetOptions& opt, int i, ClipKind kind, const std::string& stem,
                               const AnchorRig& rig, const std::string& performer, DatasetReport& rep) {
  SourceClip s;
  const auto good = [&] { return s.clip.targets_found && s.clip.reached && s.clip.max_contact_error < 0.5; };
  for (int attempt = 0; attempt < std::max(1, opt.source_attempts); ++attempt) {
    s.spec = random_clip_spec(mix_seed(opt.seed, uint64_t(100000 + 1000 * i + attempt)), kind, stem);
    s.clip = perform_clip(s.spec, rig);
    if (good()) break;
  }
  if (!good())
    rep.warnings.push_back("clip " + stem + " on " + performer + ": contacts miss by " + num(s.clip.max_contact_error) +
                           " cm after " + std::to_string(opt.source_attempts) + " draws");
  rep.max_source_contact_error = std::max(rep.max_source_contact_error, s.clip.max_contact_error);
  return s;
}

// The same clip performed by every other character, written under ground_truth/; an error or "".
std::string write_ground_truths(const fs::path& root, const Cast& cast, int performer, const SourceClip& source,
                                const std::string& stem, DatasetReport& rep, std::vector<GtEntry>& gts,
                                const std::function<void(const std::string&)>& tick) {
  std::error_code ec;
  for (int b = 0; b < int(cast.names.size()); ++b) {
    if (b == performer) continue;
    const Clip gt = perform_clip(source.spec, *cast.rigs[size_t(b)]);
    GtEntry e;
    e.target = cast.names[size_t(b)];
    e.file = "ground_truth/" + cast.names[size_t(performer)] + "__" + cast.names[size_t(b)] + "/" + stem + ".bvh";
    e.found = gt.targets_found;
    e.reached = gt.reached;
    e.error = gt.max_contact_error;
    rep.ground_truth_unreached += !(gt.reached && gt.targets_found);
    rep.max_ground_truth_contact_error = std::max(rep.max_ground_truth_contact_error, gt.max_contact_error);
    fs::create_directories((root / e.file).parent_path(), ec);
    if (std::string w = geo::write_bvh((root / e.file).string(), make_clip_bvh(cast.chars[size_t(b)].character.skeleton,
                                                                               gt.Q, gt.root, 1.0 / source.spec.fps));
        !w.empty())
      return w;
    ++rep.ground_truth_files;
    gts.push_back(e);
    tick("ground truth " + e.file);
  }
  return "";
}

// The manifest's entry of one clip: what it is, its contacts and its ground-truth files.
std::string clip_json(int i, const std::string& stem, const std::string& performer, const std::string& rel,
                      const SourceClip& s, const std::vector<GtEntry>& gts) {
  const ClipKind kind = s.spec.kind;
  const Clip& clip = s.clip;
  std::ostringstream j;
  j << (i ? ",\n" : "") << "    {\"name\": " << str(stem) << ", \"character\": " << str(performer)
    << ", \"kind\": " << str(clip_kind_name(kind)) << ", \"contact\": " << (clip_kind_has_contact(kind) ? "true" : "false")
    << ", \"seed\": " << s.spec.seed << ", \"fps\": " << num(s.spec.fps) << ", \"frames\": " << clip.frames()
    << ", \"file\": " << str(rel) << ",\n     \"max_contact_error_cm\": " << num(clip.max_contact_error)
    << ", \"contacts\": [";
  for (size_t k = 0; k < clip.contacts.size(); ++k) {
    const ContactInterval& ci = clip.contacts[k];
    j << (k ? ", " : "") << "\n       {\"hand\": " << str(geo::mixamo_joint_names()[size_t(ci.hand)])
      << ", \"bone\": " << str(geo::mixamo_joint_names()[size_t(ci.target.bone)]) << ", \"l\": " << num(ci.target.l)
      << ", \"phi\": " << num(ci.target.phi) << ", \"palm_to_palm\": " << (kind == ClipKind::Clap ? "true" : "false")
      << ", \"moving\": " << (ci.moving ? "true" : "false") << ", \"first\": " << ci.first
      << ", \"last\": " << ci.last << ", \"description\": " << str(ci.description) << "}";
  }
  j << "],\n     \"ground_truth\": [";
  for (size_t k = 0; k < gts.size(); ++k)
    j << (k ? "," : "") << "\n       {\"target\": " << str(gts[k].target) << ", \"file\": " << str(gts[k].file)
      << ", \"targets_found\": " << (gts[k].found ? "true" : "false")
      << ", \"reached\": " << (gts[k].reached ? "true" : "false")
      << ", \"max_contact_error_cm\": " << num(gts[k].error) << "}";
  j << "]}";
  return j.str();
}

std::string json_list(const std::vector<std::string>& v) {
  std::string s = "[";
  for (size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + str(v[k]);
  return s + "]";
}

// manifest.json: the characters (the last quarter held out as unseen), the clips (every fifth
// held out for testing) and the split.
std::string manifest_json(const DatasetOptions& opt, const Cast& cast, const std::string& clips_json,
                          const std::vector<std::string>& train_clips, const std::vector<std::string>& test_clips) {
  const int C = int(cast.names.size());
  std::ostringstream m;
  m << "{\n  \"format\": \"meshret-synth\",\n  \"version\": 1,\n  \"seed\": " << opt.seed
    << ",\n  \"skeleton\": \"mixamo22\",\n  \"units\": \"cm, Y up, facing +Z, T-pose rest\",\n"
    << "  \"contact_clearance_cm\": 0.2,\n  \"characters\": [\n";
  std::vector<std::string> train_chars, test_chars;
  const int unseen = C >= 4 ? std::max(1, C / 4) : 0;
  for (int i = 0; i < C; ++i) {
    const GeneratedCharacter& g = cast.chars[size_t(i)];
    const CharacterParams& p = g.params;
    const std::string& name = cast.names[size_t(i)];
    (i >= C - unseen ? test_chars : train_chars).push_back(name);
    m << (i ? ",\n" : "") << "    {\"name\": " << str(name) << ", \"file\": " << str("characters/" + name + ".npz")
      << ", \"body_type\": " << str(body_type_name(dataset_body_type(i))) << ", \"height\": " << num(g.character.height)
      << ", \"hip_height\": " << num(g.character.hip_height) << ", \"vertices\": " << g.character.vertex_count()
      << ", \"triangles\": " << g.character.face_count() << ", \"grid_spacing\": " << num(g.grid_spacing)
      << ",\n     \"params\": {\"height\": " << num(p.height) << ", \"leg_ratio\": " << num(p.leg_ratio)
      << ", \"arm_ratio\": " << num(p.arm_ratio) << ", \"shoulder_width\": " << num(p.shoulder_width)
      << ", \"torso_girth\": " << num(p.torso_girth) << ", \"belly\": " << num(p.belly)
      << ", \"arm_thickness\": " << num(p.arm_thickness) << ", \"leg_thickness\": " << num(p.leg_thickness)
      << ", \"head_scale\": " << num(p.head_scale) << "}}";
  }
  m << "\n  ],\n  \"clips\": [\n" << clips_json << "\n  ],\n  \"split\": {\"train_characters\": " << json_list(train_chars)
    << ", \"test_characters\": " << json_list(test_chars) << ",\n            \"train_clips\": " << json_list(train_clips)
    << ",\n            \"test_clips\": " << json_list(test_clips) << "}\n}\n";
  return m.str();
}

}  // namespace

DatasetReport write_dataset(const DatasetOptions& opt, const Progress& progress) {
  DatasetReport rep;
  if (opt.out.empty()) return rep.error = "synth: no output folder given", rep;
  if (opt.characters < 1) return rep.error = "synth: --characters must be at least 1", rep;
  if (opt.clips < 0) return rep.error = "synth: --clips must not be negative", rep;
  std::error_code ec;
  const fs::path root(opt.out);
  fs::create_directories(root / "characters", ec);
  if (ec) return rep.error = "synth: cannot create " + (root / "characters").string() + ": " + ec.message(), rep;

  const int C = opt.characters, N = opt.clips;
  const int total = C + N * (1 + (opt.ground_truth ? C - 1 : 0)) + 1;
  int done = 0;
  const std::function<void(const std::string&)> tick = [&](const std::string& what) {
    ++done;
    if (progress) progress(done, total, what);
  };

  Cast cast;
  cast.chars.reserve(size_t(C));  // the rigs refer to the characters
  for (int i = 0; i < C; ++i) {
    if (std::string e = add_character(opt, root, i, cast); !e.empty()) return rep.error = e, rep;
    tick("character " + cast.names.back());
  }
  rep.characters = C;

  std::string clips;
  std::vector<std::string> train_clips, test_clips;
  for (int i = 0; i < N; ++i) {
    const int a = i % C;
    const std::string& performer = cast.names[size_t(a)];
    const ClipKind kind = ClipKind(i % kClipKinds);
    char stem_text[64];
    std::snprintf(stem_text, sizeof stem_text, "%s_%03d", clip_kind_name(kind), i + 1);
    const std::string stem = stem_text;
    const SourceClip source = perform_source_clip(opt, i, kind, stem, *cast.rigs[size_t(a)], performer, rep);
    const std::string rel = "motions/" + performer + "/" + stem + ".bvh";
    fs::create_directories(root / "motions" / performer, ec);
    if (std::string e = geo::write_bvh((root / rel).string(), make_clip_bvh(cast.chars[size_t(a)].character.skeleton,
                                                                             source.clip.Q, source.clip.root,
                                                                             1.0 / source.spec.fps));
        !e.empty())
      return rep.error = e, rep;
    ++rep.clips;
    rep.contact_clips += clip_kind_has_contact(kind);
    tick("clip " + rel);

    std::vector<GtEntry> gts;
    if (opt.ground_truth)
      if (std::string e = write_ground_truths(root, cast, a, source, stem, rep, gts, tick); !e.empty())
        return rep.error = e, rep;
    (i % 5 == 4 ? test_clips : train_clips).push_back(stem);
    clips += clip_json(i, stem, performer, rel, source, gts);
  }

  const std::string error = files::write_file_atomically((root / "manifest.json").string(),
                                                         manifest_json(opt, cast, clips, train_clips, test_clips));
  if (!error.empty()) return rep.error = "synth: " + error, rep;
  tick("manifest.json");
  return rep;
}

}  // namespace synth
