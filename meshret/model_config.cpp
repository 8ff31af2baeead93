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
    c.window = 8, c.pairs_per_part = 4, c.discriminator_channels = {16, 32};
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
     << " dmi_scale=" << dmi_scale << " discriminator_channels=";
  for (size_t i = 0; i < discriminator_channels.size(); ++i) os << (i ? "," : "") << discriminator_channels[i];
  return os.str();
}

ModelConfig ModelConfig::from_description(const std::string& text) {
  ModelConfig c;
  std::istringstream in(text);
  std::string item;
  while (in >> item) {
    const size_t eq = item.find('=');
    AG_CHECK(eq != std::string::npos, "model configuration: '", item, "' is not key=value");
    const std::string key = item.substr(0, eq), value = item.substr(eq + 1);
    try {
      if (key == "preset")
        c.preset = value;
      else if (key == "d_model")
        c.d_model = std::stoi(value);
      else if (key == "heads")
        c.heads = std::stoi(value);
      else if (key == "ff")
        c.ff = std::stoi(value);
      else if (key == "encoder_layers")
        c.encoder_layers = std::stoi(value);
      else if (key == "decoder_layers")
        c.decoder_layers = std::stoi(value);
      else if (key == "dropout")
        c.dropout = std::stod(value);
      else if (key == "pointnet_depth")
        c.pointnet_depth = std::stoi(value);
      else if (key == "dmi_sensor_width")
        c.dmi_sensor_width = std::stoi(value);
      else if (key == "dmi_frame_width")
        c.dmi_frame_width = std::stoi(value);
      else if (key == "geometry_width")
        c.geometry_width = std::stoi(value);
      else if (key == "bone_embedding")
        c.bone_embedding = std::stoi(value);
      else if (key == "window")
        c.window = std::stoi(value);
      else if (key == "pairs_per_part")
        c.pairs_per_part = std::stoi(value);
      else if (key == "dmi_scale")
        c.dmi_scale = std::stod(value);
      else if (key == "discriminator_channels") {
        c.discriminator_channels.clear();
        std::istringstream list(value);
        std::string v;
        while (std::getline(list, v, ',')) c.discriminator_channels.push_back(std::stoll(v));
      } else {
        ag::fail("model configuration: unknown key '", key, "'");
      }
    } catch (const std::logic_error&) {
      ag::fail("model configuration: bad value '", value, "' for ", key);
    }
  }
  return c;
}

}  // namespace meshret
