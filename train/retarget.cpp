#include "train/retarget.h"

#include <Eigen/Geometry>

#include "geometry/rotation.h"
#include "meshret/evaluate.h"
#include "meshret/losses.h"

namespace meshret::cli {

geo::MixamoClip retarget_with_model(MeshRetModel<float>& model, const data::CharacterData& source,
                                    const data::CharacterData& target, const geo::MixamoClip& input) {
  ag::NoGradGuard no_grad;
  const geo::MixamoClip clip = resample_clip(input, 30);
  const int64_t T = clip.frame_count(), W = model.config().window;
  const Tensor<float> q6 = data::clip_rot6d(clip);
  // Window starts: every W/2 frames, the last one aligned with the end (clips shorter than a
  // window are padded by holding their last frame).
  std::vector<int64_t> starts;
  const int64_t hop = std::max<int64_t>(1, W / 2), last = std::max<int64_t>(0, T - W);
  for (int64_t s = 0; s < last; s += hop) starts.push_back(s);
  starts.push_back(last);
  std::vector<double> blended(T * 22 * 6, 0.0), weight(T, 0.0);
  Sample<float> s;
  s.source = &source.character, s.target = &target.character, s.rig_source = &source.rig, s.rig_target = &target.rig;
  s.geometry_source = source.geometry, s.geometry_target = target.geometry;
  for (int64_t start : starts) {
    s.q_source = Tensor<float>::empty({1, W, 22, 6});
    s.root_source = Tensor<float>::empty({1, W, 3});
    for (int64_t t = 0; t < W; ++t) {
      const int64_t f = std::min(T - 1, start + t);
      std::copy_n(q6.data() + f * 132, 132, s.q_source.data() + t * 132);
      for (int k = 0; k < 3; ++k) s.root_source.data()[t * 3 + k] = float(clip.root(f, k));
    }
    const Tensor<float> pred = predict(model, s);
    for (int64_t t = 0; t < W && start + t < T; ++t) {
      const double w = double(std::min(t + 1, W - t));  // triangular: the window's middle counts most
      for (int k = 0; k < 132; ++k) blended[(start + t) * 132 + k] += w * pred.data()[t * 132 + k];
      weight[start + t] += w;
    }
  }
  geo::MixamoClip out = clip;
  out.skeleton = target.character.skeleton;
  out.root = clip.root * (target.character.hip_height / source.character.hip_height);
  for (int64_t t = 0; t < T; ++t)
    for (int j = 0; j < 22; ++j) {
      Eigen::Matrix<double, 6, 1> r;
      for (int k = 0; k < 6; ++k) r[k] = blended[(t * 22 + j) * 6 + k] / weight[t];
      out.Q.row(t * 22 + j) = geo::quat_to_row(geo::matrix_to_quat(geo::rot6d_to_matrix(r))).transpose();
    }
  if (std::abs(input.frame_time - out.frame_time) < 1e-9) return out;
  // Back to the input's frame time, with exactly its frame count (the last frame held).
  geo::MixamoClip back = resample_clip(out, 1.0 / input.frame_time);
  const int64_t have = back.frame_count(), want = input.frame_count();
  back.Q.conservativeResize(want * 22, 4);
  back.root.conservativeResize(want, 3);
  for (int64_t t = have; t < want; ++t) {
    back.Q.middleRows(t * 22, 22) = back.Q.middleRows((have - 1) * 22, 22);
    back.root.row(t) = back.root.row(have - 1);
  }
  return back;
}

}  // namespace meshret::cli
