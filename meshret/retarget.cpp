#include "meshret/retarget.h"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <atomic>
#include <exception>
#include <functional>
#include <iomanip>
#include <sstream>

#include "geometry/rest_pose.h"
#include "geometry/rotation.h"
#include "meshret/evaluate.h"
#include "meshret/losses.h"
#include "meshret/metrics.h"

namespace meshret {

namespace {

constexpr int64_t kValues = kJoints * 6;  // 6-D rotations of one frame

// Window starts: every W/2 frames, the last one aligned with the end (clips shorter than a
// window are padded by holding their last frame).
std::vector<int64_t> window_starts(int64_t T, int64_t W) {
  std::vector<int64_t> starts;
  const int64_t hop = std::max<int64_t>(1, W / 2), last = std::max<int64_t>(0, T - W);
  for (int64_t s = 0; s < last; s += hop) starts.push_back(s);
  starts.push_back(last);
  return starts;
}

// Frames [start, start + W) of q6 [T, 22, 6] as [1, W, 22, 6], the last frame held past the end.
Tensor<float> window_of(const Tensor<float>& q6, int64_t start, int64_t W) {
  const int64_t T = q6.dim(0);
  Tensor<float> out = Tensor<float>::empty({1, W, kJoints, 6});
  for (int64_t t = 0; t < W; ++t)
    std::copy_n(q6.data() + std::min(T - 1, start + t) * kValues, kValues, out.data() + t * kValues);
  return out;
}
Tensor<float> root_window(const geo::MixamoClip& clip, int64_t start, int64_t W) {
  const int64_t T = clip.frame_count();
  Tensor<float> out = Tensor<float>::empty({1, W, 3});
  for (int64_t t = 0; t < W; ++t)
    for (int k = 0; k < 3; ++k) out.data()[t * 3 + k] = float(clip.root(std::min(T - 1, start + t), k));
  return out;
}

// Runs `window_result(start, W)` -> W x `values` numbers per frame ([1, W, 22, 6] by default)
// over the windows of a T-frame clip and blends the results into [T, values].
//
// `across_windows`: window_result may run on several threads at once, one window per thread
// (each then computes on one thread inside). Every computation inside gives the same bits on
// any thread count, and the results are blended in window order, so this changes only the
// time: the refinement's small autograd ops scale poorly across threads within one window
// (1.4x on 2 threads), whole windows do not. Used only when there are at least two windows per
// thread, so that short clips keep all threads inside their few windows.
Tensor<float> blend_windows(int64_t T, int64_t W, const std::function<Tensor<float>(int64_t, int64_t)>& window_result,
                            const RetargetProgress& progress, int64_t values = kValues, bool across_windows = false) {
  const std::vector<int64_t> starts = window_starts(T, W);
  const int64_t n = int64_t(starts.size());
  std::vector<Tensor<float>> results(static_cast<size_t>(n));
  int64_t done = 0;
  const auto finished = [&](int64_t k) {
    const Tensor<float>& pred = results[size_t(k)];
    AG_CHECK(pred.numel() == W * values, "blend_windows: a window result of ", pred.numel(), " values for ", W,
             " frames of ", values);
    ++done;
    if (progress)
      progress(std::min(T, (done * T + n - 1) / n), T, std::to_string(done) + "/" + std::to_string(n) + " windows");
  };
  if (across_windows && omp_get_max_threads() > 1 && n >= 2 * omp_get_max_threads()) {
    std::exception_ptr failure;
#pragma omp parallel for schedule(dynamic, 1)
    for (int64_t k = 0; k < n; ++k) {
      try {
        results[size_t(k)] = window_result(starts[size_t(k)], W);
#pragma omp critical(meshret_blend_windows)
        finished(k);
      } catch (...) {
#pragma omp critical(meshret_blend_windows)
        if (!failure) failure = std::current_exception();
      }
    }
    if (failure) std::rethrow_exception(failure);
  } else {
    for (int64_t k = 0; k < n; ++k) {
      results[size_t(k)] = window_result(starts[size_t(k)], W);
      finished(k);
    }
  }
  std::vector<double> blended(T * values, 0.0), weight(T, 0.0);
  for (int64_t k = 0; k < n; ++k) {
    const int64_t start = starts[size_t(k)];
    const float* pred = results[size_t(k)].data();
    for (int64_t t = 0; t < W && start + t < T; ++t) {
      const double w = double(std::min(t + 1, W - t));  // triangular: the window's middle counts most
      for (int k2 = 0; k2 < values; ++k2) blended[(start + t) * values + k2] += w * pred[t * values + k2];
      weight[start + t] += w;
    }
  }
  Tensor<float> out = Tensor<float>::empty(values == kValues ? ag::Shape{T, kJoints, 6} : ag::Shape{T, values});
  for (int64_t t = 0; t < T; ++t)
    for (int k = 0; k < values; ++k) out.data()[t * values + k] = float(blended[t * values + k] / weight[t]);
  return out;
}

// n 6-D rotations (6 floats each) as quaternion rows (w, x, y, z), n x 4.
Eigen::MatrixX4d quaternion_rows(const float* q6, int64_t n) {
  Eigen::MatrixX4d Q(n, 4);
  for (int64_t i = 0; i < n; ++i) {
    Eigen::Matrix<double, 6, 1> r;
    for (int k = 0; k < 6; ++k) r[k] = q6[i * 6 + k];
    Q.row(i) = geo::quat_to_row(geo::matrix_to_quat(geo::rot6d_to_matrix(r))).transpose();
  }
  return Q;
}

// The 30 fps result [T, 22, 6] as a clip on the target, at the input's frame time and count;
// root_lift (T values in cm, or none) raises the target's root.
geo::MixamoClip finish_clip(const Tensor<float>& q6, const std::vector<double>& root_lift,
                            const geo::MixamoClip& clip30, const PreparedCharacter& source,
                            const PreparedCharacter& target, const geo::MixamoClip& input) {
  geo::MixamoClip out = clip30;
  out.skeleton = target.character.skeleton;
  out.root = clip30.root * (target.character.hip_height / source.character.hip_height);
  for (size_t t = 0; t < root_lift.size(); ++t) out.root(Eigen::Index(t), 1) += root_lift[t];
  out.Q = quaternion_rows(q6.data(), int64_t(clip30.frame_count()) * kJoints);
  if (std::abs(input.frame_time - out.frame_time) < 1e-9) return out;
  // Back to the input's frame time, with exactly its frame count (the last frame held).
  geo::MixamoClip back = resample_clip(out, 1.0 / input.frame_time);
  const int64_t have = back.frame_count(), want = input.frame_count();
  back.Q.conservativeResize(want * kJoints, 4);
  back.root.conservativeResize(want, 3);
  for (int64_t t = have; t < want; ++t) {
    back.Q.middleRows(t * kJoints, kJoints) = back.Q.middleRows((have - 1) * kJoints, kJoints);
    back.root.row(t) = back.root.row(have - 1);
  }
  return back;
}

// One window on the target as a clip: rotations q [1, W, 22, 6] at frames [first, first + W)
// of the 30 fps clip, the root the source's scaled by the hip heights and raised by lift [W]
// (undefined: not raised).
geo::MixamoClip window_clip(const Tensor<float>& q, const Tensor<float>& lift, const geo::MixamoClip& clip30,
                            int64_t first, int64_t W, const PreparedCharacter& source,
                            const PreparedCharacter& target) {
  const int64_t T = clip30.frame_count();
  const double scale = target.character.hip_height / source.character.hip_height;
  geo::MixamoClip out;
  out.skeleton = target.character.skeleton;
  out.Q = quaternion_rows(q.data(), W * kJoints);
  out.root.resize(W, 3);
  for (int64_t t = 0; t < W; ++t) {
    out.root.row(t) = clip30.root.row(std::min(T - 1, first + t)) * scale;
    if (lift.defined()) out.root(t, 1) += lift.data()[t];
  }
  return out;
}

// The penetration metric (% of arm vertices inside the torso) of one window on the target.
double window_penetration(const Tensor<float>& q, const Tensor<float>& lift, const geo::MixamoClip& clip30,
                          int64_t first, int64_t W, const PreparedCharacter& source,
                          const PreparedCharacter& target) {
  const geo::MixamoClip w = window_clip(q, lift, clip30, first, W, source, target);
  return penetration_percent(target.character, w.Q, w.root);
}

// The model's window q [1, W, 22, 6] moved toward Copy's (`copy`, the same shape) until its
// local_shift from Copy is at most `cap`: q' = copy + a (q - copy) with a = sqrt(cap / shift),
// since the shift grows as the square of a small correction. Unchanged within the cap.
Tensor<float> capped_toward_copy(const Tensor<float>& q, const Tensor<float>& copy, double cap,
                                 const geo::MixamoClip& clip30, int64_t first, int64_t W,
                                 const PreparedCharacter& source, const PreparedCharacter& target) {
  const double shift = local_shift(target.character, window_clip(q, {}, clip30, first, W, source, target),
                                   window_clip(copy, {}, clip30, first, W, source, target));
  if (shift <= cap) return q;
  const float a = float(std::sqrt(cap / shift));
  Tensor<float> out = Tensor<float>::empty(q.shape());
  for (int64_t i = 0; i < q.numel(); ++i) out.data()[i] = copy.data()[i] + a * (q.data()[i] - copy.data()[i]);
  return out;
}

}  // namespace

geo::MixamoClip retarget_clip(const PreparedCharacter& source, const PreparedCharacter& target,
                              const geo::MixamoClip& input, const RetargetOptions& o) {
  const geo::MixamoClip clip = resample_clip(input, 30);
  const int64_t T = clip.frame_count();
  const Tensor<float> q_source = clip_rot6d(clip);
  Tensor<float> q = q_source;  // Copy
  if (o.model) {
    ag::NoGradGuard no_grad;
    q = blend_windows(
        T, o.model->config().window,
        [&](int64_t start, int64_t W) {
          Sample<float> s = sample_of(source, target);
          s.q_source = window_of(q_source, start, W);
          s.root_source = root_window(clip, start, W);
          const Tensor<float> predicted = predict(*o.model, s);
          if (o.model_shift_cap <= 0) return predicted;
          return capped_toward_copy(predicted, s.q_source, o.model_shift_cap, clip, start, W, source, target);
        },
        {});
    // A model whose weights or input went bad gives NaN or infinite rotations; refuse them
    // rather than write a clip (or a metric) made of them.
    const float* v = q.data();
    for (int64_t i = 0; i < q.numel(); ++i)
      AG_CHECK(std::isfinite(v[i]), "the model's output is not finite (", v[i], " at frame ", i / (kJoints * 6),
               " at 30 fps): a damaged or diverged checkpoint?");
  }
  std::vector<double> root_lift;
  if (o.refine > 0) {
    const PenetrationQueries<float> queries = make_penetration_queries<float>(target.character);
    const FootPoints<float> feet = make_foot_points<float>(target.character);
    const PenetrationObstacle obstacle = make_penetration_obstacle(target.character);
    const DmiLayout layout = make_dmi_layout(source.sensors.coords);
    RefineOptions ro = o.refine_options;
    ro.iterations = o.refine;
    const Tensor<float> start = q;
    // Counted from the windows' threads (blend_windows runs them at once).
    std::atomic<int64_t> guard_windows = 0, guard_refined_again = 0, guard_kept_start = 0;
    // The guard's budget starts from the start's penetration, measured here once per frame: the
    // windows overlap by half, so measured per window every frame would be measured twice.
    std::vector<double> start_penetration;
    if (o.guard) {
      const geo::MixamoClip whole = window_clip(start, {}, clip, 0, T, source, target);
      start_penetration = penetration_per_frame(target.character, whole.Q, whole.root);
    }
    // A window's mean, frame by frame as penetration_percent sums it (the last window repeats
    // the clip's last frame, as window_of does).
    const auto start_penetration_of = [&](int64_t first, int64_t W) {
      double total = 0;
      for (int64_t t = 0; t < W; ++t) total += start_penetration[size_t(std::min(T - 1, first + t))];
      return total / double(W);
    };
    // Per frame the 132 rotation values and the root lift, blended together.
    const Tensor<float> refined = blend_windows(
        T, o.window,
        [&](int64_t first, int64_t W) {
          Sample<float> s = sample_of(source, target);
          s.q_source = window_of(q_source, first, W);
          s.root_source = root_window(clip, first, W);
          PreparedSample<float> prepared;
          prepare_sample(s, layout, prepared);
          RefineProblem<float> problem{&s,        &prepared, &source.sensors, &target.sensors, &queries,
                                       &obstacle, window_of(start, first, W), &feet};
          const RefineTargets<float> targets = refine_targets(problem, ro);
          RefineResult<float> r = refine_window(problem, ro, targets);
          if (o.guard) {
            // The penetration metric may not grow: where pulling the source's contacts in pushed
            // the arms into the body (thin targets, docs/QUALITY.md), the window is refined
            // again with the interaction terms weaker, step by step, and where none of those
            // brings it within the tolerance, the start is kept. The budget is the start's or
            // Copy's, whichever is larger: a model's start that penetrates less than Copy would
            // otherwise leave its refinement less room than Copy's gets, and a contact that
            // Copy+refine keeps would be given up (docs/QUALITY.md).
            const auto penetration_of = [&](const RefineResult<float>& x) {
              return window_penetration(x.q, x.root_lift, clip, first, W, source, target);
            };
            const auto allowed_over = [&](double p) { return p * (1 + o.guard_relative) + o.guard_tolerance; };
            double after = penetration_of(r);
            double allowed = allowed_over(start_penetration_of(first, W));
            // Copy's budget is needed only where the start's is exceeded (the larger one is the
            // budget), which saves posing and measuring Copy in most windows.
            if (o.model && after > allowed)
              allowed = std::max(allowed, allowed_over(window_penetration(s.q_source, {}, clip, first, W, source, target)));
            ++guard_windows;
            if (after > allowed) ++guard_refined_again;
            for (const double scale : o.guard_interaction_scales) {
              if (after <= allowed) break;
              RefineOptions weaker = ro;
              weaker.weights.dmi *= scale;
              weaker.weights.contact *= scale;
              const RefineResult<float> r2 = refine_window(problem, weaker, targets);
              const double after2 = penetration_of(r2);
              if (after2 < after) r = r2, after = after2;
            }
            if (after > allowed) {
              r = RefineResult<float>{problem.q_start, Tensor<float>::zeros({W})};
              ++guard_kept_start;
            }
          }
          return ag::concat<float>({ag::reshape(r.q, {W, kValues}), ag::reshape(r.root_lift, {W, 1})}, 1);
        },
        o.progress, kValues + 1, /*across_windows=*/true);
    if (o.guard_log && guard_refined_again > 0)
      *o.guard_log << "refinement guard: " << guard_refined_again << " of " << guard_windows
                   << " windows refined again with weaker interaction terms, " << guard_kept_start
                   << " kept as they started\n";
    q = ag::reshape(ag::slice(refined, 1, 0, kValues), {T, kJoints, 6});
    root_lift.resize(size_t(T));
    for (int64_t t = 0; t < T; ++t) root_lift[size_t(t)] = refined.data()[t * (kValues + 1) + kValues];
  }
  return finish_clip(q, root_lift, clip, source, target, input);
}

geo::MixamoClip retarget_or_copy(const PreparedCharacter& source, const PreparedCharacter& target,
                                 const geo::MixamoClip& input, const RetargetOptions& options) {
  if (!options.model && options.refine == 0) return copy_retarget(input, source.character, target.character);
  return retarget_clip(source, target, input, options);
}

void write_on_file_rig(const std::string& path, const PreparedCharacter& target, const geo::MixamoClip& result) {
  const geo::Character own = geo::character_as_in_file(target.character);
  geo::MixamoClip written = geo::clip_to_file_rest(result, target.character.rest_change);
  written.skeleton.names = own.skeleton.names;
  write_clip(path, own, written);
}

RetargetOptions default_refinement() {
  RetargetOptions o;
  o.refine = RefineOptions{}.iterations;
  return o;
}

std::string describe_refinement(const RetargetOptions& o) {
  const RefineOptions& r = o.refine_options;
  std::ostringstream text;
  text << std::setprecision(17) << "steps " << o.refine << " window " << o.window << " lr " << r.lr << " leg_step "
       << r.leg_step << " refresh " << r.refresh_every << " contact_gate " << r.contact_gate << " dmi_band "
       << r.dmi_band << " inside_band " << r.inside_band << " surface_offset " << r.surface_offset << " margin "
       << r.margin << " root_scale " << r.root_scale << " foot_speed " << r.foot_speed << " foot_below "
       << r.foot_below << " foot_band " << r.foot_contact.height_band << " foot_limit " << r.foot_contact.speed_limit
       << " weights";
  RefineWeights w = r.weights;
  for (const double* v : w.values()) text << ' ' << *v;
  text << " guard " << o.guard;
  if (o.guard) {
    text << " tolerance " << o.guard_tolerance << " relative " << o.guard_relative << " scales";
    for (const double x : o.guard_interaction_scales) text << ' ' << x;
  }
  return text.str();
}

geo::MixamoClip retarget_with_model(MeshRetModel<float>& model, const PreparedCharacter& source,
                                    const PreparedCharacter& target, const geo::MixamoClip& input) {
  RetargetOptions o;
  o.model = &model;
  return retarget_clip(source, target, input, o);
}

}  // namespace meshret
