#include "synth/character_generator.h"

#include "files/atomic_file.h"
#include "formats/npz.h"
#include "formats/weights_file.h"
#include "geometry/skeleton.h"
#include "synth/contour_grid.h"
#include "synth/mesh_checks.h"
#include "synth/random.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <map>
#include <sstream>

namespace synth {

using Eigen::Vector3d;

const char* body_type_name(BodyType t) {
  static const char* n[] = {"thin", "average", "heavy", "obese", "random"};
  return n[int(t)];
}

CharacterParams random_character_params(uint64_t seed, BodyType type, const std::string& name) {
  Rng r(seed);
  CharacterParams p;
  p.name = name;
  p.height = r.uniform(120, 200);
  p.leg_ratio = r.uniform(0.44, 0.52);
  p.arm_ratio = r.uniform(0.29, 0.35);
  p.shoulder_width = r.uniform(0.10, 0.125);
  switch (type) {
    case BodyType::Thin: p.torso_girth = r.uniform(0.8, 0.95); break;
    case BodyType::Average: p.torso_girth = r.uniform(1.0, 1.2); break;
    case BodyType::Heavy: p.torso_girth = r.uniform(1.3, 1.6); break;
    case BodyType::Obese: p.torso_girth = r.uniform(1.7, 2.0); break;
    case BodyType::Random: p.torso_girth = r.uniform(0.8, 2.0); break;
  }
  const double g = (p.torso_girth - 0.8) / 1.2;  // 0 thin .. 1 obese
  p.belly = std::clamp(g * r.uniform(0.5, 1.0) + r.uniform(0.0, 0.25), 0.0, 1.0);
  p.arm_thickness = std::clamp(r.uniform(0.7, 1.1) + 0.5 * g * r.uniform(0.3, 1.0), 0.7, 1.6);
  p.leg_thickness = std::clamp(r.uniform(0.8, 1.1) + 0.4 * g * r.uniform(0.3, 1.0), 0.8, 1.5);
  p.head_scale = r.uniform() < 0.25 ? r.uniform(1.2, 1.4) : r.uniform(0.9, 1.15);
  return p;
}

double BodyPrimitive::distance(const Vector3d& p) const {
  if (kind == Capsule) {
    const Vector3d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
    return (p - (a + t * ab)).norm() - (ra + t * (rb - ra));
  }
  // Ellipsoid: the usual first-order bound k0 (k0 - 1) / k1 (exact on the surface's zero set).
  const Vector3d q = p - a;
  const double k0 = q.cwiseQuotient(axes).norm();
  const double k1 = q.cwiseQuotient(axes.cwiseProduct(axes)).norm();
  if (k1 < 1e-12) return -axes.minCoeff();
  return k0 * (k0 - 1.0) / k1;
}

double BodyLayout::field(const Vector3d& p) const {
  // Polynomial smooth minimum (Quilez): min(a, b) - h^2 k / 4 with h = max(k - |a - b|, 0) / k.
  double d = 1e30;
  for (const BodyPrimitive& q : primitives) {
    const double e = q.distance(p);
    const double h = std::max(blend - std::abs(d - e), 0.0) / blend;
    d = std::min(d, e) - h * h * blend * 0.25;
  }
  return d;
}

BodyLayout body_layout(const CharacterParams& p) {
  using namespace geo;
  const double H = p.height, g = p.torso_girth, at = p.arm_thickness, lt = p.leg_thickness, hs = p.head_scale;
  BodyLayout L;
  L.blend = 0.018 * H;
  Eigen::MatrixX3d J = Eigen::MatrixX3d::Zero(kMixamoJoints, 3);
  auto set = [&](int j, double x, double y, double z) { J.row(j) = Eigen::RowVector3d(x, y, z); };

  // Legs.
  const double ankle_y = 0.045 * H, hip_y = p.leg_ratio * H;
  const double knee_y = ankle_y + 0.5 * (hip_y - ankle_y);
  const double hip_x = 0.052 * H * (0.85 + 0.15 * g);
  const double hips_y = hip_y + 0.025 * H;
  // Head and torso, top down.
  const double ry_head = 0.065 * H * hs;
  const double head_cy = H - ry_head;
  const double head_joint_y = head_cy - 0.6 * ry_head;
  const double neck_y = head_joint_y - 0.035 * H;
  const double len = neck_y - hips_y;
  set(Hips, 0, hips_y, 0);
  set(Spine, 0, hips_y + 0.18 * len, 0);
  set(Spine1, 0, hips_y + 0.38 * len, 0);
  set(Spine2, 0, hips_y + 0.60 * len, 0);
  set(Neck, 0, neck_y, 0);
  set(Head, 0, head_joint_y, 0.004 * H);
  const double chest_rx = 0.088 * H * (0.8 + 0.2 * g);
  const double shoulder_y = J(Spine2, 1) + 0.6 * (neck_y - J(Spine2, 1));
  const double arm_x = std::max(p.shoulder_width * H, 0.95 * chest_rx + 0.02 * H);
  const double upper = 0.53 * p.arm_ratio * H, fore = 0.47 * p.arm_ratio * H, hand_len = 0.105 * H;
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;  // left is +X
    const int up = side == 0 ? LeftUpLeg : RightUpLeg;
    set(up, s * hip_x, hip_y, 0);
    set(up + 1, s * hip_x * 0.97, knee_y, 0.004 * H);
    set(up + 2, s * hip_x * 0.95, ankle_y, -0.005 * H);
    set(up + 3, s * hip_x * 0.95, 0.014 * H, 0.075 * H);
    const int sh = side == 0 ? LeftShoulder : RightShoulder;
    set(sh, s * 0.025 * H, shoulder_y, 0);
    set(sh + 1, s * arm_x, shoulder_y - 0.008 * H, 0);
    set(sh + 2, s * (arm_x + upper), shoulder_y - 0.008 * H, 0);
    set(sh + 3, s * (arm_x + upper + fore), shoulder_y - 0.008 * H, 0);
  }
  L.joints = J;
  auto row = [&](int j) { return Vector3d(J.row(j).transpose()); };
  auto capsule = [&](const Vector3d& a, const Vector3d& b, double ra, double rb) {
    BodyPrimitive q;
    q.kind = BodyPrimitive::Capsule;
    q.a = a, q.b = b, q.ra = ra, q.rb = rb;
    return q;
  };
  auto ellipsoid = [&](const Vector3d& c, const Vector3d& axes) {
    BodyPrimitive q;
    q.kind = BodyPrimitive::Ellipsoid;
    q.a = c, q.axes = axes;
    return q;
  };

  // Torso.
  const BodyPrimitive pelvis = ellipsoid(Vector3d(0, hips_y - 0.01 * H, -0.005 * H),
                                         Vector3d(0.085 * H * (0.85 + 0.15 * g), 0.07 * H, 0.06 * H * (0.8 + 0.2 * g)));
  const BodyPrimitive abdomen = ellipsoid(Vector3d(0, J(Spine1, 1) - 0.02 * H, 0),
                                          Vector3d(0.075 * H * (0.75 + 0.25 * g), 0.09 * H, 0.05 * H * (0.7 + 0.3 * g)));
  const double bz = (0.04 + 0.05 * p.belly) * H * (0.7 + 0.3 * g);
  const BodyPrimitive belly = ellipsoid(Vector3d(0, J(Spine, 1) + 0.01 * H, 0.02 * H + 0.045 * H * p.belly * (g - 0.5)),
                                        Vector3d(0.065 * H * (0.7 + 0.3 * g), 0.075 * H * (0.6 + 0.4 * p.belly), bz));
  const BodyPrimitive chest = ellipsoid(Vector3d(0, J(Spine2, 1), 0.003 * H),
                                        Vector3d(chest_rx, 0.1 * H, 0.055 * H * (0.75 + 0.25 * g)));
  const double neck_r = 0.028 * H * (0.9 + 0.1 * g);
  const BodyPrimitive head = ellipsoid(Vector3d(0, head_cy, 0.008 * H), Vector3d(0.055 * H * hs, ry_head, 0.062 * H * hs));
  L.primitives = {pelvis, abdomen, belly, chest, capsule(row(Neck), row(Head), neck_r, neck_r), head};

  L.skin_bones.assign(kMixamoJoints, BodyPrimitive{});
  auto mean_xz = [](const BodyPrimitive& e) { return 0.5 * (e.axes.x() + e.axes.z()); };
  L.skin_bones[Hips] = capsule(row(Hips), row(Spine), mean_xz(pelvis), mean_xz(belly));
  L.skin_bones[Spine] = capsule(row(Spine), row(Spine1), mean_xz(belly), mean_xz(abdomen));
  L.skin_bones[Spine1] = capsule(row(Spine1), row(Spine2), mean_xz(abdomen), mean_xz(chest));
  L.skin_bones[Spine2] = capsule(row(Spine2), row(Neck), mean_xz(chest), neck_r * 1.5);
  L.skin_bones[Neck] = capsule(row(Neck), row(Head), neck_r, neck_r);
  L.skin_bones[Head] = capsule(row(Head), Vector3d(0, H, 0), mean_xz(head), mean_xz(head));

  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;
    const int up = side == 0 ? LeftUpLeg : RightUpLeg;
    const double r_thigh = 0.055 * H * lt * (0.8 + 0.25 * g), r_knee = 0.034 * H * lt, r_ankle = 0.022 * H * lt;
    const double r_foot = 0.022 * H * std::pow(lt, 0.3);
    const Vector3d heel(J(up + 2, 0), r_foot, -0.03 * H), toe(J(up + 3, 0), 0.8 * r_foot, 0.115 * H);
    L.primitives.push_back(capsule(row(up), row(up + 1), r_thigh, r_knee));
    L.primitives.push_back(capsule(row(up + 1), row(up + 2), r_knee, r_ankle));
    L.primitives.push_back(capsule(heel, toe, r_foot, 0.8 * r_foot));
    L.skin_bones[up] = capsule(row(up), row(up + 1), r_thigh, r_knee);
    L.skin_bones[up + 1] = capsule(row(up + 1), row(up + 2), r_knee, r_ankle);
    L.skin_bones[up + 2] = capsule(row(up + 2), row(up + 3), r_ankle, r_foot);
    L.skin_bones[up + 3] = capsule(row(up + 3), toe, 0.9 * r_foot, 0.8 * r_foot);

    const int sh = side == 0 ? LeftShoulder : RightShoulder;
    const double r_sh = 0.036 * H * at * (0.85 + 0.15 * g), r_upper = 0.033 * H * at * (0.85 + 0.15 * g);
    const double r_elbow = 0.025 * H * at, r_wrist = 0.018 * H * at;
    const Vector3d hand_c = row(sh + 3) + Vector3d(s * 0.45 * hand_len, -0.002 * H, 0);
    const Vector3d hand_axes(0.5 * hand_len, 0.014 * H * std::max(1.0, 0.8 + 0.2 * at), 0.033 * H);
    L.primitives.push_back(capsule(row(sh), row(sh + 1), r_sh, r_upper));
    L.primitives.push_back(capsule(row(sh + 1), row(sh + 2), r_upper, r_elbow));
    L.primitives.push_back(capsule(row(sh + 2), row(sh + 3), r_elbow, r_wrist));
    L.primitives.push_back(ellipsoid(hand_c, hand_axes));
    L.skin_bones[sh] = capsule(row(sh), row(sh + 1), r_sh, r_upper);
    L.skin_bones[sh + 1] = capsule(row(sh + 1), row(sh + 2), r_upper, r_elbow);
    L.skin_bones[sh + 2] = capsule(row(sh + 2), row(sh + 3), r_elbow, r_wrist);
    L.skin_bones[sh + 3] = capsule(row(sh + 3), row(sh + 3) + Vector3d(s * hand_len, 0, 0), 0.5 * (hand_axes.y() + hand_axes.z()),
                                   0.5 * (hand_axes.y() + hand_axes.z()));
  }
  return L;
}

Eigen::MatrixXd skin_weights(const Eigen::MatrixX3d& V, const BodyLayout& L, double sigma, int max_influences) {
  const int J = geo::kMixamoJoints;
  const auto& parents = geo::mixamo_parents();
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(V.rows(), J);
  std::vector<std::pair<double, int>> cand;
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const Vector3d p = V.row(v).transpose();
    double d[geo::kMixamoJoints];
    int best = 0;
    for (int j = 0; j < J; ++j) {
      d[j] = L.skin_bones[size_t(j)].distance(p);
      // Above the hip joints the surface is the pelvis, not the thigh (the thigh capsule's cap
      // reaches up there): as on Mixamo skins, Hips dominates the sides of the pelvis.
      if ((j == geo::LeftUpLeg || j == geo::RightUpLeg) && p.y() > L.skin_bones[size_t(j)].a.y())
        d[j] += 2.0 * (p.y() - L.skin_bones[size_t(j)].a.y());
      if (d[j] < d[best]) best = j;
    }
    // The dominant joint and its neighbours in the skeleton.
    cand.clear();
    for (int j = 0; j < J; ++j)
      if (j == best || parents[size_t(j)] == best || parents[size_t(best)] == j)
        cand.emplace_back(std::exp(-(d[j] - d[best]) / sigma), j);
    std::sort(cand.begin(), cand.end(), [](auto& a, auto& b) { return a.first > b.first; });
    if (int(cand.size()) > max_influences) cand.resize(size_t(max_influences));
    double sum = 0;
    for (auto& [w, j] : cand) sum += w;
    for (auto& [w, j] : cand) W(v, j) = w / sum;
  }
  return W;
}

GeneratedCharacter generate_character(const CharacterParams& params, const CharacterBuildOptions& opt) {
  GeneratedCharacter out;
  out.params = params;
  const BodyLayout L = body_layout(params);
  // Bounding box of the primitives.
  Vector3d lo = Vector3d::Constant(1e30), hi = Vector3d::Constant(-1e30);
  for (const BodyPrimitive& q : L.primitives) {
    if (q.kind == BodyPrimitive::Capsule) {
      const double r = std::max(q.ra, q.rb);
      lo = lo.cwiseMin(q.a.cwiseMin(q.b) - Vector3d::Constant(r));
      hi = hi.cwiseMax(q.a.cwiseMax(q.b) + Vector3d::Constant(r));
    } else {
      lo = lo.cwiseMin(q.a - q.axes);
      hi = hi.cwiseMax(q.a + q.axes);
    }
  }
  // First guess: about 1.1 triangles per h^2 of a surface area of 0.8 * height^2 * girth.
  double h = params.height * std::sqrt(0.8 * (0.6 + 0.4 * params.torso_girth) / opt.target_triangles) * 1.05;
  std::string last;
  for (int attempt = 0; attempt < 5; ++attempt) {
    ScalarGrid g;
    g.spacing = h;
    g.origin = lo - Vector3d::Constant(2 * h);
    const Vector3d ext = hi - lo + Vector3d::Constant(4 * h);
    g.nx = int(std::ceil(ext.x() / h)) + 1;
    g.ny = int(std::ceil(ext.y() / h)) + 1;
    g.nz = int(std::ceil(ext.z() / h)) + 1;
    g.values.resize(size_t(g.nx) * g.ny * g.nz);
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i)
          g.values[size_t(i) + size_t(g.nx) * (size_t(j) + size_t(g.ny) * size_t(k))] = L.field(g.position(i, j, k));
    Eigen::MatrixX3d V;
    Eigen::MatrixX3i F;
    contour_grid(g, V, F);
    const int nF = int(F.rows());
    if (nF < opt.min_triangles || nF > opt.max_triangles) {
      last = std::to_string(nF) + " triangles at grid spacing " + std::to_string(h) + " cm";
      // No triangles at all: the grid is coarser than the whole body; halve it (the ratio would be 0).
      h *= nF > 0 ? std::sqrt(double(nF) / opt.target_triangles) : 0.5;
      continue;
    }
    const MeshTopology t = mesh_topology(V, F);
    if (!t.closed_manifold() || t.euler != 2 || t.unused_vertices) {
      last = "grid spacing " + std::to_string(h) + " cm: " + t.summary();
      h *= 0.9;  // a finer grid separates features that touch at this resolution
      continue;
    }
    // Feet on the floor: the lowest vertex at y = 0.
    const double floor_y = V.col(1).minCoeff();
    V.col(1).array() -= floor_y;
    BodyLayout Ls = L;
    for (BodyPrimitive& q : Ls.skin_bones) q.a.y() -= floor_y, q.b.y() -= floor_y;
    Eigen::MatrixX3d P = L.joints;
    P.col(1).array() -= floor_y;

    geo::Character& c = out.character;
    c.name = params.name;
    c.source = "synth:" + params.name;
    c.V = V;
    c.F = F;
    c.W = skin_weights(V, Ls, opt.weight_falloff * params.height, opt.max_influences);
    Eigen::MatrixX3d offsets(geo::kMixamoJoints, 3);
    const auto& parents = geo::mixamo_parents();
    for (int j = 0; j < geo::kMixamoJoints; ++j)
      offsets.row(j) = parents[size_t(j)] < 0 ? P.row(j) : Eigen::RowVector3d(P.row(j) - P.row(parents[size_t(j)]));
    c.skeleton = geo::make_mixamo_skeleton(offsets);
    if (std::string e = geo::finalize_character(c); !e.empty()) {
      out.error = e;
      return out;
    }
    out.grid_spacing = h;
    return out;
  }
  out.error = "synth: character '" + params.name + "': no grid spacing gave one closed surface in range (last: " + last + ")";
  return out;
}

std::string write_character_obj(const std::string& obj_path, const geo::Character& c) {
  std::ostringstream f;
  f << "# " << c.name << ", written by meshret synth (cm, Y up, facing +Z, T-pose)\n";
  f.precision(9);
  for (int v = 0; v < c.vertex_count(); ++v) f << "v " << c.V(v, 0) << ' ' << c.V(v, 1) << ' ' << c.V(v, 2) << '\n';
  for (int t = 0; t < c.face_count(); ++t) f << "f " << c.F(t, 0) + 1 << ' ' << c.F(t, 1) + 1 << ' ' << c.F(t, 2) + 1 << '\n';
  if (std::string error = files::write_file_atomically(obj_path, f.str()); !error.empty()) return error;
  return geo::write_weights_file(std::filesystem::path(obj_path).replace_extension(".weights").string(), c.W, &c.skeleton);
}

std::string write_character_npz(const std::string& path, const geo::Character& c) {
  std::map<std::string, geo::NpyArray> a;
  Eigen::MatrixXd V = c.V;
  V.rowwise() -= c.skeleton.offsets.row(0);  // R2ET: vertices relative to the rest Hips
  a["rest_vertices"] = geo::npy_from_matrix(V);
  a["rest_faces"] = geo::npy_from_matrix(c.F.cast<double>());
  a["skinning_weights"] = geo::npy_from_matrix(c.W);
  a["skeleton"] = geo::npy_from_matrix(c.skeleton.offsets);
  a["joint_names"] = geo::npy_from_strings(c.skeleton.names);
  return geo::write_npz(path, a, true);
}

}  // namespace synth
