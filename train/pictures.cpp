#include "train/pictures.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "geometry/character_npz.h"
#include "geometry/forward_kinematics.h"
#include "geometry/image.h"
#include "geometry/skinning.h"
#include "meshret/evaluate.h"
#include "meshret/metrics.h"

namespace meshret::cli {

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
      return {220, 80, 70};
    default:
      return {110, 110, 120};
  }
}

Eigen::MatrixX3d posed_vertices(const Panel& p) {
  const geo::Character& c = *p.character;
  if (!p.clip) return c.V;
  geo::Matrix3dList R;
  Eigen::MatrixX3d P;
  geo::forward_kinematics(c.skeleton, p.clip->Q, p.clip->root, R, P);
  return geo::linear_blend_skinning(c.V, c.W, c.rest_joints, R, P, p.frame);
}

}  // namespace

std::string render_panels(const std::string& path, const std::vector<Panel>& panels, int height) {
  std::vector<Eigen::MatrixX3d> posed;
  double tallest = 1, total_width = 0;
  std::vector<std::pair<double, double>> xrange;
  for (const Panel& p : panels) {
    posed.push_back(posed_vertices(p));
    const Eigen::MatrixX3d& V = posed.back();
    tallest = std::max(tallest, V.col(1).maxCoeff() - std::min(0.0, V.col(1).minCoeff()));
    xrange.push_back({V.col(0).minCoeff(), V.col(0).maxCoeff()});
  }
  const double scale = 0.9 * height / tallest, margin = 0.05 * height;
  for (auto& [lo, hi] : xrange) total_width += (hi - lo) * scale + margin;
  geo::Image image(std::max(1, int(total_width + margin)), height, {250, 250, 250});
  double x = margin;
  for (size_t i = 0; i < panels.size(); ++i) {
    const geo::Character& c = *panels[i].character;
    std::vector<std::array<uint8_t, 3>> colours(c.face_count());
    for (int f = 0; f < c.face_count(); ++f) colours[f] = part_colour(c.face_part[f]);
    geo::draw_mesh(image, posed[i], c.F, {scale, x - xrange[i].first * scale, 0.95 * height}, colours);
    x += (xrange[i].second - xrange[i].first) * scale + margin;
  }
  return geo::write_png(path, image);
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
  for (const geo::Character& c : characters) rest.push_back({&c, nullptr, 0});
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
  if (render_panels(path,
                    {{&characters[0], &source, frame}, {&characters[1], &copy, frame}, {&characters[1], &truth, frame}})
          .empty())
    written.push_back(path);
  return written;
}

}  // namespace meshret::cli
