// A synthetic full Mixamo BVH (65 joints: the 22, HeadTop_End, the Toe_Ends and four joints
// on each of five fingers per hand) with random rotations, for the reduction tests.
#pragma once

#include "formats/bvh_file.h"
#include "geometry/skeleton.h"

#include <functional>
#include <random>
#include <string>

namespace geo_test {

struct SynthOptions {
  std::string prefix = "mixamorig:";
  bool pelvis = false;      // a zero-OFFSET Pelvis with its own rotations between Hips and UpLegs
  int fingers = 5;          // 5 -> 65 joints, 3 -> 53
  int frames = 20;
  double rotation_scale = 0.6;  // radians, rough size of the random local rotations
};

inline geo::BvhFile synth_mixamo_bvh(const SynthOptions& o, unsigned seed = 11) {
  using namespace geo;
  const auto& names = mixamo_joint_names();
  const auto& parents = mixamo_parents();
  // Rest offsets of a plausible T-pose, cm.
  const double off22[22][3] = {{0, 95, 2},  {0, 10, -1},  {0, 12, 0},  {0, 13, 0},   {0, 15, 1},  {0, 8, 1},
                               {9, -5, 0},  {0, -42, 1},  {0, -41, -2}, {0, -7, 12}, {-9, -5, 0}, {0, -42, 1},
                               {0, -41, -2}, {0, -7, 12}, {5, 11, 0},  {12, 0, 0},   {27, 0, 0},  {26, 0, 0},
                               {-5, 11, 0}, {-12, 0, 0},  {-27, 0, 0}, {-26, 0, 0}};
  struct J {
    std::string name;
    int parent;
    Eigen::Vector3d off;
  };
  std::vector<J> js;
  std::vector<int> where(22, -1);
  auto add = [&](const std::string& n, int parent, Eigen::Vector3d off) {
    js.push_back({o.prefix + n, parent, off});
    return static_cast<int>(js.size()) - 1;
  };
  // Depth-first, children after parents, in the Mixamo file order.
  std::function<void(int)> visit = [&](int k) {
    int parent = parents[k] >= 0 ? where[parents[k]] : -1;
    if (o.pelvis && (k == LeftUpLeg || k == RightUpLeg)) {
      // Pelvis is added once, before the first UpLeg.
      int pel = -1;
      for (size_t i = 0; i < js.size(); ++i)
        if (js[i].name == o.prefix + "Pelvis") pel = static_cast<int>(i);
      if (pel < 0) pel = add("Pelvis", where[Hips], Eigen::Vector3d::Zero());
      parent = pel;
    }
    where[k] = add(names[k], parent, Eigen::Vector3d(off22[k][0], off22[k][1], off22[k][2]));
    if (k == Head) add("HeadTop_End", where[k], Eigen::Vector3d(0, 18, 2));
    if (k == LeftToeBase) add("LeftToe_End", where[k], Eigen::Vector3d(0, 0, 8));
    if (k == RightToeBase) add("RightToe_End", where[k], Eigen::Vector3d(0, 0, 8));
    if (k == LeftHand || k == RightHand) {
      const std::string side = k == LeftHand ? "Left" : "Right";
      const double sx = k == LeftHand ? 1 : -1;
      const char* fingers[5] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};
      for (int f = 0; f < o.fingers; ++f) {
        int p = where[k];
        for (int s = 1; s <= 4; ++s)
          p = add(side + "Hand" + fingers[f] + std::to_string(s), p,
                  s == 1 ? Eigen::Vector3d(sx * 8, 0, 4.0 - 2.0 * f) : Eigen::Vector3d(sx * 3, 0, 0));
      }
    }
    for (int c = 0; c < 22; ++c)
      if (parents[c] == k) visit(c);
  };
  visit(0);
  BvhFile b;
  b.frame_time = 1.0 / 60.0;
  for (const auto& j : js) {
    BvhJoint bj;
    bj.name = j.name;
    bj.parent = j.parent;
    bj.offset = j.off;
    if (j.parent < 0)
      bj.channels = {BvhChannel::Xposition, BvhChannel::Yposition, BvhChannel::Zposition};
    bj.channels.insert(bj.channels.end(), {BvhChannel::Xrotation, BvhChannel::Yrotation, BvhChannel::Zrotation});
    b.joints.push_back(bj);
  }
  const auto ch = joint_children(b.parents());
  for (size_t j = 0; j < b.joints.size(); ++j)
    if (ch[j].empty()) {
      b.joints[j].has_end_site = true;
      b.joints[j].end_site = Eigen::Vector3d(0, 1, 0);
    }
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, o.rotation_scale * 180 / M_PI);
  b.motion.resize(o.frames, b.channel_count());
  for (int t = 0; t < o.frames; ++t) {
    for (int c = 0; c < b.channel_count(); ++c) b.motion(t, c) = n(rng);
    b.motion(t, 0) = 3.0 * t;
    b.motion(t, 1) = 95 + 0.5 * t;
    b.motion(t, 2) = -1.0 * t;
  }
  return b;
}

}  // namespace geo_test
