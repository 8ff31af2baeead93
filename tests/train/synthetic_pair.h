#pragma once
// Small generated characters and the synthetic hands-on-belly clip, for tests that need a thin
// performer and an obese target (whose belly Copy's hands sink into).

#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "synth/character_generator.h"
#include "synth/motion_generator.h"
#include "synth/surface_anchor.h"
#include "train/dataset.h"

namespace meshret_test {

using namespace meshret;

inline PreparedCharacter generated(synth::BodyType type, uint64_t seed, const std::string& name) {
  synth::CharacterBuildOptions o;
  o.target_triangles = 5000;  // small meshes keep the test fast (seeds as tests/synth use)
  const synth::GeneratedCharacter g = synth::generate_character(synth::random_character_params(seed, type, name), o);
  REQUIRE_MESSAGE(g.ok(), g.error);
  const std::string path = (std::filesystem::path(MESHRET_TEST_TMP) / (name + ".npz")).string();
  REQUIRE(synth::write_character_npz(path, g.character).empty());
  return data::load_character(path);
}

// The synthetic hands-on-belly clip (seed 3) of `seconds` performed by `performer`.
inline geo::MixamoClip hands_on_belly(const PreparedCharacter& performer, double seconds) {
  synth::ClipSpec spec;
  spec.name = "hands_on_belly";
  spec.kind = synth::ClipKind::HandsOnBelly;
  spec.seed = 3;
  spec.duration = seconds;
  const synth::AnchorRig rig(performer.character);
  const synth::Clip performed = synth::perform_clip(spec, rig);
  REQUIRE(performed.reached);
  geo::MixamoClip clip;
  clip.skeleton = performer.character.skeleton;
  clip.Q = performed.Q;
  clip.root = performed.root;
  return clip;
}

}  // namespace meshret_test
