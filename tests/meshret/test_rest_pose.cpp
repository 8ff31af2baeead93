// A-pose characters and clips are turned into the T-pose (geometry/rest_pose.h, to_t_pose) so
// that sensors and retargeting see the same body as from the T-posed original, and output goes
// back onto the A-posed rig.
#include <doctest/doctest.h>

#include <Eigen/Geometry>

#include <random>

#include "formats/bvh_file.h"
#include "geometry/forward_kinematics.h"
#include "geometry/rest_pose.h"
#include "geometry/rotation.h"
#include "geometry/skinning.h"
#include "meshret/evaluate.h"
#include "meshret/metrics.h"
#include "meshret/sensors.h"
#include "synth/character_generator.h"
#include "tests/geometry/a_pose.h"
#include "tests/geometry/random_clip.h"

using namespace geo;

namespace {

geo::Character generated(uint64_t seed, synth::BodyType type) {
  synth::CharacterBuildOptions o;
  o.target_triangles = 4000;
  const synth::GeneratedCharacter g = synth::generate_character(synth::random_character_params(seed, type, "Synth"), o);
  REQUIRE_MESSAGE(g.ok(), g.error);
  return g.character;
}

geo::Character a_posed(const geo::Character& t, double degrees) {
  std::string error;
  const geo::Character c = geo_test::a_posed(t, degrees, &error);
  REQUIRE_MESSAGE(error.empty(), error);
  return c;
}

MixamoClip random_clip(const geo::Character& c, int frames) {
  return geo_test::random_clip(c.skeleton, frames, 9, 0.35, Eigen::RowVector3d(1.5, 0, 0.5));
}
using geo_test::joints_of;

}  // namespace

TEST_CASE("A-posed copy of a character: to_t_pose gives the T-posed original's sensors and Copy result") {
  const geo::Character t = generated(21, synth::BodyType::Average);
  geo::Character a = a_posed(t, 40);
  CHECK(t_pose_change(t.skeleton).active() == false);  // the original is a T-pose already
  std::vector<std::string> warnings;
  to_t_pose(a, warnings);
  REQUIRE(a.rest_change.active());
  CHECK(a.rest_change.max_angle_deg == doctest::Approx(40).epsilon(1e-3));
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("not a T-pose") != std::string::npos);
  REQUIRE(finalize_character(a).empty());
  CHECK((a.rest_joints - t.rest_joints).cwiseAbs().maxCoeff() < 1e-9);  // joints pose back exactly
  CHECK(a.height == doctest::Approx(t.height).epsilon(0.01));

  // The rest mesh itself comes back (the A-posed copy was made by skinning the original; unskinning
  // inverts that exactly, where skinning back did not at the shoulders: 2 sensors changed validity
  // and the worst moved 0.25 cm).
  REQUIRE(a.V.rows() == t.V.rows());
  CHECK((a.V - t.V).cwiseAbs().maxCoeff() < 1e-9 * t.height);
  // Sensors: the same ones valid, at the same places.
  const meshret::SensorSet st = meshret::derive_sensors(t), sa = meshret::derive_sensors(a);
  int both = 0, differ = 0;
  double worst = 0;
  for (int i = 0; i < st.size(); ++i) {
    if (st.valid[size_t(i)] != sa.valid[size_t(i)]) ++differ;
    if (!st.valid[size_t(i)] || !sa.valid[size_t(i)]) continue;
    ++both;
    worst = std::max(worst, (st.position.row(i) - sa.position.row(i)).norm());
  }
  MESSAGE("sensors valid on both: " << both << ", valid on one only: " << differ << ", worst distance "
                                    << worst << " cm of height " << t.height);
  CHECK(differ == 0);
  CHECK(worst < 1e-9 * t.height);

  // Copy onto the T original and onto the converted A-pose, written back on the A rig: the same
  // world motion.
  const geo::Character source = generated(22, synth::BodyType::Thin);
  const MixamoClip clip = random_clip(source, 5);
  const MixamoClip on_t = meshret::copy_retarget(clip, source, t);
  const MixamoClip on_a = clip_to_file_rest(meshret::copy_retarget(clip, source, a), a.rest_change);
  CHECK((on_a.skeleton.offsets - a.rest_change.file_skeleton.offsets).cwiseAbs().maxCoeff() == 0);
  // Root scale follows the hip heights, which the floor shift may change by a hair.
  CHECK((joints_of(on_a) - joints_of(on_t)).cwiseAbs().maxCoeff() < 0.01 * t.height);
  CHECK((joints_of(on_a) - joints_of(on_t)).cwiseAbs().maxCoeff() < 0.05);
  // ...and its rotations differ from the T ones on the arms (really written for the A rig).
  CHECK((on_a.Q.row(LeftArm) - on_t.Q.row(LeftArm)).norm() > 0.1);
}

TEST_CASE("a clip recorded on an A-posed rig is read from the T-pose: same world motion, T-pose rotations") {
  const geo::Character t = generated(21, synth::BodyType::Average);
  const geo::Character a = a_posed(t, 35);
  const RestPoseChange change = t_pose_change(a.skeleton);
  REQUIRE(change.active());
  const MixamoClip on_t = random_clip(t, 4);
  // The same motion expressed from the A rest: what an A-posed rig's animation file holds.
  MixamoClip from_a = clip_to_file_rest(on_t, change);
  CHECK((joints_of(from_a) - joints_of(on_t)).cwiseAbs().maxCoeff() < 1e-9);
  const std::string path = std::string(MESHRET_TEST_TMP) + "/a_pose_clip.bvh";
  REQUIRE(write_bvh(path, make_bvh(from_a.skeleton, from_a.Q, from_a.root, 1.0 / 30)).empty());
  std::vector<std::string> warnings;
  const MixamoClip read = meshret::load_clip(path, &warnings);
  bool said = false;
  for (const auto& w : warnings) said |= w.find("re-expressed from the T-pose") != std::string::npos;
  CHECK(said);
  CHECK((joints_of(read) - joints_of(on_t)).cwiseAbs().maxCoeff() < 1e-3);
  CHECK((read.skeleton.offsets - t.skeleton.offsets).cwiseAbs().maxCoeff() < 1e-4);
  double worst = 0;
  for (int64_t i = 0; i < read.Q.rows(); ++i)
    worst = std::max(worst, rotation_angle_between(quat_to_matrix(quat_from_row(read.Q.row(i).transpose())),
                                                   quat_to_matrix(quat_from_row(on_t.Q.row(i).transpose()))));
  CHECK(worst < 1e-4);
}
