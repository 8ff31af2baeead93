// Retarget-time refinement on a case whose answer is known: a thin performer's hands resting on
// its belly, copied onto an obese body, sink into that belly; refined, they must rest on it.
#include <doctest/doctest.h>

#include <filesystem>
#include <sstream>

#include "meshret/evaluate.h"
#include "meshret/retarget.h"
#include "tests/train/synthetic_pair.h"

using namespace meshret;
namespace fs = std::filesystem;

using meshret_test::generated;
using meshret_test::hands_on_belly;

TEST_CASE("refinement takes Copy's hands out of an obese belly and keeps them on it") {
  const PreparedCharacter thin = generated(synth::BodyType::Thin, 100, "RefineThin");
  const PreparedCharacter obese = generated(synth::BodyType::Obese, 101, "RefineObese");
  const geo::MixamoClip input = hands_on_belly(thin, 2);

  const geo::MixamoClip copy = copy_retarget(input, thin.character, obese.character);
  const Subject a = subject_of(thin), b = subject_of(obese);
  const RetargetMetrics mc = evaluate_retarget(a, b, input, copy, nullptr);
  CHECK(mc.penetration > 2);  // the case is what it claims to be
  // The defaults (weighed against the MSE to a Copy-like ground truth on real data) take most of
  // the penetration out and keep the contact (measured: 7.76 % -> 1.90 %, contact 2R 0.88 ->
  // 0.39). Not all of it; a stronger penetration weight with the pose held loosely (40, pose 0,
  // size 1) takes it to 0.12 % only by swinging the arms out and losing the near pairs (contact
  // 2R 15). Not verified: whether the rest is the upper arm near the shoulder, which the junction
  // rule of meshret/penetration.h leaves out of the term's query points.
  {
    RetargetOptions o;
    o.refine = 40;
    const double weight = o.refine_options.weights.penetration;
    const geo::MixamoClip refined = retarget_clip(thin, obese, input, o);
    REQUIRE(refined.frame_count() == input.frame_count());
    const RetargetMetrics mr = evaluate_retarget(a, b, input, refined, nullptr, 20, mc.source_penetration);
    MESSAGE("penetration weight " << weight << ": Copy penetration " << mc.penetration << " %, contact " << mc.contact
                                  << " (" << mc.contact_pairs << " close pairs), contact 2R " << mc.contact_2r
                                  << "; refined " << mr.penetration << " %, contact " << mr.contact << ", contact 2R "
                                  << mr.contact_2r << "; the source itself " << mc.source_penetration << " %");
    CHECK(mr.penetration < 0.3 * mc.penetration);
    CHECK(mr.contact <= mc.contact + 0.01);  // the contact is kept
    CHECK(mr.contact_2r <= mc.contact_2r + 0.05);
  }
}

TEST_CASE("the refinement guard: a window that penetrates more than its start is redone or kept as it started") {
  const PreparedCharacter thin = generated(synth::BodyType::Thin, 100, "GuardThin");
  const PreparedCharacter obese = generated(synth::BodyType::Obese, 101, "GuardObese");
  const geo::MixamoClip input = hands_on_belly(obese, 1.5);
  const geo::MixamoClip copy = copy_retarget(input, obese.character, thin.character);
  RetargetOptions o;
  o.refine = 5;
  o.guard = true;
  std::ostringstream log;
  o.guard_log = &log;
  // 45 frames: two windows of 30 (starts 0 and 15). A tolerance no window can meet: each is
  // redone, then kept as it started, so the result is Copy's rotations and root.
  o.guard_tolerance = -1e9;
  const geo::MixamoClip kept = retarget_clip(obese, thin, input, o);
  CHECK((kept.Q - copy.Q).cwiseAbs().maxCoeff() < 1e-5);
  CHECK((kept.root - copy.root).cwiseAbs().maxCoeff() < 1e-4);
  INFO(log.str());
  CHECK(log.str().find("refinement guard: 2 of 2 windows refined again with weaker interaction terms, 2 kept as they "
                       "started") != std::string::npos);
  // A tolerance every window meets: the guard never acts, and the result is the unguarded one.
  o.guard_tolerance = 1e9;
  std::ostringstream quiet;
  o.guard_log = &quiet;
  const geo::MixamoClip guarded = retarget_clip(obese, thin, input, o);
  o.guard = false;
  const geo::MixamoClip unguarded = retarget_clip(obese, thin, input, o);
  CHECK(guarded.Q == unguarded.Q);
  CHECK(quiet.str().empty());
}
