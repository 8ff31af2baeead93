// Closest points: every Voronoi region of a triangle by hand, and the tree against brute force
// on closed meshes, before and after the vertices move (refit).
#include <Eigen/Geometry>

#include "geometry/closest_point.h"
#include "shapes.h"
#include "test_util.h"

using namespace geo;

TEST_CASE("closest point on a triangle in each of its regions") {
  const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
  struct Case {
    Eigen::Vector3d p, point, bary;
  };
  const Case cases[] = {
      {{0.5, 0.5, 3}, {0.5, 0.5, 0}, {0.5, 0.25, 0.25}},  // face
      {{-1, -1, 1}, {0, 0, 0}, {1, 0, 0}},                // vertex a
      {{3, -1, 0}, {2, 0, 0}, {0, 1, 0}},                 // vertex b
      {{-1, 3, -2}, {0, 2, 0}, {0, 0, 1}},                // vertex c
      {{1, -2, 1}, {1, 0, 0}, {0.5, 0.5, 0}},             // edge ab
      {{-2, 1, 0}, {0, 1, 0}, {0.5, 0, 0.5}},             // edge ac
      {{2, 2, 1}, {1, 1, 0}, {0, 0.5, 0.5}},              // edge bc
  };
  for (const Case& k : cases) {
    INFO("p = ", k.p.transpose());
    Eigen::Vector3d bary;
    const Eigen::Vector3d got = closest_point_on_triangle(k.p, a, b, c, bary);
    CHECK((got - k.point).norm() < 1e-12);
    CHECK((bary - k.bary).norm() < 1e-12);
  }
  // Degenerate triangles stay finite: a segment and a point.
  Eigen::Vector3d bary;
  const Eigen::Vector3d on_segment = closest_point_on_triangle({1, 1, 0}, a, b, b, bary);
  CHECK((on_segment - Eigen::Vector3d(1, 0, 0)).norm() < 1e-12);
  CHECK(bary.allFinite());
  const Eigen::Vector3d on_point = closest_point_on_triangle({1, 1, 0}, a, a, a, bary);
  CHECK(on_point.norm() < 1e-12);
  CHECK(bary.sum() == doctest::Approx(1));
}

TEST_CASE("closest-point tree agrees with brute force, also after a refit") {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-3, 3);
  const geo_test::Mesh meshes[] = {geo_test::icosphere(3, 1.5), geo_test::torus(2.0, 0.7, 64, 32),
                                   geo_test::box({-1, -1.2, -0.8}, {1.3, 1, 0.9}, 3)};
  for (const geo_test::Mesh& m : meshes) {
    // Every other triangle, so that the subset logic is exercised too.
    std::vector<int> faces;
    for (int f = 0; f < m.F.rows(); f += 2) faces.push_back(f);
    ClosestPointTree tree(m.V, m.F, faces);
    CHECK(tree.face_count() == int(faces.size()));
    // A rigid motion plus a non-uniform stretch: refit must follow any vertex motion.
    const Eigen::Matrix3d R = geo_test::random_quat(rng).toRotationMatrix();
    const Eigen::MatrixX3d moved = ((m.V * Eigen::Vector3d(1.3, 0.8, 1.1).asDiagonal()) * R.transpose()).rowwise() +
                                   Eigen::RowVector3d(0.4, -0.2, 0.7);
    for (int pass = 0; pass < 2; ++pass) {
      const Eigen::MatrixX3d& V = pass == 0 ? m.V : moved;
      if (pass == 1) tree.refit(moved);
      for (int i = 0; i < 300; ++i) {
        const Eigen::Vector3d q(u(rng), u(rng), u(rng));
        const ClosestPoint fast = tree.nearest(q), slow = closest_point_brute_force(V, m.F, faces, q);
        REQUIRE(fast.found());
        CHECK(fast.squared_distance == doctest::Approx(slow.squared_distance).epsilon(1e-12));
        const Eigen::Vector3d rebuilt = fast.bary[0] * V.row(m.F(fast.face, 0)).transpose() +
                                        fast.bary[1] * V.row(m.F(fast.face, 1)).transpose() +
                                        fast.bary[2] * V.row(m.F(fast.face, 2)).transpose();
        CHECK((rebuilt - fast.point).norm() < 1e-9);
        // A hint (any triangle of the tree: a far one, the answer itself) changes nothing.
        for (const int hint : {faces[size_t(i) % faces.size()], fast.face}) {
          const ClosestPoint hinted = tree.nearest(q, hint);
          CHECK(hinted.face == fast.face);
          CHECK(hinted.point == fast.point);
          CHECK(hinted.bary == fast.bary);
        }
        CHECK(slow.face == fast.face);
      }
    }
  }
  CHECK_FALSE(ClosestPointTree(meshes[0].V, meshes[0].F, {}).nearest(Eigen::Vector3d::Zero()).found());
  // A hint that is not one of the tree's triangles (odd rows are left out above).
  ClosestPointTree half(meshes[0].V, meshes[0].F, {0, 2, 4});
  CHECK_THROWS_AS(half.nearest(Eigen::Vector3d::Zero(), 1), std::invalid_argument);
  CHECK_THROWS_AS(half.nearest(Eigen::Vector3d::Zero(), int(meshes[0].F.rows())), std::invalid_argument);
  CHECK_THROWS_AS(ClosestPointTree(meshes[0].V, meshes[0].F, {int(meshes[0].F.rows())}), std::invalid_argument);
}

TEST_CASE("closest-point tree: among equally near triangles the lowest row wins, whatever the hint") {
  // A fan of four triangles around the apex (0, 0, 0), all in the plane z = 0, and a point
  // straight beyond the apex's corner region of each: every triangle's nearest point is the apex
  // itself, at the same distance, bit for bit.
  Eigen::MatrixX3d V(5, 3);
  V << 0, 0, 0, 1, 0.2, 0, 0.2, 1, 0, -1, 0.3, 0, 0.1, -1, 0;
  Eigen::MatrixX3i F(4, 3);
  F << 0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1;
  // Listed out of order, so that the tree's leaf order is not the row order.
  const ClosestPointTree tree(V, F, {3, 1, 2, 0});
  const Eigen::Vector3d q(0, 0, 2);  // above the apex: the face regions of all four meet there
  const ClosestPoint none = tree.nearest(q);
  CHECK(none.face == 0);
  CHECK(none.point == Eigen::Vector3d::Zero());
  for (int hint = 0; hint < 4; ++hint) {
    const ClosestPoint hinted = tree.nearest(q, hint);
    CHECK(hinted.face == 0);
    CHECK(hinted.bary == none.bary);
  }
  CHECK(closest_point_brute_force(V, F, {3, 1, 2, 0}, q).face == 0);
}
