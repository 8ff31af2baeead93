// Retarget-time refinement on a case whose answer is known: a thin performer's hands resting on
// its belly, copied onto an obese body, sink into that belly; refined, they must rest on it.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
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

TEST_CASE("the refinement gives the same bits on one thread and on two, whole windows at once") {
  // 120 frames: seven windows, so that two threads refine whole windows side by side.
  const PreparedCharacter thin = generated(synth::BodyType::Thin, 100, "ThreadsThin");
  const PreparedCharacter obese = generated(synth::BodyType::Obese, 101, "ThreadsObese");
  const geo::MixamoClip input = hands_on_belly(thin, 4);
  RetargetOptions o;
  o.refine = 5;
  std::vector<int64_t> reported;
  o.progress = [&](int64_t done, int64_t total, const std::string&) {
    CHECK(total == input.frame_count());
    reported.push_back(done);
  };
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const geo::MixamoClip one = retarget_clip(thin, obese, input, o);
  const std::vector<int64_t> reported_one = reported;
  reported.clear();
  omp_set_num_threads(2);
  const geo::MixamoClip two = retarget_clip(thin, obese, input, o);
  omp_set_num_threads(threads);
  CHECK(one.Q == two.Q);
  CHECK(one.root == two.root);
  // Progress rises to the whole clip either way, one report per window.
  CHECK(reported == reported_one);
  REQUIRE(reported.size() == 7);
  CHECK(std::is_sorted(reported.begin(), reported.end()));
  CHECK(reported.back() == input.frame_count());
}

// One 30-frame window of `clip` (30 fps) as the refinement sees it, starting from `start` [T, 22, 6].
struct GateWindow {
  Sample<float> sample;
  PreparedSample<float> prepared;
  PenetrationQueries<float> queries;
  PenetrationObstacle obstacle;
  FootPoints<float> feet;
  RefineProblem<float> problem(const Tensor<float>& start, const PreparedCharacter& a, const PreparedCharacter& b) {
    return {&sample, &prepared, &a.sensors, &b.sensors, &queries, &obstacle, start, &feet};
  }
};

TEST_CASE("the contact gate: a start that moved the hands off a contact Copy nearly keeps gets them pulled back") {
  const PreparedCharacter thin = generated(synth::BodyType::Thin, 100, "GateThin");
  const PreparedCharacter obese = generated(synth::BodyType::Obese, 101, "GateObese");
  const geo::MixamoClip input = hands_on_belly(thin, 1);
  const int64_t T = input.frame_count();
  REQUIRE(T >= 2);
  REQUIRE(input.frame_time == doctest::Approx(1.0 / 30));
  GateWindow w;
  w.sample = sample_of(thin, obese);
  w.sample.q_source = ag::reshape(clip_rot6d(input), {1, T, 22, 6});
  w.sample.root_source = Tensor<float>::empty({1, T, 3});
  for (int64_t t = 0; t < T; ++t)
    for (int k = 0; k < 3; ++k) w.sample.root_source.data()[t * 3 + k] = float(input.root(t, k));
  prepare_sample(w.sample, make_dmi_layout(thin.sensors.coords), w.prepared);
  w.queries = make_penetration_queries<float>(obese.character);
  w.obstacle = make_penetration_obstacle(obese.character);
  w.feet = make_foot_points<float>(obese.character);
  // A start such as a network's: Copy with both elbows bent by a further 60 degrees, which takes
  // the hands off the belly.
  geo::MixamoClip bent = input;
  for (int64_t t = 0; t < T; ++t)
    for (const int joint : {geo::LeftForeArm, geo::RightForeArm}) {
      const auto row = bent.Q.row(t * 22 + joint);
      const Eigen::Quaterniond q(row(0), row(1), row(2), row(3));
      const Eigen::Quaterniond turned = q * Eigen::Quaterniond(Eigen::AngleAxisd(1.05, Eigen::Vector3d::UnitZ()));
      bent.Q.row(t * 22 + joint) << turned.w(), turned.x(), turned.y(), turned.z();
    }
  const Tensor<float> far = ag::reshape(clip_rot6d(bent), {1, T, 22, 6});

  RefineOptions o;
  const RefineTargets<float> from_copy = refine_targets(w.problem(w.sample.q_source, thin, obese), o);
  const RefineTargets<float> from_far = refine_targets(w.problem(far, thin, obese), o);
  int64_t pairs_copy = 0, pairs_far = 0;
  for (int g = 0; g < kGroups; ++g) pairs_copy += from_copy.contact[g].size(), pairs_far += from_far.contact[g].size();
  CHECK(pairs_copy > 0);  // the case is what it claims to be: Copy's hands are on the belly
  // The contacts that are pulled in are those Copy is near, wherever the start is.
  CHECK(pairs_far == pairs_copy);
  // And the bent start is far from them: on Copy's pairs, its contact term is many times Copy's.
  const Tensor<float> zero_r = Tensor<float>::zeros({T, 21, 3}), zero_lift = Tensor<float>::zeros({T});
  const double contact_copy =
      refine_objective(w.problem(w.sample.q_source, thin, obese), from_copy, zero_r, zero_lift, o).contact.item();
  RefineTargets<float> far_on_copy_pairs = from_far;
  far_on_copy_pairs.contact = from_copy.contact;
  const double contact_far =
      refine_objective(w.problem(far, thin, obese), far_on_copy_pairs, zero_r, zero_lift, o).contact.item();
  MESSAGE("contact pairs " << pairs_copy << "; contact term at Copy " << contact_copy << ", at the bent start "
                           << contact_far);
  CHECK(contact_far > 10 * contact_copy + 1e-4);
  // Refined from the bent start, the hands come back toward the belly.
  o.iterations = 20;
  const RefineResult<float> refined = refine_window(w.problem(far, thin, obese), o);
  RefineTargets<float> at_refined = refine_targets(w.problem(refined.q, thin, obese), o);
  at_refined.contact = from_copy.contact;  // the same pairs, measured at the refined pose
  const double contact_refined =
      refine_objective(w.problem(refined.q, thin, obese), at_refined, zero_r, refined.root_lift, o).contact.item();
  MESSAGE("contact term after refining the bent start " << contact_refined);
  CHECK(contact_refined < 0.5 * contact_far);
  CHECK(contact_refined < 2 * contact_copy);  // back to about where Copy is (gated on the start alone, as before, 32.4 fell only to 30.1)
}
