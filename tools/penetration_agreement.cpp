// How well the penetration term's sign agrees with the penetration metric, on real data.
//
// The term (meshret/penetration.h) calls a query point inside when its signed depth against the
// nearest torso/head point is positive; the metric (penetration_percent, meshret/metrics.h)
// calls an arm vertex inside when its generalised winding number against the posed torso
// exceeds 0.5. This program plays the real Mixamo clips of Mousey and Ortiz, copy-retargeted
// (same rotations, root scaled by the hip heights), on several real characters, in windows of
// 30 consecutive frames at 30 fps (what the refinement refreshes at once), and prints per
// character and sign variant (the term's own: interpolated normals with the rim queries left
// out; and the normal's sign alone, which counts rim queries too): the share inside by the
// winding number, agreement, false inside and false outside (shares of the queries), over all
// queries and over those within 0.5 R of the obstacle (R the arm radius), and the time per frame
// of nearest_obstacles. The winding number sees the torso only, so queries whose nearest obstacle
// point is on the head are left out of the agreement and counted on their own (head %); rim %
// is the share of the others whose nearest point is on the obstacle's open rim.
//
// --junction prints, instead, what the shoulder junction rule rests on: all arm vertices binned
// by their rest distance to the shoulder joint (in upper-arm lengths), with their mean weight on
// Spine2 and the clavicles, the share whose penalty is already active in the rest pose, and the
// share inside the torso at rest and over the clips (every 5th frame).
//
//   penetration_agreement [DATA_DIR] [--windows N] [--characters A,B,..] [--junction]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "cli/args.h"
#include "formats/character_npz.h"
#include "geometry/skinning.h"
#include "geometry/winding_number.h"
#include "meshret/evaluate.h"
#include "meshret/penetration.h"
#include "meshret/posing.h"
#include "meshret/sensors.h"

namespace fs = std::filesystem;
using namespace meshret;
using Clock = std::chrono::steady_clock;

namespace {

// World transforms [T, J, 3, 4] of a clip on a character's skeleton.
Tensor<double> world_transforms(const geo::Character& c, const geo::MixamoClip& clip) {
  const int64_t T = clip.frame_count();
  Tensor<double> offsets = Tensor<double>::empty({kJoints, 3}), root = Tensor<double>::empty({T, 3});
  for (int j = 0; j < kJoints; ++j)
    for (int k = 0; k < 3; ++k) offsets.data()[j * 3 + k] = c.skeleton.offsets(j, k);
  for (int64_t t = 0; t < T; ++t)
    for (int k = 0; k < 3; ++k) root.data()[t * 3 + k] = clip.root(t, k);
  return ag::forward_kinematics(quaternions_to_matrices<double>(clip.Q, {T, kJoints}), offsets, root, c.skeleton.parents);
}

// The character's vertices posed by frame t of transforms [T, J, 3, 4] (V x 3).
Eigen::MatrixX3d posed_mesh(const geo::Character& c, const Eigen::SparseMatrix<double, Eigen::RowMajor>& lbs,
                            const Tensor<double>& G, int64_t t) {
  Eigen::MatrixXd A(88, 3);
  for (int j = 0; j < kJoints; ++j) {
    Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> Gj(G.data() + (t * kJoints + j) * 12);
    A.block(4 * j, 0, 3, 3) = Gj.leftCols<3>().transpose();
    A.row(4 * j + 3) = (Gj.col(3) - Gj.leftCols<3>() * c.rest_joints.row(j).transpose()).transpose();
  }
  return lbs * A;
}

struct Tally {
  int64_t n = 0, inside = 0, agree = 0, false_inside = 0, false_outside = 0;
  void add(bool term_inside, bool metric_inside) {
    ++n;
    inside += metric_inside;
    agree += term_inside == metric_inside;
    false_inside += term_inside && !metric_inside;
    false_outside += !term_inside && metric_inside;
  }
  void add(const Tally& o) {
    n += o.n, inside += o.inside, agree += o.agree, false_inside += o.false_inside, false_outside += o.false_outside;
  }
  double pct(int64_t k) const { return n ? 100.0 * double(k) / double(n) : 0; }
};

// The sign variants compared: the term's own (interpolated normals, rim left out) and the others.
struct Variant {
  const char* name;
  ObstacleNormal normal;
  bool leave_out_rim;
};
constexpr Variant kVariants[4] = {{"interp, rim out", ObstacleNormal::Interpolated, true},
                                  {"interp, sign only", ObstacleNormal::Interpolated, false},
                                  {"face, rim out", ObstacleNormal::Face, true},
                                  {"face, sign only", ObstacleNormal::Face, false}};

struct Row {
  Tally all, near;
  int64_t queries = 0, on_head = 0, on_rim = 0, frames = 0;
  double seconds = 0;  // in nearest_obstacles
  void add(const Row& o) {
    all.add(o.all), near.add(o.near);
    queries += o.queries, on_head += o.on_head, on_rim += o.on_rim, frames += o.frames, seconds += o.seconds;
  }
  void print(const std::string& name, const char* variant) const {
    auto share = [](int64_t k, int64_t n) { return n ? 100.0 * double(k) / double(n) : 0.0; };
    std::printf("%-19s %-18s %6.1f %6.1f | %8lld %6.2f %7.2f %7.2f %7.2f | %7lld %6.2f %7.2f %7.2f %7.2f | %8.2f\n",
                name.c_str(), variant, share(on_head, queries), share(on_rim, queries - on_head), (long long)all.n,
                all.pct(all.inside), all.pct(all.agree), all.pct(all.false_inside), all.pct(all.false_outside),
                (long long)near.n, near.pct(near.inside), near.pct(near.agree), near.pct(near.false_inside),
                near.pct(near.false_outside), frames ? 1e3 * seconds / double(frames) : 0.0);
  }
};

// The clips both source characters have (each played from its own character), 30 fps.
struct Source {
  const geo::Character* character;
  geo::MixamoClip clip;
  std::string name;
};

std::vector<int> torso_faces(const geo::Character& c) { return c.faces_of_part(geo::BodyPart::Torso); }

// Windows of 30 frames at evenly spaced starts.
std::vector<geo::MixamoClip> windows_of(const geo::MixamoClip& clip, int windows) {
  std::vector<geo::MixamoClip> out;
  const int T = clip.frame_count(), W = 30;
  for (int k = 0; k < windows && T >= W; ++k)
    out.push_back(geo::clip_frames(clip, (T - W) * (k + 1) / (windows + 1), W));
  return out;
}

void agreement(const std::vector<geo::Character>& targets, const std::vector<Source>& sources, int windows) {
  std::printf("%-19s %-18s %6s %6s | %8s %6s %7s %7s %7s | %7s %6s %7s %7s %7s | %8s\n", "character", "sign", "head%",
              "rim%", "n all", "in%", "agree%", "f.in%", "f.out%", "n <.5R", "in%", "agree%", "f.in%", "f.out%",
              "ms/frame");
  Row totals[4];
  for (const geo::Character& c : targets) {
    const double R = derive_sensors(c).arm_radius;
    const PenetrationQueries<double> q = make_penetration_queries<double>(c);
    const PenetrationObstacle obstacle = make_penetration_obstacle(c);
    const auto lbs = geo::lbs_matrix_sparse(c.V, c.W);
    const std::vector<int> torso = torso_faces(c);
    Row rows[4];
    for (const Source& s : sources) {
      const geo::MixamoClip copy = copy_retarget(s.clip, *s.character, c);
      for (const geo::MixamoClip& window : windows_of(copy, windows)) {
        const Tensor<double> G = world_transforms(c, window);
        Tensor<double> v;
        {
          ag::NoGradGuard no_grad;
          v = ag::skin(G, q.rest_points, q.rest_joints, q.joints, q.weights, false);
        }
        // The metric's inside test for every query of every frame.
        const int64_t T = window.frame_count(), Q = q.size();
        std::vector<uint8_t> inside(T * Q);
        geo::WindingNumberTree tree;
        for (int64_t t = 0; t < T; ++t) {
          const Eigen::MatrixX3d posed = posed_mesh(c, lbs, G, t);
          if (t == 0)
            tree.build(posed, c.F, torso);
          else
            tree.refit(posed);
          for (int64_t i = 0; i < Q; ++i)
            inside[t * Q + i] =
                tree.query(Eigen::Vector3d(Eigen::Map<const Eigen::Vector3d>(v.data() + (t * Q + i) * 3))) > 0.5;
        }
        for (int k = 0; k < 4; k += 2) {  // one nearest_obstacles call per normal, two variants each
          const auto start = Clock::now();
          const ObstacleTargets<double> o = nearest_obstacles(obstacle, q, G, kVariants[k].normal);
          const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
          for (int m = k; m < k + 2; ++m) {
            Row& r = rows[m];
            r.seconds += seconds;
            r.frames += T;
            for (int64_t at = 0; at < T * Q; ++at) {
              ++r.queries;
              if (o.on_head[at]) {
                ++r.on_head;
                continue;
              }
              r.on_rim += o.on_rim[at];
              const Eigen::Vector3d vv = Eigen::Map<const Eigen::Vector3d>(v.data() + at * 3);
              const Eigen::Vector3d u = Eigen::Map<const Eigen::Vector3d>(o.u.data() + at * 3);
              const Eigen::Vector3d n = Eigen::Map<const Eigen::Vector3d>(o.n.data() + at * 3);
              const bool term_inside = (u - vv).dot(n) > 0 && !(kVariants[m].leave_out_rim && o.on_rim[at]);
              r.all.add(term_inside, inside[at]);
              if ((u - vv).norm() < 0.5 * R) r.near.add(term_inside, inside[at]);
            }
          }
        }
      }
    }
    for (int m = 0; m < 2; ++m) rows[m].print(c.name, kVariants[m].name);
    for (int m = 0; m < 4; ++m) totals[m].add(rows[m]);
    std::fflush(stdout);
  }
  for (int m = 0; m < 4; ++m) totals[m].print("all", kVariants[m].name);
}

// All arm vertices, binned by rest distance to the shoulder joint in upper-arm lengths.
void junction(const std::vector<geo::Character>& targets, const std::vector<Source>& sources, int windows) {
  constexpr int kBins = 12;  // 0.0-0.1, ..., 1.0-1.1, >= 1.1
  struct Bin {
    int64_t vertices = 0, rest_active = 0, rest_inside = 0, frames = 0, inside = 0;
    double junction_weight = 0;
  };
  std::printf(
      "per bin of rest distance to the shoulder joint / upper-arm length: arm vertices, mean weight on "
      "Spine2+clavicles,\n%% with the penalty active in the rest pose (s/R + 0.05 > 0), %% inside the torso "
      "(winding number) at rest, and over the clips' frames\n");
  std::map<std::string, std::vector<Bin>> all;
  std::vector<Bin> sum(kBins);
  for (const geo::Character& c : targets) {
    const double R = derive_sensors(c).arm_radius;
    PenetrationOptions everything;
    everything.points_per_arm = 1 << 30;
    everything.min_shoulder_distance = 0;
    const PenetrationQueries<double> q = make_penetration_queries<double>(c, everything);
    const PenetrationObstacle obstacle = make_penetration_obstacle(c);
    const auto lbs = geo::lbs_matrix_sparse(c.V, c.W);
    const std::vector<int> torso = torso_faces(c);
    std::vector<int> bin(q.size());
    std::vector<Bin> bins(kBins);
    for (int i = 0; i < q.size(); ++i) {
      const int v = q.vertices[i];
      const int shoulder = i < q.left_count ? geo::LeftArm : geo::RightArm;
      const int elbow = i < q.left_count ? geo::LeftForeArm : geo::RightForeArm;
      const double d = (c.V.row(v) - c.rest_joints.row(shoulder)).norm() /
                       (c.rest_joints.row(elbow) - c.rest_joints.row(shoulder)).norm();
      bin[i] = std::min(kBins - 1, int(d * 10));
      ++bins[bin[i]].vertices;
      bins[bin[i]].junction_weight += c.W(v, geo::Spine2) + c.W(v, geo::LeftShoulder) + c.W(v, geo::RightShoulder);
    }
    // The rest pose: identity rotations at the rest joints.
    geo::MixamoClip rest;
    rest.skeleton = c.skeleton;
    rest.Q = geo::identity_rotations(1, kJoints);
    rest.root = c.rest_joints.row(0);
    const Tensor<double> G0 = world_transforms(c, rest);
    const ObstacleTargets<double> o = nearest_obstacles(obstacle, q, G0);
    const Tensor<double> s = penetration_depths(q, o, G0);
    const Eigen::VectorXd w0 =
        geo::WindingNumberTree(c.V, c.F, torso)
            .query(Eigen::MatrixX3d(Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
                q.rest_points.data(), q.size(), 3)));
    for (int i = 0; i < q.size(); ++i) {
      bins[bin[i]].rest_active += o.counted.data()[i] > 0 && s.data()[i] / R + 0.05 > 0;
      bins[bin[i]].rest_inside += w0[i] > 0.5;
    }
    for (const Source& src : sources) {
      const geo::MixamoClip copy = copy_retarget(src.clip, *src.character, c);
      for (const geo::MixamoClip& window : windows_of(copy, windows)) {
        const Tensor<double> G = world_transforms(c, window);
        geo::WindingNumberTree tree;
        for (int64_t t = 0; t < window.frame_count(); t += 5) {
          const Eigen::MatrixX3d posed = posed_mesh(c, lbs, G, t);
          tree.build(posed, c.F, torso);
          for (int i = 0; i < q.size(); ++i) {
            ++bins[bin[i]].frames;
            bins[bin[i]].inside += tree.query(Eigen::Vector3d(posed.row(q.vertices[i]).transpose())) > 0.5;
          }
        }
      }
    }
    all[c.name] = bins;
    for (int b = 0; b < kBins; ++b) {
      sum[b].vertices += bins[b].vertices, sum[b].rest_active += bins[b].rest_active;
      sum[b].rest_inside += bins[b].rest_inside, sum[b].frames += bins[b].frames, sum[b].inside += bins[b].inside;
      sum[b].junction_weight += bins[b].junction_weight;
    }
  }
  all["(all)"] = sum;
  for (const auto& [name, bins] : all) {
    std::printf("\n%-20s %9s %8s %8s %8s %8s %9s\n", name.c_str(), "distance", "vertices", "weight", "active%",
                "inside%", "clip in%");
    for (int b = 0; b < kBins; ++b) {
      const Bin& x = bins[b];
      const double n = double(std::max<int64_t>(1, x.vertices));
      char label[16];
      std::snprintf(label, sizeof label, b + 1 < kBins ? "%.1f-%.1f" : ">= %.1f", 0.1 * b, 0.1 * (b + 1));
      std::printf("%-20s %9s %8lld %8.3f %8.1f %8.1f %9.1f\n", "", label, (long long)x.vertices, x.junction_weight / n,
                  100.0 * double(x.rest_active) / n, 100.0 * double(x.rest_inside) / n,
                  100.0 * double(x.inside) / double(std::max<int64_t>(1, x.frames)));
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  return cli::run_tool("penetration_agreement", [&] {
    const cli::Args args(argc, argv, 1, {"windows", "characters"}, {"junction"}, 1);
    if (args.help()) {
      std::printf(
          "penetration_agreement [DATA_DIR] [--windows N] [--characters A,B,..] [--junction]\n"
          "  sign of the penetration term against the winding-number inside test, on real clips\n");
      return 0;
    }
    const std::string dir = args.positional().empty() ? "../shared/data/mixamo" : args.positional()[0];
    const std::vector<std::string> names =
        args.has("characters") ? args.list("characters")
                               : std::vector<std::string>{"Mousey", "Ortiz", "AJ", "Big_Vegas", "Castle_Guard", "Kaya",
                                                          "Warrok_W_Kurniawan"};
    const int windows = int(args.integer("windows", 2));
    const bool junction_table = args.has("junction");
    auto load = [&](const std::string& name) {
      for (const char* split : {"test", "train"}) {
        const std::string path = dir + "/characters/" + split + "/" + name + ".npz";
        if (!fs::exists(path)) continue;
        geo::CharacterLoadResult r = geo::load_character_npz(path);
        if (!r.ok()) throw std::runtime_error(r.error);
        return r.character;
      }
      throw std::runtime_error("no character " + name + " under " + dir + "/characters");
    };
    const geo::Character mousey = load("Mousey"), ortiz = load("Ortiz");
    std::vector<Source> sources;
    for (const auto& [character, folder] : {std::pair{&mousey, "Mousey"}, std::pair{&ortiz, "Ortiz"}}) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(dir + "/motions/" + folder)) files.push_back(e.path());
      std::sort(files.begin(), files.end());
      for (const fs::path& p : files) {
        geo::MixamoClip clip = resample_clip(load_clip(p.string()), 30);
        clip.skeleton = character->skeleton;  // an input plays on its character's skeleton
        sources.push_back({character, clip, std::string(folder) + "/" + p.stem().string()});
      }
    }
    std::vector<geo::Character> targets;
    for (const std::string& name : names) targets.push_back(load(name));
    std::printf("%zu clips (Mousey's and Ortiz's, copy-retargeted), %d windows of 30 frames each, %zu characters\n\n",
                sources.size(), windows, targets.size());
    if (junction_table)
      junction(targets, sources, windows);
    else
      agreement(targets, sources, windows);
    return 0;
  });
}
