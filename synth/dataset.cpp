#include "synth/dataset.h"

#include "files/atomic_file.h"
#include "geometry/bvh_file.h"
#include "synth/motion_generator.h"
#include "synth/random.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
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
  auto tick = [&](const std::string& what) {
    ++done;
    if (progress) progress(done, total, what);
  };

  // Characters.
  std::vector<GeneratedCharacter> chars(static_cast<size_t>(C));
  std::vector<std::unique_ptr<AnchorRig>> rigs;
  std::vector<std::string> names;
  for (int i = 0; i < C; ++i) {
    const std::string name = "Synth" + two_digits(i + 1);
    const BodyType type = dataset_body_type(i);
    chars[size_t(i)] = generate_character(random_character_params(mix_seed(opt.seed, uint64_t(i + 1)), type, name), opt.build);
    if (!chars[size_t(i)].ok()) return rep.error = chars[size_t(i)].error, rep;
    const std::string path = (root / "characters" / (name + ".npz")).string();
    if (std::string e = write_character_npz(path, chars[size_t(i)].character); !e.empty()) return rep.error = e, rep;
    // The same character as OBJ + weights, for other tools (outside characters/, so that a
    // dataset does not hold every character twice).
    std::error_code export_error;
    fs::create_directories(root / "export", export_error);
    const std::string obj = (root / "export" / (name + ".obj")).string();
    if (std::string e = write_character_obj(obj, chars[size_t(i)].character); !e.empty()) return rep.error = e, rep;
    rigs.push_back(std::make_unique<AnchorRig>(chars[size_t(i)].character));
    names.push_back(name);
    tick("character " + name);
  }
  rep.characters = C;

  std::ostringstream clips_json;
  std::vector<std::string> train_clips, test_clips;
  for (int i = 0; i < N; ++i) {
    const int a = i % C;
    const ClipKind kind = ClipKind(i % kClipKinds);
    char stem[64];
    std::snprintf(stem, sizeof stem, "%s_%03d", clip_kind_name(kind), i + 1);
    // The source clip: redrawn while its contacts miss on its own performer.
    ClipSpec spec;
    Clip clip;
    for (int attempt = 0; attempt < std::max(1, opt.source_attempts); ++attempt) {
      spec = random_clip_spec(mix_seed(opt.seed, uint64_t(100000 + 1000 * i + attempt)), kind, stem);
      clip = perform_clip(spec, *rigs[size_t(a)]);
      if (clip.targets_found && clip.reached && clip.max_contact_error < 0.5) break;
    }
    if (!(clip.targets_found && clip.reached && clip.max_contact_error < 0.5))
      rep.warnings.push_back(std::string("clip ") + stem + " on " + names[size_t(a)] + ": contacts miss by " +
                             num(clip.max_contact_error) + " cm after " + std::to_string(opt.source_attempts) + " draws");
    rep.max_source_contact_error = std::max(rep.max_source_contact_error, clip.max_contact_error);
    const geo::Character& ca = chars[size_t(a)].character;
    const std::string rel = "motions/" + names[size_t(a)] + "/" + stem + ".bvh";
    fs::create_directories(root / "motions" / names[size_t(a)], ec);
    if (std::string e = geo::write_bvh((root / rel).string(), make_clip_bvh(ca.skeleton, clip.Q, clip.root, 1.0 / spec.fps));
        !e.empty())
      return rep.error = e, rep;
    ++rep.clips;
    rep.contact_clips += clip_kind_has_contact(kind);
    tick("clip " + rel);

    std::vector<GtEntry> gts;
    if (opt.ground_truth)
      for (int b = 0; b < C; ++b) {
        if (b == a) continue;
        const Clip gt = perform_clip(spec, *rigs[size_t(b)]);
        GtEntry e;
        e.target = names[size_t(b)];
        e.file = "ground_truth/" + names[size_t(a)] + "__" + names[size_t(b)] + "/" + stem + ".bvh";
        e.found = gt.targets_found;
        e.reached = gt.reached;
        e.error = gt.max_contact_error;
        rep.ground_truth_unreached += !(gt.reached && gt.targets_found);
        rep.max_ground_truth_contact_error = std::max(rep.max_ground_truth_contact_error, gt.max_contact_error);
        fs::create_directories((root / e.file).parent_path(), ec);
        if (std::string w = geo::write_bvh((root / e.file).string(),
                                           make_clip_bvh(chars[size_t(b)].character.skeleton, gt.Q, gt.root, 1.0 / spec.fps));
            !w.empty())
          return rep.error = w, rep;
        ++rep.ground_truth_files;
        gts.push_back(e);
        tick("ground truth " + e.file);
      }

    (i % 5 == 4 ? test_clips : train_clips).push_back(stem);
    clips_json << (i ? ",\n" : "") << "    {\"name\": " << str(stem) << ", \"character\": " << str(names[size_t(a)])
               << ", \"kind\": " << str(clip_kind_name(kind)) << ", \"contact\": " << (clip_kind_has_contact(kind) ? "true" : "false")
               << ", \"seed\": " << spec.seed << ", \"fps\": " << num(spec.fps) << ", \"frames\": " << clip.frames()
               << ", \"file\": " << str(rel) << ",\n     \"max_contact_error_cm\": " << num(clip.max_contact_error)
               << ", \"contacts\": [";
    for (size_t k = 0; k < clip.contacts.size(); ++k) {
      const ContactInterval& ci = clip.contacts[k];
      clips_json << (k ? ", " : "") << "\n       {\"hand\": " << str(geo::mixamo_joint_names()[size_t(ci.hand)])
                 << ", \"bone\": " << str(geo::mixamo_joint_names()[size_t(ci.target.bone)]) << ", \"l\": " << num(ci.target.l)
                 << ", \"phi\": " << num(ci.target.phi) << ", \"palm_to_palm\": " << (kind == ClipKind::Clap ? "true" : "false")
                 << ", \"moving\": " << (ci.moving ? "true" : "false") << ", \"first\": " << ci.first
                 << ", \"last\": " << ci.last << ", \"description\": " << str(ci.description) << "}";
    }
    clips_json << "],\n     \"ground_truth\": [";
    for (size_t k = 0; k < gts.size(); ++k)
      clips_json << (k ? "," : "") << "\n       {\"target\": " << str(gts[k].target) << ", \"file\": " << str(gts[k].file)
                 << ", \"targets_found\": " << (gts[k].found ? "true" : "false")
                 << ", \"reached\": " << (gts[k].reached ? "true" : "false")
                 << ", \"max_contact_error_cm\": " << num(gts[k].error) << "}";
    clips_json << "]}";
  }

  // The manifest.
  std::ostringstream m;
  m << "{\n  \"format\": \"meshret-synth\",\n  \"version\": 1,\n  \"seed\": " << opt.seed
    << ",\n  \"skeleton\": \"mixamo22\",\n  \"units\": \"cm, Y up, facing +Z, T-pose rest\",\n"
    << "  \"contact_clearance_cm\": 0.2,\n  \"characters\": [\n";
  std::vector<std::string> train_chars, test_chars;
  const int unseen = C >= 4 ? std::max(1, C / 4) : 0;
  for (int i = 0; i < C; ++i) {
    const GeneratedCharacter& g = chars[size_t(i)];
    const CharacterParams& p = g.params;
    (i >= C - unseen ? test_chars : train_chars).push_back(names[size_t(i)]);
    m << (i ? ",\n" : "") << "    {\"name\": " << str(names[size_t(i)]) << ", \"file\": " << str("characters/" + names[size_t(i)] + ".npz")
      << ", \"body_type\": " << str(body_type_name(dataset_body_type(i))) << ", \"height\": " << num(g.character.height)
      << ", \"hip_height\": " << num(g.character.hip_height) << ", \"vertices\": " << g.character.vertex_count()
      << ", \"triangles\": " << g.character.face_count() << ", \"grid_spacing\": " << num(g.grid_spacing)
      << ",\n     \"params\": {\"height\": " << num(p.height) << ", \"leg_ratio\": " << num(p.leg_ratio)
      << ", \"arm_ratio\": " << num(p.arm_ratio) << ", \"shoulder_width\": " << num(p.shoulder_width)
      << ", \"torso_girth\": " << num(p.torso_girth) << ", \"belly\": " << num(p.belly)
      << ", \"arm_thickness\": " << num(p.arm_thickness) << ", \"leg_thickness\": " << num(p.leg_thickness)
      << ", \"head_scale\": " << num(p.head_scale) << "}}";
  }
  auto list = [&](const std::vector<std::string>& v) {
    std::string s = "[";
    for (size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + str(v[k]);
    return s + "]";
  };
  m << "\n  ],\n  \"clips\": [\n" << clips_json.str() << "\n  ],\n  \"split\": {\"train_characters\": " << list(train_chars)
    << ", \"test_characters\": " << list(test_chars) << ",\n            \"train_clips\": " << list(train_clips)
    << ",\n            \"test_clips\": " << list(test_clips) << "}\n}\n";
  const std::string error = files::write_file_atomically((root / "manifest.json").string(), m.str());
  if (!error.empty()) return rep.error = "synth: " + error, rep;
  tick("manifest.json");
  return rep;
}

}  // namespace synth
