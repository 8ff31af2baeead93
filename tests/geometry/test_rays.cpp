#include "geometry/aabb_tree.h"
#include "geometry/normals.h"
#include "geometry/ray_triangle.h"
#include "geometry/surface_frame.h"

#include "shapes.h"
#include "test_util.h"

using namespace geo;

TEST_CASE("ray_triangle by hand: distance, barycentrics, both facings, misses, t range") {
  const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
  double t;
  Eigen::Vector3d w;
  REQUIRE(ray_triangle(Eigen::Vector3d(0.5, 0.25, 3), Eigen::Vector3d(0, 0, -1), a, b, c, 0, 1e9, t, w));
  CHECK(t == doctest::Approx(3));
  CHECK((w - Eigen::Vector3d(0.625, 0.25, 0.125)).norm() < 1e-14);
  // From below (back face) also hits.
  REQUIRE(ray_triangle(Eigen::Vector3d(0.5, 0.25, -2), Eigen::Vector3d(0, 0, 2), a, b, c, 0, 1e9, t, w));
  CHECK(t == doctest::Approx(1));  // t in units of |d|
  CHECK_FALSE(ray_triangle(Eigen::Vector3d(1.5, 1.5, 3), Eigen::Vector3d(0, 0, -1), a, b, c, 0, 1e9, t, w));
  CHECK_FALSE(ray_triangle(Eigen::Vector3d(0.5, 0.25, 3), Eigen::Vector3d(0, 0, 1), a, b, c, 0, 1e9, t, w));
  CHECK_FALSE(ray_triangle(Eigen::Vector3d(0.5, 0.25, 3), Eigen::Vector3d(0, 0, -1), a, b, c, 0, 2.5, t, w));
  // Parallel ray in the plane: no hit, no NaN.
  CHECK_FALSE(ray_triangle(Eigen::Vector3d(-1, 0.5, 0), Eigen::Vector3d(1, 0, 0), a, b, c, 0, 1e9, t, w));
  // Exactly through a vertex and an edge.
  CHECK(ray_triangle(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, -1), a, b, c, 0, 1e9, t, w));
  CHECK(ray_triangle(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(0, 0, -1), a, b, c, 0, 1e9, t, w));
  CHECK((w - Eigen::Vector3d(0, 0.5, 0.5)).norm() < 1e-14);
}

TEST_CASE("watertight: rays through shared edges and vertices of a closed mesh never leak") {
  const auto m = geo_test::icosphere(2);
  const AabbTree tree(m.V, m.F);
  int leaks = 0, rays = 0;
  // Towards every vertex and every edge midpoint projected back onto the triangle plane:
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = m.V.row(m.F(f, k));
      const Eigen::Vector3d q = 0.5 * (m.V.row(m.F(f, k)) + m.V.row(m.F(f, (k + 1) % 3))).transpose();
      for (const Eigen::Vector3d& target : {p, q}) {
        const Eigen::Vector3d o(0.01, -0.02, 0.03);
        const RayHit h = tree.closest_hit(o, target - o);
        ++rays;
        if (!h.hit()) ++leaks;
        else CHECK(h.t == doctest::Approx(1.0).epsilon(1e-9));
      }
    }
  CHECK(rays == 1920);
  CHECK(leaks == 0);
}

TEST_CASE("rays on a sphere and a box: distance and barycentrics - tree equals brute force") {
  SUBCASE("box: exact distances and barycentrics") {
    const auto m = geo_test::box(Eigen::Vector3d(-1, -2, -3), Eigen::Vector3d(1, 2, 3), 3);
    const AabbTree tree(m.V, m.F);
    const Eigen::Vector3d o(0.1, 0.2, 0.3);
    struct Case {
      Eigen::Vector3d d;
      double t;
    };
    for (const Case& c : {Case{{1, 0, 0}, 0.9}, Case{{-1, 0, 0}, 1.1}, Case{{0, 1, 0}, 1.8}, Case{{0, 0, -2}, 1.65},
                          Case{{1, 1, 0}, 0.9}}) {
      const RayHit h = tree.closest_hit(o, c.d);
      REQUIRE(h.hit());
      CHECK(h.t == doctest::Approx(c.t));
      const Eigen::Vector3d p = surface_point(m.V, m.F, h.face, h.bary);
      CHECK((p - (o + h.t * c.d)).norm() < 1e-12);
      CHECK(h.bary.minCoeff() >= 0);
      CHECK(h.bary.sum() == doctest::Approx(1.0));
    }
    // Outside looking away: miss.
    CHECK_FALSE(tree.closest_hit(Eigen::Vector3d(5, 0, 0), Eigen::Vector3d(1, 0, 0)).hit());
    // From outside: the near face, at the known distance.
    const RayHit h = tree.closest_hit(Eigen::Vector3d(-5, 0.5, 0.5), Eigen::Vector3d(1, 0, 0));
    CHECK(h.t == doctest::Approx(4.0));
  }
  SUBCASE("sphere: hit distance within the faceting error; tree equals brute force") {
    const auto m = geo_test::icosphere(4, 2.0);
    const AabbTree tree(m.V, m.F);
    std::mt19937 rng(21);
    std::normal_distribution<double> n(0, 1);
    for (int i = 0; i < 500; ++i) {
      const Eigen::Vector3d o = 0.5 * Eigen::Vector3d(n(rng), n(rng), n(rng)).cwiseMin(1).cwiseMax(-1);
      const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      const RayHit h = tree.closest_hit(o, d);
      const RayHit g = closest_hit_brute_force(m.V, m.F, o, d);
      REQUIRE(h.hit());
      CHECK(h.face == g.face);
      CHECK(h.t == doctest::Approx(g.t).epsilon(1e-12));
      CHECK((h.bary - g.bary).norm() < 1e-12);
      // Exact sphere: |o + t d| = 2; the icosphere's inscribed radius is within 0.2 %.
      const double b = o.dot(d), exact = -b + std::sqrt(b * b - o.squaredNorm() + 4.0);
      CHECK(std::abs(h.t - exact) < 0.005 * 2.0);
      const Eigen::Vector3d p = surface_point(m.V, m.F, h.face, h.bary);
      CHECK((p - (o + h.t * d)).norm() < 1e-10);
    }
  }
}

TEST_CASE("closest hit restricted to a subset of triangles: labels and allow lists - refit") {
  const auto m = geo_test::icosphere(3);
  Eigen::VectorXi labels(m.F.rows());
  std::vector<uint8_t> west(m.F.rows());
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const double x = m.V(m.F(f, 0), 0) + m.V(m.F(f, 1), 0) + m.V(m.F(f, 2), 0);
    labels[f] = x > 0 ? 5 : 9;
    west[f] = x <= 0;
  }
  AabbTree tree(m.V, m.F, labels);
  const Eigen::Vector3d o(-3, 0.05, 0.02), d(1, 0, 0);
  const RayHit near = tree.closest_hit(o, d);
  const RayHit east = tree.closest_hit(o, d, uint64_t{1} << 5);
  REQUIRE(near.hit());
  REQUIRE(east.hit());
  CHECK(near.t == doctest::Approx(2.0).epsilon(0.01));
  CHECK(east.t == doctest::Approx(4.0).epsilon(0.01));
  CHECK(labels[east.face] == 5);
  CHECK_FALSE(tree.closest_hit(o, d, uint64_t{1} << 7).hit());
  const RayHit w = tree.closest_hit(Eigen::Vector3d(3, 0.05, 0.02), -d, west);
  REQUIRE(w.hit());
  CHECK(w.t == doctest::Approx(4.0).epsilon(0.01));
  const RayHit wb = closest_hit_brute_force(m.V, m.F, Eigen::Vector3d(3, 0.05, 0.02), -d, west);
  CHECK(w.face == wb.face);
  // Refit after moving the sphere by +10 in y.
  Eigen::MatrixX3d V2 = m.V;
  V2.col(1).array() += 10;
  tree.refit(V2);
  CHECK_FALSE(tree.closest_hit(o, d).hit());
  const RayHit moved = tree.closest_hit(Eigen::Vector3d(-3, 10.05, 0.02), d);
  CHECK(moved.face == near.face);
  CHECK(moved.t == doctest::Approx(near.t));
  // Misuse is refused with the sizes named.
  CHECK_THROWS_AS(tree.refit(m.V.topRows(10)), std::invalid_argument);
  CHECK_THROWS_AS(tree.closest_hit(o, d, std::vector<uint8_t>(3)), std::invalid_argument);
  Eigen::MatrixX3i badF = m.F;
  badF(0, 0) = 99999;
  CHECK_THROWS_AS(AabbTree(m.V, badF), std::invalid_argument);
}

TEST_CASE("surface frames: orthonormal, right-handed, outward normal, tangent along the bone") {
  const auto m = geo_test::icosphere(3, 1.5);
  const Eigen::MatrixX3d N = vertex_normals(m.V, m.F);
  const AabbTree tree(m.V, m.F);
  std::mt19937 rng(31);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const RayHit h = tree.closest_hit(Eigen::Vector3d::Zero(), d);
    REQUIRE(h.hit());
    const Eigen::Vector3d bone(0, 1, 0);
    const Eigen::Matrix3d T = surface_frame(m.V, m.F, N, h.face, h.bary, bone);
    CHECK((T.transpose() * T - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    CHECK(T.determinant() == doctest::Approx(1.0));
    const Eigen::Vector3d p = surface_point(m.V, m.F, h.face, h.bary);
    CHECK(T.col(2).dot(p.normalized()) > 0.99);  // outward, close to the sphere normal
    CHECK(std::abs(T.col(0).dot(T.col(2))) < 1e-12);
    const Eigen::Vector3d proj = (bone - bone.dot(T.col(2)) * T.col(2));
    if (proj.norm() > 1e-3) CHECK((T.col(0) - proj.normalized()).norm() < 1e-12);
  }
  // Bone along the normal: fallback tangent, still a proper frame.
  const Eigen::Matrix3d T = tangent_frame(Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 3, 0));
  CHECK(T.allFinite());
  CHECK(T.determinant() == doctest::Approx(1.0));
  CHECK(std::abs(T.col(0).dot(Eigen::Vector3d(0, 1, 0))) < 1e-12);
  // Face normal when no vertex normals are given: on a box face it is exact.
  const auto b = geo_test::box(Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1));
  const RayHit hb = AabbTree(b.V, b.F).closest_hit(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 1));
  REQUIRE(hb.hit());
  const Eigen::Matrix3d Tb = surface_frame(b.V, b.F, Eigen::MatrixX3d(), hb.face, hb.bary, Eigen::Vector3d(1, 0, 0.5));
  CHECK((Tb.col(2) - Eigen::Vector3d(0, 0, 1)).norm() < 1e-14);
  CHECK((Tb.col(0) - Eigen::Vector3d(1, 0, 0)).norm() < 1e-14);
  CHECK((Tb.col(1) - Eigen::Vector3d(0, 1, 0)).norm() < 1e-14);
}
