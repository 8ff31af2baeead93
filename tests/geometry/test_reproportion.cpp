// Re-proportioned characters (geometry/reproportion.h): the identity, a uniform scale known by
// hand, longer arms that move the hands and leave the torso, and bad scales refused.
#include <doctest/doctest.h>

#include "geometry/reproportion.h"
#include "synth_character.h"

using namespace geo;

namespace {
// The synthetic character in the loaders' convention: floor at y = 0, the hips above x = z = 0.
Character finalized(double girth = 1) {
  Character c = geo_test::synth_character(girth);
  const Eigen::RowVector3d shift(-c.skeleton.offsets(0, 0), -c.V.col(1).minCoeff(), -c.skeleton.offsets(0, 2));
  c.V.rowwise() += shift;
  c.skeleton.offsets.row(0) += shift;
  REQUIRE(finalize_character(c).empty());
  return c;
}
}  // namespace

TEST_CASE("reproportion: all ones is the character itself, a uniform k scales it by k about its floor point") {
  const Character c = finalized();
  REQUIRE(std::abs(c.V.col(1).minCoeff()) < 1e-9);  // the floor at y = 0, the hips above x = z = 0
  const Character same = reproportion(c, {}, "_same");
  CHECK(same.name == c.name + "_same");
  CHECK((same.V - c.V).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((same.skeleton.offsets - c.skeleton.offsets).cwiseAbs().maxCoeff() < 1e-9);
  Proportions uniform;
  for (double* v : uniform.values()) *v = 1.2;
  const Character big = reproportion(c, uniform, "_big");
  CHECK((big.V - 1.2 * c.V).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((big.skeleton.offsets - 1.2 * c.skeleton.offsets).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(big.height == doctest::Approx(1.2 * c.height));
}

TEST_CASE("reproportion: longer arms carry the hands out by the added length, the torso and legs stay") {
  const Character c = finalized();
  Proportions p;
  p.arms = 1.25;
  const Character longer = reproportion(c, p, "_arms");
  const double upper = (c.rest_joints.row(LeftForeArm) - c.rest_joints.row(LeftArm)).norm();
  const double fore = (c.rest_joints.row(LeftHand) - c.rest_joints.row(LeftForeArm)).norm();
  // Joints: the hand moves out by a quarter of both arm bones, the elbow by a quarter of one.
  CHECK((longer.rest_joints.row(LeftHand) - c.rest_joints.row(LeftHand)).norm() ==
        doctest::Approx(0.25 * (upper + fore)));
  CHECK((longer.rest_joints.row(LeftForeArm) - c.rest_joints.row(LeftForeArm)).norm() == doctest::Approx(0.25 * upper));
  CHECK((longer.rest_joints.row(LeftArm) - c.rest_joints.row(LeftArm)).norm() < 1e-9);
  // A vertex wholly on the hand moves as the hand joint does; one wholly on the spine stays.
  int hand = -1, spine = -1;
  for (Eigen::Index v = 0; v < c.V.rows(); ++v) {
    if (c.W(v, LeftHand) == 1 && hand < 0) hand = int(v);
    if (c.W(v, Spine1) == 1 && spine < 0) spine = int(v);
  }
  REQUIRE(hand >= 0);
  REQUIRE(spine >= 0);
  CHECK(((longer.V.row(hand) - c.V.row(hand)) - (longer.rest_joints.row(LeftHand) - c.rest_joints.row(LeftHand)))
            .norm() < 1e-9);
  CHECK((longer.V.row(spine) - c.V.row(spine)).norm() < 1e-9);
  CHECK(longer.hip_height == doctest::Approx(c.hip_height));

  // Girth: a limb vertex moves away from its bone's axis by the factor, along it not at all.
  Proportions thick;
  thick.limb_girth = 1.5;
  const Character fat = reproportion(c, thick, "_thick");
  int fore_v = -1;
  for (Eigen::Index v = 0; v < c.V.rows(); ++v)
    if (c.W(v, LeftForeArm) == 1) fore_v = int(v);
  REQUIRE(fore_v >= 0);
  const Eigen::RowVector3d a = c.rest_joints.row(LeftForeArm), d = (c.rest_joints.row(LeftHand) - a).normalized();
  const Eigen::RowVector3d r = c.V.row(fore_v) - a, r_fat = fat.V.row(fore_v) - fat.rest_joints.row(LeftForeArm);
  CHECK(r_fat.dot(d) == doctest::Approx(r.dot(d)));
  CHECK((r_fat - r_fat.dot(d) * d).norm() == doctest::Approx(1.5 * (r - r.dot(d) * d).norm()));
}

TEST_CASE("reproportion: a scale that is not a positive number is refused, naming it") {
  const Character c = finalized();
  Proportions p;
  p.legs = 0;
  CHECK_THROWS_WITH_AS(reproportion(c, p, "_x"), doctest::Contains("the legs scale is 0"), std::invalid_argument);
  p.legs = 1;
  p.head = std::nan("");
  CHECK_THROWS_WITH_AS(reproportion(c, p, "_x"), doctest::Contains("the head scale"), std::invalid_argument);
}
