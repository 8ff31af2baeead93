// The foot metrics (meshret/feet.h) and the refinement's foot term (meshret/foot_term.h) on
// cases whose answers are known by hand: a foot held still, dragged at a known speed, sunk a
// known depth, and a source foot that is not planted.
#include <doctest/doctest.h>

#include "meshret/foot_term.h"
#include "meshret/posing.h"
#include "tests/geometry/synth_character.h"

using namespace meshret;
using Td = ag::Tensor<double>;

namespace {

constexpr int kT = 10;
constexpr double kFrameTime = 1.0 / 30;

geo::Character finalized(double scale) {
  geo::Character c = geo_test::synth_character(scale);
  REQUIRE(geo::finalize_character(c).empty());
  return c;
}

// kT frames of the rest pose, the root at its rest position moved by `step` per frame from `offset`.
Eigen::MatrixX3d root_path(const geo::Character& c, const Eigen::RowVector3d& step,
                           const Eigen::RowVector3d& offset = Eigen::RowVector3d::Zero()) {
  Eigen::MatrixX3d root(kT, 3);
  for (int t = 0; t < kT; ++t) root.row(t) = c.rest_joints.row(0) + offset + double(t) * step;
  return root;
}

FootTrack track(const geo::Character& c, const Eigen::MatrixX3d& root) {
  return foot_track(c, geo::identity_rotations(kT, 22), root, kFrameTime);
}

}  // namespace

TEST_CASE("feet: the synthetic character's lowest vertices are on its feet, on the floor") {
  const geo::Character c = finalized(1.0);
  const FootTrack still = track(c, root_path(c, Eigen::RowVector3d::Zero()));
  for (int f = 0; f < kFeet; ++f) {
    CHECK_FALSE(foot_vertices(c, f).empty());
    CHECK(still.lowest[f].cwiseAbs().maxCoeff() < 1e-9);  // the floor is the rest floor
    CHECK(still.speed[f].maxCoeff() < 1e-9);
  }
}

TEST_CASE("foot skating: a foot held still scores 0, a foot dragged at a known speed scores that speed") {
  const geo::Character a = finalized(1.0), b = finalized(1.5);
  const FootTrack source = track(a, root_path(a, Eigen::RowVector3d::Zero()));
  const FootTrack held = track(b, root_path(b, Eigen::RowVector3d::Zero()));
  FootMetrics m = foot_metrics(source, held);
  CHECK(m.contact_frames == kFeet * (kT - 1));  // the source's feet are planted throughout
  CHECK(m.skating == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(m.floor_penetration == doctest::Approx(0.0).epsilon(1e-12));
  // Dragged (3, 0, 4) cm per frame: 5 cm / frame = 150 cm/s, over the target's height.
  const FootTrack dragged = track(b, root_path(b, Eigen::RowVector3d(3, 0, 4)));
  m = foot_metrics(source, dragged);
  const double want = 5 / kFrameTime / b.height;
  CHECK(m.skating == doctest::Approx(want).epsilon(1e-9));
  CHECK(m.skating_per_foot[0] == doctest::Approx(want).epsilon(1e-9));
  CHECK(m.skating_per_foot[1] == doctest::Approx(want).epsilon(1e-9));
  CHECK(m.floor_penetration == doctest::Approx(0.0).epsilon(1e-12));
  // Vertical motion is not skating.
  CHECK(foot_metrics(source, track(b, root_path(b, Eigen::RowVector3d(0, 0.5, 0)))).skating ==
        doctest::Approx(0.0).epsilon(1e-12));
}

TEST_CASE("floor penetration: a foot sunk a known depth scores that depth; a floor found from the clip would not") {
  const geo::Character a = finalized(1.0), b = finalized(1.5);
  const FootTrack source = track(a, root_path(a, Eigen::RowVector3d::Zero()));
  const FootMetrics m = foot_metrics(source, track(b, root_path(b, Eigen::RowVector3d::Zero(), {0, -2.5, 0})));
  CHECK(m.floor_penetration == doctest::Approx(2.5 / b.height).epsilon(1e-9));
  CHECK(m.skating == doctest::Approx(0.0).epsilon(1e-12));
  // Above the floor counts 0: half the frames 2 cm below, half 2 cm above.
  Eigen::MatrixX3d root = root_path(b, Eigen::RowVector3d::Zero());
  for (int t = 0; t < kT; ++t) root(t, 1) += t % 2 ? 2 : -2;
  CHECK(foot_metrics(source, track(b, root)).floor_penetration == doctest::Approx(1.0 / b.height).epsilon(1e-9));
}

TEST_CASE("foot contact: the source's foot counts only near the floor and slow") {
  const geo::Character a = finalized(1.0), b = finalized(1.0);
  const FootContactOptions o;  // 0.02 h, 0.1 h/s
  const FootTrack dragged = track(b, root_path(b, Eigen::RowVector3d(1, 0, 0)));
  // Raised above the height band: never planted, so nothing is skating.
  const double band = o.height_band * a.height;
  FootMetrics m = foot_metrics(track(a, root_path(a, Eigen::RowVector3d::Zero(), {0, 1.1 * band, 0})), dragged, o);
  CHECK(m.contact_frames == 0);
  CHECK(m.skating == 0);
  // Within the band: planted.
  m = foot_metrics(track(a, root_path(a, Eigen::RowVector3d::Zero(), {0, 0.9 * band, 0})), dragged, o);
  CHECK(m.contact_frames == kFeet * (kT - 1));
  // The source itself moving just above / below the speed limit.
  const double limit = o.speed_limit * a.height * kFrameTime;  // cm per frame
  CHECK(foot_metrics(track(a, root_path(a, {1.1 * limit, 0, 0})), dragged, o).contact_frames == 0);
  CHECK(foot_metrics(track(a, root_path(a, {0.9 * limit, 0, 0})), dragged, o).contact_frames == kFeet * (kT - 1));
  // One foot lifted by a bent knee: only the other is planted.
  Eigen::MatrixX4d Q = geo::identity_rotations(kT, 22);
  for (int t = 0; t < kT; ++t) Q.row(t * 22 + geo::LeftUpLeg) << std::cos(0.25), std::sin(0.25), 0, 0;  // 0.5 rad about x
  const auto planted = foot_contacts(foot_track(a, Q, root_path(a, Eigen::RowVector3d::Zero()), kFrameTime), o);
  CHECK(std::count(planted[0].begin(), planted[0].end(), 1) == 0);
  CHECK(std::count(planted[1].begin(), planted[1].end(), 1) == kT - 1);
  const FootTrack short_clip =
      foot_track(b, geo::identity_rotations(5, 22), root_path(b, Eigen::RowVector3d::Zero()).topRows(5), kFrameTime);
  CHECK_THROWS_WITH_AS(foot_metrics(dragged, short_clip, o), doctest::Contains("10 frames, the target 5"), ag::Error);
}

TEST_CASE("foot term: zero for a planted foot held on the floor, the known squares when dragged or sunk") {
  const geo::Character c = finalized(1.0);
  const SensorSet sensors = derive_sensors(c);
  const Rig<double> rig = make_rig<double>(c, sensors);
  FootPoints<double> feet = make_foot_points<double>(c, 16);
  REQUIRE(feet.left_count > 0);
  REQUIRE(feet.size() > feet.left_count);
  // The sampled points need not include the very lowest vertex: measure the floor on them.
  Td local = Td::zeros({kT, 22, 3, 3});
  for (int64_t i = 0; i < kT * 22; ++i)
    for (int k = 0; k < 3; ++k) local.data()[i * 9 + k * 4] = 1;
  auto transforms_at = [&](const Eigen::MatrixX3d& root) { return pose_skeleton(rig, local, tensor_of<double>(root)); };
  const Td rest = ag::skin(transforms_at(root_path(c, Eigen::RowVector3d::Zero())), feet.rest_points,
                           feet.rest_joints, feet.joints, feet.weights, false);
  double lowest = 1e30;
  for (int i = 0; i < feet.size(); ++i) lowest = std::min(lowest, rest.data()[i * 3 + 1]);
  feet.floor_y = lowest;
  FootContacts planted;
  for (auto& p : planted) p.assign(kT - 1, 1);
  const double R = 4;
  CHECK(foot_penalty(feet, planted, transforms_at(root_path(c, Eigen::RowVector3d::Zero())), R).item() ==
        doctest::Approx(0.0).epsilon(1e-12));
  // Dragged 3 cm per frame: every planted entry costs 9 / R^2.
  CHECK(foot_penalty(feet, planted, transforms_at(root_path(c, {3, 0, 0})), R).item() ==
        doctest::Approx(9 / (R * R)).epsilon(1e-9));
  // Sunk 2 cm: 4 / R^2 for the planted height and 4 / R^2 below the floor.
  CHECK(foot_penalty(feet, planted, transforms_at(root_path(c, Eigen::RowVector3d::Zero(), {0, -2, 0})), R).item() ==
        doctest::Approx(8 / (R * R)).epsilon(1e-9));
  // ... with the below-the-floor part weighed 10 times: 4 / R^2 + 10 x 4 / R^2.
  CHECK(foot_penalty(feet, planted, transforms_at(root_path(c, Eigen::RowVector3d::Zero(), {0, -2, 0})), R, 1, 10)
            .item() == doctest::Approx(44 / (R * R)).epsilon(1e-9));
  // ... and the slide weighed 5 times: 5 x 9 / R^2.
  CHECK(foot_penalty(feet, planted, transforms_at(root_path(c, {3, 0, 0})), R, 5).item() ==
        doctest::Approx(45 / (R * R)).epsilon(1e-9));
  // Raised 2 cm and not planted: nothing to pay; planted: 4 / R^2.
  FootContacts free;
  for (auto& p : free) p.assign(kT - 1, 0);
  const Td raised = transforms_at(root_path(c, Eigen::RowVector3d::Zero(), {0, 2, 0}));
  CHECK(foot_penalty(feet, free, raised, R).item() == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(foot_penalty(feet, planted, raised, R).item() == doctest::Approx(4 / (R * R)).epsilon(1e-9));
  // The source's planted frames from its transforms are the metric's contacts.
  const FootContacts from_transforms = planted_frames(c, raised, kFrameTime);
  const auto from_track = foot_contacts(track(c, root_path(c, Eigen::RowVector3d::Zero(), {0, 2, 0})));
  CHECK(from_transforms[0] == from_track[0]);
  CHECK(from_transforms[1] == from_track[1]);
}
