#include <gtest/gtest.h>

#include <cmath>

#include "mesh_fixtures.h"
#include "vitrify/geometry/hull.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

TEST(ConvexHull, CubeCornersGiveCube) {
  std::vector<Vec3> pts;
  for (int i = 0; i < 8; ++i) pts.push_back({double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
  pts.push_back({0.5, 0.5, 0.5});  // interior point is dropped
  pts.push_back({0.5, 0.5, 0.0});  // point in a face is dropped
  const TriMesh h = convex_hull(pts);
  EXPECT_EQ(h.num_vertices(), 8u);
  EXPECT_EQ(h.num_triangles(), 12u);
  EXPECT_NEAR(signed_volume(h), 1.0, 1e-14);
  EXPECT_VALID_MESH(h);
}

TEST(ConvexHull, RandomPointsConvexAndContainEveryPoint) {
  Rng rng(2024);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 4 + static_cast<int>(rng.below(200));
    std::vector<Vec3> pts;
    const Vec3 scale{rng.uniform(0.2, 3), rng.uniform(0.2, 3), rng.uniform(0.2, 3)};
    for (int i = 0; i < n; ++i) {
      const Vec3 g{rng.normal(), rng.normal(), rng.normal()};
      pts.push_back({g.x * scale.x, g.y * scale.y, g.z * scale.z});
    }
    const TriMesh h = convex_hull(pts);
    ASSERT_VALID_MESH(h);
    // Convex: every hull vertex lies on or behind every face plane.
    // Contains every input point: same test for the input points.
    const double tol = 1e-9 * std::max({scale.x, scale.y, scale.z}) * 10;
    for (const Triangle& t : h.triangles) {
      const Vec3& a = h.vertices[static_cast<std::size_t>(t[0])];
      const Vec3 nrm = normalized(cross(h.vertices[static_cast<std::size_t>(t[1])] - a,
                                        h.vertices[static_cast<std::size_t>(t[2])] - a));
      for (const Vec3& p : h.vertices) ASSERT_LE(dot(nrm, p - a), tol);
      for (const Vec3& p : pts) ASSERT_LE(dot(nrm, p - a), tol);
    }
    // Every hull vertex is an input point.
    for (const Vec3& v : h.vertices) {
      bool found = false;
      for (const Vec3& p : pts) found = found || p == v;
      ASSERT_TRUE(found);
    }
  }
}

TEST(ConvexHull, PointsOnSphereVolumeConverges) {
  Rng rng(9);
  std::vector<Vec3> pts;
  for (int i = 0; i < 20000; ++i) pts.push_back(rng.unit_vector());
  const TriMesh h = convex_hull(pts);
  EXPECT_NEAR(signed_volume(h) / (4.0 / 3.0 * kPi), 1.0, 2e-3);
  EXPECT_VALID_MESH(h);
}

TEST(ConvexHull, DeterministicAndOrderIndependentVolume) {
  Rng rng(1);
  std::vector<Vec3> pts;
  for (int i = 0; i < 50; ++i) pts.push_back({rng.normal(), rng.normal(), rng.normal()});
  const TriMesh a = convex_hull(pts), b = convex_hull(pts);
  ASSERT_EQ(a.vertices, b.vertices);
  ASSERT_EQ(a.triangles, b.triangles);
  std::vector<Vec3> rev(pts.rbegin(), pts.rend());
  EXPECT_NEAR(signed_volume(convex_hull(rev)), signed_volume(a), 1e-12);
}

TEST(ConvexHull, RejectsDegenerateInput) {
  EXPECT_THROW(convex_hull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}), std::invalid_argument);
  EXPECT_THROW(convex_hull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.2, 0}}), std::invalid_argument);
  EXPECT_THROW(convex_hull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, NAN}}), std::invalid_argument);
}

}  // namespace
}  // namespace vitrify
