#pragma once
// Feet on the ground: where each foot touches the floor, and the two foot metrics, foot skating
// (a planted foot that slides) and floor penetration (a foot below the floor). Plain Eigen, no
// gradient; the refinement's differentiable foot term is in meshret/foot_term.h.
//
// Definitions (docs/METRICS.md, "The metrics"):
// - A foot is the mesh of its segment (LeftFoot or RightFoot after the toe bases are merged in:
//   vertex_segment). Per frame its contact point is its lowest posed vertex.
// - The floor is the character's rest floor, floor_y (its lowest rest vertex: the project's
//   characters stand on y = 0 in the rest pose), not the lowest foot height over the clip, which
//   would hide a foot that sinks for the whole clip.
// - The foot's speed at frame t is the horizontal (x, z) displacement of frame t's lowest vertex
//   (the same vertex) from t to t + 1, over the frame time: a planted foot's touching point stays
//   put even while the foot rolls about it.
// - The source's foot is in contact at t (0 <= t < T - 1) when its lowest vertex is within
//   height_band x h_A of the source's floor and its speed is below speed_limit x h_A per second.
// - Foot skating, per foot: the mean over the source's contact frames of the target's speed at
//   those frames over h_B, in heights per second; 0 when the source's foot never touches.
// - Floor penetration: the mean over frames and both feet of max(0, floor - lowest vertex) / h_B.
//
// Legend: T frames, J = 22 joints, F = 2 feet (0 left, 1 right).

#include <array>
#include <vector>

#include "geometry/character.h"
#include "geometry/forward_kinematics.h"

namespace meshret {

constexpr int kFeet = 2;

struct FootContactOptions {
  // Chosen on the real Mousey and Ortiz clips (tools/foot_survey, docs/METRICS.md, "Where the
  // foot thresholds come from"): their feet meet the floor within about a centimetre of it (the
  // lowest foot vertex's 5th to 50th percentiles per clip lie between -1.1 and +1.4 cm), and
  // 0.02 h is 2.7 cm on Mousey, 3.7 on Ortiz. Within that band the speeds run on without a gap
  // (33 % below 0.01 h/s, 60 % below 0.05, 71 % below 0.1, 12 % above 0.5: dancers pivot and
  // slide), so 0.1 h/s (13 and 19 cm/s) keeps the slow pivots and leaves out the steps in passing.
  double height_band = 0.02;  // x h
  double speed_limit = 0.1;   // x h per second
};

// The feet of one clip on one character: per foot and frame, the lowest vertex's height above
// the floor (negative below it) and its horizontal speed to the next frame.
struct FootTrack {
  double height = 0;  // the character's
  std::array<Eigen::VectorXd, kFeet> lowest;  // T: cm above the floor
  std::array<Eigen::VectorXd, kFeet> speed;   // T - 1: cm per second
  int frames() const { return int(lowest[0].size()); }
};

// The foot vertices of a character (rows of c.V): foot f's segment.
std::vector<int> foot_vertices(const geo::Character& c, int foot);

// Q: T*J x 4 local rotations, root T x 3, played on the character's skeleton.
FootTrack foot_track(const geo::Character& c, const Eigen::MatrixX4d& Q, const Eigen::MatrixX3d& root,
                     double frame_time);
// The same from world rotations R (T*J) and joint positions P (T*J x 3), as forward_kinematics gives them.
FootTrack foot_track(const geo::Character& c, const geo::Matrix3dList& R, const Eigen::MatrixX3d& P,
                     double frame_time);

// Per foot, T - 1 flags: the source's foot in contact at frame t (see above).
std::array<std::vector<uint8_t>, kFeet> foot_contacts(const FootTrack& source, const FootContactOptions& options = {});

struct FootMetrics {
  std::array<double, kFeet> skating_per_foot{};  // heights per second
  double skating = 0;                            // over both feet's contact frames together
  double floor_penetration = 0;                  // heights
  int64_t contact_frames = 0;                    // (foot, frame) entries in contact, both feet
};
// The source's contacts against the target's track (the same number of frames).
FootMetrics foot_metrics(const FootTrack& source, const FootTrack& target, const FootContactOptions& options = {});

}  // namespace meshret
