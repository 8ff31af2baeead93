// The pictures of the demo and of `meshret synth`: labelled panels, and arm vertices inside the
// torso painted red where Copy puts a thin performer's hands on its belly onto an obese body.
#include <doctest/doctest.h>

#include <filesystem>

#include "cli/render_command.h"
#include "meshret/evaluate.h"
#include "synth/dataset.h"
#include "train/dataset.h"
#include "train/pictures.h"

using namespace meshret;
using namespace meshret::cli;
using namespace meshret::train;
namespace fs = std::filesystem;

namespace {
std::string tmp(const std::string& name) { return (fs::path(MESHRET_TEST_TMP) / name).string(); }

// Pixels of the penetration red (shaded 225, 20, 20): no part colour is near it.
int red_pixels(const geo::Image& im) {
  int n = 0;
  for (size_t i = 0; i < size_t(im.width) * im.height; ++i)
    n += im.rgb[i * 3] > 100 && im.rgb[i * 3 + 1] < 40 && im.rgb[i * 3 + 2] < 40;
  return n;
}
int dark_pixels(const geo::Image& im, int rows) {
  int n = 0;
  for (size_t i = 0; i < size_t(im.width) * rows; ++i) n += im.rgb[i * 3] < 60 && im.rgb[i * 3 + 1] < 60;
  return n;
}
// A synthetic dataset of `characters` characters and `clips` clips (seed 1) in the test folder.
std::string small_dataset(const std::string& name, int characters, int clips, bool ground_truth) {
  synth::DatasetOptions so;
  so.out = tmp(name);
  so.characters = characters;
  so.clips = clips;
  so.seed = 1;
  so.ground_truth = ground_truth;
  const synth::DatasetReport report = synth::write_dataset(so);
  REQUIRE_MESSAGE(report.ok(), report.error);
  return so.out;
}
}  // namespace

TEST_CASE("panels: labels in a band above, penetrating arm vertices in red, dataset pictures still written") {
  // Two characters (thin Synth01, obese Synth02); clip 3 is hands_on_belly_003 by the thin one.
  const std::string dir = small_dataset("pictures_data", 2, 3, true);
  const std::vector<std::string> written = write_dataset_pictures(dir);
  CHECK(written.size() == 2);
  for (const std::string& file : written) CHECK(fs::file_size(file) > 1000);

  const data::Dataset d = data::load_dataset(dir);
  const data::ClipData* belly = nullptr;
  for (const data::ClipData& c : d.clips)
    if (c.name == "hands_on_belly_003") belly = &c;
  REQUIRE(belly != nullptr);
  const geo::Character& thin = d.characters[belly->character].character;
  const geo::Character& obese = d.characters[1 - belly->character].character;
  geo::MixamoClip input = belly->clip;
  input.skeleton = thin.skeleton;
  const geo::MixamoClip copy = copy_retarget(input, thin, obese);
  const std::vector<double> inside = penetration_per_frame(obese, copy.Q, copy.root);
  const int frame = int(std::max_element(inside.begin(), inside.end()) - inside.begin());
  REQUIRE(inside[size_t(frame)] > 2);  // Copy sinks the hands into the belly
  CHECK(penetrating_arm_vertices(obese, copy.Q, copy.root, frame).size() ==
        size_t(std::lround(inside[size_t(frame)] / 100 *
                           double(obese.vertices_of_part(geo::BodyPart::LeftArm).size() +
                                  obese.vertices_of_part(geo::BodyPart::RightArm).size()))));

  const geo::Image plain = draw_panels({{.character = &obese, .clip = &copy, .frame = frame, .label = ""}}, 240);
  const geo::Image marked =
      draw_panels({{.character = &obese, .clip = &copy, .frame = frame, .label = "", .mark_penetration = true}}, 240);
  CHECK(plain.height == 240);
  CHECK(red_pixels(plain) == 0);
  CHECK(red_pixels(marked) > 20);
  // The source's own frame there, by contrast, has its hands on the surface: little or no red.
  const geo::Image source =
      draw_panels({{.character = &thin, .clip = &input, .frame = frame, .label = "", .mark_penetration = true}}, 240);
  CHECK(red_pixels(source) < red_pixels(marked));

  // Two lines of label at text scale 1 (240 pixels): a band of 2 x 10 + 2 rows, text in it only;
  // the panel widens to hold the longer line.
  const geo::Image labelled = draw_panels(
      {{.character = &obese, .clip = &copy, .frame = frame, .label = "COPY+REFINE WITH A LONG LINE\nSynth02"}}, 240);
  CHECK(labelled.height == 240 + 22);
  CHECK(labelled.width >= geo::text_width("COPY+REFINE WITH A LONG LINE", 1));
  CHECK(labelled.width > plain.width);
  CHECK(dark_pixels(labelled, 22) > 50);
  CHECK(dark_pixels(plain, 22) == 0);
}

TEST_CASE("contact sheet: side views, rows at one scale with columns lined up, meshret render writes it") {
  const data::Dataset d = data::load_dataset(small_dataset("sheet_data", 1, 1, false));
  const geo::Character& c = d.characters[0].character;
  // At rest (a T-pose) the arms span the front view; seen from the side the figure is narrow.
  auto panel = [&c](bool side) {
    Panel p;
    p.character = &c;
    p.side = side;
    return p;
  };
  const geo::Image front = draw_panels({panel(false)}, 240), side = draw_panels({panel(true)}, 240);
  CHECK(side.height == front.height);
  CHECK(side.width * 2 < front.width);
  // Two rows: the sheet is as wide as the wider row, the side panels centred under the front ones.
  const geo::Image sheet = draw_sheet({{panel(false), panel(false)}, {panel(true), panel(true)}}, 240);
  CHECK(sheet.height == 2 * 240);
  CHECK(sheet.width == draw_panels({panel(false), panel(false)}, 240).width);

  const std::string motion = d.clips[0].file, out = tmp("sheet.png");
  fs::remove(out);
  std::vector<std::string> words{"render", "--character", d.characters[0].file, "--motion", motion, "--frames", "0,5",
                                 "--height", "120", "--out", out};
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  CHECK(run_render_command(int(argv.size()), argv.data()) == 0);
  CHECK(fs::file_size(out) > 1000);
  words[6] = "0,100000";
  argv.clear();
  for (std::string& w : words) argv.push_back(w.data());
  CHECK(run_render_command(int(argv.size()), argv.data()) == 1);
}
