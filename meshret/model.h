#pragma once
// The MeshRet network (docs/DESIGN.md section 1, item 4).
//
//   Every PointNet is the released code's block PointNet (nn/block_pointnet.h).
//   DMI encoders (one per interaction group): a per-sensor PointNet pools each observation
//     sensor's pair features [d / |d|, |d| / h, emb(b_i), emb(b_j), l_i, l_j, phi_i, phi_j]
//     (4 + 8 + 8 + 4 = 24; the released code's unit direction and height-normalised distance);
//     a per-frame PointNet pools the group's observation sensors. -> H^f_A, one token a frame.
//   Geometry encoders (body, head, arms, legs): PointNets over a character's rest sensors
//     [(p - hips) / h, t, emb(b), l, phi] -> H^g, one token.
//   Motion encoder: an MLP over the source's 6-D rotations, one token a frame, with the root
//     rotation taken relative to the window's first frame (as released: the window's facing
//     does not matter).
//   With extra_inputs (the released code's): each frame's DMI token also gets NormMLPs of the
//     source's end-effector sensor velocities [E x 3] and of its relative root rotation [6].
//   Transformer encoder over [H^g_B, H^f_A(1..T)]; decoder over [H^g_A, Motion(Q_A)(1..T)] with
//   cross-attention under the alignment mask; its last T outputs go through a linear head:
//   Q^_B = head(.) ("absolute", the released code's) or Q_A + head(.) ("residual", whose head
//   starts scaled by 0.01 so that an untrained model is the Copy baseline). Either way the
//   root rotation of Q^_B is the source's, never predicted.
//
// Legend: B batch, T frames, J = 22 joints, S sensors, N = B T, K observation sensors of a
// group, P pairs per observation sensor.

#include <array>
#include <memory>

#include "meshret/dmi.h"
#include "meshret/model_config.h"
#include "nn/block_pointnet.h"
#include "nn/mlp.h"
#include "nn/transformer.h"

namespace meshret {

// The training recipe a checkpoint was made with; a checkpoint of another recipe cannot be
// loaded. 1: four interaction groups, the pooled DMI loss. 2: the released code's six groups and
// per-sample, per-group DMI loss (docs/DESIGN.md section 6). 3: the released pair features, output
// head, losses, per-frame discriminator and batches of independent samples.
inline constexpr int kRecipe = 3;
inline constexpr int kPairFeatures = 4;  // unit direction (3), distance / height
inline constexpr int kGeometryFeatures = 14;  // (p - hips) / h (3), t row-major (9), l, phi / 2 pi
inline constexpr int kGeometryPlaceFeatures = 12;  // the first of them: (p - hips) / h, t

// A character's rest sensors as geometry-encoder input: [S, 14].
template <typename Real>
Tensor<Real> geometry_features(const geo::Character& c, const SensorSet& s);

// The network's view of pair vectors d [N, K, P, 3] of a character of height h: [d / |d|, |d| / h]
// [N, K, P, 4] (data, no gradient; a zero vector has direction 0).
template <typename Real>
Tensor<Real> pair_features(const Tensor<Real>& d, double height);

// Q [B, T, J, 6] with each window's root rotation made relative to its first frame's: R_0^T R_t.
template <typename Real>
Tensor<Real> with_relative_root(const Tensor<Real>& q);

// A bone's place along its body part's chain (geo::body_part_of_joint): how many of its ancestors
// are in the same part. Hips 0, Spine 1, Spine1 2, Spine2 3; Neck 0, Head 1; Arm 0, ForeArm 1,
// Hand 2; UpLeg 0, Leg 1, Foot 2. (The released code counts the shoulder into the arm, so its
// arms start at 1: a constant offset, which the first layer's bias absorbs.)
int sensor_bone_place(int bone);

// The end-effector bones of the released code (hands, shins, head), and the sensors on them
// (indices into sensor_bones, one per sensor), valid or not: the sensors of the extra input.
bool is_end_effector_bone(int joint);
std::vector<int64_t> end_effector_input_sensors(const std::vector<int>& sensor_bones);

template <typename Real>
struct ModelInput {
  Tensor<Real> q_source;                       // [B, T, J, 6]
  std::array<Tensor<Real>, kGroups> d_source;  // [N, K, P, 4]: pair_features of the source
  const DmiPairs* pairs = nullptr;             // selected on the source; valid is M_src
  Tensor<Real> geometry_source, geometry_target;  // [B, S, 14]
  ag::Mask valid_source, valid_target;         // [B, S]
  // [B, T, E, 3]: the source's end_effector_input_sensors' velocities (losses.h,
  // end_effector_velocity_input); read only with extra_inputs.
  Tensor<Real> ee_velocity_source;
};

template <typename Real>
class MeshRetModel : public nn::Module<Real> {
 public:
  MeshRetModel(const ModelConfig& config, const std::vector<SensorCoord>& coords, ag::Rng& rng);
  // Q^_B [B, T, J, 6].
  Tensor<Real> forward(const ModelInput<Real>& in);
  const ModelConfig& config() const { return config_; }
  const DmiLayout& layout() const { return layout_; }
  // The sensors (indices into the coordinates) of the geometry encoders' regions: body, head, arms, legs.
  const std::array<std::vector<int64_t>, 4>& region_sensors() const { return region_sensors_; }
  // E: the sensors of the end-effector velocity input (read only with extra_inputs).
  int64_t end_effector_sensor_count() const { return ee_sensor_count_; }
  // Per sensor, the row of the embedding it reads: its bone, or with as_released its body part.
  const std::vector<int64_t>& embedding_rows() const { return embedding_row_; }
  // Per sensor, its coordinates as the network reads them, sensor_coordinate_width() each:
  // (l, phi / 2 pi), or with as_released (t, cos phi, sin phi), t = the bone's place along its
  // body part (sensor_bone_place) + l, as the released code's t runs along a joint group.
  const std::vector<double>& sensor_coordinates() const { return sensor_coordinates_; }
  int sensor_coordinate_width() const { return config_.as_released ? 3 : 2; }

 private:
  Tensor<Real> encode_dmi(const ModelInput<Real>& in, int64_t B, int64_t frames);
  Tensor<Real> encode_geometry(const Tensor<Real>& features, const ag::Mask& valid);

  ModelConfig config_;
  std::vector<SensorCoord> coords_;
  DmiLayout layout_;
  std::array<std::vector<int64_t>, 4> region_sensors_;  // body, head, arms, legs
  nn::Embedding<Real> bone_embedding_;
  std::vector<std::unique_ptr<nn::BlockPointNet<Real>>> dmi_sensor_, dmi_frame_, geometry_;
  nn::Linear<Real> dmi_proj_, geometry_proj_;
  nn::MLP<Real> motion_encoder_;
  nn::TransformerEncoder<Real> encoder_;
  nn::TransformerDecoder<Real> decoder_;
  nn::Linear<Real> head_;
  std::vector<int64_t> embedding_row_;       // per sensor
  std::vector<double> sensor_coordinates_;   // per sensor, sensor_coordinate_width() values
  nn::Dropout<Real> position_dropout_;       // with as_released: after the positional encoding
  int64_t ee_sensor_count_ = 0;                                              // E
  std::unique_ptr<nn::NormMLP<Real>> ee_velocity_input_, root_rotation_input_;  // with extra_inputs
};

}  // namespace meshret
