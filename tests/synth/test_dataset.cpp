// Checks of the ground truth and of the written dataset (issue 5, items 2 to 4): contacts kept
// on other bodies, the interpenetration that copying rotations onto a fat body produces, and
// the dataset folder read back through geometry's own loaders.
#include <doctest/doctest.h>

#include "formats/bvh_file.h"
#include "formats/character_npz.h"
#include "geometry/forward_kinematics.h"
#include "formats/mixamo_reduction.h"
#include "geometry/skinning.h"
#include "geometry/winding_number.h"
#include "synth/character_generator.h"
#include "synth/dataset.h"
#include "synth/mesh_checks.h"
#include "synth/motion_generator.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

using namespace synth;
using Eigen::Vector3d;

namespace {

struct Body {
  GeneratedCharacter g;
  std::unique_ptr<AnchorRig> rig;
};
// 0 thin, 1 obese.
const Body& body(int i) {
  static std::unique_ptr<Body> b[2];
  if (!b[i]) {
    b[i] = std::make_unique<Body>();
    CharacterBuildOptions opt;
    opt.target_triangles = 5000;
    const CharacterParams p = random_character_params(7 + uint64_t(i), i ? BodyType::Obese : BodyType::Thin, i ? "Obese" : "Thin");
    b[i]->g = generate_character(p, opt);
    REQUIRE_MESSAGE(b[i]->g.ok(), b[i]->g.error);
    b[i]->rig = std::make_unique<AnchorRig>(b[i]->g.character);
  }
  return *b[i];
}

// Recomputes the palm-to-target distance over the contact intervals from rotations alone.
double contact_error(const geo::Character& c, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root,
                     const std::vector<ContactInterval>& contacts, int& frames) {
  const AnchorRig rig(c);
  double worst = 0;
  frames = 0;
  for (const ContactInterval& ci : contacts) {
    if (ci.moving) continue;
    const SurfaceAnchor palm = find_anchor(rig, palm_point(ci.hand)), target = find_anchor(rig, ci.target);
    REQUIRE(palm.valid());
    REQUIRE(target.valid());
    for (int t = ci.first; t <= ci.last; ++t) {
      geo::Matrix3dList R;
      Eigen::MatrixX3d P;
      geo::forward_kinematics(c.skeleton, Q.middleRows(Eigen::Index(t) * 22, 22), root.row(t), R, P);
      Vector3d p, n, q, m;
      posed_anchor(c, palm, R, P, p, n);
      posed_anchor(c, target, R, P, q, m);
      worst = std::max(worst, (p - q).norm());
      ++frames;
    }
  }
  return worst;
}

// docs/DESIGN.md section 5's penetration: per frame, the share of arm vertices inside the posed torso
// segment meshes (generalised winding number > 0.5); the mean over every `step`-th frame, in %.
double penetration_percent(const geo::Character& c, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root, int step) {
  std::vector<int> torso = c.faces_of_part(geo::BodyPart::Torso);
  std::vector<int> arms = c.vertices_of_part(geo::BodyPart::LeftArm);
  for (int v : c.vertices_of_part(geo::BodyPart::RightArm)) arms.push_back(v);
  geo::WindingNumberTree tree(c.V, c.F, torso);
  const Eigen::MatrixXd M = geo::lbs_matrix(c.V, c.W);
  double sum = 0;
  int n = 0;
  for (int t = 0; t < int(root.rows()); t += step) {
    geo::Matrix3dList R;
    Eigen::MatrixX3d P;
    geo::forward_kinematics(c.skeleton, Q.middleRows(Eigen::Index(t) * 22, 22), root.row(t), R, P);
    const Eigen::MatrixX3d X = M * geo::lbs_transforms(c.rest_joints, R, P);
    tree.refit(X);
    Eigen::MatrixX3d A(Eigen::Index(arms.size()), 3);
    for (size_t k = 0; k < arms.size(); ++k) A.row(Eigen::Index(k)) = X.row(arms[k]);
    sum += tree.inside_fraction(A);
    ++n;
  }
  return 100.0 * sum / std::max(n, 1);
}

int joint_index(const std::string& name) {
  const auto& n = geo::mixamo_joint_names();
  for (int j = 0; j < geo::kMixamoJoints; ++j)
    if (n[size_t(j)] == name) return j;
  FAIL("no joint " << name);
  return -1;
}

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("ground truth: the same program on another body keeps every contact on that body's surface") {
  for (int k = 0; k < kClipKinds; ++k) {
    const ClipKind kind = ClipKind(k);
    for (int dir = 0; dir < 2; ++dir) {
      const Body& src = body(dir), &tgt = body(1 - dir);
      const ClipSpec spec = random_clip_spec(500 + uint64_t(k), kind, clip_kind_name(kind));
      const Clip a = perform_clip(spec, *src.rig);
      const Clip b = perform_clip(spec, *tgt.rig);
      INFO(clip_kind_name(kind) << " from " << src.g.character.name << " to " << tgt.g.character.name);
      REQUIRE(b.frames() == a.frames());
      // The root follows docs/DESIGN.md: the source's scaled by the ratio of hip heights.
      CHECK((b.root - scaled_root(a.root, src.g.character, tgt.g.character)).cwiseAbs().maxCoeff() < 1e-9);
      // Torso, legs and head keep the source's rotations exactly; only arms adapt.
      for (int t = 0; t < a.frames(); ++t)
        for (int j : {geo::Hips, geo::Spine, geo::Spine1, geo::Spine2, geo::Neck, geo::Head, geo::LeftUpLeg, geo::LeftLeg,
                      geo::RightFoot, geo::LeftShoulder})
          REQUIRE((a.Q.row(t * 22 + j) - b.Q.row(t * 22 + j)).cwiseAbs().maxCoeff() < 1e-12);
      if (!clip_kind_has_contact(kind)) continue;
      CHECK(b.targets_found);
      CHECK(b.reached);
      CHECK(b.contacts.size() == a.contacts.size());
      CHECK(b.max_contact_error < 0.5);
      int frames = 0;
      CHECK(contact_error(tgt.g.character, b.Q, b.root, b.contacts, frames) < 0.5);
      // Copying the source's rotations instead misses the contacts on the other body.
      int copy_frames = 0;
      const double copy = contact_error(tgt.g.character, a.Q, b.root, b.contacts, copy_frames);
      if (kind != ClipKind::ScratchHead) {
        CHECK(frames > 0);
        CHECK(copy > 1.0);
      }
    }
  }
}

TEST_CASE("copying hands-on-belly clips from a thin body onto an obese one makes the arms sink into the torso") {
  const Body& thin = body(0);
  const Body& obese = body(1);
  for (uint64_t seed : {11, 12, 13, 14}) {
    for (ClipKind kind : {ClipKind::HandsOnBelly}) {
      const ClipSpec spec = random_clip_spec(seed, kind, clip_kind_name(kind));
      const Clip src = perform_clip(spec, *thin.rig);
      const Clip gt = perform_clip(spec, *obese.rig);
      const Eigen::MatrixX3d root = scaled_root(src.root, thin.g.character, obese.g.character);
      const double copy = penetration_percent(obese.g.character, src.Q, root, 4);
      const double truth = penetration_percent(obese.g.character, gt.Q, gt.root, 4);
      const double own = penetration_percent(thin.g.character, src.Q, src.root, 4);
      MESSAGE(std::string(clip_kind_name(kind)) << " seed " << seed << ": penetration of the source on the thin body " << own
                                   << " %, copied onto the obese body " << copy << " %, ground truth on the obese body "
                                   << truth << " %");
      CHECK(copy > 2.0);
      CHECK(copy > 2.0 * truth + 1.0);
    }
  }
}

TEST_CASE("a written dataset reads back through the project's loaders, with its contacts intact") {
  const std::string dir = std::string(MESHRET_TEST_TMP) + "/synth_dataset";
  std::filesystem::remove_all(dir);
  DatasetOptions opt;
  opt.out = dir;
  opt.characters = 3;
  opt.clips = 11;  // every kind once
  opt.seed = 5;
  opt.build.target_triangles = 4000;
  int calls = 0, last = 0, total = 0;
  const DatasetReport r = write_dataset(opt, [&](int done, int all, const std::string&) {
    ++calls;
    CHECK(done == last + 1);
    last = done, total = all;
  });
  REQUIRE_MESSAGE(r.ok(), r.error);
  CHECK(r.warnings.empty());
  CHECK(calls == total);
  CHECK(r.characters == 3);
  CHECK(r.clips == 11);
  CHECK(r.ground_truth_files == 22);
  CHECK(r.max_source_contact_error < 0.5);

  const nlohmann::json m = nlohmann::json::parse(read_text(dir + "/manifest.json"));
  CHECK(m["format"] == "meshret-synth");
  REQUIRE(m["characters"].size() == 3);
  REQUIRE(m["clips"].size() == 11);
  std::map<std::string, geo::Character> chars;
  for (const auto& c : m["characters"]) {
    const geo::CharacterLoadResult lr = geo::load_character_npz(dir + "/" + c["file"].get<std::string>());
    REQUIRE_MESSAGE(lr.ok(), lr.error);
    CHECK(lr.warnings.empty());
    CHECK(lr.character.name == c["name"].get<std::string>());
    CHECK(lr.character.face_count() == c["triangles"].get<int>());
    CHECK(mesh_topology(lr.character.V, lr.character.F).closed_manifold());
    chars[c["name"]] = lr.character;
  }
  int contact_frames = 0;
  for (const auto& clip : m["clips"]) {
    INFO(clip["name"].get<std::string>());
    const geo::Character& c = chars.at(clip["character"]);
    std::vector<ContactInterval> contacts;
    for (const auto& ci : clip["contacts"]) {
      ContactInterval x;
      x.hand = ci["hand"] == "LeftHand" ? geo::LeftHand : geo::RightHand;
      x.target = {joint_index(ci["bone"].get<std::string>()), ci["l"].get<double>(), ci["phi"].get<double>()};
      x.moving = ci["moving"].get<bool>();
      x.first = ci["first"], x.last = ci["last"];
      contacts.push_back(x);
    }
    CHECK(clip["contact"].get<bool>() == !contacts.empty());
    auto check_file = [&](const std::string& file, const geo::Character& on) {
      const geo::BvhReadResult b = geo::read_bvh(dir + "/" + file);
      REQUIRE_MESSAGE(b.ok(), b.error);
      REQUIRE(b.bvh.joint_count() == 22);
      CHECK(b.bvh.frame_count() == clip["frames"].get<int>());
      CHECK(b.bvh.frame_time == doctest::Approx(1.0 / 30));
      // The trainer's path: the BVH reduced (here: reordered by name) to the 22-joint order.
      const geo::MixamoReductionResult red = geo::reduce_to_mixamo(b.bvh, file);
      REQUIRE_MESSAGE(red.ok(), red.error);
      CHECK(red.max_position_error < 1e-3);
      const Eigen::MatrixX3d& off = red.clip.skeleton.offsets;
      CHECK((off.bottomRows(21) - on.skeleton.offsets.bottomRows(21)).cwiseAbs().maxCoeff() < 1e-5);
      const Eigen::MatrixX4d& Q = red.clip.Q;
      const Eigen::MatrixX3d& root = red.clip.root;
      int frames = 0;
      CHECK(contact_error(on, Q, root, contacts, frames) < 0.5);
      contact_frames += frames;
    };
    check_file(clip["file"], c);
    REQUIRE(clip["ground_truth"].size() == 2);
    for (const auto& gt : clip["ground_truth"]) {
      CHECK(gt["reached"].get<bool>());
      check_file(gt["file"], chars.at(gt["target"]));
    }
  }
  CHECK(contact_frames > 100);
  // Same seed, same bytes.
  const std::string dir2 = dir + "_again";
  std::filesystem::remove_all(dir2);
  opt.out = dir2;
  REQUIRE(write_dataset(opt).ok());
  CHECK(read_text(dir + "/manifest.json") == read_text(dir2 + "/manifest.json"));
  const std::string any_clip = m["clips"][3]["file"];
  CHECK(read_text(dir + "/" + any_clip) == read_text(dir2 + "/" + any_clip));
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(dir2);
}
