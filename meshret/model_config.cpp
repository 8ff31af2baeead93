#include "meshret/model_config.h"

#include <sstream>

#include "autograd/check.h"

namespace meshret {

ModelConfig ModelConfig::from_preset(const std::string& name) {
  ModelConfig c;  // the defaults are the paper's
  c.preset = name;
  if (name == "paper") return c;
  if (name == "small") {
    c.d_model = 128, c.heads = 4, c.ff = 256, c.encoder_layers = 3, c.decoder_layers = 3;
    c.pointnet_depth = 3, c.dmi_sensor_width = 64, c.dmi_frame_width = 128, c.geometry_width = 64;
    c.pairs_per_part = 10;
    return c;
  }
  if (name == "tiny") {
    c.d_model = 32, c.heads = 2, c.ff = 64, c.encoder_layers = 1, c.decoder_layers = 1, c.dropout = 0.0;
    c.pointnet_depth = 2, c.dmi_sensor_width = 16, c.dmi_frame_width = 32, c.geometry_width = 16;
    c.window = 8, c.pairs_per_part = 4;
    return c;
  }
  ag::fail("unknown model preset '", name, "' (expected paper, small or tiny)");
}

std::string ModelConfig::describe() const {
  std::ostringstream os;
  os << "preset=" << preset << " d_model=" << d_model << " heads=" << heads << " ff=" << ff
     << " encoder_layers=" << encoder_layers << " decoder_layers=" << decoder_layers << " dropout=" << dropout
     << " pointnet_depth=" << pointnet_depth << " dmi_sensor_width=" << dmi_sensor_width
     << " dmi_frame_width=" << dmi_frame_width << " geometry_width=" << geometry_width
     << " bone_embedding=" << bone_embedding << " window=" << window << " pairs_per_part=" << pairs_per_part
     << " dmi_scale=" << dmi_scale;
  return os.str();
}

}  // namespace meshret
