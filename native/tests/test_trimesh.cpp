#include <gtest/gtest.h>

#include <cmath>

#include "mesh_fixtures.h"
#include "vitrify/geometry/shape_measures.h"
#include "vitrify/geometry/trimesh.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {
using namespace testing;  // the fixtures of mesh_fixtures.h

TEST(MassProperties, CubeVolumeCentroidInertia) {
  const double a = 2.5;
  const MassProperties mp = mass_properties(make_box({1, 2, 3}, {1 + a, 2 + a, 3 + a}));
  EXPECT_NEAR(mp.volume, a * a * a, 1e-12);
  EXPECT_NEAR(mp.centroid.x, 1 + a / 2, 1e-12);
  EXPECT_NEAR(mp.centroid.y, 2 + a / 2, 1e-12);
  EXPECT_NEAR(mp.centroid.z, 3 + a / 2, 1e-12);
  // Solid cube about its centre: I = m a^2 / 6 on the diagonal, no products.
  const double i = a * a * a * a * a / 6.0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mp.inertia(r, c), r == c ? i : 0.0, 1e-10);
}

TEST(MassProperties, RegularTetrahedronIsIsotropic) {
  const double a = 3.0;
  const TriMesh t = make_regular_tetrahedron(a);
  const MassProperties mp = mass_properties(t);
  const double v = a * a * a / (6.0 * std::sqrt(2.0));
  EXPECT_NEAR(mp.volume, v, 1e-12);
  EXPECT_NEAR(norm(mp.centroid), 0.0, 1e-12);
  // Regular tetrahedron: I = m a^2 / 20 about every axis through the centroid.
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(mp.inertia(r, c), r == c ? v * a * a / 20.0 : 0.0, 1e-11);
}

TEST(MassProperties, RightTetrahedronProductsOfInertia) {
  // Tetrahedron (0,0,0),(1,0,0),(0,1,0),(0,0,1): V = 1/6, centroid (1/4,1/4,1/4);
  // about the origin int x^2 = 1/60, int xy = 1/120.
  const MassProperties mp = mass_properties(make_tetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}));
  const double v = 1.0 / 6.0;
  EXPECT_NEAR(mp.volume, v, 1e-15);
  const double c = 0.25;
  const double ixx = 2.0 / 60 - v * 2 * c * c, ixy = -(1.0 / 120 - v * c * c);
  EXPECT_NEAR(mp.inertia(0, 0), ixx, 1e-14);
  EXPECT_NEAR(mp.inertia(0, 1), ixy, 1e-14);
  EXPECT_NEAR(mp.inertia(1, 2), ixy, 1e-14);
}

TEST(MassProperties, InvariantUnderRigidMotion) {
  Rng rng(5);
  const TriMesh t = make_tetrahedron({0, 0, 0}, {2, 0.1, 0}, {0.3, 1.5, 0.2}, {0.1, 0.2, 1.1});
  const MassProperties ref = mass_properties(t);
  for (int k = 0; k < 20; ++k) {
    Pose p;
    p.rotation = rng.rotation();
    p.translation = rng.unit_vector() * 1e3;
    const MassProperties mp = mass_properties(t.transformed(p));
    EXPECT_NEAR(mp.volume, ref.volume, 1e-9 * ref.volume);
    EXPECT_NEAR(norm(mp.centroid - p.apply(ref.centroid)), 0.0, 1e-9);
    // I' = R I R^T.
    const Mat3 rot = p.rotation * ref.inertia * p.rotation.transposed();
    for (std::size_t i = 0; i < 9; ++i) EXPECT_NEAR(mp.inertia.m[i], rot.m[i], 1e-9);
  }
}

TEST(MassProperties, SphereConvergesToAnalytic) {
  const double r = 2.0;
  const TriMesh s = make_uv_sphere(r, 200, 400);
  const MassProperties mp = mass_properties(s);
  const double v = 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_NEAR(mp.volume / v, 1.0, 2e-4);
  EXPECT_NEAR(mp.inertia(2, 2) / (0.4 * v * r * r), 1.0, 5e-4);
  EXPECT_NEAR(surface_area(s) / (4 * kPi * r * r), 1.0, 2e-4);
}

TEST(MeanWidth, CubeIsThreeHalvesEdge) {
  EXPECT_NEAR(mean_width(make_cube(2.0)), 3.0, 1e-12);
  EXPECT_NEAR(mean_width(make_box({0, 0, 0}, {1, 2, 3})), (1 + 2 + 3) / 2.0, 1e-12);
}

TEST(MeanWidth, RegularTetrahedron) {
  // b = 3 a (pi - arccos(1/3)) / (2 pi) for a regular tetrahedron of edge a.
  const double a = 1.7;
  EXPECT_NEAR(mean_width(make_regular_tetrahedron(a)), 3 * a * (kPi - std::acos(1.0 / 3.0)) / (2 * kPi), 1e-12);
}

TEST(MeanWidth, SphereApproximation) {
  EXPECT_NEAR(mean_width(make_uv_sphere(1.0, 120, 240)), 2.0, 2e-3);
}

TEST(MeanWidth, RejectsOpenMesh) {
  TriMesh m = make_cube(1.0);
  m.triangles.pop_back();
  EXPECT_THROW(mean_width(m), std::invalid_argument);
}

}  // namespace
}  // namespace vitrify
