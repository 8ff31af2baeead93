#pragma once
// Pictures of characters, rest or posed, side by side (front view, coloured by body part), as
// PNG: the dataset pictures of `meshret synth` and the demo's source / Copy / model frame.

#include <string>
#include <vector>

#include "geometry/character.h"
#include "geometry/mixamo_reduction.h"

namespace meshret::cli {

struct Panel {
  const geo::Character* character = nullptr;
  const geo::MixamoClip* clip = nullptr;  // null: the rest pose
  int frame = 0;
};

// One PNG of `height` pixels with the panels left to right at a common scale; "" or an error.
std::string render_panels(const std::string& path, const std::vector<Panel>& panels, int height = 480);

// DIR/pictures/characters.png (every character of a synthetic dataset in its rest pose) and
// DIR/pictures/contact.png (a contact clip of the first character at its middle contact frame,
// on it, and on the second character by Copy and by the ground truth). Returns the files written.
std::vector<std::string> write_dataset_pictures(const std::string& dir);

}  // namespace meshret::cli
