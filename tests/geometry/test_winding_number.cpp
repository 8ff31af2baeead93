#include "geometry/winding_number.h"

#include "shapes.h"
#include "test_util.h"

using namespace geo;

namespace {
Eigen::MatrixX3d random_points(int n, double half, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-half, half);
  Eigen::MatrixX3d Q(n, 3);
  for (int i = 0; i < n; ++i) Q.row(i) << u(rng), u(rng), u(rng);
  return Q;
}
}  // namespace

TEST_CASE("solid angle: an octant triangle subtends 4pi/8 from the origin") {
  CHECK(solid_angle(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::Zero()) ==
        doctest::Approx(M_PI / 2));
  CHECK(solid_angle(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d::Zero()) ==
        doctest::Approx(-M_PI / 2));
}

TEST_CASE("inside tests on a sphere, a box and a torus: exact and tree agree with the truth") {
  struct Shape {
    const char* name;
    geo_test::Mesh mesh;
    std::function<bool(const Eigen::Vector3d&)> inside;
    double margin;  // points closer than this to the surface are not judged
    std::function<double(const Eigen::Vector3d&)> surface_distance;
  };
  const double R = 2.0, r = 0.7;
  std::vector<Shape> shapes;
  shapes.push_back({"sphere", geo_test::icosphere(4, 1.5), [](const Eigen::Vector3d& p) { return p.norm() < 1.5; }, 0.02,
                    [](const Eigen::Vector3d& p) { return std::abs(p.norm() - 1.5); }});
  shapes.push_back({"box", geo_test::box(Eigen::Vector3d(-1, -1.2, -0.8), Eigen::Vector3d(1.3, 1, 0.9), 4),
                    [](const Eigen::Vector3d& p) {
                      return p.x() > -1 && p.x() < 1.3 && p.y() > -1.2 && p.y() < 1 && p.z() > -0.8 && p.z() < 0.9;
                    },
                    1e-3,
                    [](const Eigen::Vector3d& p) {
                      const Eigen::Vector3d lo(-1, -1.2, -0.8), hi(1.3, 1, 0.9);
                      return std::min((p - lo).cwiseAbs().minCoeff(), (p - hi).cwiseAbs().minCoeff());
                    }});
  shapes.push_back({"torus", geo_test::torus(R, r, 96, 48),
                    [=](const Eigen::Vector3d& p) { return std::hypot(std::hypot(p.x(), p.y()) - R, p.z()) < r; }, 0.01,
                    [=](const Eigen::Vector3d& p) { return std::abs(std::hypot(std::hypot(p.x(), p.y()) - R, p.z()) - r); }});
  for (const auto& s : shapes) {
    const Eigen::MatrixX3d Q = random_points(3000, 3.0, 41);
    const WindingNumberTree tree(s.mesh.V, s.mesh.F);
    const Eigen::VectorXd fast = tree.query(Q);
    int judged = 0, wrong_exact = 0, wrong_fast = 0;
    double worst_diff = 0;
    for (int i = 0; i < Q.rows(); ++i) {
      const Eigen::Vector3d p = Q.row(i).transpose();
      const double w = winding_number(s.mesh.V, s.mesh.F, p);
      worst_diff = std::max(worst_diff, std::abs(w - fast[i]));
      if (s.surface_distance(p) < s.margin) continue;
      ++judged;
      wrong_exact += (w > 0.5) != s.inside(p);
      wrong_fast += (fast[i] > 0.5) != s.inside(p);
      // A closed mesh gives 0 or 1 up to rounding, away from the surface.
      CHECK(std::min(std::abs(w), std::abs(w - 1)) < 1e-6);
    }
    MESSAGE(std::string(s.name) << ": " << judged << " points judged, exact wrong " << wrong_exact << ", tree wrong " << wrong_fast
                   << ", max |tree - exact| " << worst_diff);
    CHECK(judged > 2500);
    CHECK(wrong_exact == 0);
    CHECK(wrong_fast == 0);
    CHECK(worst_diff < 2e-2);
    // A larger beta is more accurate.
    const WindingNumberTree precise(s.mesh.V, s.mesh.F, 4.0);
    double worst4 = 0;
    for (int i = 0; i < 300; ++i)
      worst4 = std::max(worst4, std::abs(precise.query(Eigen::Vector3d(Q.row(i).transpose())) -
                                         winding_number(s.mesh.V, s.mesh.F, Q.row(i).transpose())));
    CHECK(worst4 < 2e-3);
  }
  // The torus hole is outside.
  const auto t = geo_test::torus(R, r);
  CHECK(std::abs(winding_number(t.V, t.F, Eigen::Vector3d::Zero())) < 1e-9);
  CHECK(std::abs(winding_number(t.V, t.F, Eigen::Vector3d(R, 0, 0)) - 1) < 1e-9);
}

TEST_CASE("inside test on a sphere with a hole cut in it: only points near the hole are ambiguous") {
  const auto closed = geo_test::icosphere(4, 1.0);
  const auto holed = geo_test::cut_cap(closed, 0.8);  // a round hole of radius ~0.6 at the top
  CHECK(holed.F.rows() < closed.F.rows());
  const WindingNumberTree tree(holed.V, holed.F);
  // Inside points on a grid, at least 0.02 below the surface.
  int inside = 0, ambiguous = 0;
  double lowest_ambiguous = 1.0;
  for (double x = -0.95; x <= 0.95; x += 0.05)
    for (double y = -0.95; y <= 0.95; y += 0.05)
      for (double z = -0.95; z <= 0.95; z += 0.05) {
        const Eigen::Vector3d p(x, y, z);
        if (p.norm() > 0.98) continue;
        ++inside;
        const double w = tree.query(p);
        CHECK(w > 0.0);
        CHECK(w < 1.02);  // the tree's approximation error; the exact value is below 1
        if (w <= 0.5) {
          ++ambiguous;
          lowest_ambiguous = std::min(lowest_ambiguous, z);
        }
      }
  MESSAGE("sphere with a hole: " << ambiguous << " of " << inside << " inside grid points read w <= 0.5, all with z >= "
                                 << lowest_ambiguous << " (the hole's rim is at z = 0.8)");
  CHECK(inside > 30000);
  // The ambiguous points are the ones inside the missing cap itself (z above the rim, about 3 %
  // of the ball's volume), where "inside" has no clear meaning for an open surface.
  CHECK(ambiguous < inside * 3 / 100);
  CHECK(lowest_ambiguous >= 0.75);
  // Outside points stay outside, except right above the hole.
  int outside_wrong = 0;
  const Eigen::MatrixX3d Q = random_points(2000, 2.0, 43);
  for (int i = 0; i < Q.rows(); ++i) {
    const Eigen::Vector3d p = Q.row(i).transpose();
    if (p.norm() < 1.02 || p.z() > 0.5) continue;
    outside_wrong += tree.query(p) > 0.5;
  }
  CHECK(outside_wrong == 0);
}

TEST_CASE("winding tree on a subset of faces, refit after moving, empty subset") {
  const auto a = geo_test::icosphere(3, 1.0);
  // Two spheres in one mesh: a at the origin, b shifted to x = 5.
  Eigen::MatrixX3d V(2 * a.V.rows(), 3);
  V << a.V, a.V.rowwise() + Eigen::RowVector3d(5, 0, 0);
  Eigen::MatrixX3i F(2 * a.F.rows(), 3);
  F << a.F, a.F.array() + static_cast<int>(a.V.rows());
  std::vector<int> second;
  for (int f = static_cast<int>(a.F.rows()); f < F.rows(); ++f) second.push_back(f);
  WindingNumberTree tree(V, F, second);
  CHECK(tree.query(Eigen::Vector3d(0, 0, 0)) == doctest::Approx(0.0).epsilon(1e-6));
  CHECK(tree.query(Eigen::Vector3d(5, 0, 0)) == doctest::Approx(1.0).epsilon(0.01));
  Eigen::MatrixX3d V2 = V;
  V2.col(1).array() += 3;
  tree.refit(V2);
  CHECK(tree.query(Eigen::Vector3d(5, 0, 0)) == doctest::Approx(0.0).epsilon(1e-6));
  CHECK(tree.query(Eigen::Vector3d(5, 3, 0)) == doctest::Approx(1.0).epsilon(0.01));
  const WindingNumberTree none(V, F, std::vector<int>{});
  CHECK(none.query(Eigen::Vector3d(5, 0, 0)) == 0.0);
  CHECK_THROWS_AS(WindingNumberTree(V, F, std::vector<int>{static_cast<int>(F.rows())}), std::invalid_argument);
}
