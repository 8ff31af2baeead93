// The picture helpers: the bitmap font (set pixels exactly where the glyph has them, scaling,
// clipping, characters outside the font left blank), the rasteriser's overlay mode, the PNG file.
#include "formats/image.h"

#include <filesystem>
#include <fstream>
#include <iterator>

#include "test_util.h"

using namespace geo;

namespace {
const std::array<uint8_t, 3> kWhite{255, 255, 255}, kInk{10, 20, 30};

bool is(const Image& im, int x, int y, std::array<uint8_t, 3> c) {
  const size_t at = (size_t(y) * im.width + x) * 3;
  return im.rgb[at] == c[0] && im.rgb[at + 1] == c[1] && im.rgb[at + 2] == c[2];
}
int count_ink(const Image& im) {
  int n = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) n += is(im, x, y, kInk);
  return n;
}
}  // namespace

TEST_CASE("draw_text: a glyph sets exactly its own pixels") {
  Image im(20, 12, kWhite);
  // 'T' is ##### on its first row and ..#.. on the six below.
  CHECK(draw_text(im, 3, 2, "T", 1, kInk) == 5);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const bool top = (y == 2) && (x >= 3) && (x < 8), stem = (y > 2) && (y < 9) && (x == 5);
      CHECK_MESSAGE(is(im, x, y, kInk) == (top || stem), "pixel ", x, ", ", y);
    }
  CHECK(count_ink(im) == 5 + 6);
}

TEST_CASE("draw_text: scale, advance, lower case, characters outside the font") {
  // At scale 3 each font pixel is a 3 x 3 block: 'I' has 3 + 5 + 3 = 11 set pixels, so 99.
  Image a(40, 30, kWhite);
  CHECK(draw_text(a, 1, 1, "I", 3, kInk) == 15);
  CHECK(count_ink(a) == 11 * 9);
  CHECK(is(a, 1 + 3, 1, kInk));          // row 0, column 1: the block's corner
  CHECK(is(a, 1 + 3 + 2, 1 + 2, kInk));  // and its far corner
  CHECK(is(a, 1 + 2, 1, kWhite));        // column 0 is empty

  // The second glyph starts kGlyphAdvance pixels to the right; lower case is the capital.
  Image upper(30, 10, kWhite), lower(30, 10, kWhite), shifted(30, 10, kWhite);
  draw_text(upper, 0, 0, "AB", 1, kInk);
  draw_text(lower, 0, 0, "ab", 1, kInk);
  draw_text(shifted, kGlyphAdvance, 0, "B", 1, kInk);
  Image b_only = upper;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < kGlyphAdvance; ++x)
      for (int k = 0; k < 3; ++k) b_only.rgb[(size_t(y) * 30 + x) * 3 + k] = 255;
  CHECK(upper.rgb == lower.rgb);
  CHECK(b_only.rgb == shifted.rgb);

  // A character outside the font is left blank but keeps its place.
  CHECK_FALSE(font_has('@'));
  CHECK_FALSE(font_has('\n'));
  CHECK(font_has(' '));
  CHECK(font_has('%'));
  CHECK(font_has('q'));
  Image unknown(30, 10, kWhite), spaced(30, 10, kWhite);
  CHECK(draw_text(unknown, 0, 0, "A@B", 1, kInk) == text_width("A B", 1));
  draw_text(spaced, 0, 0, "A B", 1, kInk);
  CHECK(unknown.rgb == spaced.rgb);
  Image only_unknown(10, 10, kWhite);
  draw_text(only_unknown, 0, 0, "@~", 2, kInk);
  CHECK(count_ink(only_unknown) == 0);

  CHECK(text_width("", 2) == 0);
  CHECK(text_width("COPY+REFINE", 2) == (11 * kGlyphAdvance - 1) * 2);
}

TEST_CASE("draw_text: every glyph of the font draws something, and text is clipped at the edges") {
  for (char c : std::string("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789+-.,%_/:()=<>!?*#|")) {
    REQUIRE(font_has(c));
    Image im(8, 9, kWhite);
    draw_text(im, 1, 1, std::string(1, c), 1, kInk);
    CHECK_MESSAGE(count_ink(im) > 0, "glyph '", c, "'");
  }
  Image im(6, 6, kWhite);
  draw_text(im, -4, -3, "8%", 2, kInk);  // partly outside on every side: no write out of bounds
  draw_text(im, 4, 4, "8", 3, kInk);
  CHECK(count_ink(im) > 0);
}

TEST_CASE("draw_mesh: with depth_test off the faces are drawn over nearer ones") {
  Eigen::MatrixX3d V(3, 3);
  V << 0, 0, 0, 10, 0, 0, 0, 10, 0;
  Eigen::MatrixX3i F(1, 3);
  F << 0, 1, 2;
  const View view{1, 0, 10};
  Image im(12, 12, kWhite);
  draw_mesh(im, V, F, view, {{0, 0, 200}});  // the front triangle at z = 0
  Eigen::MatrixX3d behind = V;
  behind.col(2).setConstant(-5);
  draw_mesh(im, behind, F, view, {{200, 0, 0}});
  CHECK(im.rgb[(size_t(8) * 12 + 1) * 3 + 2] > 0);  // still blue: the one behind is hidden
  CHECK(im.rgb[(size_t(8) * 12 + 1) * 3 + 0] == 0);
  const std::vector<float> depth = im.depth;
  draw_mesh(im, behind, F, view, {{200, 0, 0}}, false);
  CHECK(im.rgb[(size_t(8) * 12 + 1) * 3 + 0] > 0);  // now red over it
  CHECK(im.rgb[(size_t(8) * 12 + 1) * 3 + 2] == 0);
  CHECK(im.depth == depth);  // the z-buffer is unchanged
}

TEST_CASE("write_png: a PNG signature and the image's size in its header") {
  Image im(7, 5, kWhite);
  draw_text(im, 1, 0, "1", 1, kInk);
  const std::string path = (std::filesystem::path(MESHRET_TEST_TMP) / "image_test.png").string();
  REQUIRE(write_png(path, im).empty());
  std::ifstream f(path, std::ios::binary);
  const std::vector<unsigned char> bytes{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  REQUIRE(bytes.size() > 33);
  CHECK(bytes[1] == 'P');
  CHECK(bytes[2] == 'N');
  CHECK(bytes[3] == 'G');
  CHECK(bytes[19] == 7);  // IHDR width, big-endian
  CHECK(bytes[23] == 5);  // height
  CHECK_FALSE(write_png(path, Image(0, 0)).empty());
}

TEST_CASE("draw_line, fill_rect, paste: exactly the expected pixels, clipped at the edges") {
  Image im(10, 8);
  draw_line(im, 1, 2, 6, 2, kInk);  // horizontal: pixels 1..6 of row 2
  CHECK(count_ink(im) == 6);
  for (int x = 1; x <= 6; ++x) CHECK(is(im, x, 2, kInk));
  draw_line(im, 0, 0, 7, 7, kInk);  // diagonal: one pixel per column, (2, 2) already set
  CHECK(count_ink(im) == 6 + 8 - 1);
  for (int k = 0; k < 8; ++k) CHECK(is(im, k, k, kInk));
  Image clipped(4, 4);
  draw_line(clipped, -5, 1, 10, 1, kInk);
  CHECK(count_ink(clipped) == 4);
  Image box(6, 6);
  fill_rect(box, 4, -1, 5, 3, kInk);  // x 4..5, y 0..1 inside the image
  CHECK(count_ink(box) == 4);
  CHECK(is(box, 5, 1, kInk));
  CHECK(is(box, 3, 1, kWhite));
  Image dst(5, 5);
  paste(dst, box, -3, 2);  // box's columns 3..5 land on 0..2, rows 0..2 on 2..4
  CHECK(count_ink(dst) == 4);
  CHECK(is(dst, 1, 2, kInk));
  CHECK(is(dst, 2, 3, kInk));
  CHECK(is(dst, 0, 2, kWhite));
}
