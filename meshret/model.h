#pragma once
// The MeshRet network (DESIGN.md section 1, item 4).
//
//   DMI encoders (one per interaction group): a per-sensor PointNet max-pools each observation
//     sensor's pair features [d, emb(b_i), emb(b_j), l_i, l_j, phi_i, phi_j] (3 + 8 + 8 + 4 = 23);
//     a per-frame PointNet max-pools the group's observation sensors. -> H^f_A, one token a frame.
//   Geometry encoders (body, head, arms, legs): PointNets over a character's rest sensors
//     [(p - hips) / h, t, emb(b), l, phi] -> H^g, one token.
//   Motion encoder: an MLP over the source's 6-D rotations, one token a frame.
//   Transformer encoder over [H^g_B, H^f_A(1..T)]; decoder over [H^g_A, Motion(Q_A)(1..T)] with
//   cross-attention under the alignment mask; its last T outputs, through a linear head, are
//   added to the source rotations: Q^_B = Q_A + head(.). (The residual form is this project's
//   choice: an untrained model starts as the Copy baseline.)
//
// Legend: B batch, T frames, J = 22 joints, S sensors, N = B T, K observation sensors of a
// group, P pairs per observation sensor.

#include <array>
#include <memory>

#include "meshret/dmi.h"
#include "meshret/model_config.h"
#include "nn/mlp.h"
#include "nn/transformer.h"

namespace meshret {

// The training recipe a checkpoint was made with; a checkpoint of another recipe cannot be
// loaded. 1: four interaction groups, the pooled DMI loss. 2: the released code's six groups and
// per-sample, per-group DMI loss (DESIGN.md section 6).
inline constexpr int kRecipe = 2;
inline constexpr int kGeometryFeatures = 14;  // (p - hips) / h (3), t row-major (9), l, phi / 2 pi

// A character's rest sensors as geometry-encoder input: [S, 14].
template <typename T>
Tensor<T> geometry_features(const geo::Character& c, const SensorSet& s);

template <typename T>
struct ModelInput {
  Tensor<T> q_source;                          // [B, T, J, 6]
  std::array<Tensor<T>, kGroups> d_source;     // [N, K, P, 3]: dmi_scale * d / height of the source
  const DmiPairs* pairs = nullptr;             // selected on the source; valid is M_src
  Tensor<T> geometry_source, geometry_target;  // [B, S, 14]
  ag::Mask valid_source, valid_target;         // [B, S]
};

template <typename T>
class MeshRetModel : public nn::Module<T> {
 public:
  MeshRetModel(const ModelConfig& config, const std::vector<SensorCoord>& coords, ag::Rng& rng);
  // Q^_B [B, T, J, 6].
  Tensor<T> forward(const ModelInput<T>& in);
  const ModelConfig& config() const { return config_; }
  const DmiLayout& layout() const { return layout_; }

 private:
  Tensor<T> encode_dmi(const ModelInput<T>& in, int64_t B, int64_t frames);
  Tensor<T> encode_geometry(const Tensor<T>& features, const ag::Mask& valid);

  ModelConfig config_;
  std::vector<SensorCoord> coords_;
  DmiLayout layout_;
  std::array<std::vector<int64_t>, 4> region_sensors_;  // body, head, arms, legs
  nn::Embedding<T> bone_embedding_;
  std::vector<std::unique_ptr<nn::PointNet<T>>> dmi_sensor_, dmi_frame_, geometry_;
  nn::Linear<T> dmi_proj_, geometry_proj_;
  nn::MLP<T> motion_encoder_;
  nn::TransformerEncoder<T> encoder_;
  nn::TransformerDecoder<T> decoder_;
  nn::Linear<T> head_;
};

}  // namespace meshret
