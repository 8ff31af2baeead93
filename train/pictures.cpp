#include "train/pictures.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "formats/character_npz.h"
#include "geometry/forward_kinematics.h"
#include "formats/image.h"
#include "geometry/skinning.h"
#include "meshret/evaluate.h"
#include "meshret/metrics.h"

namespace meshret::train {

namespace fs = std::filesystem;

namespace {

std::array<uint8_t, 3> part_colour(int part) {
  switch (geo::BodyPart(part)) {
    case geo::BodyPart::Torso:
      return {170, 170, 180};
    case geo::BodyPart::Head:
      return {225, 190, 160};
    case geo::BodyPart::LeftArm:
      return {70, 120, 220};
    case geo::BodyPart::RightArm:
      return {80, 165, 95};  // not red: red marks penetration
    default:
      return {110, 110, 120};
  }
}

constexpr std::array<uint8_t, 3> kInsideColour{225, 20, 20};

// The rest pose as a one-frame clip, for the inside test of a rest panel.
geo::MixamoClip rest_clip(const geo::Character& c) {
  geo::MixamoClip rest;
  rest.skeleton = c.skeleton;
  rest.Q = geo::identity_rotations(1, c.skeleton.joint_count());
  rest.root = c.rest_joints.row(0);
  return rest;
}

Eigen::MatrixX3d posed_vertices(const geo::Character& c, const geo::MixamoClip& clip, int frame) {
  geo::Matrix3dList R;
  Eigen::MatrixX3d P;
  geo::forward_kinematics(c.skeleton, clip.Q, clip.root, R, P);
  return geo::linear_blend_skinning(c.V, c.W, c.rest_joints, R, P, frame);
}

std::vector<std::string> label_lines(const std::string& label) {
  std::vector<std::string> lines;
  if (label.empty()) return lines;
  size_t start = 0;
  for (size_t end; (end = label.find('\n', start)) != std::string::npos; start = end + 1)
    lines.push_back(label.substr(start, end - start));
  lines.push_back(label.substr(start));
  return lines;
}

}  // namespace

geo::Image draw_sheet(const std::vector<std::vector<Panel>>& rows, int height) {
  struct Laid {
    Eigen::MatrixX3d V;
    std::vector<int> inside;  // penetrating arm vertices, when marked
    std::vector<std::string> lines;
    double lo = 0, hi = 0;  // x range of the figure, cm
  };
  std::vector<std::vector<Laid>> laid(rows.size());
  double tallest = 1;
  std::vector<size_t> most_lines(rows.size(), 0);
  size_t columns = 0;
  for (size_t r = 0; r < rows.size(); ++r) {
    columns = std::max(columns, rows[r].size());
    for (const Panel& p : rows[r]) {
      const geo::Character& c = *p.character;
      const geo::MixamoClip clip = p.clip ? *p.clip : rest_clip(c);
      const int frame = p.clip ? p.frame : 0;
      Laid l;
      l.V = p.clip ? posed_vertices(c, clip, frame) : c.V;
      if (p.side) {
        // Looking along -X: the picture's x is -z, the depth towards the viewer is x.
        const Eigen::MatrixX3d front = l.V;
        l.V.col(0) = -front.col(2);
        l.V.col(2) = front.col(0);
      }
      if (p.mark_penetration) l.inside = penetrating_arm_vertices(c, clip.Q, clip.root, frame);
      l.lines = label_lines(p.label);
      l.lo = l.V.col(0).minCoeff();
      l.hi = l.V.col(0).maxCoeff();
      tallest = std::max(tallest, l.V.col(1).maxCoeff() - std::min(0.0, l.V.col(1).minCoeff()));
      most_lines[r] = std::max(most_lines[r], l.lines.size());
      laid[r].push_back(std::move(l));
    }
  }
  // Figures at a common scale in `height` pixels; the text scaled with the picture (2 at 480).
  // A column is as wide as its widest panel over the rows, so the rows line up.
  const double scale = 0.9 * height / tallest, margin = 0.05 * height;
  const int text = std::max(1, height / 240), line_step = (geo::kGlyphHeight + 3) * text;
  std::vector<double> widths(columns, 0.0);
  for (const std::vector<Laid>& row : laid)
    for (size_t k = 0; k < row.size(); ++k) {
      widths[k] = std::max(widths[k], (row[k].hi - row[k].lo) * scale);
      for (const std::string& line : row[k].lines) widths[k] = std::max(widths[k], double(geo::text_width(line, text)));
    }
  double total_width = margin;
  for (double w : widths) total_width += w + margin;
  std::vector<int> bands(rows.size());
  int total_height = 0;
  for (size_t r = 0; r < rows.size(); ++r) {
    bands[r] = most_lines[r] ? int(most_lines[r]) * line_step + 2 * text : 0;
    total_height += bands[r] + height;
  }
  geo::Image image(std::max(1, int(total_width)), std::max(1, total_height), {250, 250, 250});
  int top = 0;
  for (size_t r = 0; r < rows.size(); ++r) {
    double x = margin;
    for (size_t i = 0; i < rows[r].size(); ++i) {
      const geo::Character& c = *rows[r][i].character;
      const Laid& l = laid[r][i];
      std::vector<std::array<uint8_t, 3>> colours(c.face_count());
      for (int f = 0; f < c.face_count(); ++f) colours[f] = part_colour(c.face_part[f]);
      const double figure_x = x + (widths[i] - (l.hi - l.lo) * scale) / 2;
      const geo::View view{scale, figure_x - l.lo * scale, top + bands[r] + 0.95 * height};
      geo::draw_mesh(image, l.V, c.F, view, colours);
      if (!l.inside.empty()) {
        std::vector<bool> is_inside(size_t(c.V.rows()), false);
        for (int v : l.inside) is_inside[size_t(v)] = true;
        std::vector<int> marked;
        for (int f = 0; f < c.face_count(); ++f)
          if (is_inside[size_t(c.F(f, 0))] || is_inside[size_t(c.F(f, 1))] || is_inside[size_t(c.F(f, 2))])
            marked.push_back(f);
        Eigen::MatrixX3i F(Eigen::Index(marked.size()), 3);
        for (size_t k = 0; k < marked.size(); ++k) F.row(Eigen::Index(k)) = c.F.row(marked[k]);
        geo::draw_mesh(image, l.V, F, view, {kInsideColour}, false);
      }
      for (size_t k = 0; k < l.lines.size(); ++k) {
        const int w = geo::text_width(l.lines[k], text);
        const std::array<uint8_t, 3> ink{uint8_t(k ? 90 : 20), uint8_t(k ? 90 : 20), uint8_t(k ? 90 : 20)};
        geo::draw_text(image, int(x + (widths[i] - w) / 2), top + 2 * text + int(k) * line_step, l.lines[k], text, ink);
      }
      x += widths[i] + margin;
    }
    top += bands[r] + height;
  }
  return image;
}

geo::Image draw_panels(const std::vector<Panel>& panels, int height) { return draw_sheet({panels}, height); }

std::string render_panels(const std::string& path, const std::vector<Panel>& panels, int height) {
  return geo::write_png(path, draw_panels(panels, height));
}

std::vector<std::string> write_dataset_pictures(const std::string& dir) {
  std::vector<std::string> written;
  std::ifstream in(fs::path(dir) / "manifest.json");
  if (!in) return written;
  const nlohmann::json manifest = nlohmann::json::parse(in);
  std::vector<geo::Character> characters;
  for (const auto& entry : manifest["characters"]) {
    const geo::CharacterLoadResult r =
        geo::load_character_npz((fs::path(dir) / entry["file"].get<std::string>()).string());
    if (r.ok()) characters.push_back(r.character);
  }
  if (characters.empty()) return written;
  fs::create_directories(fs::path(dir) / "pictures");
  std::vector<Panel> rest;
  for (const geo::Character& c : characters) rest.push_back({.character = &c, .label = c.name});
  const std::string all = (fs::path(dir) / "pictures" / "characters.png").string();
  if (render_panels(all, rest).empty()) written.push_back(all);
  // A contact clip of the first character (thin), shown on it and, by Copy and by the ground
  // truth, on the second (obese); hands on the belly when there is such a clip.
  if (characters.size() < 2) return written;
  const std::string a = manifest["characters"][0]["name"], b = manifest["characters"][1]["name"];
  const nlohmann::json* chosen = nullptr;
  for (const auto& clip : manifest["clips"]) {
    if (clip.value("character", "") != a || !clip.value("contact", false) || clip["contacts"].empty()) continue;
    bool has_truth = false;
    for (const auto& gt : clip["ground_truth"]) has_truth = has_truth || gt.value("target", "") == b;
    if (!has_truth) continue;
    if (!chosen || clip.value("kind", "") == "hands_on_belly") chosen = &clip;
  }
  if (!chosen) return written;
  std::string truth_file;
  for (const auto& gt : (*chosen)["ground_truth"])
    if (gt.value("target", "") == b) truth_file = (fs::path(dir) / gt["file"].get<std::string>()).string();
  geo::MixamoClip source = load_clip((fs::path(dir) / (*chosen)["file"].get<std::string>()).string());
  const geo::MixamoClip truth = load_clip(truth_file);
  source.skeleton = characters[0].skeleton;
  const geo::MixamoClip copy = copy_retarget(source, characters[0], characters[1]);
  const auto& contact = (*chosen)["contacts"][0];
  const int frame = std::clamp((contact.value("first", 0) + contact.value("last", 0)) / 2, 0, source.frame_count() - 1);
  const std::string path = (fs::path(dir) / "pictures" / "contact.png").string();
  const std::vector<Panel> panels{{&characters[0], &source, frame, "SOURCE\n" + a, true},
                                  {&characters[1], &copy, frame, "COPY\n" + b, true},
                                  {&characters[1], &truth, frame, "GROUND TRUTH\n" + b, true}};
  if (render_panels(path, panels).empty()) written.push_back(path);
  return written;
}

}  // namespace meshret::train
