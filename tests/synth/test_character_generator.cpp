// Checks of the synthetic characters (issue 5, item 4): one closed, manifold, outward-oriented
// surface; smooth bounded weights; the rest pose skins back to the rest mesh; every joint
// inside the mesh; the shape file reads back through geometry's loader.
#include <doctest/doctest.h>

#include "formats/character_npz.h"
#include "formats/character_obj.h"
#include "geometry/forward_kinematics.h"
#include "geometry/skinning.h"
#include "geometry/winding_number.h"
#include "synth/character_generator.h"
#include "synth/mesh_checks.h"

#include <filesystem>

using namespace synth;

namespace {

// A few seeds over every body type, so that thin and obese bodies are both covered.
struct Case {
  uint64_t seed;
  BodyType type;
};
const Case kCases[] = {{1, BodyType::Thin}, {2, BodyType::Obese}, {3, BodyType::Average}, {4, BodyType::Heavy},
                       {5, BodyType::Random}};

const GeneratedCharacter& cached(int i) {
  static std::vector<GeneratedCharacter> cache;
  if (cache.empty())
    for (const Case& c : kCases)
      cache.push_back(generate_character(random_character_params(c.seed, c.type, "Seed" + std::to_string(c.seed))));
  return cache[size_t(i)];
}

}  // namespace

TEST_CASE("mesh_topology tells a closed oriented surface from a holed, a flipped and a split one") {
  // A tetrahedron, counter-clockwise seen from outside.
  Eigen::MatrixX3d V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Eigen::MatrixX3i F(4, 3);
  F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  MeshTopology t = mesh_topology(V, F);
  CHECK(t.closed_manifold());
  CHECK(t.euler == 2);
  CHECK(t.signed_volume == doctest::Approx(1.0 / 6));
  // One triangle flipped: two... every edge of it misoriented.
  Eigen::MatrixX3i Fl = F;
  std::swap(Fl(3, 1), Fl(3, 2));
  t = mesh_topology(V, Fl);
  CHECK_FALSE(t.closed_manifold());
  CHECK(t.misoriented_edges == 3);
  // One triangle removed: three boundary edges, Euler characteristic 1.
  t = mesh_topology(V, F.topRows(3));
  CHECK(t.boundary_edges == 3);
  CHECK(t.euler == 1);
  // Two tetrahedra: two components.
  Eigen::MatrixX3d V2(8, 3);
  V2 << V, V.array() + 5;
  Eigen::MatrixX3i F2(8, 3);
  F2 << F, F.array() + 4;
  t = mesh_topology(V2, F2);
  CHECK(t.components == 2);
  CHECK(t.euler == 4);
  CHECK_FALSE(t.closed_manifold());
  // Inward orientation: negative volume.
  Eigen::MatrixX3i Fi = F;
  Fi.col(1).swap(Fi.col(2));
  CHECK(mesh_topology(V, Fi).signed_volume < 0);
}

TEST_CASE("generated characters are one closed, manifold, outward-oriented genus-0 surface of 3k to 15k triangles") {
  for (int i = 0; i < int(std::size(kCases)); ++i) {
    const GeneratedCharacter& g = cached(i);
    INFO("seed " << kCases[i].seed << " (" << body_type_name(kCases[i].type) << "): " << g.error);
    REQUIRE(g.ok());
    const geo::Character& c = g.character;
    const MeshTopology t = mesh_topology(c.V, c.F);
    INFO(t.summary());
    CHECK(t.closed_manifold());
    CHECK(t.euler == 2);
    CHECK(t.boundary_edges == 0);
    CHECK(t.nonmanifold_edges == 0);
    CHECK(t.misoriented_edges == 0);
    CHECK(t.signed_volume > 0);
    CHECK(c.face_count() >= 3000);
    CHECK(c.face_count() <= 15000);
    // Outward: a point far outside has winding number 0, the Hips joint 1.
    CHECK(std::abs(geo::winding_number(c.V, c.F, Eigen::Vector3d(0, 100, 500))) < 1e-6);
    CHECK(geo::winding_number(c.V, c.F, c.rest_joints.row(geo::Hips).transpose()) == doctest::Approx(1.0).epsilon(1e-6));
    // Conventions: feet on the floor, Y up, facing +Z (the toes in front of the ankles), left at +X.
    CHECK(c.floor_y == doctest::Approx(0.0));
    CHECK(c.height > 115);
    CHECK(c.height < 205);
    CHECK(c.rest_joints(geo::LeftToeBase, 2) > c.rest_joints(geo::LeftFoot, 2));
    CHECK(c.rest_joints(geo::LeftHand, 0) > c.rest_joints(geo::RightHand, 0));
    CHECK(c.rest_joints(geo::Head, 1) > c.rest_joints(geo::Hips, 1));
    CHECK(c.warnings.empty());
  }
}

TEST_CASE("a triangle budget too small for any body is an error that says so, not a zero grid spacing") {
  // 20 to 80 triangles: the first grid is so coarse that it holds no surface at all. The retry
  // used to scale the spacing by sqrt(0 / target) = 0, and the next grid size was int(inf) (UBSan).
  CharacterBuildOptions tiny;
  tiny.target_triangles = 40;
  tiny.min_triangles = 20;
  tiny.max_triangles = 80;
  const GeneratedCharacter g = generate_character(random_character_params(3, BodyType::Average, "Tiny"), tiny);
  REQUIRE_FALSE(g.ok());
  INFO(g.error);
  CHECK(g.error.find("no grid spacing gave one closed surface in range") != std::string::npos);
  CHECK(g.error.find("grid spacing 0.000000") == std::string::npos);
}

TEST_CASE("generated bodies differ: heights and torso girth span the ranges") {
  // The obese torso is wider and deeper than the thin one at the belly.
  const geo::Character& thin = cached(0).character;
  const geo::Character& obese = cached(1).character;
  auto depth = [](const geo::Character& c) {
    double zmax = -1e9;
    for (Eigen::Index v = 0; v < c.V.rows(); ++v)
      if (c.vertex_part[v] == int(geo::BodyPart::Torso)) zmax = std::max(zmax, c.V(v, 2));
    return zmax / c.height;
  };
  CHECK(depth(obese) > 1.4 * depth(thin));
  double lo = 1e9, hi = -1e9;
  for (uint64_t s = 1; s <= 40; ++s) {
    const CharacterParams p = random_character_params(s);
    lo = std::min(lo, p.height), hi = std::max(hi, p.height);
    CHECK(p.height >= 120);
    CHECK(p.height <= 200);
    CHECK(p.torso_girth >= 0.8);
    CHECK(p.torso_girth <= 2.0);
  }
  CHECK(hi - lo > 50);
}

TEST_CASE("skinning weights: at most 4 influences, rows sum to one, every joint used, the rest pose skins back") {
  for (int i = 0; i < int(std::size(kCases)); ++i) {
    const geo::Character& c = cached(i).character;
    INFO("seed " << kCases[i].seed);
    for (Eigen::Index v = 0; v < c.W.rows(); ++v) {
      int nz = 0;
      for (int j = 0; j < geo::kMixamoJoints; ++j) nz += c.W(v, j) > 0;
      REQUIRE(nz <= 4);
      REQUIRE(c.W.row(v).sum() == doctest::Approx(1.0).epsilon(1e-12));
    }
    CHECK(c.joints_without_weight.empty());
    const Eigen::MatrixX4d Q = geo::identity_rotations(1, geo::kMixamoJoints);
    geo::Matrix3dList R;
    Eigen::MatrixX3d P;
    geo::forward_kinematics(c.skeleton, Q, c.skeleton.offsets.row(0), R, P);
    const Eigen::MatrixX3d posed = geo::linear_blend_skinning(c.V, c.W, c.rest_joints, R, P);
    CHECK((posed - c.V).cwiseAbs().maxCoeff() < 1e-9);
  }
}

TEST_CASE("skinning weights are smooth: bending an elbow 90 degrees stretches no edge much") {
  const geo::Character& c = cached(2).character;
  Eigen::MatrixX4d Q = geo::identity_rotations(1, geo::kMixamoJoints);
  const Eigen::Quaterniond bend(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
  Q.row(geo::LeftForeArm) << bend.w(), bend.x(), bend.y(), bend.z();
  Q.row(geo::RightLeg) = Eigen::Vector4d(std::cos(M_PI / 4), std::sin(M_PI / 4), 0, 0);  // knee bent 90
  geo::Matrix3dList R;
  Eigen::MatrixX3d P;
  geo::forward_kinematics(c.skeleton, Q, c.skeleton.offsets.row(0), R, P);
  auto worst_stretch = [&](const Eigen::MatrixXd& W) {
    const Eigen::MatrixX3d X = geo::linear_blend_skinning(c.V, W, c.rest_joints, R, P);
    double worst = 0;
    for (Eigen::Index f = 0; f < c.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) {
        const int a = c.F(f, k), b = c.F(f, (k + 1) % 3);
        const double rest = (c.V.row(a) - c.V.row(b)).norm(), now = (X.row(a) - X.row(b)).norm();
        worst = std::max(worst, now / std::max(rest, 1e-9));
      }
    return worst;
  };
  // The same mesh with rigid weights (each vertex on its dominant joint only) tears at the
  // joints: edges across the crease stretch several times; smooth weights keep them close.
  Eigen::MatrixXd rigid = Eigen::MatrixXd::Zero(c.W.rows(), c.W.cols());
  for (Eigen::Index v = 0; v < c.W.rows(); ++v) rigid(v, c.vertex_joint[v]) = 1;
  const double smooth = worst_stretch(c.W), torn = worst_stretch(rigid);
  MESSAGE("worst edge stretch with the generated weights " << smooth << ", with rigid weights " << torn);
  CHECK(torn > 3.0);
  CHECK(smooth < 2.0);
}

TEST_CASE("every joint lies inside the generated mesh (winding number)") {
  for (int i = 0; i < int(std::size(kCases)); ++i) {
    const geo::Character& c = cached(i).character;
    const Eigen::VectorXd w = geo::winding_numbers(c.V, c.F, c.rest_joints);
    for (int j = 0; j < geo::kMixamoJoints; ++j) {
      INFO("seed " << kCases[i].seed << " joint " << geo::mixamo_joint_names()[size_t(j)]);
      CHECK(w[j] > 0.99);
    }
  }
}

TEST_CASE("a generated character written as an R2ET shape file reads back through load_character_npz") {
  const geo::Character& c = cached(1).character;
  const std::string path = std::string(MESHRET_TEST_TMP) + "/synth_roundtrip.npz";
  REQUIRE(write_character_npz(path, c) == "");
  const geo::CharacterLoadResult r = geo::load_character_npz(path);
  REQUIRE_MESSAGE(r.ok(), r.error);
  CHECK(r.warnings.empty());
  CHECK((r.character.V - c.V).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((r.character.F - c.F).cwiseAbs().maxCoeff() == 0);
  CHECK((r.character.W - c.W).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((r.character.rest_joints - c.rest_joints).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(r.character.height == doctest::Approx(c.height));
  std::filesystem::remove(path);
}

TEST_CASE("a generated character written as OBJ + weights reads back through load_character_obj") {
  const geo::Character& c = cached(1).character;
  const std::string path = std::string(MESHRET_TEST_TMP) + "/synth_roundtrip.obj";
  REQUIRE(write_character_obj(path, c) == "");
  geo::ObjCharacterOptions o;
  o.weights_path = std::string(MESHRET_TEST_TMP) + "/synth_roundtrip.weights";
  const geo::CharacterLoadResult r = geo::load_character_obj(path, o);
  REQUIRE_MESSAGE(r.ok(), r.error);
  // The OBJ loader puts the floor at y = 0 and the hips at x = z = 0: the same body up to that shift.
  const Eigen::RowVector3d shift = r.character.rest_joints.row(0) - c.rest_joints.row(0);
  CHECK(std::abs(shift.x()) < 1e-6);
  CHECK(std::abs(shift.z()) < 1e-6);
  // tinyobjloader reads single-precision floats: 1e-4 cm.
  CHECK((r.character.V.rowwise() - shift - c.V).cwiseAbs().maxCoeff() < 1e-4);
  CHECK((r.character.F - c.F).cwiseAbs().maxCoeff() == 0);
  CHECK((r.character.W - c.W).cwiseAbs().maxCoeff() < 1e-6);
  CHECK((r.character.skeleton.offsets.bottomRows(21) - c.skeleton.offsets.bottomRows(21)).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(r.character.height == doctest::Approx(c.height).epsilon(1e-6));
}
