// The penetration term: by hand against a plane, its gradient with respect to the transforms,
// and on synthetic characters (zero in the rest pose, positive with an arm swung into the torso,
// and lowered by gradient steps on axis-angle corrections, as the refinement will use it).
#include <doctest/doctest.h>

#include <filesystem>

#include "formats/character_npz.h"
#include "meshret/penetration.h"
#include "meshret/sensors.h"
#include "synth/character_generator.h"
#include "tests/autograd/gradcheck.h"
#include "tests/geometry/synth_character.h"

using namespace meshret;
using T = Tensor<double>;
using Ts = std::vector<T>;

namespace {

// A plane-like obstacle: the square [-50, 50]^2 at z = 0 facing +z, skinned to joint 0; query
// points on joint 1 (both joints rest at the origin).
struct PlaneScene {
  PenetrationObstacle obstacle;
  PenetrationQueries<double> queries;
};
PlaneScene plane_scene(const std::vector<Eigen::Vector3d>& points) {
  Eigen::MatrixX3d V(4, 3);
  V << -50, -50, 0, 50, -50, 0, 50, 50, 0, -50, 50, 0;
  Eigen::MatrixX3i F(2, 3);
  F << 0, 1, 2, 0, 2, 3;
  const Eigen::MatrixX3d joints = Eigen::MatrixX3d::Zero(2, 3);
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(4, 2);
  W.col(0).setOnes();
  PlaneScene s{make_penetration_obstacle(V, F, W, joints, {0, 1}, {0, 0}), {}};
  const int64_t Q = int64_t(points.size());
  s.queries.rest_points = T::empty({Q, 3});
  for (int64_t i = 0; i < Q; ++i)
    for (int k = 0; k < 3; ++k) s.queries.rest_points.at({i, k}) = points[i][k];
  s.queries.vertices.assign(Q, 0);
  s.queries.rest_joints = T::zeros({2, 3});
  s.queries.joints = ag::Index(ag::Shape{Q, 1}, std::vector<int64_t>(Q, 1));
  s.queries.weights = T::ones({Q, 1});
  return s;
}

// One frame of the plane's joint at rest and the queries' joint moved by `shift`: [1, 2, 3, 4].
T translation(const Eigen::Vector3d& shift) {
  T G = T::zeros({1, 2, 3, 4});
  for (int i = 0; i < 3; ++i) G.at({0, 0, i, i}) = 1, G.at({0, 1, i, i}) = 1, G.at({0, 1, i, 3}) = shift[i];
  return G;
}

T offsets_of(const geo::Character& c) {
  T o = T::empty({22, 3});
  for (int j = 0; j < 22; ++j)
    for (int k = 0; k < 3; ++k) o.at({j, k}) = c.skeleton.offsets(j, k);
  return o;
}

// World transforms [1, 22, 3, 4] of local rotations [22, 3, 3], the root at its rest place.
T pose(const geo::Character& c, const T& local) {
  T root = T::empty({1, 3});
  for (int k = 0; k < 3; ++k) root.at({0, k}) = c.rest_joints(0, k);
  return ag::forward_kinematics(ag::reshape(local, {1, 22, 3, 3}), offsets_of(c), root, c.skeleton.parents);
}
// ... of local axis-angle rotations w [22, 3].
T pose_by_axis_angles(const geo::Character& c, const T& w) { return pose(c, ag::axis_angle_to_matrix(w)); }

// The left arm swung 170 degrees about the vertical, from pointing left to through the chest.
T arm_into_torso() {
  T w = T::zeros({22, 3});
  w.at({geo::LeftArm, 1}) = -170 * M_PI / 180;
  return w;
}

geo::Character tube_character() {
  geo::Character c = geo_test::synth_character(1.0);
  const std::string error = geo::finalize_character(c);
  REQUIRE_MESSAGE(error.empty(), error);
  return c;
}

}  // namespace

TEST_CASE("penetration by hand: a point 2 cm behind a plane with R = 4") {
  // Behind the plane, in front of it, behind the diagonal edge the two triangles share, and
  // beyond the square's outer edge and corner.
  const PlaneScene s = plane_scene({{3, -5, -2}, {1, 1, 1}, {10, 10, -2}, {80, 0, -2}, {80, 80, -2}});
  const T G = translation(Eigen::Vector3d::Zero());
  const ObstacleTargets<double> o = nearest_obstacles(s.obstacle, s.queries, G);
  REQUIRE(o.u.shape() == ag::Shape{1, 5, 3});
  CHECK(o.u.at({0, 0, 0}) == doctest::Approx(3));
  CHECK(o.u.at({0, 0, 1}) == doctest::Approx(-5));
  CHECK(o.u.at({0, 0, 2}) == doctest::Approx(0));
  CHECK(o.u.at({0, 3, 0}) == doctest::Approx(50));
  for (int i = 0; i < 3; ++i) CHECK(o.n.at({0, i, 2}) == doctest::Approx(1));
  // Only the outer edge and corner are the obstacle's rim; the shared diagonal is not.
  CHECK(o.on_rim == std::vector<uint8_t>{0, 0, 0, 1, 1});
  CHECK(o.counted.to_vector() == std::vector<double>{1, 1, 1, 0, 0});
  const T s_depth = penetration_depths(s.queries, o, G);
  CHECK(s_depth.at({0, 0}) == doctest::Approx(2));
  CHECK(s_depth.at({0, 1}) == doctest::Approx(-1));
  CHECK(s_depth.at({0, 2}) == doctest::Approx(2));
  // relu(2 / 4 + 0.05)^2 for the first and third, relu(-1 / 4 + 0.05)^2 = 0 for the second, the
  // last two left out: the mean over the five.
  const double margin = 0.05;
  CHECK(penetration_penalty(s.queries, o, G, 4.0, margin).item() ==
        doctest::Approx(2 * (0.5 + margin) * (0.5 + margin) / 5));
  // Moved 3 cm out along the normal (targets refreshed), nothing is behind the plane any more.
  const T out = translation({0, 0, 3});
  CHECK(penetration_penalty(s.queries, nearest_obstacles(s.obstacle, s.queries, out), out, 4.0).item() == 0);
  for (ObstacleNormal normal : {ObstacleNormal::Interpolated, ObstacleNormal::Face})
    CHECK(nearest_obstacles(s.obstacle, s.queries, G, normal).n.at({0, 0, 2}) == doctest::Approx(1));
}

TEST_CASE("zero penalty and zero gradient beyond the margin, a small one inside it") {
  const double R = 4, margin = 0.05;
  // s / R = -0.075 and -0.5: both further out than the margin.
  const PlaneScene far = plane_scene({{0, 0, 0.3}, {10, 20, 2}});
  T G = translation(Eigen::Vector3d::Zero());
  const ObstacleTargets<double> o = nearest_obstacles(far.obstacle, far.queries, G);
  G.set_requires_grad();
  T p = penetration_penalty(far.queries, o, G, R, margin);
  CHECK(p.item() == 0);
  p.backward();
  for (double g : G.grad().to_vector()) CHECK(g == 0);
  // s / R = -0.025: within the margin, penalised by (0.05 - 0.025)^2.
  const PlaneScene near = plane_scene({{0, 0, 0.1}});
  const T G0 = translation(Eigen::Vector3d::Zero());
  CHECK(penetration_penalty(near.queries, nearest_obstacles(near.obstacle, near.queries, G0), G0, R, margin).item() ==
        doctest::Approx(0.025 * 0.025));
  CHECK_THROWS_WITH_AS(penetration_penalty(near.queries, o, G0, R), doctest::Contains("penetration_depths: targets"),
                       ag::Error);
  CHECK_THROWS_WITH_AS(penetration_penalty(near.queries, o, G0, 0.0), doctest::Contains("R is 0"), ag::Error);
}

TEST_CASE("gradient of the penalty with respect to the transforms, targets held fixed") {
  const geo::Character c = tube_character();
  PenetrationOptions options;
  options.points_per_arm = 4;
  const PenetrationQueries<double> q = make_penetration_queries<double>(c, options);
  REQUIRE(q.size() == 8);
  ag::Rng rng(5);
  // Two frames of random rotations near the rest pose.
  T w = ag::testing::random_tensor({2, 22, 3}, rng, -0.4, 0.4);
  T root = T::empty({2, 3});
  for (int t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) root.at({t, k}) = c.rest_joints(0, k) + t;
  const T G = ag::forward_kinematics(ag::axis_angle_to_matrix(w), offsets_of(c), root, c.skeleton.parents).detach();
  // Targets a known signed distance off each skinned point, so that s / R + margin = off / R
  // stays away from relu's kink: off = +-(0.2 .. 1) R, half of them active. One query left out.
  const double R = 3.5, margin = 0.05;
  ObstacleTargets<double> o;
  {
    ag::NoGradGuard no_grad;
    const T v = ag::skin(G, q.rest_points, q.rest_joints, q.joints, q.weights, false);
    o.n = ag::normalize(ag::testing::random_tensor({2, 8, 3}, rng), -1);
    T off = T::empty({2, 8, 1});
    for (int i = 0; i < 16; ++i) off.data()[i] = (i % 2 ? 1 : -1) * R * rng.uniform(0.2, 1.0) - margin * R;
    o.u = ag::add(v, ag::mul(off, o.n));
    o.counted = T::ones({2, 8});
    o.counted.at({1, 3}) = 0;
  }
  CHECK(penetration_penalty(q, o, G, R, margin).item() > 0);
  CHECK_GRADIENTS([&](const Ts& x) { return penetration_penalty(q, o, x[0], R, margin); }, {G});
}

TEST_CASE("queries: farthest-point sample of each arm, the shoulder junction left out") {
  const geo::Character c = tube_character();
  const PenetrationQueries<double> all = make_penetration_queries<double>(c, {1 << 20, 0.0});
  PenetrationOptions few;
  few.points_per_arm = 10;
  const PenetrationQueries<double> q = make_penetration_queries<double>(c, few);
  REQUIRE(q.size() == 20);
  CHECK(q.left_count == 10);
  CHECK(all.size() ==
        int(c.vertices_of_part(geo::BodyPart::LeftArm).size() + c.vertices_of_part(geo::BodyPart::RightArm).size()));
  const double upper_arm = (c.rest_joints.row(geo::LeftForeArm) - c.rest_joints.row(geo::LeftArm)).norm();
  for (int i = 0; i < q.size(); ++i) {
    const int v = q.vertices[i];
    const int shoulder = i < q.left_count ? geo::LeftArm : geo::RightArm;
    CHECK(c.vertex_part[v] == int(i < q.left_count ? geo::BodyPart::LeftArm : geo::BodyPart::RightArm));
    CHECK((c.V.row(v) - c.rest_joints.row(shoulder)).norm() >= 0.8 * upper_arm);
    CHECK(q.weights.at({i, 0}) > 0);
  }
  for (int i = 1; i < q.size(); ++i) CHECK(q.vertices[i] != q.vertices[i - 1]);
  // No query is a corner of an obstacle triangle (it would sit on the obstacle in every pose).
  for (int f = 0; f < c.face_count(); ++f)
    if (c.face_part[f] == int(geo::BodyPart::Torso) || c.face_part[f] == int(geo::BodyPart::Head))
      for (int k = 0; k < 3; ++k)
        CHECK(std::find(all.vertices.begin(), all.vertices.end(), c.F(f, k)) == all.vertices.end());
  // Deterministic, and the sample spreads out: it reaches the fingertip end of the hand tube.
  CHECK(make_penetration_queries<double>(c, few).vertices == q.vertices);
  double reach = 0;
  for (int i = 0; i < q.left_count; ++i)
    reach = std::max(reach, (c.V.row(q.vertices[i]) - c.rest_joints.row(geo::LeftArm)).norm());
  CHECK(reach > (c.rest_joints.row(geo::LeftHand) - c.rest_joints.row(geo::LeftArm)).norm() + 10);
}

TEST_CASE("synthetic characters: zero in the T-pose, positive with an arm in the torso, lowered by gradient steps") {
  std::vector<geo::Character> characters{tube_character()};
  for (synth::BodyType type : {synth::BodyType::Average, synth::BodyType::Obese}) {
    synth::GeneratedCharacter g = synth::generate_character(synth::random_character_params(7, type, "Synth"));
    REQUIRE_MESSAGE(g.ok(), g.error);
    characters.push_back(g.character);
  }
  for (const geo::Character& c : characters) {
    INFO(c.name);
    const PenetrationQueries<double> q = make_penetration_queries<double>(c);
    const PenetrationObstacle obstacle = make_penetration_obstacle(c);
    const double R = 4.0;
    const T rest = pose_by_axis_angles(c, T::zeros({22, 3}));
    CHECK(penetration_penalty(q, nearest_obstacles(obstacle, q, rest), rest, R).item() == 0);
    // In the T-pose the generated bodies' arm queries are all nearest to the rim of the arm
    // opening and left out; with the arms held forward most are counted, and still clear.
    T forward_w = T::zeros({22, 3});
    forward_w.at({geo::LeftArm, 1}) = -M_PI / 2;
    forward_w.at({geo::RightArm, 1}) = M_PI / 2;
    const T forward = pose_by_axis_angles(c, forward_w);
    const ObstacleTargets<double> ahead = nearest_obstacles(obstacle, q, forward);
    CHECK(ag::sum(ahead.counted).item() > 0.75 * q.size());
    CHECK(penetration_penalty(q, ahead, forward, R).item() == 0);
    const T bent = pose_by_axis_angles(c, arm_into_torso());
    const double start = penetration_penalty(q, nearest_obstacles(obstacle, q, bent), bent, R).item();
    // The tube body has few queries inside its thin torso (0.004); the generated ones 0.1 to 0.26.
    CHECK(start > 1e-3);
    // A few steps of the refinement this term is for: axis-angle corrections w of the arm
    // joints on top of the given rotations, local = R_given Rodrigues(w), starting at w = 0,
    // targets refreshed every 5 steps.
    const T given = ag::axis_angle_to_matrix(arm_into_torso());
    T w = T::zeros({22, 3});
    w.set_requires_grad();
    double last = start;
    ObstacleTargets<double> o;
    for (int step = 0; step < 30; ++step) {
      const T G = pose(c, ag::matmul(given, ag::axis_angle_to_matrix(w)));
      if (step % 5 == 0) o = nearest_obstacles(obstacle, q, G.detach());
      T p = penetration_penalty(q, o, G, R);
      last = p.item();
      p.backward();
      for (int j : {geo::LeftArm, geo::LeftForeArm})
        for (int k = 0; k < 3; ++k) w.at({j, k}) -= 0.5 * w.grad().at({j, k});
      w.zero_grad();
    }
    CHECK(last < 0.2 * start);
  }
}

TEST_CASE("real characters: 256 distinct queries per arm, and nothing penalised in the rest pose") {
  const std::filesystem::path dir = std::filesystem::path(MESHRET_SHARED_DATA) / "mixamo" / "characters" / "test";
  if (!std::filesystem::exists(dir)) {
    MESSAGE("skipped: no real data at " << dir.string());
    return;
  }
  for (const std::string name : {"Mousey", "Ortiz", "Castle_Guard"}) {
    INFO(name);
    const geo::CharacterLoadResult r = geo::load_character_npz((dir / (name + ".npz")).string());
    REQUIRE_MESSAGE(r.ok(), r.error);
    const geo::Character& c = r.character;
    const PenetrationQueries<double> q = make_penetration_queries<double>(c);
    CHECK(q.size() == 512);
    CHECK(q.left_count == 256);
    // Mixamo meshes double vertices along UV seams: the sample never takes one position twice.
    for (int i = 0; i < q.size(); ++i)
      for (int k = 0; k < i; ++k) CHECK(c.V.row(q.vertices[i]) != c.V.row(q.vertices[k]));
    T rest = T::zeros({1, 22, 3, 4});
    for (int j = 0; j < 22; ++j)
      for (int i = 0; i < 3; ++i) rest.at({0, j, i, i}) = 1, rest.at({0, j, i, 3}) = c.rest_joints(j, i);
    const double R = derive_sensors(c).arm_radius;
    const PenetrationObstacle obstacle = make_penetration_obstacle(c);
    const ObstacleTargets<double> at_rest = nearest_obstacles(obstacle, q, rest);
    CHECK(penetration_penalty(q, at_rest, rest, R).item() == 0);
    // Hints from another pose (the refinement's refreshes pass the last answers) change no
    // answer: three frames with the arms lowered step by step, searched with the rest pose's
    // faces as hints and without.
    std::vector<T> frames;
    for (int t = 0; t < 3; ++t) {
      T lowered = T::zeros({22, 3});
      lowered.at({geo::LeftArm, 2}) = -0.3 * (t + 1);
      lowered.at({geo::RightArm, 2}) = 0.3 * (t + 1);
      frames.push_back(pose_by_axis_angles(c, lowered));
    }
    const T posed = ag::concat<double>(frames, 0);
    std::vector<int> hints;
    for (int t = 0; t < 3; ++t) hints.insert(hints.end(), at_rest.face.begin(), at_rest.face.end());
    const ObstacleTargets<double> plain = nearest_obstacles(obstacle, q, posed);
    const ObstacleTargets<double> hinted = nearest_obstacles(obstacle, q, posed, ObstacleNormal::Interpolated, hints);
    CHECK(hinted.face == plain.face);
    CHECK(hinted.on_rim == plain.on_rim);
    CHECK(hinted.u.to_vector() == plain.u.to_vector());
    CHECK(hinted.n.to_vector() == plain.n.to_vector());
    CHECK(hinted.counted.to_vector() == plain.counted.to_vector());
    CHECK_THROWS(nearest_obstacles(obstacle, q, posed, ObstacleNormal::Interpolated, at_rest.face));
  }
}
