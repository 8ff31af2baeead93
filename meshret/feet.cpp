// Foot contacts, foot skating and floor penetration (see feet.h).
#include "meshret/feet.h"

#include <cmath>

#include "autograd/tensor.h"
#include "geometry/skinning.h"

namespace meshret {

namespace {
constexpr int kFootJoints[kFeet] = {geo::LeftFoot, geo::RightFoot};
}  // namespace

std::vector<int> foot_vertices(const geo::Character& c, int foot) {
  AG_CHECK(foot >= 0 && foot < kFeet, "foot_vertices: foot ", foot, " (0 left, 1 right)");
  std::vector<int> out;
  for (int v = 0; v < c.vertex_count(); ++v)
    if (c.vertex_segment[v] == kFootJoints[foot]) out.push_back(v);
  return out;
}

FootTrack foot_track(const geo::Character& c, const geo::Matrix3dList& R, const Eigen::MatrixX3d& P,
                     double frame_time) {
  const int T = int(P.rows() / geo::kMixamoJoints);
  AG_CHECK(T > 0 && P.rows() == int64_t(T) * geo::kMixamoJoints && R.size() == size_t(P.rows()), "foot_track: ", R.size(),
           " rotations and ", P.rows(), " positions (expected T*22 of each)");
  AG_CHECK(frame_time > 0, "foot_track: frame time ", frame_time);
  FootTrack out;
  out.height = c.height;
  for (int f = 0; f < kFeet; ++f) {
    const std::vector<int> feet = foot_vertices(c, f);
    AG_CHECK(!feet.empty(), "foot_track: character ", c.name, " has no vertex on its ",
             f == 0 ? "left" : "right", " foot");
    Eigen::MatrixX3d V(feet.size(), 3);
    Eigen::MatrixXd W(feet.size(), c.W.cols());
    for (size_t k = 0; k < feet.size(); ++k) V.row(k) = c.V.row(feet[k]), W.row(k) = c.W.row(feet[k]);
    const Eigen::MatrixXd M = geo::lbs_matrix(V, W);
    std::vector<Eigen::MatrixX3d> posed(static_cast<size_t>(T));
    for (int t = 0; t < T; ++t) posed[t] = M * geo::lbs_transforms(c.rest_joints, R, P, t);
    out.lowest[f].resize(T);
    out.speed[f].resize(std::max(0, T - 1));
    for (int t = 0; t < T; ++t) {
      Eigen::Index low = 0;
      out.lowest[f][t] = posed[t].col(1).minCoeff(&low) - c.floor_y;
      if (t + 1 < T) {
        const Eigen::RowVector3d step = posed[t + 1].row(low) - posed[t].row(low);
        out.speed[f][t] = std::hypot(step.x(), step.z()) / frame_time;
      }
    }
  }
  return out;
}

FootTrack foot_track(const geo::Character& c, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root,
                     double frame_time) {
  AG_CHECK(Q.rows() == root.rows() * geo::kMixamoJoints, "foot_track: ", Q.rows(), " rotations for ", root.rows(),
           " frames of 22 joints");
  geo::Matrix3dList R;
  Eigen::MatrixX3d P;
  geo::forward_kinematics(c.skeleton, Q, root, R, P);
  return foot_track(c, R, P, frame_time);
}

std::array<std::vector<uint8_t>, kFeet> foot_contacts(const FootTrack& s, const FootContactOptions& o) {
  std::array<std::vector<uint8_t>, kFeet> out;
  for (int f = 0; f < kFeet; ++f) {
    out[f].resize(size_t(s.speed[f].size()));
    for (Eigen::Index t = 0; t < s.speed[f].size(); ++t)
      out[f][t] = s.lowest[f][t] < o.height_band * s.height && s.speed[f][t] < o.speed_limit * s.height;
  }
  return out;
}

FootMetrics foot_metrics(const FootTrack& source, const FootTrack& target, const FootContactOptions& o) {
  AG_CHECK(source.frames() == target.frames(), "foot_metrics: the source has ", source.frames(),
           " frames, the target ", target.frames());
  AG_CHECK(target.height > 0, "foot_metrics: the target's height is ", target.height);
  const std::array<std::vector<uint8_t>, kFeet> contact = foot_contacts(source, o);
  FootMetrics m;
  double all = 0, below = 0;
  for (int f = 0; f < kFeet; ++f) {
    double sum = 0;
    int64_t n = 0;
    for (size_t t = 0; t < contact[f].size(); ++t)
      if (contact[f][t]) sum += target.speed[f][Eigen::Index(t)], ++n;
    m.skating_per_foot[f] = n ? sum / double(n) / target.height : 0;
    all += sum;
    m.contact_frames += n;
    below += (-target.lowest[f].array()).max(0.0).sum();
  }
  m.skating = m.contact_frames ? all / double(m.contact_frames) / target.height : 0;
  m.floor_penetration = below / double(kFeet * target.frames()) / target.height;
  return m;
}

}  // namespace meshret
