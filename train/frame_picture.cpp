#include "train/frame_picture.h"

#include <algorithm>
#include <cstdio>

#include "meshret/evaluate.h"
#include "meshret/retarget.h"
#include "train/pictures.h"

namespace meshret::train {

FramePicture write_frame_picture(const std::string& path, const data::Dataset& d, const std::vector<EvalRow>& rows,
                                 MeshRetModel<float>* model, const EvalOptions& o) {
  FramePicture result;
  result.path = path;
  const EvalRow* worst = nullptr;
  for (const EvalRow& row : rows)
    if (row.method == "Copy" && (!worst || row.metrics.penetration > worst->metrics.penetration)) worst = &row;
  if (!worst) return result.error = "no Copy row to picture", result;
  const bool penetrates = worst->metrics.penetration > 0;
  if (!penetrates)
    for (const EvalRow& row : rows)
      if (row.method == "Copy" && row.metrics.contact > worst->metrics.contact) worst = &row;
  for (const data::ClipData& clip : d.clips) {
    if (clip.name != worst->clip || d.characters[clip.character].name != worst->source) continue;
    const PreparedCharacter& a = d.characters[clip.character];
    const PreparedCharacter& b = d.characters[d.find_character(worst->target)];
    geo::MixamoClip input = o.max_frames > 0 ? geo::clip_frames(clip.clip, 0, o.max_frames) : clip.clip;  // as measured
    input.skeleton = a.character.skeleton;
    struct Shown {
      const char* title;
      const PreparedCharacter* who;
      geo::MixamoClip clip;
    };
    std::vector<Shown> shown{{"SOURCE", &a, input}, {"COPY", &b, copy_retarget(input, a.character, b.character)}};
    if (model) shown.push_back({"MESHRET", &b, retarget_with_model(*model, a, b, input)});
    if (o.refine.refine > 0) {
      RetargetOptions copy_refine = o.refine;
      copy_refine.model = nullptr;
      shown.push_back({"COPY+REFINE", &b, retarget_clip(a, b, input, copy_refine)});
    }
    const std::vector<double> copy_inside = penetration_per_frame(b.character, shown[1].clip.Q, shown[1].clip.root);
    const int frame = penetrates ? int(std::max_element(copy_inside.begin(), copy_inside.end()) - copy_inside.begin())
                                 : input.frame_count() / 2;
    std::vector<Panel> panels;
    result.description = worst->clip + " frame " + std::to_string(frame) + ": ";
    for (size_t k = 0; k < shown.size(); ++k) {
      char inside[32];
      const geo::MixamoClip one = geo::clip_frames(shown[k].clip, frame, 1);  // only the shown frame is measured
      std::snprintf(inside, sizeof inside, "%.1f%%", penetration_per_frame(shown[k].who->character, one.Q, one.root)[0]);
      panels.push_back({&shown[k].who->character, &shown[k].clip, frame,
                        std::string(shown[k].title) + "\n" + shown[k].who->name + "\n" + inside + " INSIDE", true});
      result.description += std::string(k ? " | " : "") + shown[k].who->name + " by " + shown[k].title + " (" + inside + ")";
    }
    result.description += "; red: arm vertices inside the torso";
    result.error = render_panels(path, panels);
    return result;
  }
  return result.error = "the clip " + worst->clip + " of " + worst->source + " is not in the dataset", result;
}

}  // namespace meshret::train
