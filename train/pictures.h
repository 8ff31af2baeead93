#pragma once
// Pictures of characters, rest or posed, side by side (front view, coloured by body part: torso
// grey, head beige, left arm blue, right arm green, legs dark grey), as PNG: the dataset pictures
// of `meshret synth`, the demo's source / Copy / model / Copy+refine frame, the contact sheets of
// `meshret render`, tools/refine_picture.

#include <string>
#include <vector>

#include "geometry/character.h"
#include "formats/image.h"
#include "geometry/mixamo_clip.h"

namespace meshret::train {

struct Panel {
  const geo::Character* character = nullptr;
  const geo::MixamoClip* clip = nullptr;  // null: the rest pose
  int frame = 0;
  // Drawn above the figure, one line per '\n', in the bitmap font of formats/image.h (letters
  // as capitals; characters outside the font left blank). The panel widens to fit it.
  std::string label;
  // Paint red the arm triangles with a vertex inside the posed torso (penetration_percent's
  // test, meshret::penetrating_arm_vertices), drawn over the torso so that they show through it.
  bool mark_penetration = false;
  // Seen from the character's left (+X towards the viewer, the character facing left in the
  // picture) instead of from the front.
  bool side = false;
};

// The panels left to right at a common scale: the figures `height` pixels high, the labels in a
// band above them.
geo::Image draw_panels(const std::vector<Panel>& panels, int height = 480);
// The same as a PNG file; "" or an error.
std::string render_panels(const std::string& path, const std::vector<Panel>& panels, int height = 480);
// Rows of panels stacked top to bottom, at one scale, a column as wide as its widest panel in
// any row (so frames line up); draw_panels is the one-row case.
geo::Image draw_sheet(const std::vector<std::vector<Panel>>& rows, int height = 480);

// DIR/pictures/characters.png (every character of a synthetic dataset in its rest pose) and
// DIR/pictures/contact.png (a contact clip of the first character at its middle contact frame,
// on it, and on the second character by Copy and by the ground truth). Returns the files written.
std::vector<std::string> write_dataset_pictures(const std::string& dir);

}  // namespace meshret::train
