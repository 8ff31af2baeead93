// The metrics on cases whose answers are known by hand, and the Copy baseline.
#include <doctest/doctest.h>

#include <Eigen/Dense>

#include <omp.h>

#include <algorithm>
#include <filesystem>

#include "formats/bvh_file.h"
#include "formats/character_npz.h"
#include "geometry/forward_kinematics.h"
#include "formats/mixamo_reduction.h"
#include "geometry/skinning.h"
#include "geometry/winding_number.h"
#include "meshret/evaluate.h"
#include "meshret/metrics.h"
#include "tests/geometry/synth_character.h"

using namespace meshret;
using Td = ag::Tensor<double>;

TEST_CASE("MSE: a clip against itself, and against a copy shifted by the height") {
  ag::Rng rng(1);
  Eigen::MatrixX3d P = Eigen::MatrixX3d::Random(3 * 22, 3) * 50;
  CHECK(mse_global(P, P, 170) == 0);
  CHECK(mse_local(P, P, 170) == 0);
  Eigen::MatrixX3d shifted = P;
  shifted.col(0).array() += 170;
  // Every x differs by h: (h^2 + 0 + 0) / 3 / h^2 = 1/3; relative to the root nothing moved.
  CHECK(mse_global(shifted, P, 170) == doctest::Approx(1.0 / 3.0));
  CHECK(mse_local(shifted, P, 170) == doctest::Approx(0.0).epsilon(1e-12));
  // One joint of one frame off by (3, 4, 0) cm relative to the others.
  Eigen::MatrixX3d moved = P;
  moved.row(22 + 5) += Eigen::RowVector3d(3, 4, 0);
  CHECK(mse_local(moved, P, 10) == doctest::Approx(25.0 / (3 * 22 * 3) / 100));
  CHECK_THROWS_WITH_AS(mse_global(P, P.topRows(22), 170), doctest::Contains("66 and 22 joint positions"), ag::Error);
}

TEST_CASE("contact error by hand") {
  // Group left_arm_head with three pairs in one frame; a leg group with a close pair that must not count.
  DmiPairs pairs;
  for (GroupPairs& g : pairs.groups) g.N = 1, g.K = 1, g.P = 0;
  pairs.groups[0].P = 3;
  pairs.groups[0].i = {0, 0, 0};
  pairs.groups[0].j = {1, 2, 3};
  pairs.groups[0].valid = {1, 1, 1};
  pairs.groups[4].P = 1;
  pairs.groups[4].i = {0};
  pairs.groups[4].j = {1};
  pairs.groups[4].valid = {1};
  const double Ra = 2, Rb = 4;
  std::array<Td, kGroups> da, db;
  for (int g = 0; g < kGroups; ++g) da[g] = db[g] = Td::zeros({1, 1, pairs.groups[g].P, 3});
  // |d_A| = 1 (0.5 R_A), |d_B| = 6 (1.5 R_B): excess 1. |d_A| = 1, |d_B| = 0.8: target closer, 0.
  // |d_A| = 6 (3 R_A): not a contact.
  da[0] = Td::from_values({1, 1, 3, 3}, {1, 0, 0, 0, 1, 0, 0, 0, 6});
  db[0] = Td::from_values({1, 1, 3, 3}, {0, 6, 0, 0.8, 0, 0, 0, 0, 20});
  da[4] = Td::from_values({1, 1, 1, 3}, {0.1, 0, 0});
  db[4] = Td::from_values({1, 1, 1, 3}, {50, 0, 0});
  ContactError e = contact_error(da, db, pairs, Ra, Ra, Rb);
  CHECK(e.pairs == 2);
  CHECK(e.value == doctest::Approx(0.5));
  // A field against itself gives zero.
  CHECK(contact_error(da, da, pairs, Ra, Ra, Ra).value == 0);
  // Dropping the first pair (invalid on the target) leaves only the zero one.
  pairs.groups[0].valid[0] = 0;
  e = contact_error(da, db, pairs, Ra, Ra, Rb);
  CHECK(e.pairs == 1);
  CHECK(e.value == 0);
}

TEST_CASE("the paper's contact metric by hand") {
  // Group left_forearm (2): three pairs in one frame; right_forearm (3): one pair; the arm-head
  // group (0) has a close pair that must not count.
  DmiPairs pairs;
  for (GroupPairs& g : pairs.groups) g.N = 1, g.K = 1, g.P = 0;
  auto set_group = [&](int g, int P) {
    pairs.groups[g].P = P;
    pairs.groups[g].i.assign(P, 0);
    pairs.groups[g].j.assign(P, 1);
    pairs.groups[g].valid.assign(P, 1);
  };
  set_group(0, 1);
  set_group(2, 3);
  set_group(3, 1);
  SensorSet sa, sb;
  sa.limb_diameter[int(geo::BodyPart::LeftArm)] = sa.limb_diameter[int(geo::BodyPart::RightArm)] = 10;
  sb.limb_diameter[int(geo::BodyPart::LeftArm)] = sb.limb_diameter[int(geo::BodyPart::RightArm)] = 5;
  const double ha = 100, hb = 200;  // the target is twice as tall: source distances count double
  std::array<Td, kGroups> da, db;
  for (int g = 0; g < kGroups; ++g) da[g] = db[g] = Td::zeros({1, 1, pairs.groups[g].P, 3});
  // Close means |d_A| < 0.1 D_A = 1. Pair 1: |d_A| = 0.5 (1 on the target's scale), |d_B| = 3:
  // (3 - 1) / 5 = 0.4, squared 0.16. Pair 2: |d_A| = 0.5, |d_B| = 0.2: the target is closer, 0.
  // Pair 3: |d_A| = 2, not close.
  da[2] = Td::from_values({1, 1, 3, 3}, {0.5, 0, 0, 0, 0.5, 0, 0, 0, 2});
  db[2] = Td::from_values({1, 1, 3, 3}, {0, 3, 0, 0.2, 0, 0, 0, 0, 40});
  // right_forearm: |d_A| = 0.25 (0.5 scaled), |d_B| = 5.5: (5.5 - 0.5) / 5 = 1, squared 1.
  da[3] = Td::from_values({1, 1, 1, 3}, {0, 0, 0.25});
  db[3] = Td::from_values({1, 1, 1, 3}, {0, 0, 5.5});
  da[0] = Td::from_values({1, 1, 1, 3}, {0.1, 0, 0});
  db[0] = Td::from_values({1, 1, 1, 3}, {50, 0, 0});
  PaperContactError e = paper_contact_error(da, db, pairs, sa, sb, ha, hb);
  CHECK(e.pairs == 3);
  CHECK(e.per_group[0] == doctest::Approx(0.08));  // (0.16 + 0) / 2
  CHECK(e.per_group[1] == doctest::Approx(1.0));
  CHECK(e.value == doctest::Approx(0.54));
  // The same field on the same character gives 0; a group without close pairs counts 0.
  CHECK(paper_contact_error(da, da, pairs, sa, sa, ha, ha).value == 0);
  pairs.groups[3].valid[0] = 0;
  e = paper_contact_error(da, db, pairs, sa, sb, ha, hb);
  CHECK(e.pairs == 2);
  CHECK(e.value == doctest::Approx(0.04));
  // Without a limb diameter the metric is undefined, and says so.
  SensorSet none;
  CHECK_THROWS_WITH_AS(paper_contact_error(da, db, pairs, none, sb, ha, hb), doctest::Contains("no limb diameter"),
                       ag::Error);
}

namespace {

// Appends the closed box [lo, hi] (12 outward triangles) skinned fully to `joint`.
void add_box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int joint, std::vector<Eigen::Vector3d>& V,
             std::vector<Eigen::Vector3i>& F, std::vector<int>& owner) {
  const int b = int(V.size());
  for (int k = 0; k < 8; ++k) {
    V.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
    owner.push_back(joint);
  }
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    F.emplace_back(b + q[0], b + q[1], b + q[2]);
    F.emplace_back(b + q[0], b + q[2], b + q[3]);
  }
}

// A torso box x in [-10, 10] (Spine1) and a left-arm box x in [arm_start, arm_start + length].
geo::Character box_character(double arm_start, double length) {
  geo::Character c;
  c.name = c.source = "boxes";
  c.skeleton = geo::make_mixamo_skeleton(geo_test::synth_offsets());
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  std::vector<int> owner;
  add_box({-10, 90, -10}, {10, 140, 10}, geo::Spine1, V, F, owner);
  add_box({arm_start, 125, -3}, {arm_start + length, 131, 3}, geo::LeftForeArm, V, F, owner);
  add_box({-3, 0, -3}, {3, 90, 3}, geo::LeftLeg, V, F, owner);  // something to stand on
  add_box({-5, 140, -5}, {5, 170, 5}, geo::Head, V, F, owner);  // and a head
  c.V.resize(V.size(), 3);
  c.W = Eigen::MatrixXd::Zero(V.size(), 22);
  for (size_t i = 0; i < V.size(); ++i) c.V.row(i) = V[i].transpose(), c.W(i, owner[i]) = 1;
  c.F.resize(F.size(), 3);
  for (size_t i = 0; i < F.size(); ++i) c.F.row(i) = F[i].transpose();
  geo::finalize_character(c);
  return c;
}

}  // namespace

TEST_CASE("penetration: an arm pushed a known depth into a box torso") {
  const Eigen::MatrixX4d Q = geo::identity_rotations(2, 22);
  struct Case {
    double start, length, want;
  };
  for (const Case& k : {Case{12, 20, 0}, Case{5, 20, 50}, Case{-8, 16, 100}}) {
    const geo::Character c = box_character(k.start, k.length);
    const Eigen::MatrixX3d root = c.rest_joints.row(0).replicate(2, 1);
    INFO("arm box from x = ", k.start, " to ", k.start + k.length);
    // Of the 8 arm vertices, those with x < 10 are inside the torso: none, the 4 inner ones, all.
    CHECK(penetration_percent(c, Q, root) == doctest::Approx(k.want));
    // Per frame, and the vertices themselves (the arm box is vertices 8..15; bit 0 of the
    // corner index is x = hi, so the even ones are its inner end).
    const std::vector<double> per_frame = penetration_per_frame(c, Q, root);
    REQUIRE(per_frame.size() == 2);
    CHECK(per_frame[0] == doctest::Approx(k.want));
    CHECK(per_frame[1] == doctest::Approx(k.want));
    const std::vector<int> inside = penetrating_arm_vertices(c, Q, root, 1);
    if (k.want == 0) CHECK(inside.empty());
    if (k.want == 50) CHECK(inside == std::vector<int>{8, 10, 12, 14});
    if (k.want == 100) CHECK(inside.size() == 8);
  }
  const geo::Character c = box_character(5, 20);
  CHECK_THROWS_WITH_AS(penetrating_arm_vertices(c, Q, c.rest_joints.row(0).replicate(2, 1), 2),
                       doctest::Contains("frame 2 of 2"), ag::Error);
}

namespace {
// Over the frames of a clip on character c: how many arm vertices the tree's inside() (with
// the bounding-polytope shortcut) and the full sum w > 0.5 call inside, and how often they
// disagree.
struct HullAgreement {
  long inside = 0, disagree = 0, total = 0;
};
HullAgreement hull_agreement(const geo::Character& c, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root) {
  std::vector<int> arms = c.vertices_of_part(geo::BodyPart::LeftArm);
  const std::vector<int> right = c.vertices_of_part(geo::BodyPart::RightArm);
  arms.insert(arms.end(), right.begin(), right.end());
  geo::Matrix3dList R;
  Eigen::MatrixX3d P;
  geo::forward_kinematics(c.skeleton, Q, root, R, P);
  const auto M = geo::lbs_matrix_sparse(c.V, c.W);
  HullAgreement a;
  for (int t = 0; t < root.rows(); ++t) {
    const Eigen::MatrixX3d V = M * geo::lbs_transforms(c.rest_joints, R, P, t);
    const geo::WindingNumberTree tree(V, c.F, c.faces_of_part(geo::BodyPart::Torso));
    for (int v : arms) {
      const Eigen::Vector3d q = V.row(v).transpose();
      const bool fast = tree.inside(q), full = tree.query(q) > 0.5;
      a.inside += full;
      a.disagree += fast != full;
      ++a.total;
    }
  }
  return a;
}
}  // namespace

TEST_CASE("penetration: the inside test's bounding-polytope shortcut agrees with the full sum") {
  // The synthetic character with its arms swung down and forwards into the body and out again.
  geo::Character c = geo_test::synth_character(1.6);
  REQUIRE(geo::finalize_character(c).empty());
  const int T = 24;
  Eigen::MatrixX4d Q = geo::identity_rotations(T, 22);
  for (int t = 0; t < T; ++t)
    for (const char* arm : {"LeftArm", "RightArm"}) {
      const int j = c.skeleton.find(arm);
      REQUIRE(j >= 0);
      const double a = M_PI * t / T;
      const Eigen::Quaterniond r = Eigen::AngleAxisd(1.4 * std::sin(a), Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(1.2 * a, Eigen::Vector3d::UnitY());
      Q.row(t * 22 + j) << r.w(), r.x(), r.y(), r.z();
    }
  const Eigen::MatrixX3d root = c.rest_joints.row(0).replicate(T, 1);
  const HullAgreement s = hull_agreement(c, Q, root);
  MESSAGE("synthetic: " << s.inside << " of " << s.total << " inside, " << s.disagree << " disagree");
  CHECK(s.disagree == 0);
  CHECK(s.inside > 0);
  // The metric runs its frames in parallel: the same numbers on 1 and 2 threads.
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const std::vector<double> one = penetration_per_frame(c, Q, root);
  omp_set_num_threads(2);
  const std::vector<double> two = penetration_per_frame(c, Q, root);
  omp_set_num_threads(threads);
  CHECK(one == two);
  CHECK(*std::max_element(one.begin(), one.end()) > 0);
  // Real characters and clips, when the shared data is here.
  const std::filesystem::path data = std::filesystem::path(MESHRET_SHARED_DATA) / "mixamo";
  if (!std::filesystem::exists(data)) {
    MESSAGE("real clips skipped: no data at " << data.string());
    return;
  }
  for (const char* name : {"Ortiz", "Mousey"}) {
    const geo::CharacterLoadResult r = geo::load_character_npz((data / "characters/test" / (std::string(name) + ".npz")).string());
    REQUIRE_MESSAGE(r.ok(), r.error);
    const std::string file = (data / "motions" / name / "Angry.bvh").string();
    const geo::BvhReadResult b = geo::read_bvh(file);
    REQUIRE_MESSAGE(b.ok(), b.error);
    const geo::MixamoReductionResult m = geo::reduce_to_mixamo(b.bvh, file);
    REQUIRE_MESSAGE(m.ok(), m.error);
    const geo::MixamoClip clip = geo::clip_frames(m.clip, 0, 40);
    const HullAgreement h = hull_agreement(r.character, clip.Q, clip.root);
    MESSAGE(std::string(name) << ", Angry: " << h.inside << " of " << h.total << " inside, " << h.disagree << " disagree");
    CHECK(h.disagree == 0);
  }
}

TEST_CASE("Copy keeps the rotations and scales the root by the hip heights") {
  geo::Character a = geo_test::synth_character(1.0), b = geo_test::synth_character(1.5);
  REQUIRE(geo::finalize_character(a).empty());
  REQUIRE(geo::finalize_character(b).empty());
  b.hip_height = 2 * a.hip_height;  // as if B's legs were twice as long
  geo::MixamoClip clip;
  clip.skeleton = a.skeleton;
  clip.Q = geo::identity_rotations(2, 22);
  clip.root = Eigen::MatrixX3d::Constant(2, 3, 10);
  const geo::MixamoClip out = copy_retarget(clip, a, b);
  CHECK(out.Q == clip.Q);
  CHECK(out.root(1, 1) == doctest::Approx(20));
  CHECK(out.skeleton.offsets == b.skeleton.offsets);
}

TEST_CASE("local_shift: zero for the same pose anywhere, and a half turn about the root by hand") {
  geo::Character c = geo_test::synth_character();
  REQUIRE(geo::finalize_character(c).empty());
  const int T = 2;
  geo::MixamoClip a;
  a.skeleton = c.skeleton;
  a.Q = Eigen::MatrixX4d::Zero(T * 22, 4);
  a.Q.col(0).setOnes();
  a.root = Eigen::MatrixX3d::Zero(T, 3);
  for (int t = 0; t < T; ++t) a.root.row(t) = c.skeleton.offsets.row(0);
  CHECK(local_shift(c, a, a) == 0);
  geo::MixamoClip moved = a;
  moved.root.col(0).array() += 37;  // the root's translation does not count
  CHECK(local_shift(c, moved, a) == doctest::Approx(0.0).epsilon(1e-12));
  // Frame 1's hips turned half about y: every joint p relative to the root goes to (-x, y, -z),
  // a squared distance of 4 (x^2 + z^2); frame 0 is unchanged.
  geo::MixamoClip turned = a;
  turned.Q.row(22) = Eigen::RowVector4d(0, 0, 1, 0);
  double sum = 0;
  for (int j = 0; j < 22; ++j) {
    const Eigen::RowVector3d p = c.rest_joints.row(j) - c.rest_joints.row(0);
    sum += 4 * (p.x() * p.x() + p.z() * p.z());
  }
  CHECK(local_shift(c, turned, a) == doctest::Approx(sum / (T * 22 * 3) / (c.height * c.height)));
  CHECK_THROWS_WITH_AS(local_shift(c, a, geo::clip_frames(a, 0, 1)), doctest::Contains("2 and 1 frames"), ag::Error);
}
