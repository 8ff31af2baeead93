#pragma once
// The network's sizes, with named presets. `paper` is the configuration of the paper
// (docs/DESIGN.md section 1); `small` and `tiny` are CPU presets for training here and for tests.

#include <cstdint>
#include <string>
#include <vector>

namespace meshret {

struct ModelConfig {
  std::string preset = "custom";
  int d_model = 256;  // transformer width
  int heads = 4;
  int ff = 1024;  // transformer feed-forward width
  std::string activation = "gelu";  // of the transformer's feed-forward layers: gelu (the released code's) or relu
  int encoder_layers = 8, decoder_layers = 8;
  double dropout = 0.1;
  // Block widths of the PointNets (nn/block_pointnet.h), the released code's: the per-sensor net
  // over an observation sensor's pairs (its output is its last width), the per-frame net over a
  // group's observation sensors and the geometry nets (body, head, arms, legs), both to d_model.
  std::vector<int64_t> dmi_sensor_widths{8, 8, 8, 16};
  std::vector<int64_t> dmi_frame_widths{32, 64, 128, 256};
  std::vector<int64_t> geometry_widths{32, 64, 128, 256};
  int bone_embedding = 8;
  int window = 30;                                       // T frames at 30 fps
  int pairs_per_part = 20;                               // L
  // The output head: "residual" (the default: Q_A + a linear layer scaled by 0.01 at the start,
  // so an untrained model is Copy) or "absolute" (the released code's: a linear layer gives the
  // rotations). Either way the root rotation is copied from the source, never predicted. Measured
  // on the real data (docs/RESULTS.md): after 30 minutes of `small` training the
  // absolute head is still 13x Copy's MSE, the residual one 1.5x; the released code trains 180,000
  // GPU steps, not a few hundred.
  std::string head = "residual";
  std::vector<int64_t> discriminator_channels{16, 32, 64, 64};  // per-frame Conv1d stack widths (the released)
  // The released code's extra encoder inputs: MLPs of the source's end-effector sensor velocities
  // and of its root rotation (relative to the window's first frame), added to each frame's DMI
  // token. On in `paper`; off in `small` and `tiny`, whose measured recipe predates them, and in
  // checkpoints whose description does not name them.
  bool extra_inputs = false;
  // The released network where this one departs from it (docs/DESIGN.md section 8, "The
  // `paper` preset as released"): the decoder's cross-attention mask (frame t sees memory token
  // t only, token 0 sees all), dropout after the positional encoding, the sensor coordinates
  // (t along the body part, cos phi, sin phi), embeddings per body part instead of per bone,
  // and the PointNets' norm with the unbiased variance. On in `paper`; off in `small` and
  // `tiny`, whose measured recipes and shipped weights predate it, and in checkpoints whose
  // description does not name it.
  bool as_released = false;

  // "paper", "small" or "tiny"; fails naming the preset otherwise.
  static ModelConfig from_preset(const std::string& name);
  static std::vector<std::string> preset_names() { return {"paper", "small", "tiny"}; }
  // "key=value key=value ..." of every field, for checkpoints and logs; from_description reads
  // it back (failing on an unknown key or a bad value). Older descriptions' recompute_dmi is
  // read and ignored: the DMI encoders now always recompute their per-sensor nets (model.cpp).
  std::string describe() const;
  static ModelConfig from_description(const std::string& text);
  // Fails naming the field when head or activation is not one of the known values.
  void check() const;
};

}  // namespace meshret
