#include "formats/bvh_file.h"
#include "formats/character_obj.h"
#include "geometry/forward_kinematics.h"
#include "formats/weights_file.h"

#include "synth_character.h"
#include "test_util.h"

#include <fstream>

using namespace geo;

namespace {
std::string write_obj(const std::string& name, const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, bool crlf = false) {
  const std::string p = geo_test::tmp_path(name);
  std::ofstream out(p);
  out.precision(12);
  const char* nl = crlf ? "\r\n" : "\n";
  out << "# test mesh" << nl << "o body" << nl;
  for (Eigen::Index v = 0; v < V.rows(); ++v) out << "v " << V(v, 0) << ' ' << V(v, 1) << ' ' << V(v, 2) << nl;
  for (Eigen::Index f = 0; f < F.rows(); ++f) out << "f " << F(f, 0) + 1 << ' ' << F(f, 1) + 1 << ' ' << F(f, 2) + 1 << nl;
  return p;
}
std::string write_text(const std::string& name, const std::string& text) {
  const std::string p = geo_test::tmp_path(name);
  std::ofstream(p) << text;
  return p;
}
// The convention shift of the synthetic character: floor to y = 0, hips to x = z = 0.
Eigen::RowVector3d synth_shift(const Character& c) {
  return Eigen::RowVector3d(-c.skeleton.offsets(0, 0), -c.V.col(1).minCoeff(), -c.skeleton.offsets(0, 2));
}
}  // namespace

TEST_CASE("OBJ character with a companion weights file (skeleton inside it)") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  const std::string obj = write_obj("synth.obj", src.V, src.F, true);
  const std::string wts = geo_test::tmp_path("synth.weights");
  REQUIRE(write_weights_file(wts, src.W, &src.skeleton).empty());
  ObjCharacterOptions o;
  o.weights_path = wts;
  const CharacterLoadResult r = load_character_obj(obj, o);
  REQUIRE_MESSAGE(r.ok(), r.error);
  const Character& c = r.character;
  CHECK(r.warnings.empty());
  CHECK(c.F == src.F);
  CHECK((c.V - (src.V.rowwise() + synth_shift(src))).cwiseAbs().maxCoeff() < 1e-4);  // OBJ floats
  CHECK((c.W - src.W).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(c.floor_y == doctest::Approx(0.0).epsilon(1e-6));
  CHECK(std::abs(c.rest_joints(Hips, 0)) < 1e-9);
}

TEST_CASE("OBJ character: weights from bone distances, skeleton from a BVH") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  const std::string obj = write_obj("auto.obj", src.V, src.F);
  const Eigen::MatrixX4d Q = identity_rotations(1, 22);
  const BvhFile b = make_bvh(src.skeleton, Q, src.skeleton.offsets.topRows(1), 1.0 / 30);
  const std::string bvh = geo_test::tmp_path("skel.bvh");
  REQUIRE(write_bvh(bvh, b).empty());
  ObjCharacterOptions o;
  o.skeleton_bvh = bvh;
  const CharacterLoadResult r = load_character_obj(obj, o);
  REQUIRE_MESSAGE(r.ok(), r.error);
  const Character& c = r.character;
  REQUIRE(r.warnings.size() == 1);
  CHECK(r.warnings[0].find("derived from distances to the bones") != std::string::npos);
  CHECK((c.W.rowwise().sum().array() - 1).abs().maxCoeff() < 1e-12);
  // Vertices of each tube are dominated by that tube's joint or its child for most vertices.
  int agree = 0;
  for (int v = 0; v < c.vertex_count(); ++v) agree += c.vertex_segment[v] == src.vertex_segment[v] ||
                                                      c.vertex_joint[v] == src.vertex_joint[v];
  CHECK(agree > 0.8 * c.vertex_count());
}

TEST_CASE("OBJ character: quads and polygons are fan-triangulated") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  // A box around the whole skeleton, written as quads, plus one pentagon cap on top.
  std::string text;
  const double x0 = -80, x1 = 80, y0 = -5, y1 = 185, z0 = -25, z1 = 25;
  const double xs[2] = {x0, x1}, ys[2] = {y0, y1}, zs[2] = {z0, z1};
  for (int i = 0; i < 8; ++i)
    text += "v " + std::to_string(xs[i & 1]) + " " + std::to_string(ys[(i >> 1) & 1]) + " " + std::to_string(zs[i >> 2]) + "\n";
  text += "v 0 200 0\n";
  // Faces (1-based): six quads, then a pentagon sharing no topology meaning (just triangulation).
  text += "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\nf 3 7 9 8 4\n";
  const std::string obj = write_text("poly.obj", text);
  ObjCharacterOptions o;
  o.skeleton = src.skeleton;
  const CharacterLoadResult r = load_character_obj(obj, o);
  REQUIRE_MESSAGE(r.ok(), r.error);
  CHECK(r.character.face_count() == 6 * 2 + 3);
  CHECK(r.character.vertex_count() == 9);
  CHECK(r.character.F.row(12) == Eigen::RowVector3i(2, 6, 8));
  CHECK(r.character.F.row(14) == Eigen::RowVector3i(2, 7, 3));
}

TEST_CASE("OBJ bad input: out-of-range index, no skeleton, bad weights files") {
  Character src = geo_test::synth_character();
  REQUIRE(finalize_character(src).empty());
  Eigen::MatrixX3i F = src.F;
  F(7, 1) = static_cast<int>(src.V.rows()) + 5;
  const std::string bad = write_obj("badidx.obj", src.V, F);
  ObjCharacterOptions o;
  o.skeleton = src.skeleton;
  CharacterLoadResult r = load_character_obj(bad, o);
  CHECK_FALSE(r.ok());
  MESSAGE(r.error);
  CHECK(r.error.find("badidx.obj") != std::string::npos);
  CHECK(r.error.find("out of range") != std::string::npos);
  const int fline = 2 + static_cast<int>(src.V.rows()) + 8;  // comment, 'o', the v lines, then face 8
  CHECK_MESSAGE(r.error.find(":" + std::to_string(fline) + ":") != std::string::npos, r.error);

  const std::string good = write_obj("good.obj", src.V, src.F);
  r = load_character_obj(good);
  CHECK(r.error.find("no skeleton") != std::string::npos);
  CHECK(load_character_obj(geo_test::tmp_path("nothere.obj")).error.find("cannot open") != std::string::npos);
  CHECK(load_character_obj(write_text("empty.obj", "# nothing\n"), o).error.find("no vertices") != std::string::npos);
  CHECK(load_character_obj(write_text("nofaces.obj", "v 0 0 0\nv 1 0 0\n"), o).error.find("no faces") != std::string::npos);

  auto wfail = [&](const std::string& text, const std::vector<std::string>& words) {
    ObjCharacterOptions w;
    w.skeleton = src.skeleton;
    w.weights_path = write_text("bad.weights", text);
    const CharacterLoadResult x = load_character_obj(good, w);
    CHECK_FALSE(x.ok());
    CHECK_MESSAGE(x.error.find("bad.weights") != std::string::npos, x.error);
    for (const auto& s : words) CHECK_MESSAGE(x.error.find(s) != std::string::npos, "missing '", s, "' in: ", x.error);
  };
  const std::string n = std::to_string(src.V.rows());
  wfail("hello 1\n", {":1:", "meshret_weights"});
  wfail("meshret_weights 2\n", {":1:", "version 2"});
  wfail("meshret_weights 1\nvertices 2\nw 0 Hips 1\nw 1 Hips 1\n", {"2 vertices"});
  wfail("meshret_weights 1\nvertices " + n + "\nw 0 Skull 1\n", {":3:", "unknown joint 'Skull'"});
  wfail("meshret_weights 1\nvertices " + n + "\nw 0 Hips nan\n", {":3:", "bad weight"});
  wfail("meshret_weights 1\nvertices " + n + "\nw 0 Hips -1\n", {":3:", "bad weight"});
  wfail("meshret_weights 1\nvertices " + n + "\nw " + n + " Hips 1\n", {":3:", "out of range"});
  wfail("meshret_weights 1\nvertices " + n + "\nw 0 Hips 1\n", {"vertex 1 has no 'w' line"});
  wfail("meshret_weights 1\njoint Hips Spine 0 0 0\n", {":2:", "expected '-'"});
  wfail("meshret_weights 1\njoint Hips - 0 0 0\nvertices " + n + "\nw 0 Hips 1\n", {"joints missing", "Spine"});
}
