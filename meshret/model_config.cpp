#include "meshret/model_config.h"

#include <sstream>

#include "autograd/check.h"

namespace meshret {

namespace {
std::string list(const std::vector<int64_t>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
  return s;
}
std::vector<int64_t> parse_list(const std::string& text) {
  std::vector<int64_t> out;
  std::istringstream in(text);
  std::string v;
  while (std::getline(in, v, ',')) out.push_back(std::stoll(v));
  AG_CHECK(!out.empty(), "model configuration: an empty list");
  return out;
}
}  // namespace

ModelConfig ModelConfig::from_preset(const std::string& name) {
  ModelConfig c;  // the defaults are the paper's, but for extra_inputs and as_released (off, as older checkpoints were made)
  c.preset = name;
  if (name == "paper") {
    c.extra_inputs = true;
    c.as_released = true;
    return c;
  }
  if (name == "small") {
    c.d_model = 128, c.heads = 4, c.ff = 512, c.encoder_layers = 3, c.decoder_layers = 3;
    c.dmi_frame_widths = {16, 32, 64, 128}, c.geometry_widths = {16, 32, 64, 128};
    c.pairs_per_part = 10;
    return c;
  }
  if (name == "tiny") {
    c.d_model = 32, c.heads = 2, c.ff = 64, c.encoder_layers = 1, c.decoder_layers = 1, c.dropout = 0.0;
    c.dmi_sensor_widths = {4, 8}, c.dmi_frame_widths = {8, 16}, c.geometry_widths = {8, 16};
    c.window = 8, c.pairs_per_part = 4, c.discriminator_channels = {8, 16};
    return c;
  }
  ag::fail("unknown model preset '", name, "' (expected paper, small or tiny)");
}

std::string ModelConfig::describe() const {
  std::ostringstream os;
  os << "preset=" << preset << " d_model=" << d_model << " heads=" << heads << " ff=" << ff << " activation=" << activation
     << " encoder_layers=" << encoder_layers << " decoder_layers=" << decoder_layers << " dropout=" << dropout
     << " dmi_sensor_widths=" << list(dmi_sensor_widths) << " dmi_frame_widths=" << list(dmi_frame_widths)
     << " geometry_widths=" << list(geometry_widths) << " bone_embedding=" << bone_embedding << " window=" << window << " pairs_per_part=" << pairs_per_part
     << " head=" << head << " discriminator_channels=" << list(discriminator_channels)
     << " extra_inputs=" << (extra_inputs ? 1 : 0) << " as_released=" << (as_released ? 1 : 0);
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
      else if (key == "dmi_sensor_widths")
        c.dmi_sensor_widths = parse_list(value);
      else if (key == "dmi_frame_widths")
        c.dmi_frame_widths = parse_list(value);
      else if (key == "geometry_widths")
        c.geometry_widths = parse_list(value);
      else if (key == "bone_embedding")
        c.bone_embedding = std::stoi(value);
      else if (key == "window")
        c.window = std::stoi(value);
      else if (key == "pairs_per_part")
        c.pairs_per_part = std::stoi(value);
      else if (key == "activation")
        c.activation = value;
      else if (key == "head")
        c.head = value;
      else if (key == "discriminator_channels")
        c.discriminator_channels = parse_list(value);
      else if (key == "recompute_dmi") {
        AG_CHECK(value == "0" || value == "1", "model configuration: recompute_dmi=", value, " (expected 0 or 1)");
      } else if (key == "extra_inputs") {
        AG_CHECK(value == "0" || value == "1", "model configuration: extra_inputs=", value, " (expected 0 or 1)");
        c.extra_inputs = value == "1";
      } else if (key == "as_released") {
        AG_CHECK(value == "0" || value == "1", "model configuration: as_released=", value, " (expected 0 or 1)");
        c.as_released = value == "1";
      }
      else
        ag::fail("model configuration: unknown key '", key, "'");
    } catch (const std::logic_error&) {
      ag::fail("model configuration: bad value '", value, "' for ", key);
    }
  }
  c.check();
  return c;
}

void ModelConfig::check() const {
  AG_CHECK(head == "absolute" || head == "residual", "model configuration: head '", head,
           "' (expected absolute or residual)");
  AG_CHECK(activation == "gelu" || activation == "relu", "model configuration: activation '", activation,
           "' (expected gelu or relu)");
}

}  // namespace meshret
