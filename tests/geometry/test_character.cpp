#include "geometry/character.h"
#include "formats/character_convention.h"
#include <Eigen/Geometry>
#include "formats/character_npz.h"
#include "geometry/forward_kinematics.h"
#include "formats/npz.h"
#include "geometry/skinning.h"

#include "synth_character.h"
#include "test_util.h"

#include <filesystem>
#include <fstream>

using namespace geo;

namespace {
// Writes c as an R2ET-style npz (vertices relative to the hips, float weights).
std::map<std::string, NpyArray> r2et_arrays(const Character& c) {
  std::map<std::string, NpyArray> m;
  Eigen::MatrixX3d V = c.V;
  V.rowwise() -= c.skeleton.offsets.row(0);
  m["rest_vertices"] = npy_from_matrix(V);
  m["rest_faces"] = npy_from_matrix(c.F.cast<double>());
  m["skinning_weights"] = npy_from_matrix(c.W);
  m["skeleton"] = npy_from_matrix(c.skeleton.offsets);
  std::vector<std::string> names(mixamo_joint_names().begin(), mixamo_joint_names().end());
  m["joint_names"] = npy_from_strings(names);
  return m;
}
std::string write_arrays(const std::string& name, const std::map<std::string, NpyArray>& m) {
  const std::string p = geo_test::tmp_path(name);
  REQUIRE(write_npz(p, m, true).empty());
  return p;
}
}  // namespace

TEST_CASE("synthetic character: derived data, parts, height") {
  Character c = geo_test::synth_character();
  REQUIRE(finalize_character(c).empty());
  CHECK(c.warnings.empty());
  CHECK_FALSE(c.partial_mesh);
  CHECK(c.joints_without_weight.empty());
  // Head tube top: head joint y = 100+10+12+13+15+8 = 158, tube 18 up -> 176 + radius-free cap.
  CHECK((c.floor_y < 5 && c.floor_y > -3.5));  // the foot tube's underside, below the toe joint (y = 5)
  CHECK(c.height == doctest::Approx(176 - c.floor_y));
  CHECK(c.hip_height == doctest::Approx(100 - c.floor_y));
  // Shoulder triangles join Spine2's segment and the torso part; toe triangles the foot.
  int shoulder_faces = 0;
  for (int f = 0; f < c.face_count(); ++f) {
    CHECK(c.face_segment[f] != LeftShoulder);
    CHECK(c.face_segment[f] != LeftToeBase);
    if (c.vertex_joint[c.F(f, 0)] == LeftShoulder && c.vertex_joint[c.F(f, 1)] == LeftShoulder &&
        c.vertex_joint[c.F(f, 2)] == LeftShoulder) {
      ++shoulder_faces;
      CHECK(c.face_part[f] == static_cast<int>(BodyPart::Torso));
    }
  }
  CHECK(shoulder_faces > 0);
  CHECK(!c.faces_of_part(BodyPart::LeftArm).empty());
  CHECK(c.joint_vertices[LeftHand].size() > 0);
}

TEST_CASE("character checks: weights renormalised, defects warned, bad input refused") {
  Character base = geo_test::synth_character();
  SUBCASE("rows summing to 0.997 are renormalised quietly") {
    Character c = base;
    c.W *= 0.997;
    REQUIRE(finalize_character(c).empty());
    CHECK(c.warnings.empty());
    CHECK((c.W.rowwise().sum().array() - 1.0).abs().maxCoeff() < 1e-12);
  }
  SUBCASE("rows far from one warn") {
    Character c = base;
    c.W.row(3) *= 2;
    REQUIRE(finalize_character(c).empty());
    REQUIRE(c.warnings.size() == 1);
    CHECK(c.warnings[0].find("did not sum to one") != std::string::npos);
  }
  SUBCASE("a joint without weight is recorded") {
    Character c = base;
    c.W.col(LeftForeArm) += c.W.col(LeftHand);
    c.W.col(LeftHand).setZero();
    REQUIRE(finalize_character(c).empty());
    CHECK(c.joints_without_weight == std::vector<int>{LeftHand});
    REQUIRE(c.warnings.size() == 1);
    CHECK(c.joints_without_vertices == std::vector<int>{LeftHand});
    CHECK(c.warnings[0].find("no skinning weight at all on LeftHand") != std::string::npos);
  }
  SUBCASE("errors") {
    Character c = base;
    c.F(5, 1) = static_cast<int>(c.V.rows());
    std::string e = finalize_character(c);
    CHECK(e.find("triangle 5") != std::string::npos);
    c = base;
    c.W(7, 3) = std::nan("");
    e = finalize_character(c);
    CHECK(e.find("vertex 7") != std::string::npos);
    CHECK(e.find("Spine2") != std::string::npos);
    c = base;
    c.W.row(9).setZero();
    CHECK(finalize_character(c).find("vertex 9 has no skinning weight") != std::string::npos);
    c = base;
    c.skeleton.offsets(LeftHand, 0) = 500;
    CHECK(finalize_character(c).find("joint LeftHand") != std::string::npos);
    c = base;
    c.V(2, 1) = INFINITY;
    CHECK(finalize_character(c).find("vertex 2") != std::string::npos);
  }
}

TEST_CASE("npz character loader: synthetic R2ET file, reordered joints, prefixes") {
  const Character src = geo_test::synth_character();
  auto m = r2et_arrays(src);
  CharacterLoadResult r = load_character_npz(write_arrays("synth.npz", m));
  REQUIRE_MESSAGE(r.ok(), r.error);
  CHECK(r.warnings.empty());
  CHECK((r.character.V - src.V).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(r.character.F == src.F);
  CHECK(r.character.name == "synth");
  // Permuted, prefixed joint names: columns follow the names.
  std::vector<std::string> names(mixamo_joint_names().begin(), mixamo_joint_names().end());
  std::swap(names[3], names[17]);
  for (auto& n : names) n = "mixamorig:" + n;
  Eigen::MatrixXd W = src.W, S = src.skeleton.offsets;
  W.col(3).swap(W.col(17));
  S.row(3).swap(S.row(17));
  m["joint_names"] = npy_from_strings(names);
  m["skinning_weights"] = npy_from_matrix(W);
  m["skeleton"] = npy_from_matrix(S);
  r = load_character_npz(write_arrays("perm.npz", m));
  REQUIRE_MESSAGE(r.ok(), r.error);
  CHECK((r.character.W - src.W).cwiseAbs().maxCoeff() < 1e-12);
  CHECK(r.warnings.size() == 1);
}

TEST_CASE("npz character loader bad input: missing arrays, wrong shapes, bad indices, NaN, names") {
  const Character src = geo_test::synth_character();
  auto check = [&](std::map<std::string, NpyArray> m, const std::string& file, std::vector<std::string> words) {
    const CharacterLoadResult r = load_character_npz(write_arrays(file, m));
    CHECK_FALSE(r.ok());
    CHECK_MESSAGE(r.error.find(file) != std::string::npos, r.error);
    for (const auto& w : words) CHECK_MESSAGE(r.error.find(w) != std::string::npos, "missing '", w, "' in: ", r.error);
  };
  for (const char* key : {"rest_vertices", "rest_faces", "skinning_weights", "skeleton", "joint_names"}) {
    auto m = r2et_arrays(src);
    m.erase(key);
    check(m, std::string("no_") + key + ".npz", {std::string("'") + key + "'", "missing"});
  }
  auto m = r2et_arrays(src);
  m["skinning_weights"] = npy_from_matrix(src.W.leftCols(21));
  check(m, "w21.npz", {"'skinning_weights'", "shape (", ", 21)", "expected ("});
  m = r2et_arrays(src);
  m["skinning_weights"] = npy_from_matrix(src.W.topRows(10));
  check(m, "w10.npz", {"'skinning_weights'", "(10, 22)"});
  m = r2et_arrays(src);
  m["skeleton"] = npy_from_matrix(Eigen::MatrixXd::Zero(21, 3));
  check(m, "sk.npz", {"'skeleton'", "(21, 3)"});
  m = r2et_arrays(src);
  Eigen::MatrixXd F = src.F.cast<double>();
  F(4, 2) = src.V.rows() + 3;
  m["rest_faces"] = npy_from_matrix(F);
  check(m, "faces.npz", {"'rest_faces'", "row 4", "out of range"});
  m = r2et_arrays(src);
  Eigen::MatrixXd V = src.V;
  V(11, 0) = std::nan("");
  m["rest_vertices"] = npy_from_matrix(V);
  check(m, "nan.npz", {"'rest_vertices'", "row 11", "not finite"});
  m = r2et_arrays(src);
  std::vector<std::string> names(mixamo_joint_names().begin(), mixamo_joint_names().end());
  names[5] = "Skull";
  m["joint_names"] = npy_from_strings(names);
  check(m, "names.npz", {"'joint_names'", "'Skull'"});
  m = r2et_arrays(src);
  m["rest_vertices"] = npy_from_strings({"a", "b"});
  check(m, "str.npz", {"'rest_vertices'", "strings"});
  // Garbage file.
  const std::string junk = geo_test::tmp_path("junk.npz");
  {
    std::ofstream f(junk);
    f << "this is not a zip file at all, really not";
  }
  CHECK(load_character_npz(junk).error.find("junk.npz") != std::string::npos);
}

TEST_CASE("rest convention on rotated and rescaled characters: found from the skeleton, or as given") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  // The character facing -Z (turned half round about Y) and in metres; then facing +X.
  for (const double turn : {M_PI, M_PI / 2}) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitY()).toRotationMatrix();
    Character moved = src;
    moved.V = (src.V * R.transpose() * 0.01).eval();
    moved.skeleton.offsets = (src.skeleton.offsets * R.transpose() * 0.01).eval();
    const Eigen::RowVector3d shift(-src.rest_joints(Hips, 0), -src.floor_y, -src.rest_joints(Hips, 2));
    const std::string facing = turn == M_PI ? "-Z" : "+X";
    for (const bool given : {false, true}) {
      Character c = moved;
      ConventionOptions o;
      if (given) {
        o.forward = facing;
        o.up = "+Y";
        REQUIRE(parse_units("m", o.unit_scale));
      }
      std::vector<std::string> warnings;
      to_rest_convention(c, o, warnings);
      CHECK((c.V - (src.V.rowwise() + shift)).cwiseAbs().maxCoeff() < 1e-9);
      CHECK(c.assumed.find("facing " + facing + (given ? " (given)" : " (from the arms)")) != std::string::npos);
      CHECK(c.assumed.find(given ? "100 cm per unit (given)" : "units m (from the height") != std::string::npos);
    }
  }
  // A format whose unit is the metre (glTF): metres are silent, a file in cm by its height is not.
  auto unit_warnings = [](const Character& c0) {
    Character c = c0;
    ConventionOptions o;
    o.format_in_metres = true;
    std::vector<std::string> warnings;
    to_rest_convention(c, o, warnings);
    int n = 0;
    for (const std::string& w : warnings) n += w.find("units tall") != std::string::npos;
    return std::make_pair(n, c.assumed);
  };
  Character metres = src;
  metres.V *= 0.01;
  metres.skeleton.offsets *= 0.01;
  CHECK(unit_warnings(metres).first == 0);
  CHECK(unit_warnings(metres).second.find("units m (from the height") != std::string::npos);
  CHECK(unit_warnings(src).first == 1);
  CHECK(unit_warnings(src).second.find("units cm (from the height") != std::string::npos);

  double cm = 0;
  Eigen::Vector3d axis;
  CHECK(parse_units("ft", cm));
  CHECK(cm == doctest::Approx(30.48));
  CHECK(parse_units("2.5", cm));
  CHECK_FALSE(parse_units("parsec", cm));
  CHECK_FALSE(parse_units("-1", cm));
  CHECK(parse_axis("-z", axis));
  CHECK(axis == Eigen::Vector3d(0, 0, -1));
  CHECK_FALSE(parse_axis("+W", axis));
  CHECK_FALSE(parse_axis("XY", axis));
}
