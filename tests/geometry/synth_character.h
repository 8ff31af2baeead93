// A synthetic character for tests: the 22-joint T-pose skeleton with a closed tube around every
// bone (plus a cap-closed tube continuing each leaf), weights blending each tube from its joint
// towards its child. Every tube is a closed, outward-oriented surface.
#pragma once

#include "geometry/character.h"
#include "geometry/skeleton.h"

#include <Eigen/Geometry>
#include <cmath>

namespace geo_test {

inline Eigen::MatrixX3d synth_offsets() {
  Eigen::MatrixX3d o(22, 3);
  o << 0, 100, 0, 0, 10, 0, 0, 12, 0, 0, 13, 0, 0, 15, 0, 0, 8, 0, 9, -5, 0, 0, -42, 0, 0, -41, 0, 0, -7, 12, -9, -5,
      0, 0, -42, 0, 0, -41, 0, 0, -7, 12, 5, 11, 0, 12, 0, 0, 27, 0, 0, 26, 0, 0, -5, 11, 0, -12, 0, 0, -27, 0, 0,
      -26, 0, 0;
  return o;
}

// Appends a closed tube from a to b (radius r, `sides` around, `rings` along) to V, F and W;
// the tube's weight goes from joint ja (at a) towards jb (at b) by `blend` at the far end.
inline void add_tube(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r, int ja, int jb, double blend,
                     std::vector<Eigen::Vector3d>& V, std::vector<Eigen::Vector3i>& F,
                     std::vector<Eigen::VectorXd>& W, int sides = 12, int rings = 6) {
  const Eigen::Vector3d d = (b - a).normalized();
  const Eigen::Vector3d e = std::abs(d.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d u = d.cross(e).normalized(), w = d.cross(u);
  const int base = static_cast<int>(V.size());
  auto weight = [&](double s) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(22);
    x[ja] += 1 - blend * s;
    x[jb] += blend * s;
    return x;
  };
  for (int i = 0; i <= rings; ++i) {
    const double s = static_cast<double>(i) / rings;
    for (int k = 0; k < sides; ++k) {
      const double t = 2 * M_PI * k / sides;
      V.push_back(a + s * (b - a) + r * (std::cos(t) * u + std::sin(t) * w));
      W.push_back(weight(s));
    }
  }
  const int ca = static_cast<int>(V.size());
  V.push_back(a);
  W.push_back(weight(0));
  const int cb = static_cast<int>(V.size());
  V.push_back(b);
  W.push_back(weight(1));
  // (u, w, d) is right-handed, so quads (i,k) (i,k+1) (i+1,k+1) face outwards.
  for (int i = 0; i < rings; ++i)
    for (int k = 0; k < sides; ++k) {
      const int k1 = (k + 1) % sides;
      const int p00 = base + i * sides + k, p01 = base + i * sides + k1;
      const int p10 = base + (i + 1) * sides + k, p11 = base + (i + 1) * sides + k1;
      F.emplace_back(p00, p01, p11);
      F.emplace_back(p00, p11, p10);
    }
  for (int k = 0; k < sides; ++k) {
    const int k1 = (k + 1) % sides;
    F.emplace_back(ca, base + k1, base + k);
    F.emplace_back(cb, base + rings * sides + k, base + rings * sides + k1);
  }
}

inline geo::Character synth_character(double girth = 1.0) {
  using namespace geo;
  Character c;
  c.name = "synth";
  c.source = "synth";
  c.skeleton = make_mixamo_skeleton(synth_offsets());
  const Eigen::MatrixX3d P = rest_joint_positions(c.skeleton);
  const auto ch = joint_children(c.skeleton.parents);
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  std::vector<Eigen::VectorXd> W;
  auto radius = [&](int j) {
    switch (j) {
      case Hips: case Spine: case Spine1: case Spine2: return 9.0 * girth;
      case Neck: return 4.0;
      case Head: return 8.0;
      case LeftUpLeg: case RightUpLeg: return 6.5 * girth;
      case LeftLeg: case RightLeg: return 5.0 * girth;
      case LeftFoot: case RightFoot: case LeftToeBase: case RightToeBase: return 3.5;
      case LeftShoulder: case RightShoulder: return 4.0 * girth;
      default: return 3.5 * girth;
    }
  };
  for (int j = 0; j < kMixamoJoints; ++j) {
    const Eigen::Vector3d a = P.row(j).transpose();
    if (ch[j].empty()) {
      const Eigen::Vector3d dir = (a - P.row(c.skeleton.parents[j]).transpose()).normalized();
      const double len = j == Head ? 18.0 : (j == LeftHand || j == RightHand ? 16.0 : 8.0);
      add_tube(a, a + len * dir, radius(j), j, j, 0.0, V, F, W);
    } else {
      // The main child continues the chain (Spine2 -> Neck, Hips -> Spine).
      int child = ch[j][0];
      if (j == Spine2) child = Neck;
      const Eigen::Vector3d b = P.row(child).transpose();
      add_tube(a, b, radius(j), j, child, 0.3, V, F, W);
    }
  }
  c.V.resize(V.size(), 3);
  c.W.resize(V.size(), 22);
  for (size_t i = 0; i < V.size(); ++i) {
    c.V.row(i) = V[i].transpose();
    c.W.row(i) = W[i].transpose();
  }
  c.F.resize(F.size(), 3);
  for (size_t i = 0; i < F.size(); ++i) c.F.row(i) = F[i].transpose();
  return c;
}

}  // namespace geo_test
