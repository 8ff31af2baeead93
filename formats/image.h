// Pictures: an RGB image, a PNG writer (zlib), an orthographic front-view rasteriser of
// triangle meshes (flat shading, z-buffer), lines and rectangles for plots and a small bitmap
// font for labels, for the pictures of `meshret synth`, the demo, `meshret render`, the training
// loss plot and tools/refine_picture.
//
// Legend: V vertices, F triangles.  V  V x 3 (cm, Y up, the character facing +Z),  F  F x 3.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace geo {

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3, row-major from the top
  std::vector<float> depth;  // z-buffer of the rasteriser
  Image(int w, int h, std::array<uint8_t, 3> background = {255, 255, 255});
};

// Writes atomically (temporary file, then rename). Returns "" or an error naming the file.
std::string write_png(const std::string& path, const Image& image);

// Seen from the front (+Z towards the viewer): pixel x = V.x * scale + x0, y = y0 - V.y * scale.
struct View {
  double scale = 2;  // pixels per cm
  double x0 = 0, y0 = 0;
};

// Draws the triangles, each in colors[f] (or colors[0] when there is one colour), shaded by the
// angle to a light from the upper left front. depth_test false draws them over whatever is there
// and leaves the z-buffer as it was: an overlay that shows hidden faces (an arm inside the belly)
// through the surface in front of them.
void draw_mesh(Image& image, const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const View& view,
               const std::vector<std::array<uint8_t, 3>>& colors, bool depth_test = true);

// Plain 2-D drawing for plots (pixels outside the image are clipped; the z-buffer is not
// touched): a straight line through the centres of the pixels from (x0, y0) to (x1, y1), one
// pixel wide; a filled rectangle [x, x + w) x [y, y + h); and a copy of `src` with its top-left
// corner at (x, y).
void draw_line(Image& image, double x0, double y0, double x1, double y1, std::array<uint8_t, 3> colour);
void fill_rect(Image& image, int x, int y, int w, int h, std::array<uint8_t, 3> colour);
void paste(Image& image, const Image& src, int x, int y);

// Text in a 5 x 7 pixel bitmap font, each font pixel drawn as a scale x scale block. A glyph
// advances kGlyphAdvance * scale pixels (its 5 columns and one of spacing); a line is
// kGlyphHeight * scale pixels high. The font has A-Z, 0-9, the space and + - . , % _ / : ( ) = < >
// ! ? * # |; lower-case letters are drawn as their capitals. Any other character is left blank
// (it still advances, so the rest of the text keeps its place): a label never fails on a name,
// and font_has says which characters are drawn.
inline constexpr int kGlyphWidth = 5, kGlyphHeight = 7, kGlyphAdvance = 6;
bool font_has(char c);
// Width in pixels of `text` at `scale` (without the spacing column after the last glyph); 0 for "".
int text_width(std::string_view text, int scale = 1);
// Draws `text` on one line with the top-left corner of its first glyph at pixel (x, y), in
// `colour`; pixels outside the image are clipped; the z-buffer is not touched. Returns
// text_width(text, scale).
int draw_text(Image& image, int x, int y, std::string_view text, int scale = 1,
              std::array<uint8_t, 3> colour = {0, 0, 0});

}  // namespace geo
