// Sensors on a synthetic tube character (answers known by construction) and on the real
// Mixamo characters (when ../shared/data is present).
#include <doctest/doctest.h>

#include <Eigen/Dense>
#include <filesystem>

#include "formats/character_npz.h"
#include "geometry/segment_axes.h"
#include "meshret/sensors.h"
#include "synth/character_generator.h"
#include "tests/geometry/synth_character.h"

using namespace meshret;
namespace fs = std::filesystem;

namespace {
geo::Character tube_character(double girth) {
  geo::Character c = geo_test::synth_character(girth);
  const std::string error = geo::finalize_character(c);
  REQUIRE_MESSAGE(error.empty(), error);
  return c;
}
}  // namespace

TEST_CASE("the default sensor set is 18 bones x 4 positions x 4 angles") {
  const auto coords = default_sensor_coords();
  CHECK(coords.size() == 288);
  CHECK(coords[0].bone == geo::Hips);
  CHECK(coords[5].l == 0.25);
  CHECK(coords[5].phi == doctest::Approx(0.5 * M_PI));
  CHECK(coords[287].bone == geo::RightFoot);
  CHECK(geo::bone_axis_child(geo::Spine2) == geo::Neck);
  CHECK(geo::bone_axis_child(geo::LeftFoot) == geo::LeftToeBase);
  CHECK(geo::bone_axis_child(geo::Head) == -1);
}

TEST_CASE("sensors on a tube character sit on the tube around their bone") {
  const geo::Character c = tube_character(1.0);
  const SensorSet s = derive_sensors(c);
  CHECK(s.size() == 288);
  CHECK(s.valid_count() >= 270);
  for (int i = 0; i < s.size(); ++i) {
    if (!s.valid[i]) continue;
    const Eigen::Vector3d p = s.position.row(i).transpose(), o = s.origin.row(i).transpose(),
                          d = s.direction.row(i).transpose();
    // The hit lies on the ray, in front of its origin.
    const double t = (p - o).dot(d);
    CHECK(t > 0);
    CHECK((o + t * d - p).norm() < 1e-6);
    // The frame is orthonormal and right-handed.
    const Eigen::Matrix3d& F = s.frame[i];
    CHECK((F.transpose() * F - Eigen::Matrix3d::Identity()).norm() < 1e-9);
    CHECK(F.determinant() == doctest::Approx(1.0));
    // Mid-forearm, away from other tubes and the tube ends, the normal points along the ray.
    const SensorCoord& sc = s.coords[i];
    if ((sc.bone == geo::LeftForeArm || sc.bone == geo::RightForeArm) && sc.l == 0.5) CHECK(F.col(2).dot(d) > 0.95);
    CHECK(s.weights.row(i).sum() == doctest::Approx(1.0));
  }
  // Arm tubes have radius 3.5 with 12 sides: ray lengths between 3.5 cos(15 deg) and 3.5.
  CHECK(s.arm_radius > 3.5 * std::cos(M_PI / 12) - 1e-6);
  CHECK(s.arm_radius < 3.5 + 1e-6);
  // The limb diameter of the released evaluation: opposite forearm sensors are two ray lengths
  // apart (the tube's diameter, 7, less a 12-gon's flats); the torso has none.
  for (geo::BodyPart arm : {geo::BodyPart::LeftArm, geo::BodyPart::RightArm}) {
    CHECK(s.limb_diameter[int(arm)] > 7 * std::cos(M_PI / 12) - 1e-6);
    CHECK(s.limb_diameter[int(arm)] < 7 + 1e-6);
  }
  CHECK(s.limb_diameter[int(geo::BodyPart::Torso)] == 0);
  // A ring with an invalid sensor does not count; without a complete ring there is no diameter.
  SensorSet broken = s;
  for (int i = 0; i < broken.size(); ++i)
    if (broken.coords[i].bone == geo::LeftForeArm && broken.coords[i].phi == 0) broken.valid[i] = 0;
  CHECK(limb_diameter_of(broken, geo::LeftForeArm) == 0);
}

TEST_CASE("the same coordinate names the same place on a thicker character") {
  const SensorSet thin = derive_sensors(tube_character(1.0)), thick = derive_sensors(tube_character(2.0));
  CHECK(thick.arm_radius == doctest::Approx(2 * thin.arm_radius).epsilon(0.02));
  int compared = 0;
  for (int i = 0; i < thin.size(); ++i) {
    if (!thin.valid[i] || !thick.valid[i]) continue;
    // Same bone, same ray direction; at mid-bone (away from the joints, where a thicker
    // neighbour may cover the tube) the hit is on the same bone's tube.
    CHECK((thin.direction.row(i) - thick.direction.row(i)).norm() < 1e-9);
    if (thin.coords[i].l != 0.5) continue;
    int a, b;
    thin.weights.row(i).maxCoeff(&a);
    thick.weights.row(i).maxCoeff(&b);
    CHECK(a == b);
    ++compared;
  }
  CHECK(compared >= 70);
}

TEST_CASE("sensors on the real Mixamo characters") {
  const fs::path dir = fs::path(MESHRET_SHARED_DATA) / "mixamo" / "characters";
  if (!fs::exists(dir)) {
    MESSAGE("skipped: no real data at " << dir.string());
    return;
  }
  for (const std::string split : {"train", "test"})
    for (const auto& entry : fs::directory_iterator(dir / split)) {
      const geo::CharacterLoadResult r = geo::load_character_npz(entry.path().string());
      REQUIRE_MESSAGE(r.ok(), r.error);
      const SensorSet s = derive_sensors(r.character);
      const std::string name = entry.path().stem().string();
      INFO(split, "/", name, ": ", s.valid_count(), " valid sensors, arm radius ", s.arm_radius);
      MESSAGE(split << "/" << name << ": " << s.valid_count() << " of 288 valid, arm radius " << s.arm_radius);
      if (name == "XBot") {
        CHECK(r.character.partial_mesh);  // its file holds only the joint rings
        continue;
      }
      // docs/DESIGN.md section 5: 241 to 264 of 288 on these characters (Mutant, whose LeftHand has
      // no weights, through the empty-leaf rule of geo::bone_axis).
      CHECK(s.valid_count() >= 240);
      CHECK(s.valid_count() <= 270);
      CHECK(s.arm_radius > 2);
      CHECK(s.arm_radius < 25);
    }
}

TEST_CASE("sensor locations scale with a uniformly scaled character") {
  geo::Character a = geo_test::synth_character(1.0);
  geo::Character b = a;
  const double k = 1.37;
  b.V *= k;
  b.skeleton.offsets *= k;
  REQUIRE(geo::finalize_character(a).empty());
  REQUIRE(geo::finalize_character(b).empty());
  const SensorSet sa = derive_sensors(a), sb = derive_sensors(b);
  // Rays with l = 0 start exactly on the end cap of the tube meeting at that joint in this test
  // mesh (a hit at t = 0 either way); the others must agree.
  double worst = 0;
  int compared = 0;
  for (int i = 0; i < sa.size(); ++i) {
    if (sa.coords[i].l == 0) continue;
    CHECK(sa.valid[i] == sb.valid[i]);
    if (sa.valid[i] && sb.valid[i])
      worst = std::max(worst, (k * sa.position.row(i) - sb.position.row(i)).norm()), ++compared;
  }
  CHECK(compared > 200);
  CHECK(worst < 1e-4 * b.height);
  CHECK(sb.arm_radius == doctest::Approx(k * sa.arm_radius).epsilon(0.01));
}

TEST_CASE("at least 90 % of the sensors are valid on the synthetic characters") {
  int index = 0;
  for (synth::BodyType type : {synth::BodyType::Thin, synth::BodyType::Average, synth::BodyType::Heavy,
                               synth::BodyType::Obese, synth::BodyType::Random}) {
    for (uint64_t seed : {1, 2}) {
      const synth::GeneratedCharacter g =
          synth::generate_character(synth::random_character_params(seed * 100 + uint64_t(index), type, "Synth"));
      REQUIRE_MESSAGE(g.ok(), g.error);
      const SensorSet s = derive_sensors(g.character);
      INFO(synth::body_type_name(type), " seed ", seed, ": ", s.valid_count(), " valid");
      CHECK(s.valid_count() >= 260);  // 90 % of 288
    }
    ++index;
  }
}
