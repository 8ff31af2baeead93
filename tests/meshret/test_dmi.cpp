// The DMI field: layout, pair selection against brute force, pair vectors by hand, invariance
// under a rigid motion of the whole body, and gradients.
#include <doctest/doctest.h>

#include <omp.h>

#include <Eigen/Dense>

#include "meshret/dmi.h"
#include "tests/autograd/gradcheck.h"
#include "tests/geometry/synth_character.h"

using namespace meshret;
using Td = Tensor<double>;

namespace {

struct Fixture {
  geo::Character c;
  SensorSet s;
  Rig<float> rig;
  Rig<double> rig_d;
  Fixture() {
    c = geo_test::synth_character(1.0);
    REQUIRE(geo::finalize_character(c).empty());
    s = derive_sensors(c);
    rig = make_rig<float>(c, s);
    rig_d = make_rig<double>(c, s);
  }
};

// Local rotations: random small rotations (6-D near the identity), and a root position.
template <typename T>
PosedSensors<T> random_pose(const Rig<T>& rig, ag::Rng& rng, int frames,
                            const Eigen::Matrix3d& global = Eigen::Matrix3d::Identity(),
                            const Eigen::Vector3d& shift = Eigen::Vector3d::Zero()) {
  Tensor<T> r6 = Tensor<T>::zeros({frames, 22, 6});
  for (int64_t i = 0; i < frames * 22; ++i) {
    r6.data()[i * 6 + 0] = 1, r6.data()[i * 6 + 4] = 1;
    for (int k = 0; k < 6; ++k) r6.data()[i * 6 + k] += T(0.3 * rng.normal());
  }
  Tensor<T> local = rot6d_to_matrix(r6);
  // Apply the global rotation to the root's local rotation and move the root.
  for (int t = 0; t < frames; ++t) {
    Eigen::Map<Eigen::Matrix<T, 3, 3, Eigen::RowMajor>> R0(local.data() + t * 22 * 9);
    R0 = (global.cast<T>() * R0).eval();
  }
  Tensor<T> root = Tensor<T>::empty({frames, 3});
  for (int t = 0; t < frames; ++t)
    for (int k = 0; k < 3; ++k) root.at({t, k}) = T(shift[k] + (k == 1 ? 100 : 0));
  return pose_sensors(rig, pose_skeleton(rig, local, root));
}

}  // namespace

TEST_CASE("DMI layout: the six groups of the released code") {
  const DmiLayout layout = make_dmi_layout(default_sensor_coords());
  // Whole arms (3 bones x 16 sensors) observe the head (Neck and Head, 32 sensors).
  CHECK(layout.observers[0].size() == 48);
  CHECK(layout.pairs_per_observer(0) == 20);
  CHECK(layout.target_sets[1][0].size() == 32);
  // Forearm + hand observe the other arm and the torso (Hips to Spine2).
  CHECK(layout.observers[2].size() == 32);
  CHECK(layout.pairs_per_observer(2) == 40);
  CHECK(layout.target_sets[3][0].size() == 48);
  CHECK(layout.target_sets[3][1].size() == 64);
  // Shins observe the other leg and the torso; thighs and feet do not observe.
  CHECK(layout.observers[4].size() == 16);
  CHECK(layout.pairs_per_observer(5) == 40);
  CHECK(interaction_groups()[5].name == "right_shin");
  for (int64_t s : layout.observers[2]) CHECK(default_sensor_coords()[s].bone != geo::LeftArm);
}

TEST_CASE("pair selection takes the nearest and furthest valid sensors of each part") {
  Fixture f;
  ag::Rng rng(1);
  const PosedSensors<float> posed = random_pose(f.rig, rng, 2);
  const DmiLayout layout = make_dmi_layout(f.s.coords);
  const DmiPairs pairs = select_pairs(posed.p, f.s.valid, layout);
  const int group = 2;  // left forearm + hand against the right arm and the torso
  const GroupPairs& g = pairs.groups[group];
  CHECK(g.K == 32);
  CHECK(g.P == 40);
  auto dist = [&](int n, int64_t a, int64_t b) {
    double s = 0;
    for (int k = 0; k < 3; ++k) s += std::pow(posed.p.at({n, a, k}) - posed.p.at({n, b, k}), 2);
    return s;
  };
  for (int n = 0; n < 2; ++n)
    for (int64_t k = 0; k < g.K; ++k) {
      const int64_t obs = layout.observers[group][k];
      if (!f.s.valid[obs]) continue;
      for (int part = 0; part < 2; ++part) {
        std::vector<double> all;
        for (int64_t s : layout.target_sets[group][part])
          if (f.s.valid[s]) all.push_back(dist(n, obs, s));
        std::sort(all.begin(), all.end());
        const int64_t base = (n * g.K + k) * g.P + part * 20;
        // The first pair is the nearest, pair 10 the furthest; every chosen pair is valid.
        CHECK(dist(n, obs, g.j[base]) == doctest::Approx(all.front()));
        CHECK(dist(n, obs, g.j[base + 10]) == doctest::Approx(all.back()));
        for (int q = 0; q < 20; ++q) CHECK(g.valid[base + q] == (q < int(all.size()) ? 1 : 0));
      }
    }
  // Dropping a sensor on the target drops every pair that touches it.
  std::vector<uint8_t> target_valid = f.s.valid;
  const int64_t dropped = g.j[5];
  target_valid[dropped] = 0;
  const DmiPairs tgt = restrict_to_target(pairs, target_valid);
  for (size_t q = 0; q < g.j.size(); ++q)
    CHECK(tgt.groups[group].valid[q] == (g.valid[q] && g.j[q] != dropped && g.i[q] != dropped));
  CHECK(tgt.valid_count() < pairs.valid_count());
}

TEST_CASE("pair selection equals sorting every part whole, on any number of threads") {
  Fixture f;
  ag::Rng rng(2);
  const int frames = 6;
  const PosedSensors<float> posed = random_pose(f.rig, rng, frames);
  std::vector<uint8_t> valid = f.s.valid;
  for (size_t s = 0; s < valid.size(); s += 7) valid[s] = 0;  // some invalid sensors too
  const int threads = omp_get_max_threads();
  for (int L : {20, 6}) {
    const DmiLayout layout = make_dmi_layout(f.s.coords, L);
    omp_set_num_threads(1);
    const DmiPairs one = select_pairs(posed.p, valid, layout);
    omp_set_num_threads(2);
    const DmiPairs two = select_pairs(posed.p, valid, layout);
    for (int g = 0; g < kGroups; ++g) {
      CHECK(one.groups[g].j == two.groups[g].j);
      CHECK(one.groups[g].valid == two.groups[g].valid);
      // The simple twin: sort each part's valid targets by (distance, index) and take the first
      // and the last L/2 (the same float arithmetic as select_pairs).
      const GroupPairs& gp = one.groups[g];
      for (int n = 0; n < frames; ++n)
        for (int64_t k = 0; k < gp.K; ++k) {
          const int64_t obs = layout.observers[g][k];
          int64_t at = (n * gp.K + k) * gp.P;
          for (const std::vector<int64_t>& set : layout.target_sets[g]) {
            std::vector<std::pair<float, int64_t>> all;
            const float* pi = posed.p.data() + (n * 288 + obs) * 3;
            if (valid[obs])
              for (int64_t s : set)
                if (valid[s]) {
                  const float* pj = posed.p.data() + (n * 288 + s) * 3;
                  const float dx = pj[0] - pi[0], dy = pj[1] - pi[1], dz = pj[2] - pi[2];
                  all.push_back({dx * dx + dy * dy + dz * dz, s});
                }
            std::sort(all.begin(), all.end());
            std::vector<int64_t> want;
            const int64_t count = int64_t(all.size()), nearest = std::min<int64_t>(L / 2, count),
                          furthest = std::min<int64_t>(L / 2, count - nearest);
            for (int64_t q = 0; q < nearest; ++q) want.push_back(all[size_t(q)].second);
            for (int64_t q = 0; q < furthest; ++q) want.push_back(all[size_t(count - 1 - q)].second);
            for (int64_t q = 0; q < L; ++q, ++at) {
              CHECK(gp.valid[at] == (q < int64_t(want.size())));
              CHECK(gp.j[at] == (q < int64_t(want.size()) ? want[size_t(q)] : obs));
            }
          }
        }
    }
  }
  omp_set_num_threads(threads);
}

TEST_CASE("pair vectors are t_i^-1 (p_j - p_i) and do not change under a rigid motion of the body") {
  Fixture f;
  ag::Rng rng(2), same(2);
  const PosedSensors<double> posed = random_pose(f.rig_d, rng, 1);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, 1, -0.2).normalized()).toRotationMatrix();
  const PosedSensors<double> moved = random_pose(f.rig_d, same, 1, turn, Eigen::Vector3d(40, -7, 13));
  const DmiLayout layout = make_dmi_layout(f.s.coords);
  PosedSensors<float> pf{Tensor<float>::empty(posed.p.shape()), Tensor<float>::empty(posed.t.shape())};
  for (int64_t q = 0; q < posed.p.numel(); ++q) pf.p.data()[q] = float(posed.p.data()[q]);
  const DmiPairs pairs = select_pairs(pf.p, f.s.valid, layout);
  const Td d = pair_vectors(posed, pairs.groups[1]);
  const Td d_moved = pair_vectors(moved, pairs.groups[1]);
  CHECK(d.shape() == ag::Shape{1, 48, 20, 3});
  const GroupPairs& g = pairs.groups[1];
  double worst = 0, worst_moved = 0;
  for (int64_t q = 0; q < int64_t(g.i.size()); ++q) {
    Eigen::Matrix3d t;
    Eigen::Vector3d pi, pj;
    for (int r = 0; r < 3; ++r) {
      pi[r] = posed.p.at({0, g.i[q], r});
      pj[r] = posed.p.at({0, g.j[q], r});
      for (int c = 0; c < 3; ++c) t(r, c) = posed.t.at({0, g.i[q], r, c});
    }
    const Eigen::Vector3d want = t.inverse() * (pj - pi);
    for (int r = 0; r < 3; ++r) {
      worst = std::max(worst, std::abs(d.data()[q * 3 + r] - want[r]));
      worst_moved = std::max(worst_moved, std::abs(d_moved.data()[q * 3 + r] - d.data()[q * 3 + r]));
    }
  }
  CHECK(worst < 1e-9);
  CHECK(worst_moved < 1e-9);
}

TEST_CASE("gradient of the pair vectors with respect to the rotations") {
  Fixture f;
  const DmiLayout layout = make_dmi_layout(f.s.coords);
  ag::Rng rng(3);
  const PosedSensors<float> pf = random_pose(f.rig, rng, 1);
  DmiPairs pairs = select_pairs(pf.p, f.s.valid, layout);
  // A few pairs of one observer keep the check small.
  GroupPairs g = pairs.groups[0];
  g.K = 1;
  g.i.resize(g.P);
  g.j.resize(g.P);
  g.valid.resize(g.P);
  Td root = Td::from_values({1, 3}, {0, 100, 0});
  auto fn = [&](const std::vector<Td>& x) {
    return pair_vectors(pose_sensors(f.rig_d, pose_skeleton(f.rig_d, rot6d_to_matrix(x[0]), root)), g);
  };
  Td r6 = Td::zeros({1, 22, 6});
  for (int j = 0; j < 22; ++j) {
    r6.at({0, j, 0}) = 1, r6.at({0, j, 4}) = 1;
    for (int k = 0; k < 6; ++k) r6.at({0, j, k}) += 0.2 * rng.normal();
  }
  auto result = ag::testing::gradcheck(fn, {r6}, {.step = 1e-6, .tolerance = 1e-6});
  INFO(result.message);
  CHECK(result.ok);
}
