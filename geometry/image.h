// Pictures: an RGB image, a PNG writer (zlib), and an orthographic front-view rasteriser of
// triangle meshes (flat shading, z-buffer), for the pictures of `meshret synth` and the demo.
//
// Legend: V vertices, F triangles.  V  V x 3 (cm, Y up, the character facing +Z),  F  F x 3.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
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
// angle to a light from the upper left front.
void draw_mesh(Image& image, const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const View& view,
               const std::vector<std::array<uint8_t, 3>>& colors);

}  // namespace geo
