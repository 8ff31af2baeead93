#pragma once
// Evaluation of one retargeted clip: the metrics of docs/DESIGN.md section 5 for a source clip on a
// source character, its retargeted version on a target character and, when there is one, the
// ground truth on the target. Also loading and resampling of clips.

#include <optional>
#include <string>

#include "geometry/character.h"
#include "formats/joint_map.h"
#include "geometry/mixamo_clip.h"
#include "meshret/feet.h"
#include "meshret/metrics.h"
#include "meshret/prepared_character.h"

namespace meshret {

// geo::read_clip_file and geo::write_clip_file (formats/file_formats.h, where the format is
// chosen by the extension), failing with the file's message; the reader's warnings are appended
// to `warnings` when given.
geo::MixamoClip load_clip(const std::string& path, std::vector<std::string>* warnings = nullptr,
                          const geo::JointNameMap& joint_map = {});
void write_clip(const std::string& path, const geo::Character& target, const geo::MixamoClip& clip);
// Resamples to `fps` (slerp of rotations, linear root); exact every-k-th-frame where the rates divide.
geo::MixamoClip resample_clip(const geo::MixamoClip& clip, double fps);

// A character with its sensors.
struct Subject {
  const geo::Character* character = nullptr;
  const SensorSet* sensors = nullptr;
};
inline Subject subject_of(const PreparedCharacter& c) { return {&c.character, &c.sensors}; }

struct RetargetMetrics {
  double mse = NAN, mse_local = NAN;  // against the ground truth (NaN without one)
  // Root-relative MSE against Copy's result on the same target (local_shift): how far a method
  // moves the joints away from Copy. Where no ground truth exists (the validation split's
  // training characters) it stands in for the MSE cost, since Mixamo's ground truth is Copy-like.
  // NaN where there is no Copy result to compare with (a peer's file).
  double shift_local = NAN;
  double contact = 0;                 // the paper's contact metric (paper_contact_error)
  int64_t contact_pairs = 0;          // its close pairs
  double contact_2r = 0;              // "contact 2R" (contact_error with the arm radii)
  double contact_2r_height = 0;       // the same, height-normalised
  int64_t contact_2r_pairs = 0;
  double penetration = 0;         // % on the target
  double source_penetration = 0;  // % of the source clip on the source character
  // The feet (meshret/feet.h): skating in target heights per second while the source's foot is
  // planted, per foot and over both; floor penetration in target heights.
  double foot_skating = 0;
  std::array<double, kFeet> foot_skating_per_foot{};  // left, right
  double floor_penetration = 0;
  int64_t foot_contact_frames = 0;  // (foot, frame) entries where the source's foot is planted
};

// `source` plays on the source character's skeleton (an input), `result` on the target's;
// `ground_truth` on its own offsets.
// The source's own penetration depends only on the source: pass it when it is known already.
RetargetMetrics evaluate_retarget(const Subject& source_subject, const Subject& target_subject,
                                  const geo::MixamoClip& source, const geo::MixamoClip& result,
                                  const geo::MixamoClip* ground_truth, int pairs_per_part = 20,
                                  std::optional<double> source_penetration = std::nullopt);

// mse_local between two clips played on one character's skeleton (their root translations do
// not matter): both are posed by forward kinematics on `character`.
double local_shift(const geo::Character& character, const geo::MixamoClip& a, const geo::MixamoClip& b);

}  // namespace meshret
