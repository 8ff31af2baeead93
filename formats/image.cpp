#include "formats/image.h"

#include "files/atomic_file.h"

#include <zlib.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <limits>

namespace geo {

Image::Image(int w, int h, std::array<uint8_t, 3> background)
    : width(w), height(h), rgb(size_t(w) * h * 3), depth(size_t(w) * h, -std::numeric_limits<float>::infinity()) {
  for (size_t i = 0; i < size_t(w) * h; ++i)
    for (int k = 0; k < 3; ++k) rgb[i * 3 + k] = background[k];
}

namespace {

void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(uint8_t(v >> s));
}

void chunk(std::vector<uint8_t>& out, const char* type, const std::vector<uint8_t>& data) {
  put_u32(out, uint32_t(data.size()));
  const size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  put_u32(out, uint32_t(crc32(0, out.data() + start, uInt(out.size() - start))));
}

}  // namespace

std::string write_png(const std::string& path, const Image& image) {
  if (image.width <= 0 || image.height <= 0) return path + ": an empty image";
  // Scanlines with filter byte 0 (none), deflated.
  std::vector<uint8_t> raw;
  raw.reserve(size_t(image.height) * (image.width * 3 + 1));
  for (int y = 0; y < image.height; ++y) {
    raw.push_back(0);
    raw.insert(raw.end(), image.rgb.begin() + size_t(y) * image.width * 3,
               image.rgb.begin() + size_t(y + 1) * image.width * 3);
  }
  uLongf packed_size = compressBound(uLong(raw.size()));
  std::vector<uint8_t> packed(packed_size);
  if (compress2(packed.data(), &packed_size, raw.data(), uLong(raw.size()), 6) != Z_OK)
    return path + ": compression failed";
  packed.resize(packed_size);
  std::vector<uint8_t> png{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<uint8_t> header;
  put_u32(header, uint32_t(image.width));
  put_u32(header, uint32_t(image.height));
  header.insert(header.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, no filter, no interlace
  chunk(png, "IHDR", header);
  chunk(png, "IDAT", packed);
  chunk(png, "IEND", {});
  return files::write_file_atomically(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

void draw_mesh(Image& image, const Eigen::MatrixX3d& V, const Eigen::MatrixX3i& F, const View& view,
               const std::vector<std::array<uint8_t, 3>>& colors, bool depth_test) {
  const Eigen::Vector3d light = Eigen::Vector3d(-0.4, 0.6, 1.0).normalized();
  for (int f = 0; f < F.rows(); ++f) {
    Eigen::Vector3d p[3];
    double sx[3], sy[3];
    for (int k = 0; k < 3; ++k) {
      p[k] = V.row(F(f, k)).transpose();
      sx[k] = p[k].x() * view.scale + view.x0;
      sy[k] = view.y0 - p[k].y() * view.scale;
    }
    const Eigen::Vector3d n = (p[1] - p[0]).cross(p[2] - p[0]);
    if (n.norm() == 0) continue;
    const double shade = 0.3 + 0.7 * std::abs(n.normalized().dot(light));
    const std::array<uint8_t, 3>& c = colors.size() == size_t(F.rows()) ? colors[f] : colors[0];
    const double area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0]);
    if (std::abs(area) < 1e-12) continue;
    const int xa = std::max(0, int(std::floor(std::min({sx[0], sx[1], sx[2]})))),
              xb = std::min(image.width - 1, int(std::ceil(std::max({sx[0], sx[1], sx[2]})))),
              ya = std::max(0, int(std::floor(std::min({sy[0], sy[1], sy[2]})))),
              yb = std::min(image.height - 1, int(std::ceil(std::max({sy[0], sy[1], sy[2]}))));
    for (int y = ya; y <= yb; ++y)
      for (int x = xa; x <= xb; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((sx[1] - px) * (sy[2] - py) - (sx[2] - px) * (sy[1] - py)) / area;
        const double w1 = ((sx[2] - px) * (sy[0] - py) - (sx[0] - px) * (sy[2] - py)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float z = float(w0 * p[0].z() + w1 * p[1].z() + w2 * p[2].z());
        const size_t at = size_t(y) * image.width + x;
        if (depth_test) {
          if (z <= image.depth[at]) continue;
          image.depth[at] = z;
        }
        for (int k = 0; k < 3; ++k) image.rgb[at * 3 + k] = uint8_t(std::min(255.0, c[k] * shade));
      }
  }
}

namespace {

void put_pixel(Image& image, int x, int y, const std::array<uint8_t, 3>& colour) {
  if (x < 0 || y < 0 || x >= image.width || y >= image.height) return;
  for (int k = 0; k < 3; ++k) image.rgb[(size_t(y) * image.width + x) * 3 + k] = colour[k];
}

}  // namespace

void draw_line(Image& image, double x0, double y0, double x1, double y1, std::array<uint8_t, 3> colour) {
  // One pixel per step along the longer axis (a DDA), so the line has no gaps.
  const int steps = int(std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0))));
  for (int i = 0; i <= steps; ++i) {
    const double u = steps ? double(i) / steps : 0.0;
    put_pixel(image, int(std::floor(x0 + u * (x1 - x0) + 0.5)), int(std::floor(y0 + u * (y1 - y0) + 0.5)), colour);
  }
}

void fill_rect(Image& image, int x, int y, int w, int h, std::array<uint8_t, 3> colour) {
  for (int py = std::max(0, y); py < std::min(image.height, y + h); ++py)
    for (int px = std::max(0, x); px < std::min(image.width, x + w); ++px) put_pixel(image, px, py, colour);
}

void paste(Image& image, const Image& src, int x, int y) {
  for (int sy = 0; sy < src.height; ++sy)
    for (int sx = 0; sx < src.width; ++sx) {
      const size_t at = (size_t(sy) * src.width + sx) * 3;
      put_pixel(image, x + sx, y + sy, {src.rgb[at], src.rgb[at + 1], src.rgb[at + 2]});
    }
}

namespace {

// The font: per glyph its 7 rows from the top, '#' a set pixel.
struct Glyph {
  char c;
  const char* rows[kGlyphHeight];
};
constexpr Glyph kFont[] = {
    {'A', {".###.", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {'B', {"####.", "#...#", "#...#", "####.", "#...#", "#...#", "####."}},
    {'C', {".###.", "#...#", "#....", "#....", "#....", "#...#", ".###."}},
    {'D', {"####.", "#...#", "#...#", "#...#", "#...#", "#...#", "####."}},
    {'E', {"#####", "#....", "#....", "####.", "#....", "#....", "#####"}},
    {'F', {"#####", "#....", "#....", "####.", "#....", "#....", "#...."}},
    {'G', {".###.", "#...#", "#....", "#.###", "#...#", "#...#", ".####"}},
    {'H', {"#...#", "#...#", "#...#", "#####", "#...#", "#...#", "#...#"}},
    {'I', {".###.", "..#..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {'J', {"..###", "...#.", "...#.", "...#.", "...#.", "#..#.", ".##.."}},
    {'K', {"#...#", "#..#.", "#.#..", "##...", "#.#..", "#..#.", "#...#"}},
    {'L', {"#....", "#....", "#....", "#....", "#....", "#....", "#####"}},
    {'M', {"#...#", "##.##", "#.#.#", "#.#.#", "#...#", "#...#", "#...#"}},
    {'N', {"#...#", "#...#", "##..#", "#.#.#", "#..##", "#...#", "#...#"}},
    {'O', {".###.", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {'P', {"####.", "#...#", "#...#", "####.", "#....", "#....", "#...."}},
    {'Q', {".###.", "#...#", "#...#", "#...#", "#.#.#", "#..#.", ".##.#"}},
    {'R', {"####.", "#...#", "#...#", "####.", "#.#..", "#..#.", "#...#"}},
    {'S', {".####", "#....", "#....", ".###.", "....#", "....#", "####."}},
    {'T', {"#####", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."}},
    {'U', {"#...#", "#...#", "#...#", "#...#", "#...#", "#...#", ".###."}},
    {'V', {"#...#", "#...#", "#...#", "#...#", "#...#", ".#.#.", "..#.."}},
    {'W', {"#...#", "#...#", "#...#", "#.#.#", "#.#.#", "#.#.#", ".#.#."}},
    {'X', {"#...#", "#...#", ".#.#.", "..#..", ".#.#.", "#...#", "#...#"}},
    {'Y', {"#...#", "#...#", ".#.#.", "..#..", "..#..", "..#..", "..#.."}},
    {'Z', {"#####", "....#", "...#.", "..#..", ".#...", "#....", "#####"}},
    {'0', {".###.", "#...#", "#..##", "#.#.#", "##..#", "#...#", ".###."}},
    {'1', {"..#..", ".##..", "..#..", "..#..", "..#..", "..#..", ".###."}},
    {'2', {".###.", "#...#", "....#", "...#.", "..#..", ".#...", "#####"}},
    {'3', {"#####", "...#.", "..#..", "...#.", "....#", "#...#", ".###."}},
    {'4', {"...#.", "..##.", ".#.#.", "#..#.", "#####", "...#.", "...#."}},
    {'5', {"#####", "#....", "####.", "....#", "....#", "#...#", ".###."}},
    {'6', {"..##.", ".#...", "#....", "####.", "#...#", "#...#", ".###."}},
    {'7', {"#####", "....#", "...#.", "..#..", ".#...", ".#...", ".#..."}},
    {'8', {".###.", "#...#", "#...#", ".###.", "#...#", "#...#", ".###."}},
    {'9', {".###.", "#...#", "#...#", ".####", "....#", "...#.", ".##.."}},
    {'+', {".....", "..#..", "..#..", "#####", "..#..", "..#..", "....."}},
    {'-', {".....", ".....", ".....", "#####", ".....", ".....", "....."}},
    {'.', {".....", ".....", ".....", ".....", ".....", ".##..", ".##.."}},
    {',', {".....", ".....", ".....", ".....", ".##..", "..#..", ".#..."}},
    {'%', {"##...", "##..#", "...#.", "..#..", ".#...", "#..##", "...##"}},
    {'_', {".....", ".....", ".....", ".....", ".....", ".....", "#####"}},
    {'/', {".....", "....#", "...#.", "..#..", ".#...", "#....", "....."}},
    {':', {".....", ".##..", ".##..", ".....", ".##..", ".##..", "....."}},
    {'(', {"...#.", "..#..", ".#...", ".#...", ".#...", "..#..", "...#."}},
    {')', {".#...", "..#..", "...#.", "...#.", "...#.", "..#..", ".#..."}},
    {'=', {".....", ".....", "#####", ".....", "#####", ".....", "....."}},
    {'<', {"...#.", "..#..", ".#...", "#....", ".#...", "..#..", "...#."}},
    {'>', {".#...", "..#..", "...#.", "....#", "...#.", "..#..", ".#..."}},
    {'!', {"..#..", "..#..", "..#..", "..#..", "..#..", ".....", "..#.."}},
    {'?', {".###.", "#...#", "....#", "...#.", "..#..", ".....", "..#.."}},
    {'*', {".....", "..#..", "#.#.#", ".###.", "#.#.#", "..#..", "....."}},
    {'#', {".#.#.", ".#.#.", "#####", ".#.#.", "#####", ".#.#.", ".#.#."}},
    {'|', {"..#..", "..#..", "..#..", "..#..", "..#..", "..#..", "..#.."}},
};

const Glyph* find_glyph(char c) {
  if (c >= 'a' && c <= 'z') c = char(c - 'a' + 'A');
  for (const Glyph& g : kFont)
    if (g.c == c) return &g;
  return nullptr;
}

}  // namespace

bool font_has(char c) { return c == ' ' || find_glyph(c) != nullptr; }

int text_width(std::string_view text, int scale) {
  return text.empty() ? 0 : (int(text.size()) * kGlyphAdvance - 1) * scale;
}

int draw_text(Image& image, int x, int y, std::string_view text, int scale, std::array<uint8_t, 3> colour) {
  for (size_t i = 0; i < text.size(); ++i) {
    const Glyph* g = find_glyph(text[i]);
    if (!g) continue;
    const int gx = x + int(i) * kGlyphAdvance * scale;
    for (int r = 0; r < kGlyphHeight; ++r)
      for (int c = 0; c < kGlyphWidth; ++c) {
        if (g->rows[r][c] != '#') continue;
        for (int py = y + r * scale; py < y + (r + 1) * scale; ++py)
          for (int px = gx + c * scale; px < gx + (c + 1) * scale; ++px) put_pixel(image, px, py, colour);
      }
  }
  return text_width(text, scale);
}

}  // namespace geo
