#include "formats/bvh_file.h"
#include "geometry/forward_kinematics.h"

#include "test_util.h"

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace geo;

namespace {
// Odd channel orders, position channels on a non-root joint, a name with a space, CRLF line
// ends and mixed tabs and spaces.
std::string odd_bvh() {
  std::string s =
      "HIERARCHY\r\n"
      "ROOT Root Bone\r\n"
      "{\r\n"
      "\tOFFSET 1.0 2.0 3.0\r\n"
      "\tCHANNELS 6 Zrotation Xposition Yrotation Yposition Xrotation Zposition\r\n"
      "  JOINT Slider\r\n"
      "  {\r\n"
      "    OFFSET 0 10 0\r\n"
      "    CHANNELS 4 Yposition Zrotation Xrotation Yrotation\r\n"
      "\t\tJOINT Tip\r\n"
      "\t\t{\r\n"
      "\t\t\tOFFSET 5 0 0\r\n"
      "\t\t\tCHANNELS 3 Yrotation Zrotation Xrotation\r\n"
      "\t\t\tEnd Site\r\n"
      "\t\t\t{\r\n"
      "\t\t\t\tOFFSET 1 0 0\r\n"
      "\t\t\t}\r\n"
      "\t\t}\r\n"
      "  }\r\n"
      "  JOINT NoChannels\r\n"
      "  {\r\n"
      "    OFFSET 0 -3 0\r\n"
      "    CHANNELS 0\r\n"
      "    End Site\r\n"
      "    {\r\n"
      "      OFFSET 0 -1 0\r\n"
      "    }\r\n"
      "  }\r\n"
      "}\r\n"
      "MOTION\r\n"
      "Frames: 3\r\n"
      "Frame Time: 0.033333\r\n"
      "0 0 0 0 0 0  0 0 0 0  0 0 0\r\n"
      "90 1 0 2 0 3  7 0 0 0  0 0 0\r\n"
      "10.5 -1 20.25 0.5 -30 4  12 45 -60 15  5 -10 170\r\n";
  return s;
}
}  // namespace

TEST_CASE("BVH reader: odd channel orders, position channels on a non-root joint, CRLF") {
  const BvhReadResult r = read_bvh_text(odd_bvh(), "odd.bvh");
  REQUIRE_MESSAGE(r.ok(), r.error);
  const BvhFile& b = r.bvh;
  REQUIRE(b.joint_count() == 4);
  CHECK(b.joints[0].name == "Root Bone");
  CHECK(b.joints[1].name == "Slider");
  CHECK(b.joints[2].parent == 1);
  CHECK(b.joints[3].parent == 0);
  CHECK(b.joints[2].has_end_site);
  CHECK(b.channel_count() == 13);
  CHECK(b.frame_count() == 3);
  CHECK(b.frame_time == 1.0 / 30.0);  // snapped from 0.033333
  CHECK(b.motion(2, 2) == 20.25);

  std::vector<Eigen::Matrix3d> R;
  Eigen::MatrixX3d P;
  bvh_forward_kinematics(b, R, P);
  // Frame 0: positions channels replace the offsets (root at (0,0,0); slider y = 0).
  CHECK((P.row(0) - Eigen::RowVector3d(0, 0, 0)).norm() < 1e-12);
  CHECK((P.row(1) - Eigen::RowVector3d(0, 0, 0)).norm() < 1e-12);
  CHECK((P.row(2) - Eigen::RowVector3d(5, 0, 0)).norm() < 1e-12);
  CHECK((P.row(3) - Eigen::RowVector3d(0, -3, 0)).norm() < 1e-12);
  // Frame 1: root at (1,2,3) rotated 90 about Z; slider local (0,7,0) -> world (-7,0,0) + root.
  CHECK((P.row(4) - Eigen::RowVector3d(1, 2, 3)).norm() < 1e-12);
  CHECK((P.row(5) - Eigen::RowVector3d(-6, 2, 3)).norm() < 1e-12);
  CHECK((P.row(6) - Eigen::RowVector3d(-6, 7, 3)).norm() < 1e-12);
  // Frame 2, root rotation is Rz(10.5) Ry(20.25) Rx(-30): channel order as listed.
  const double d = M_PI / 180;
  const Eigen::Matrix3d Rroot =
      axis_rotation(Axis::Z, 10.5 * d) * axis_rotation(Axis::Y, 20.25 * d) * axis_rotation(Axis::X, -30 * d);
  CHECK((R[8] - Rroot).norm() < 1e-12);
  const Eigen::Matrix3d Rtip_local =
      axis_rotation(Axis::Y, 5 * d) * axis_rotation(Axis::Z, -10 * d) * axis_rotation(Axis::X, 170 * d);
  const Eigen::Matrix3d Rslider_local =
      axis_rotation(Axis::Z, 45 * d) * axis_rotation(Axis::X, -60 * d) * axis_rotation(Axis::Y, 15 * d);
  CHECK((R[10] - Rroot * Rslider_local * Rtip_local).norm() < 1e-12);
  CHECK((P.row(9) - (Eigen::RowVector3d(-1, 0.5, 4) + (Rroot * Eigen::Vector3d(0, 12, 0)).transpose())).norm() < 1e-12);
}

TEST_CASE("BVH round trip read-write-read within 1e-6, also through a file") {
  const BvhReadResult a = read_bvh_text(odd_bvh(), "odd.bvh");
  REQUIRE(a.ok());
  const std::string text = write_bvh_text(a.bvh);
  const BvhReadResult b = read_bvh_text(text, "written.bvh");
  REQUIRE_MESSAGE(b.ok(), b.error);
  REQUIRE(b.bvh.joint_count() == a.bvh.joint_count());
  for (int j = 0; j < a.bvh.joint_count(); ++j) {
    CHECK(a.bvh.joints[j].name == b.bvh.joints[j].name);
    CHECK(a.bvh.joints[j].parent == b.bvh.joints[j].parent);
    CHECK(a.bvh.joints[j].channels == b.bvh.joints[j].channels);
    CHECK((a.bvh.joints[j].offset - b.bvh.joints[j].offset).norm() < 1e-6);
  }
  CHECK((a.bvh.motion - b.bvh.motion).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(std::abs(a.bvh.frame_time - b.bvh.frame_time) < 1e-9);

  const std::string path = geo_test::tmp_path("roundtrip.bvh");
  REQUIRE(write_bvh(path, a.bvh).empty());
  const BvhReadResult c = read_bvh(path);
  REQUIRE_MESSAGE(c.ok(), c.error);
  CHECK((a.bvh.motion - c.bvh.motion).cwiseAbs().maxCoeff() < 1e-6);
  // Writing again gives the same bytes.
  CHECK(write_bvh_text(c.bvh) == text);
}

TEST_CASE("BVH pose encode/decode: set_pose reproduces the world pose in every channel order") {
  const BvhReadResult a = read_bvh_text(odd_bvh(), "odd.bvh");
  REQUIRE(a.ok());
  Eigen::MatrixX4d Q;
  Eigen::MatrixX3d L;
  bvh_pose(a.bvh, Q, L);
  BvhFile b = a.bvh;
  b.motion.setZero();
  bvh_set_pose(b, Q, L);
  std::vector<Eigen::Matrix3d> R1, R2;
  Eigen::MatrixX3d P1, P2;
  bvh_forward_kinematics(a.bvh, R1, P1);
  bvh_forward_kinematics(b, R2, P2);
  CHECK((P1 - P2).norm() < 1e-9);
  for (size_t i = 0; i < R1.size(); ++i) CHECK((R1[i] - R2[i]).norm() < 1e-9);
}

TEST_CASE("make_bvh writes a standard file that reads back to the same pose") {
  std::mt19937 rng(5);
  Skeleton s;
  s.names = {"Hips", "Spine", "Head", "Leg"};
  s.parents = {-1, 0, 1, 0};
  s.offsets.resize(4, 3);
  s.offsets << 0, 90, 0, 0, 10, 0, 0, 30, 0, 10, -40, 0;
  const int T = 5;
  Eigen::MatrixX4d Q(T * 4, 4);
  for (int i = 0; i < T * 4; ++i) Q.row(i) = quat_to_row(geo_test::random_quat(rng)).transpose();
  Eigen::MatrixX3d root = Eigen::MatrixX3d::Random(T, 3) * 50;
  for (auto axes : all_euler_axis_orders()) {
    const BvhFile b = make_bvh(s, Q, root, 1.0 / 60.0, axes);
    const BvhReadResult r = read_bvh_text(write_bvh_text(b, {9}), "made.bvh");
    REQUIRE_MESSAGE(r.ok(), r.error);
    CHECK(r.bvh.frame_time == 1.0 / 60.0);
    std::vector<Eigen::Matrix3d> R1, R2;
    Eigen::MatrixX3d P1, P2;
    forward_kinematics(s, Q, root, R1, P1);
    bvh_forward_kinematics(r.bvh, R2, P2);
    CHECK((P1 - P2).cwiseAbs().maxCoeff() < 1e-6);
    CHECK(r.bvh.joints[2].has_end_site);
  }
}

TEST_CASE("a skeleton whose array order is not depth-first writes its motion columns in file order") {
  // Regression: the hierarchy is written depth-first (Hips, Spine, Head, Leg) while the array is
  // Hips, Spine, Leg, Head; the columns must follow the hierarchy. (The 22-joint Mixamo order
  // lists the legs before the arms, so every 22-joint make_bvh file hit this.)
  std::mt19937 rng(6);
  Skeleton s;
  s.names = {"Hips", "Spine", "Leg", "Head"};
  s.parents = {-1, 0, 0, 1};
  s.offsets.resize(4, 3);
  s.offsets << 0, 90, 0, 0, 10, 0, 10, -40, 0, 0, 30, 0;
  const int T = 3;
  Eigen::MatrixX4d Q(T * 4, 4);
  for (int i = 0; i < T * 4; ++i) Q.row(i) = quat_to_row(geo_test::random_quat(rng)).transpose();
  Eigen::MatrixX3d root = Eigen::MatrixX3d::Random(T, 3) * 50;
  const BvhReadResult r = read_bvh_text(write_bvh_text(make_bvh(s, Q, root, 1.0 / 30.0), {9}), "order.bvh");
  REQUIRE_MESSAGE(r.ok(), r.error);
  std::vector<Eigen::Matrix3d> R1, R2;
  Eigen::MatrixX3d P1, P2;
  forward_kinematics(s, Q, root, R1, P1);
  bvh_forward_kinematics(r.bvh, R2, P2);
  for (int j = 0; j < 4; ++j) {
    int k = 0;
    while (r.bvh.joints[k].name != s.names[j]) ++k;
    for (int t = 0; t < T; ++t) CHECK((P1.row(t * 4 + j) - P2.row(t * 4 + k)).cwiseAbs().maxCoeff() < 1e-6);
  }
}

namespace {
void check_error(const std::string& text, const std::string& file, const std::vector<std::string>& words) {
  const BvhReadResult r = read_bvh_text(text, file);
  CHECK_FALSE(r.ok());
  CHECK(r.bvh.joint_count() == 0);  // nothing half-read
  CHECK_MESSAGE(r.error.find(file) != std::string::npos, r.error);
  for (const auto& w : words) CHECK_MESSAGE(r.error.find(w) != std::string::npos, "missing '", w, "' in: ", r.error);
}
const char* kHead =
    "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Spine\n  {\n    OFFSET 0 1 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n    {\n      OFFSET 0 1 0\n    }\n  }\n}\n";
}  // namespace

TEST_CASE("BVH bad input: each error names the file, the line and the problem") {
  const std::string head = kHead;
  const std::string motion = "MOTION\nFrames: 2\nFrame Time: 0.0333333\n";
  const std::string good_frame = "0 0 0 0 0 0 0 0 0\n";
  // The good file reads.
  CHECK(read_bvh_text(head + motion + good_frame + good_frame, "good.bvh").ok());
  // Truncated: fewer frames than declared.
  check_error(head + motion + good_frame, "trunc.bvh", {":19:", "truncated", "1 of 2"});
  // Truncated inside the hierarchy.
  check_error(head.substr(0, 120), "cut.bvh", {"unexpected end of file"});
  // A frame with the wrong number of values.
  check_error(head + motion + good_frame + "0 0 0 0 0 0 0 0\n", "short.bvh", {":20:", "8 values", "9 channels"});
  check_error(head + motion + good_frame + "0 0 0 0 0 0 0 0 0 0\n", "long.bvh", {":20:", "more than the 9"});
  // CHANNELS count disagreeing with the list.
  std::string wrong = head;
  wrong.replace(wrong.find("CHANNELS 3"), 10, "CHANNELS 4");
  check_error(wrong + motion + good_frame + good_frame, "chan.bvh", {":9:", "Spine", "says 4 but lists 3"});
  std::string wrong2 = head;
  wrong2.replace(wrong2.find("CHANNELS 3"), 10, "CHANNELS 2");
  check_error(wrong2 + motion, "chan2.bvh", {":9:", "says 2 but lists more"});
  // NaN and garbage values.
  check_error(head + motion + good_frame + "0 0 0 0 nan 0 0 0 0\n", "nan.bvh",
              {":20:", "frame 1", "Xrotation", "Hips", "non-finite"});
  check_error(head + motion + good_frame + "0 0 0 0 0 0 0 x1 0\n", "junk.bvh", {":20:", "Spine", "not a number"});
  std::string nan_offset = head;
  nan_offset.replace(nan_offset.find("OFFSET 0 1 0"), 12, "OFFSET 0 nan 0");
  check_error(nan_offset + motion, "nanoff.bvh", {":8:", "non-finite", "Spine"});
  // Unknown channel, missing OFFSET, missing header words.
  std::string unk = head;
  unk.replace(unk.find("Zrotation Xrotation Yrotation\n    End"), 9, "Wrotation");
  check_error(unk + motion, "unk.bvh", {":9:", "unknown channel 'Wrotation'"});
  check_error("ROOT Hips\n{\n}\n", "nohier.bvh", {":1:", "HIERARCHY"});
  check_error("", "empty.bvh", {"empty file"});
  check_error(head + "MOTION\nFrames: -3\nFrame Time: 0.1\n", "neg.bvh", {":17:", "bad frame count"});
  check_error(head + "MOTION\nFrames: 1\nFrame Time: 0\n" + good_frame, "ft.bvh", {":18:", "frame time"});
  std::string dup = head;
  dup.replace(dup.find("JOINT Spine"), 11, "JOINT Hips");
  check_error(dup + motion, "dup.bvh", {":6:", "duplicate joint name 'Hips'"});
  // A frame count the file cannot hold is refused before anything is allocated.
  check_error(head + "MOTION\nFrames: 2000000000000\nFrame Time: 0.1\n" + good_frame, "huge.bvh",
              {"1 of 2000000000000 frames", "truncated"});
  // Absurdly deep hierarchies are refused instead of overflowing the stack.
  std::string deep = "HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  for (int i = 1; i < 5000; ++i) deep += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  check_error(deep, "deep.bvh", {"deeper than 1000"});
  // A missing file.
  const BvhReadResult m = read_bvh("/nonexistent/dir/missing.bvh");
  CHECK_FALSE(m.ok());
  CHECK(m.error.find("missing.bvh") != std::string::npos);
  // Extra lines after the frames are a warning, not an error.
  const BvhReadResult w = read_bvh_text(head + motion + good_frame + good_frame + good_frame, "extra.bvh");
  CHECK(w.ok());
  CHECK(w.warnings.size() == 1);
}

TEST_CASE("real BVHs: writing reproduces the Blender-exported files, read-write-read within 1e-6") {
  SKIP_WITHOUT_MIXAMO();
  namespace fs = std::filesystem;
  int files = 0, identical = 0;
  for (const std::string sub : {"motions/Mousey", "motions/Ortiz", "peers/r2et"}) {
    for (const auto& e : fs::directory_iterator(geo_test::mixamo_dir() + "/" + sub)) {
      if (e.path().extension() != ".bvh") continue;
      std::ifstream in(e.path(), std::ios::binary);
      std::string original((std::istreambuf_iterator<char>(in)), {});
      const BvhReadResult a = read_bvh_text(original, e.path().string());
      REQUIRE_MESSAGE(a.ok(), a.error);
      const std::string written = write_bvh_text(a.bvh);
      const BvhReadResult b = read_bvh_text(written, "rewritten");
      REQUIRE(b.ok());
      CHECK((a.bvh.motion - b.bvh.motion).cwiseAbs().maxCoeff() <= 1e-6);
      // Blender writes a trailing space on frame lines and "-0.000000"; otherwise the same text.
      std::string norm;
      norm.reserve(original.size());
      std::istringstream ss(original);
      for (std::string line; std::getline(ss, line);) {
        while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
        for (size_t p; (p = line.find("-0.000000")) != std::string::npos &&
                       (p + 9 == line.size() || line[p + 9] == ' ');)
          line.erase(p, 1);
        norm += line + "\n";
      }
      identical += norm == written;
      ++files;
    }
  }
  MESSAGE(identical << " of " << files << " real BVH files are reproduced byte for byte (after trailing spaces and -0)");
  CHECK(identical == files);
}
