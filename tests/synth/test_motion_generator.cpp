// Checks of the synthetic motions (issue 5, items 2 and 4): two-bone IK, contacts solved on the
// performer's own surface within 0.5 cm, the ground truth on other bodies.
#include <doctest/doctest.h>

#include "geometry/forward_kinematics.h"
#include "synth/character_generator.h"
#include "synth/motion_generator.h"
#include "synth/random.h"
#include "synth/two_bone_ik.h"

#include <memory>

using namespace synth;
using Eigen::Vector3d;

namespace {

struct Body {
  GeneratedCharacter g;
  std::unique_ptr<AnchorRig> rig;
};
const Body& body(int i) {
  static std::vector<std::unique_ptr<Body>> bodies;
  static const BodyType types[] = {BodyType::Thin, BodyType::Obese, BodyType::Average, BodyType::Heavy};
  while (int(bodies.size()) <= i) {
    const int k = int(bodies.size());
    auto b = std::make_unique<Body>();
    CharacterBuildOptions opt;
    opt.target_triangles = 5000;  // small meshes keep the tests fast
    b->g = generate_character(random_character_params(100 + uint64_t(k), types[k % 4], "Body" + std::to_string(k)), opt);
    REQUIRE_MESSAGE(b->g.ok(), b->g.error);
    b->rig = std::make_unique<AnchorRig>(b->g.character);
    bodies.push_back(std::move(b));
  }
  return *bodies[size_t(i)];
}

// The palm-to-target distance of every full-contact frame recomputed from the clip's rotations
// alone (forward kinematics, skinning of the two semantic points), independent of the solver.
double recomputed_contact_error(const Clip& clip, const AnchorRig& rig, int& frames_checked) {
  const geo::Character& c = rig.character;
  double worst = 0;
  frames_checked = 0;
  for (const ContactInterval& ci : clip.contacts) {
    const SurfaceAnchor palm = find_anchor(rig, palm_point(ci.hand));
    const SurfaceAnchor target = find_anchor(rig, ci.target);
    REQUIRE(palm.valid());
    REQUIRE(target.valid());
    for (int t = ci.first; t <= ci.last; ++t) {
      geo::Matrix3dList R;
      Eigen::MatrixX3d P;
      geo::forward_kinematics(c.skeleton, clip.Q.middleRows(Eigen::Index(t) * 22, 22), clip.root.row(t), R, P);
      Vector3d p, n, q, m;
      posed_anchor(c, palm, R, P, p, n);
      posed_anchor(c, target, R, P, q, m);
      worst = std::max(worst, (p - q).norm());
      ++frames_checked;
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("two-bone IK reaches targets within reach exactly, bends the elbow towards the pole, clamps the rest") {
  Rng r(5);
  const Vector3d rest_dir(1, 0, 0), hinge = rest_dir.cross(Vector3d::UnitZ());
  for (int i = 0; i < 200; ++i) {
    const Vector3d root(r.uniform(-5, 5), r.uniform(-5, 5), r.uniform(-5, 5));
    const double a = r.uniform(20, 35), b = r.uniform(18, 30);
    Vector3d dir(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
    dir.normalize();
    const double d = r.uniform(std::abs(a - b) + 1, a + b - 0.5);
    const Vector3d target = root + d * dir;
    const Vector3d pole(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
    const TwoBoneIk ik = solve_two_bone_ik(root, a, b, rest_dir, hinge, target, pole);
    CHECK(ik.reached);
    // The posed chain, from the rotations alone.
    const Vector3d elbow = root + ik.upper * (a * rest_dir);
    const Vector3d end = elbow + ik.lower * (b * rest_dir);
    CHECK((end - target).norm() < 1e-9);
    CHECK((elbow - ik.elbow).norm() < 1e-9);
    // The elbow is on the pole's side of the root-target line.
    const Vector3d u = (target - root).normalized();
    CHECK((elbow - root).dot(pole - pole.dot(u) * u) > 0);
    // A hinge: the lower bone's rotation relative to the upper one keeps the hinge axis and
    // bends by a positive angle about it.
    const Eigen::Matrix3d rel = ik.upper.transpose() * ik.lower;
    CHECK((rel * hinge - hinge).norm() < 1e-9);
    CHECK((rel * rest_dir).dot(rest_dir.cross(hinge).cross(rest_dir)) > -1e-9);
    CHECK((rel * rest_dir).dot(hinge.cross(rest_dir)) > 0);
  }
  // Out of reach: the chain points straight at the target and says so.
  const TwoBoneIk far = solve_two_bone_ik(Vector3d::Zero(), 30, 25, rest_dir, hinge, Vector3d(0, 0, 100), Vector3d(0, -1, 0));
  CHECK_FALSE(far.reached);
  CHECK((far.end - Vector3d(0, 0, 55)).norm() < 1e-3);
}

TEST_CASE("contact clips: every hand reaches its target on the performer's own surface within 0.5 cm") {
  for (int i = 0; i < 3; ++i) {
    const Body& b = body(i);
    for (int k = 0; k < kClipKinds; ++k) {
      const ClipKind kind = ClipKind(k);
      const ClipSpec spec = random_clip_spec(1000 + uint64_t(31 * i + k), kind, clip_kind_name(kind));
      const Clip clip = perform_clip(spec, *b.rig);
      INFO("body " << i << " (" << b.g.character.name << ", girth " << b.g.params.torso_girth << ") clip " << spec.name
                   << " seed " << spec.seed << " duration " << spec.duration);
      CHECK(clip.frames() == spec.frames());
      CHECK(clip.frames() >= 60);
      CHECK(clip.frames() <= 301);
      CHECK(clip.Q.allFinite());
      if (!clip_kind_has_contact(kind)) {
        CHECK(clip.contacts.empty());
        continue;
      }
      CHECK(clip.targets_found);
      CHECK(clip.reached);
      CHECK_FALSE(clip.contacts.empty());
      CHECK(clip.max_contact_error < 0.5);
      int frames = 0;
      const double e = recomputed_contact_error(clip, *b.rig, frames);
      if (kind != ClipKind::ScratchHead) {  // scratching moves its target during the hold
        CHECK(frames > 0);
        // The palm sits 0.2 cm out along the target's normal.
        CHECK(e < 0.5);
      }
    }
  }
}
