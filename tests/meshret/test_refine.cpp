// The retarget-time refinement (meshret/refine.h): cleaned interaction targets by hand, the
// residual rotations, and a gradient check in double of the whole objective.
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include "meshret/refine.h"
#include "tests/autograd/gradcheck.h"
#include "tests/geometry/synth_character.h"

using namespace meshret;
using Td = Tensor<double>;

TEST_CASE("surface contact targets: a pair inside the body becomes a surface contact") {
  SensorSet sa;
  sa.arm_radius = 4;
  sa.limb_diameter[int(geo::BodyPart::LeftArm)] = 8;  // band 0.5 x 8 = 4 cm
  std::array<Td, kGroups> d;
  for (Td& g : d) g = Td::zeros({1, 1, 0, 3});
  // Group left_forearm: 2 cm inside; 2 cm in front; 5 cm behind (beyond the band: the far side
  // of a limb, not a penetration).
  d[2] = Td::from_values({1, 1, 3, 3}, {1, 0.5, -2, 1, 0.5, 2, 0, 0, -5});
  const std::array<Td, kGroups> clean = surface_contact_targets(d, sa, 0.5, 0.05);
  const std::vector<double> want{1, 0.5, 0.05 * 4, 1, 0.5, 2, 0, 0, -5};
  REQUIRE(clean[2].numel() == 9);
  for (int k = 0; k < 9; ++k) CHECK(clean[2].data()[k] == doctest::Approx(want[k]));
  // The right arm has no diameter here: its band is empty and nothing changes.
  d[3] = Td::from_values({1, 1, 1, 3}, {0, 0, -1});
  CHECK(surface_contact_targets(d, sa, 0.5, 0.05)[3].data()[2] == -1);
}

TEST_CASE("refined rotations: a zero residual is the start, a residual turns the joint after it") {
  ag::Rng rng(1);
  Td start = Td::zeros({2, 22, 3, 3});
  for (int64_t i = 0; i < 44; ++i) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(rng.uniform(0, 3), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized())
            .toRotationMatrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) start.data()[i * 9 + r * 3 + c] = R(r, c);
  }
  const Td same = refined_rotations(start, Td::zeros({2, 21, 3}));
  for (int64_t k = 0; k < start.numel(); ++k) CHECK(same.data()[k] == doctest::Approx(start.data()[k]));
  Td r = Td::zeros({2, 21, 3});
  r.at({1, 4, 2}) = 0.3;  // joint 5 (Head) of frame 1, about its local z
  const Td turned = refined_rotations(start, r);
  Eigen::Matrix3d S, got;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) S(a, b) = start.at({1, 5, a, b}), got(a, b) = turned.at({1, 5, a, b});
  CHECK((got - S * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix()).norm() < 1e-12);
  for (int a = 0; a < 3; ++a) CHECK(turned.at({1, 0, a, a}) == start.at({1, 0, a, a}));  // the root is not refined
}

TEST_CASE("gradient check of the whole refinement objective, double") {
  geo::Character a = geo_test::synth_character(1.0), b = geo_test::synth_character(1.5);
  REQUIRE(geo::finalize_character(a).empty());
  REQUIRE(geo::finalize_character(b).empty());
  const SensorSet sa = derive_sensors(a), sb = derive_sensors(b);
  const Rig<double> ra = make_rig<double>(a, sa), rb = make_rig<double>(b, sb);
  ag::Rng rng(5);
  const int64_t T = 3;
  Sample<double> s;
  s.source = &a, s.target = &b, s.rig_source = &ra, s.rig_target = &rb;
  s.geometry_source = geometry_features<double>(a, sa);
  s.geometry_target = geometry_features<double>(b, sb);
  s.q_source = Td::zeros({1, T, 22, 6});
  for (int64_t i = 0; i < T * 22; ++i) {
    s.q_source.data()[i * 6] = 1, s.q_source.data()[i * 6 + 4] = 1;
    for (int k = 0; k < 6; ++k) s.q_source.data()[i * 6 + k] += 0.3 * rng.normal();
  }
  s.root_source = Td::zeros({1, T, 3});
  for (int64_t t = 0; t < T; ++t) s.root_source.data()[t * 3 + 1] = a.rest_joints(0, 1);
  PreparedSample<double> prepared;
  prepare_sample(s, make_dmi_layout(sa.coords), prepared);
  const PenetrationQueries<double> queries = make_penetration_queries<double>(b);
  const PenetrationObstacle obstacle = make_penetration_obstacle(b);
  FootPoints<double> feet = make_foot_points<double>(b, 16);
  RefineProblem<double> problem{&s, &prepared, &sa, &sb, &queries, &obstacle, s.q_source, &feet};
  RefineOptions o;
  o.margin = 10;    // query points within 10 R of the body count in the penetration term
  o.dmi_band = 10;  // and pairs within 10 limb diameters in the dmi term (random poses touch little)
  RefineTargets<double> targets = refine_targets(problem, o);
  // Random poses have no touching pairs: pull a few near pairs of the left forearm group to
  // distances they do not have, so that the contact term is in the check.
  REQUIRE(targets.near[2].size() >= 5);
  targets.contact[2].i.assign(targets.near[2].i.begin(), targets.near[2].i.begin() + 5);
  targets.contact[2].j.assign(targets.near[2].j.begin(), targets.near[2].j.begin() + 5);
  targets.contact[2].target = Td::from_values({5}, {0.5, 1, 2, 0.1, 0.3});
  // Random poses plant no foot either: plant the left foot at frame 0 and the right at frame 1,
  // and raise the floor into the feet so that the below-the-floor part is in the check too.
  REQUIRE(targets.planted[0].size() == size_t(T - 1));
  targets.planted[0] = {1, 0};
  targets.planted[1] = {0, 1};
  feet.floor_y += 8;
  const Td lift0 = Td::zeros({T});
  const RefineTerms<double> at_zero = refine_objective(problem, targets, Td::zeros({T, 21, 3}), lift0, o);
  CHECK(at_zero.size.item() == 0);
  CHECK(at_zero.pose.item() == doctest::Approx(0.0).epsilon(1e-12));
  CHECK(at_zero.smooth.item() == 0);
  CHECK(at_zero.penetration.item() > 0);
  CHECK(at_zero.feet.item() > 0);
  const Td r = ag::testing::random_tensor({T, 21, 3}, rng, -0.2, 0.2);
  const Td lift = ag::testing::random_tensor({T}, rng, -0.05, 0.05);
  for (int term = 0; term < RefineWeights::kTerms; ++term) {
    RefineOptions one = o;
    const auto w = one.weights.values();
    for (int k = 0; k < RefineWeights::kTerms; ++k) *w[size_t(k)] = k == term ? 1 : 0;
    INFO("term ", term);
    CHECK_GRADIENTS(
        [&](const std::vector<Td>& x) { return refine_objective(problem, targets, x[0], x[1], one).total; },
        {r, lift});
  }
  CHECK_GRADIENTS([&](const std::vector<Td>& x) { return refine_objective(problem, targets, x[0], x[1], o).total; },
                  {r, lift});
  // The torso's nearest points are held at the lift they were found at, so lifting the root
  // moves arms and torso alike and leaves the penetration term as it was.
  const Td other_lift = ag::add_scalar(lift, 0.3);
  CHECK(refine_objective(problem, targets, r, other_lift, o).penetration.item() ==
        refine_objective(problem, targets, r, lift, o).penetration.item());
  CHECK(refine_objective(problem, targets, r, other_lift, o).feet.item() !=
        refine_objective(problem, targets, r, lift, o).feet.item());

  // The whole optimisation: with the floor raised into the feet the root rises (and never
  // sinks); without a feet weight it stays exactly where it was.
  RefineOptions run = o;
  run.iterations = 5;
  const RefineResult<double> raised = refine_window(problem, run);
  REQUIRE(raised.root_lift.shape() == ag::Shape({T}));
  double total = 0;
  for (int64_t t = 0; t < T; ++t) {
    CHECK(raised.root_lift.data()[t] >= 0);
    total += raised.root_lift.data()[t];
  }
  CHECK(total > 0);
  run.weights.feet = 0;
  const RefineResult<double> kept = refine_window(problem, run);
  for (int64_t t = 0; t < T; ++t) CHECK(kept.root_lift.data()[t] == 0);
}
