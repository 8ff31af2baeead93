#pragma once
// A character ready for the method: the loaded character with what every part of MeshRet needs
// from it once, computed together so that they always belong to the same body: its sensors
// (meshret/sensors.h), its rig (posing), and the geometry encoder's input. Training, retargeting,
// evaluation and the benchmarks all take this one bundle.

#include <string>

#include "geometry/character.h"
#include "meshret/posing.h"
#include "meshret/sensors.h"

namespace meshret {

struct PreparedCharacter {
  std::string name, file;
  geo::Character character;
  SensorSet sensors;
  Rig<float> rig;
  Tensor<float> geometry;  // [S, 14] geometry-encoder input
};

// The character ready for the method; fails naming `file` when no arm sensor is valid.
PreparedCharacter prepare_character(const geo::Character& character, const std::string& name, const std::string& file);

// 6-D rotations [T, 22, 6] of a clip's local rotations.
Tensor<float> clip_rot6d(const geo::MixamoClip& clip);

}  // namespace meshret
