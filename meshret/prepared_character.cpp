#include "meshret/prepared_character.h"

#include "meshret/model.h"

namespace meshret {

PreparedCharacter prepare_character(const geo::Character& character, const std::string& name, const std::string& file) {
  PreparedCharacter c;
  c.file = file;
  c.name = name;
  c.character = character;
  c.sensors = derive_sensors(c.character);
  AG_CHECK(c.sensors.arm_radius > 0, file, ": no valid arm sensor");
  c.rig = make_rig<float>(c.character, c.sensors);
  c.geometry = geometry_features<float>(c.character, c.sensors);
  return c;
}

Tensor<float> clip_rot6d(const geo::MixamoClip& clip) {
  const int64_t T = clip.frame_count();
  const Tensor<float> R = quaternions_to_matrices<float>(clip.Q, {T, kJoints});
  ag::NoGradGuard no_grad;
  return matrix_to_rot6d(R);
}

}  // namespace meshret
