#pragma once
// The network's sizes, with named presets. `paper` is the configuration of the paper
// (DESIGN.md section 1); `small` and `tiny` are CPU presets for training here and for tests.

#include <cstdint>
#include <string>
#include <vector>

namespace meshret {

struct ModelConfig {
  std::string preset = "custom";
  int d_model = 256;  // transformer width
  int heads = 4;
  int ff = 256;  // transformer feed-forward width
  int encoder_layers = 8, decoder_layers = 8;
  double dropout = 0.1;
  int pointnet_depth = 6;      // layers of every PointNet
  int dmi_sensor_width = 256;  // per-sensor PointNet over an observation sensor's pairs
  int dmi_frame_width = 256;   // per-frame PointNet over a group's observation sensors
  int geometry_width = 256;    // geometry encoders (body, head, arms, legs)
  int bone_embedding = 8;
  int window = 30;                                       // T frames at 30 fps
  int pairs_per_part = 20;                               // L
  double dmi_scale = 10.0;                               // d enters the network as dmi_scale * d / height
  std::vector<int64_t> discriminator_channels{64, 128};  // temporal Conv1d stack widths

  // "paper", "small" or "tiny"; fails naming the preset otherwise.
  static ModelConfig from_preset(const std::string& name);
  static std::vector<std::string> preset_names() { return {"paper", "small", "tiny"}; }
  // "key=value key=value ..." of every field, for checkpoints and logs; from_description reads
  // it back (failing on an unknown key or a bad value).
  std::string describe() const;
  static ModelConfig from_description(const std::string& text);
};

}  // namespace meshret
