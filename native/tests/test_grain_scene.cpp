#include <gtest/gtest.h>

#include <cmath>

#include "bond/grain_scene.h"
#include "mesh_fixtures.h"
#include "vitrify/grains.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

TEST(AxisExit, CubeClosedForms) {
  const double a = 4.0;
  const TriMesh cube = testing::make_box({-a / 2, -a / 2, -a / 2}, {a / 2, a / 2, a / 2});
  const std::vector<TriMesh> grains{cube};
  const GrainScene scene(grains);
  const Vec3 c{0, 0, 0};
  // Along a face normal, a face diagonal and the body diagonal.
  const std::pair<Vec3, Vec3> cases[] = {{{10, 0, 0}, {a / 2, 0, 0}},
                                         {{10, 10, 0}, {a / 2, a / 2, 0}},
                                         {{-10, -10, -10}, {-a / 2, -a / 2, -a / 2}},
                                         {{3, 1, 0}, {a / 2, a / 6, 0}}};
  for (const auto& [target, expected] : cases) {
    const AxisHit plain = axis_exit_plain(cube, c, target), fast = scene.axis_exit(0, c, target);
    ASSERT_TRUE(plain.hit);
    ASSERT_TRUE(fast.hit);
    EXPECT_NEAR(distance(plain.point, expected), 0.0, 1e-12);
    EXPECT_NEAR(distance(fast.point, expected), 0.0, 1e-9);
  }
}

TEST(CircleClearance, CubeClosedForms) {
  const double a = 4.0;
  const TriMesh cube = testing::make_box({-a / 2, -a / 2, -a / 2}, {a / 2, a / 2, a / 2});
  const std::vector<TriMesh> grains{cube};
  const GrainScene scene(grains);
  // Through the centre: perpendicular to a face normal the section is an a x a
  // square (inradius a/2); to a face diagonal an a x a sqrt 2 rectangle (a/2); to the
  // body diagonal a regular hexagon of side a/sqrt 2 (inradius a sqrt 6 / 4).
  const std::pair<Vec3, double> cases[] = {
      {{1, 0, 0}, a / 2}, {normalized(Vec3{1, 1, 0}), a / 2}, {normalized(Vec3{1, 1, 1}), a * std::sqrt(6.0) / 4}};
  for (const auto& [n, r] : cases) {
    EXPECT_NEAR(circle_clearance_plain(cube, {0, 0, 0}, n, 100.0), r, 1e-12);
    EXPECT_NEAR(scene.circle_clearance(0, {0, 0, 0}, n, 100.0), r, 1e-12);
  }
  // Off centre along the x axis, perpendicular to it: still a/2 (the square keeps
  // its size); shifted sideways by s: a/2 - s.
  EXPECT_NEAR(circle_clearance_plain(cube, {1.0, 0, 0}, {1, 0, 0}, 100.0), a / 2, 1e-12);
  EXPECT_NEAR(scene.circle_clearance(0, {0, 0.5, 0}, {1, 0, 0}, 100.0), a / 2 - 0.5, 1e-12);
  // r_max caps the answer.
  EXPECT_EQ(scene.circle_clearance(0, {0, 0, 0}, {1, 0, 0}, 0.3), 0.3);
}

TEST(GrainScene, MatchesThePlainLoopsOnRandomGrains) {
  // Many posed grains in one scene; each query must see only its own grain.
  std::vector<TriMesh> grains;
  Rng rng(5);
  for (int i = 0; i < 30; ++i) {
    Pose p;
    p.rotation = rng.rotation();
    p.translation = {rng.uniform(0, 200), rng.uniform(0, 200), rng.uniform(0, 200)};
    grains.push_back(make_grain(static_cast<GrainShape>(i % 4), 40.0, {}, 3, i).mesh.transformed(p));
  }
  const GrainScene scene(grains);
  int compared = 0;
  for (std::size_t k = 0; k < grains.size(); ++k) {
    const Vec3 c = mass_properties(grains[k]).centroid;
    for (int q = 0; q < 20; ++q) {
      const Vec3 target = c + rng.unit_vector() * 100.0;
      const AxisHit a = axis_exit_plain(grains[k], c, target), b = scene.axis_exit(k, c, target);
      ASSERT_TRUE(a.hit);
      ASSERT_TRUE(b.hit);
      EXPECT_NEAR(distance(a.point, b.point), 0.0, 1e-6);
      const Vec3 n = normalized(target - c);
      for (double s : {0.0, 0.3, 0.7}) {
        const Vec3 p = c + (a.point - c) * s;
        EXPECT_NEAR(circle_clearance_plain(grains[k], p, n, 60.0), scene.circle_clearance(k, p, n, 60.0), 1e-9);
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 30 * 20 * 3);
}

TEST(GrainScene, SegmentBlockedIgnoresTheTwoEnds) {
  const TriMesh a = testing::make_box({0, 0, 0}, {1, 1, 1});
  const TriMesh b = testing::make_box({3, 0, 0}, {4, 1, 1});
  const TriMesh between = testing::make_box({1.8, 0.4, 0.4}, {2.2, 0.6, 0.6});
  const std::vector<TriMesh> grains{a, b, between};
  const GrainScene scene(grains);
  EXPECT_TRUE(scene.segment_blocked(0, 1, {1, 0.5, 0.5}, {3, 0.5, 0.5}));
  EXPECT_FALSE(scene.segment_blocked(0, 1, {1, 0.9, 0.9}, {3, 0.9, 0.9}));
  EXPECT_FALSE(scene.segment_blocked(0, 2, {1, 0.5, 0.5}, {2.9, 0.5, 0.5}));  // grain 2 ignored
}

}  // namespace
}  // namespace vitrify
