// The training loss plot (train/loss_plot.h): which columns are read, errors that name the line,
// and a picture with one plot per term whose curve falls where the values say.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "train/loss_plot.h"

using namespace meshret::train;
namespace fs = std::filesystem;

namespace {
std::string write(const std::string& name, const std::string& text) {
  const std::string path = (fs::path(MESHRET_TEST_TMP) / name).string();
  std::ofstream(path) << text;
  return path;
}
const char* kHeader = "step,total,rec,dmi,adv,ee_velocity,spine,global_pose,discriminator,disc_updated,dmi_pairs\n";
}  // namespace

TEST_CASE("loss log: the loss columns of every row; bad files name the line") {
  const std::string path = write("loss_ok.csv", std::string(kHeader) + "1,3,1,1,0.5,0.25,0.125,0.125,0.7,1,40\n" +
                                                    "2,2,0.5,1,0.25,0.125,0.0625,0.0625,0.69,0,38\n");
  LossLog log;
  REQUIRE(read_loss_log(path, log).empty());
  CHECK(log.terms == std::vector<std::string>{"total", "rec", "dmi", "adv", "ee_velocity", "spine", "global_pose",
                                              "discriminator"});
  CHECK(log.steps == std::vector<double>{1, 2});
  CHECK(log.values[0] == std::vector<double>{3, 2});
  CHECK(log.values[7] == std::vector<double>{0.7, 0.69});
  // A step whose discriminator loss was not computed (logged as 0) has none.
  REQUIRE(read_loss_log(write("loss_disc.csv", std::string(kHeader) + "1,3,1,1,1,1,1,1,0.7,1,40\n" +
                                                   "2,2,1,1,1,1,1,1,0,0,38\n"), log).empty());
  CHECK(std::isnan(log.values[7][1]));

  CHECK(read_loss_log(write("loss_short.csv", std::string(kHeader) + "1,3,1\n"), log).find("line 2 has 3 fields") !=
        std::string::npos);
  CHECK(read_loss_log(write("loss_nan.csv", std::string(kHeader) + "1,x,1,1,1,1,1,1,1,1,1\n"), log)
            .find("line 2 holds a field that is not a number") != std::string::npos);
  CHECK(read_loss_log(write("loss_noheader.csv", "1,2,3\n"), log).find("line 1 is not a header") != std::string::npos);
  CHECK(read_loss_log("/nonexistent/log.csv", log).find("/nonexistent/log.csv: cannot open") != std::string::npos);
}

TEST_CASE("loss plot: eight plots, a falling term's curve goes from the top left to the bottom right") {
  std::string text = kHeader;
  for (int step = 1; step <= 200; ++step) {
    const double falling = 1.0 / step;
    text += std::to_string(step) + "," + std::to_string(falling) + ",1,1,1,1,1,1,1,0,0\n";
  }
  LossLog log;
  REQUIRE(read_loss_log(write("loss_fall.csv", text), log).empty());
  const geo::Image im = draw_loss_plot(log);
  CHECK(im.width == 16 + 4 * (330 + 16));
  CHECK(im.height == 16 + 2 * (200 + 16));
  // The mean curve's dark blue in the first cell (total): high on its left, low on its right.
  auto blue_rows = [&](int x0, int x1) {
    int lo = im.height, hi = -1;
    for (int y = 16; y < 16 + 200; ++y)
      for (int x = x0; x < x1; ++x) {
        const uint8_t* p = &im.rgb[(size_t(y) * im.width + x) * 3];
        if (p[0] < 40 && p[1] < 80 && p[2] > 150) lo = std::min(lo, y), hi = std::max(hi, y);
      }
    return std::pair<int, int>(lo, hi);
  };
  const auto left = blue_rows(16 + 70, 16 + 110), right = blue_rows(16 + 280, 16 + 320);
  REQUIRE(left.second >= 0);
  REQUIRE(right.second >= 0);
  CHECK(left.first < right.first);
  CHECK(right.second - right.first < 10);  // flat near the end
  const std::string png = (fs::path(MESHRET_TEST_TMP) / "loss_fall.png").string();
  CHECK(write_loss_plot((fs::path(MESHRET_TEST_TMP) / "loss_fall.csv").string(), png).empty());
  CHECK(fs::file_size(png) > 1000);
}
