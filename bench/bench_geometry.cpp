// bench_geometry: ray casting, inside tests and FK + skinning throughput on the largest shared
// character (Ortiz) and one of its real clips, or on a synthetic stand-in when
// MESHRET_SHARED_DATA is absent. Prints a table; asserts nothing.
//
//   bench_geometry [shared_data_dir]
#include "cli/args.h"
#include "geometry/aabb_tree.h"
#include "formats/bvh_file.h"
#include "formats/character_npz.h"
#include "geometry/forward_kinematics.h"
#include "formats/mixamo_reduction.h"
#include "geometry/skinning.h"
#include "geometry/winding_number.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>

using namespace geo;

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string cpu_name() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

// Runs f with `threads` OpenMP threads, repeating until min_seconds elapsed, three times;
// returns the best items per second of the three (the machine is shared, so the best trial is
// the least disturbed one).
template <class F>
double rate(F&& f, double items, int threads, double min_seconds = 0.3) {
  omp_set_num_threads(threads);
  f();  // warm up
  double best = 0;
  for (int trial = 0; trial < 3; ++trial) {
    int reps = 0;
    const double t0 = now();
    double t;
    do {
      f();
      ++reps;
      t = now() - t0;
    } while (t < min_seconds);
    best = std::max(best, items * reps / t);
  }
  return best;
}

void row(const char* what, const char* unit, double r1, double r2, const std::string& note) {
  char b2[32];
  if (r2 > 0) std::snprintf(b2, sizeof b2, "%14.4g", r2);
  else std::snprintf(b2, sizeof b2, "%14s", "-");
  std::printf("| %-44s | %14.4g | %s | %-10s | %s\n", what, r1, b2, unit, note.c_str());
}
// The character and clip measured on, and the second column's thread count.
struct Subject {
  const Character& c;
  const MixamoClip& clip;
  int frames;    // of the clip
  int threads2;  // 2, or 1 on a one-core machine
  Matrix3dList Rw;  // the clip posed: world rotations and positions, T*J
  Eigen::MatrixX3d Pw;
  Eigen::MatrixXd M;  // the skinning matrix, dense and sparse (skinning.h)
  Eigen::SparseMatrix<double, Eigen::RowMajor> Ms;
};

// Closest-hit rays from random points on the bones (inside the body): the whole mesh, the arms
// alone (label-masked), and brute force.
void bench_rays(const Subject& s) {
  const Character& c = s.c;
  const int threads2 = s.threads2;
  const double t0 = now();
  AabbTree tree(c.V, c.F, c.face_part);
  const double t_build = now() - t0;
  const int R = 200000;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> n(0, 1);
  Eigen::MatrixX3d O(R, 3), D(R, 3);
  for (int i = 0; i < R; ++i) {
    int j = 1 + static_cast<int>(u(rng) * (kMixamoJoints - 1));
    j = std::min(j, kMixamoJoints - 1);
    const int p = mixamo_parents()[j];
    const double l = u(rng);
    O.row(i) = (1 - l) * c.rest_joints.row(p) + l * c.rest_joints.row(j);
    D.row(i) = Eigen::RowVector3d(n(rng), n(rng), n(rng)).normalized();
  }
  long hits = 0;
  auto cast_all = [&] {
    long h = 0;
#pragma omp parallel for schedule(dynamic, 1024) reduction(+ : h)
    for (int i = 0; i < R; ++i) h += tree.closest_hit(O.row(i).transpose(), D.row(i).transpose()).hit();
    hits = h;
  };
  const double rays1 = rate(cast_all, R, 1), rays2 = rate(cast_all, R, threads2);
  row("rays, closest hit, whole mesh", "rays/s", rays1, rays2,
      std::to_string(100 * hits / R) + "% hit; tree built in " + std::to_string(static_cast<int>(1e3 * t_build)) + " ms");
  const uint64_t arms = (uint64_t{1} << static_cast<int>(BodyPart::LeftArm)) | (uint64_t{1} << static_cast<int>(BodyPart::RightArm));
  auto cast_part = [&] {
    long h = 0;
#pragma omp parallel for schedule(dynamic, 1024) reduction(+ : h)
    for (int i = 0; i < R; ++i) h += tree.closest_hit(O.row(i).transpose(), D.row(i).transpose(), arms).hit();
    hits = h;
  };
  const double part1 = rate(cast_part, R, 1), part2 = rate(cast_part, R, threads2);
  row("rays, closest hit, arm triangles only", "rays/s", part1, part2, "label-masked query");
  const int RB = 2000;
  auto cast_brute = [&] {
#pragma omp parallel for schedule(dynamic, 16)
    for (int i = 0; i < RB; ++i) closest_hit_brute_force(c.V, c.F, O.row(i).transpose(), D.row(i).transpose());
  };
  row("rays, brute force (reference)", "rays/s", rate(cast_brute, RB, 1), rate(cast_brute, RB, threads2), "every triangle");
}

// Inside tests: every arm vertex of a posed frame against the posed torso segments.
void bench_inside(const Subject& s) {
  const Character& c = s.c;
  const int threads2 = s.threads2;
  const int frame = s.frames / 2;
  const Eigen::MatrixX3d Vp = s.M * lbs_transforms(c.rest_joints, s.Rw, s.Pw, frame);
  const std::vector<int> torso = c.faces_of_part(BodyPart::Torso);
  std::vector<int> arm_v = c.vertices_of_part(BodyPart::LeftArm);
  const std::vector<int> rarm = c.vertices_of_part(BodyPart::RightArm);
  arm_v.insert(arm_v.end(), rarm.begin(), rarm.end());
  Eigen::MatrixX3d A(arm_v.size(), 3);
  for (size_t i = 0; i < arm_v.size(); ++i) A.row(i) = Vp.row(arm_v[i]);
  WindingNumberTree wtree(c.V, c.F, torso);
  Eigen::MatrixX3d A0(arm_v.size(), 3);
  for (size_t i = 0; i < arm_v.size(); ++i) A0.row(i) = c.V.row(arm_v[i]);
  const double rest_inside = wtree.inside_fraction(A0);
  const Eigen::MatrixX3d rest = c.V;
  bool posed_now = false;
  const double refits = rate([&] { wtree.refit((posed_now = !posed_now) ? Vp : rest); }, 1, 1);
  wtree.refit(Vp);
  const int NA = static_cast<int>(A.rows());
  long inside = 0;
  auto inside_all = [&] {
    long k = 0;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : k)
    for (int i = 0; i < NA; ++i) k += wtree.query(Eigen::Vector3d(A.row(i).transpose())) > 0.5;
    inside = k;
  };
  const double in1 = rate(inside_all, NA, 1), in2 = rate(inside_all, NA, threads2);
  char note[256];
  std::snprintf(note, sizeof note, "%d arm vertices vs %zu torso triangles; frame %d: %.2f%% inside (rest pose %.2f%%)",
                NA, torso.size(), frame, 100.0 * inside / NA, 100.0 * rest_inside);
  row("inside queries, winding-number tree", "queries/s", in1, in2, note);
  row("winding-number tree refit to a posed mesh", "refits/s", refits, 0, "serial; moments bottom-up, exact radii");
  Eigen::MatrixX3i Ft(torso.size(), 3);
  for (size_t i = 0; i < torso.size(); ++i) Ft.row(i) = c.F.row(torso[i]);
  const int NE = std::min(NA, 400);
  auto inside_exact = [&] {
#pragma omp parallel for schedule(dynamic, 8)
    for (int i = 0; i < NE; ++i) winding_number(Vp, Ft, A.row(i).transpose());
  };
  row("inside queries, exact winding number", "queries/s", rate(inside_exact, NE, 1), rate(inside_exact, NE, threads2),
      "sum over every torso triangle (reference)");

}

// Forward kinematics and skinning of the whole clip: dense, sparse, FK alone, the plain loop.
void bench_skinning(const Subject& s) {
  const Character& c = s.c;
  const MixamoClip& clip = s.clip;
  const int T = s.frames, threads2 = s.threads2;
  const Eigen::MatrixXd& M = s.M;
  const Eigen::SparseMatrix<double, Eigen::RowMajor>& Ms = s.Ms;
  char note[256];
  auto fk_skin = [&] {
    Matrix3dList Rl;
    Eigen::MatrixX3d Pl;
    forward_kinematics(c.skeleton, clip.Q, clip.root, Rl, Pl);
#pragma omp parallel for schedule(static)
    for (int t = 0; t < T; ++t) {
      const Eigen::MatrixXd Vt = M * lbs_transforms(c.rest_joints, Rl, Pl, t);
      (void)Vt;
    }
  };
  std::snprintf(note, sizeof note, "%d vertices; dense (V x 88)(88 x 3) product per frame", c.vertex_count());
  row("FK + skinning, dense lbs_matrix", "frames/s", rate(fk_skin, T, 1), rate(fk_skin, T, threads2), note);
  auto fk_skin_sparse = [&] {
    Matrix3dList Rl;
    Eigen::MatrixX3d Pl;
    forward_kinematics(c.skeleton, clip.Q, clip.root, Rl, Pl);
#pragma omp parallel for schedule(static)
    for (int t = 0; t < T; ++t) {
      const Eigen::MatrixXd Vt = Ms * lbs_transforms(c.rest_joints, Rl, Pl, t);
      (void)Vt;
    }
  };
  std::snprintf(note, sizeof note, "whole clip of %d frames; %ld nonzeros", T, static_cast<long>(Ms.nonZeros()));
  row("FK + skinning, sparse lbs_matrix", "frames/s", rate(fk_skin_sparse, T, 1), rate(fk_skin_sparse, T, threads2), note);
  auto fk_only = [&] {
    Matrix3dList Rl;
    Eigen::MatrixX3d Pl;
    forward_kinematics(c.skeleton, clip.Q, clip.root, Rl, Pl);
  };
  row("FK only, 22 joints", "frames/s", rate(fk_only, T, 1), 0, "serial (one call per clip)");
  const int TP = std::min(T, 60);
  auto skin_plain = [&] {
#pragma omp parallel for schedule(static)
    for (int t = 0; t < TP; ++t) {
      const Eigen::MatrixX3d Vt = linear_blend_skinning(c.V, c.W, c.rest_joints, s.Rw, s.Pw, t);
      (void)Vt;
    }
  };
  row("skinning, plain loop (reference)", "frames/s", rate(skin_plain, TP, 1), rate(skin_plain, TP, threads2),
      "per vertex, per nonzero weight");
}

}  // namespace

int run(int argc, char** argv) {
  const meshret::cli::Args args(argc, argv, 1, {}, {}, 1);
  if (args.help()) {
    std::printf("bench_geometry [DATA_DIR]: posing, skinning, rays and inside tests on Ortiz (DATA_DIR/mixamo; "
                "default %s)\n", MESHRET_SHARED_DATA);
    return 0;
  }
  const std::string data = args.positional().empty() ? MESHRET_SHARED_DATA : args.positional()[0];
  const std::string npz = data + "/mixamo/characters/test/Ortiz.npz";
  const std::string bvh = data + "/mixamo/motions/Ortiz/Gangnam_Style.bvh";
  if (!std::filesystem::exists(npz) || !std::filesystem::exists(bvh)) {
    std::printf("bench_geometry: no shared data at %s (needs mixamo/characters/test/Ortiz.npz and "
                "mixamo/motions/Ortiz/Gangnam_Style.bvh); nothing to measure\n",
                data.c_str());
    return 0;
  }
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  const int threads2 = std::min(2, std::max(1, cores));
  double t0 = now();
  const CharacterLoadResult cr = load_character_npz(npz);
  const double t_load = now() - t0;
  if (!cr.ok()) {
    std::printf("bench_geometry: %s\n", cr.error.c_str());
    return 0;
  }
  const Character& c = cr.character;
  t0 = now();
  const BvhReadResult br = read_bvh(bvh);
  const double t_bvh = now() - t0;
  if (!br.ok()) {
    std::printf("bench_geometry: %s\n", br.error.c_str());
    return 0;
  }
  t0 = now();
  const MixamoReductionResult mr = reduce_to_mixamo(br.bvh, bvh);
  const double t_red = now() - t0;
  const MixamoClip& clip = mr.clip;
  const int T = clip.frame_count();

  std::printf("bench_geometry on %s, %d hardware threads (OpenMP over queries / frames)\n", cpu_name().c_str(), cores);
  std::printf("character %s: %d vertices, %d triangles; clip %s: %d frames, %d joints in the file\n", c.name.c_str(),
              c.vertex_count(), c.face_count(), std::filesystem::path(bvh).filename().c_str(), T, br.bvh.joint_count());
  std::printf("load npz %.1f ms, read BVH %.1f ms, reduce to 22 joints %.1f ms\n\n", 1e3 * t_load, 1e3 * t_bvh,
              1e3 * t_red);
  std::printf("| %-44s | %14s | %14s | %-10s | %s\n", "measure", "1 thread", (std::to_string(threads2) + " threads").c_str(),
              "unit", "note");
  std::printf("|%s|%s|%s|%s|\n", std::string(46, '-').c_str(), std::string(16, '-').c_str(), std::string(16, '-').c_str(),
              std::string(12, '-').c_str());

  Subject subject{c, clip, T, threads2, {}, {}, lbs_matrix(c.V, c.W), lbs_matrix_sparse(c.V, c.W)};
  forward_kinematics(c.skeleton, clip.Q, clip.root, subject.Rw, subject.Pw);
  bench_rays(subject);
  bench_inside(subject);
  bench_skinning(subject);
  return 0;
}

int main(int argc, char** argv) {
  return meshret::cli::run_tool("bench_geometry", [&] { return run(argc, argv); });
}
