#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "mesh_fixtures.h"
#include "vitrify/geometry/shape_measures.h"
#include "vitrify/grains.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {
using namespace testing;  // the fixtures of mesh_fixtures.h

const GrainShape kShapes[] = {GrainShape::Tetrahedron, GrainShape::Octahedron, GrainShape::Hexahedron,
                              GrainShape::Icosahedron};

double edge_length(const TriMesh& m) {
  double e = 1e300;
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    for (std::size_t j = i + 1; j < m.vertices.size(); ++j) e = std::min(e, distance(m.vertices[i], m.vertices[j]));
  return e;
}

TEST(PlatonicSolids, VolumesMatchClosedForms) {
  const double sqrt2 = std::sqrt(2.0), sqrt5 = std::sqrt(5.0);
  const std::map<GrainShape, std::pair<std::size_t, double>> expected = {
      {GrainShape::Tetrahedron, {4, 1.0 / (6.0 * sqrt2)}},      // a^3 / (6 sqrt 2)
      {GrainShape::Octahedron, {6, sqrt2 / 3.0}},               // sqrt 2 a^3 / 3
      {GrainShape::Hexahedron, {8, 1.0}},                       // a^3
      {GrainShape::Icosahedron, {12, 5.0 * (3 + sqrt5) / 12}},  // 5 (3 + sqrt 5) a^3 / 12
  };
  for (GrainShape s : kShapes) {
    const TriMesh m = platonic_solid(s);
    ASSERT_VALID_MESH(m);
    EXPECT_EQ(m.num_vertices(), expected.at(s).first) << shape_name(s);
    const double a = edge_length(m);
    EXPECT_NEAR(signed_volume(m), expected.at(s).second * a * a * a, 1e-13) << shape_name(s);
    for (const Vec3& v : m.vertices) EXPECT_NEAR(norm(v), 1.0, 1e-15);  // circumradius 1
  }
}

TEST(SieveSize, AnalyticCases) {
  EXPECT_NEAR(sieve_size(make_cube(2.0).vertices), 2.0, 1e-9);
  // Box a <= b <= c passes with its two shortest sides: b, unless it is flat enough
  // (a < (sqrt 2 - 1) b) to pass diagonally with side (a + b) / sqrt 2.
  EXPECT_NEAR(sieve_size(make_box({0, 0, 0}, {1, 2, 3}).vertices), 2.0, 1e-9);
  EXPECT_NEAR(sieve_size(make_box({0, 0, 0}, {5, 0.2, 1}).vertices), 1.2 / std::sqrt(2.0), 1e-8);
  // Regular tetrahedron: projected along a line through opposite edge midpoints it
  // is a square of side a / sqrt 2.
  EXPECT_NEAR(sieve_size(make_regular_tetrahedron(3.0).vertices), 3.0 / std::sqrt(2.0), 1e-8);
  EXPECT_NEAR(sieve_size(make_uv_sphere(1.0, 24, 48).vertices), 2.0, 2e-2);
}

TEST(SieveSize, RotationInvariant) {
  Rng rng(4);
  const TriMesh m = make_grain(GrainShape::Tetrahedron, 10.0, {}, 1, 0).mesh;
  for (int k = 0; k < 10; ++k) {
    Pose p;
    p.rotation = rng.rotation();
    EXPECT_NEAR(sieve_size(m.transformed(p).vertices), 10.0, 1e-6);
  }
}

TEST(Grains, EachShapeIsValidConvexAndSized) {
  for (GrainShape s : kShapes) {
    for (int id = 0; id < 40; ++id) {
      const Grain g = make_grain(s, 46.0, {}, 3, id);
      ASSERT_VALID_MESH(g.mesh);
      EXPECT_EQ(g.shape, s);
      EXPECT_EQ(g.id, id);
      const MassProperties mp = mass_properties(g.mesh);
      EXPECT_NEAR(mp.volume, g.volume, 1e-9 * g.volume);
      EXPECT_NEAR(norm(mp.centroid), 0.0, 1e-9);
      EXPECT_NEAR(sieve_size(g.mesh.vertices), 46.0, 46.0 * 5e-4);  // an independent search agrees
      EXPECT_NEAR(mean_width(g.mesh), g.mean_width, 1e-9);
      // Convex: every vertex on or behind every face plane.
      for (const Triangle& t : g.mesh.triangles) {
        const Vec3& a = g.mesh.vertices[static_cast<std::size_t>(t[0])];
        const Vec3 n = normalized(cross(g.mesh.vertices[static_cast<std::size_t>(t[1])] - a,
                                        g.mesh.vertices[static_cast<std::size_t>(t[2])] - a));
        for (const Vec3& v : g.mesh.vertices) ASSERT_LE(dot(n, v - a), 1e-9);
      }
      for (const Vec3& v : g.mesh.vertices)
        ASSERT_LE(distance(v, g.bounding_sphere.center), g.bounding_sphere.radius);
    }
  }
}

// Shape statistics that tell blocky, angular grains from slivers and balls.
struct ShapeStats {
  double sphericity;  // pi^(1/3) (6V)^(2/3) / A: 1 for a ball, 0.67 for a regular tetrahedron
  double elongation;  // sqrt(smallest / largest second moment of volume)
};
ShapeStats shape_stats(const TriMesh& m) {
  const MassProperties mp = mass_properties(m);
  const double tr = mp.inertia(0, 0) + mp.inertia(1, 1) + mp.inertia(2, 2);
  const SymmetricEigen e = symmetric_eigen(Mat3::identity() * (0.5 * tr) + mp.inertia * -1.0);
  return {std::cbrt(kPi) * std::pow(6 * mp.volume, 2.0 / 3.0) / surface_area(m), std::sqrt(e.values.x / e.values.z)};
}

TEST(Grains, DefaultsAreBlockyNotSlivers) {
  for (GrainShape s : kShapes) {
    const TriMesh regular = platonic_solid(s);
    const double regular_sphericity = shape_stats(regular).sphericity;
    for (int id = 0; id < 100; ++id) {
      const ShapeStats st = shape_stats(make_grain(s, 46.0, {}, 11, id).mesh);
      EXPECT_GE(st.elongation, 0.5) << shape_name(s) << " grain " << id << " is a sliver";
      // Cut corners round a grain off, but it stays angular: sphericity between its
      // regular solid's and a few hundredths above it, never ball-like.
      EXPECT_GE(st.sphericity, regular_sphericity - 0.01) << shape_name(s);
      EXPECT_LE(st.sphericity, std::min(regular_sphericity + 0.12, 0.96)) << shape_name(s);
    }
  }
}

TEST(Grains, NoTinyEdgesOrNeedleTriangles) {
  // Features below ~1 % of the grain size would only make the tetrahedral mesh finer:
  // every edge and every triangle height stays above that (docs/grains.md).
  for (GrainShape s : kShapes) {
    double shortest = 1e300, thinnest = 1e300;
    for (int id = 0; id < 100; ++id) {
      const TriMesh m = make_grain(s, 46.0, {}, 13, id).mesh;
      for (const Triangle& t : m.triangles)
        for (int k = 0; k < 3; ++k) {
          const Vec3& a = m.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
          const Vec3& b = m.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 1) % 3)])];
          const Vec3& c = m.vertices[static_cast<std::size_t>(t[static_cast<std::size_t>((k + 2) % 3)])];
          shortest = std::min(shortest, distance(a, b));
          thinnest = std::min(thinnest, norm(cross(b - a, c - a)) / distance(a, b));
        }
    }
    EXPECT_GE(shortest, 0.01 * 46.0) << shape_name(s);
    EXPECT_GE(thinnest, 0.01 * 46.0) << shape_name(s);
  }
}

TEST(Grains, RandomizationChangesTheSolid) {
  // With the defaults no two grains are alike and none is the regular solid.
  const Grain a = make_grain(GrainShape::Hexahedron, 10.0, {}, 5, 0);
  const Grain b = make_grain(GrainShape::Hexahedron, 10.0, {}, 5, 1);
  EXPECT_NE(a.mesh.vertices, b.mesh.vertices);
  EXPECT_GT(a.mesh.num_vertices(), 8u);  // corners were cut off
  // Without randomization the regular cube comes back exactly (size = edge).
  GrainRandomization none;
  none.stretch = none.vertex_jitter = none.corner_cut_probability = none.edge_cut_probability = 0.0;
  const Grain c = make_grain(GrainShape::Hexahedron, 10.0, none, 5, 0);
  EXPECT_EQ(c.mesh.num_vertices(), 8u);
  EXPECT_NEAR(c.volume, 1000.0, 1e-6);
}

TEST(Grains, SizeDistributionMeanAndSpread) {
  const int n = 40000;
  double s = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = draw_grain_size(46.0, 0.1, 9, i);
    ASSERT_GT(x, 0.0);
    s += x;
    s2 += x * x;
  }
  const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
  EXPECT_NEAR(mean, 46.0, 0.1);
  EXPECT_NEAR(sd / mean, 0.1, 0.003);
  EXPECT_EQ(draw_grain_size(46.0, 0.0, 9, 3), 46.0);
}

TEST(Grains, NominalSizeIsTheUpperSieveOfTheGritClass) {
  // FEPA / ISO 6106: a B46 grain passes the 46 um sieve and stays on the next finer
  // one (46 / 2^(1/4)); the grains' mean sieve size is the class midpoint.
  GrainParams p;
  p.count = 400;
  p.size_spread = 0.0;
  for (const Grain& g : make_grains(p, 1)) EXPECT_NEAR(g.size, 46.0 * (1 + std::pow(2.0, -0.25)) / 2, 1e-12);
  p.size_spread = 0.1;
  double mean = 0;
  for (const Grain& g : make_grains(p, 1)) mean += g.size / 400;
  EXPECT_NEAR(mean / 46.0, kMeanSieveOfNominalSize, 0.01);
}

TEST(Grains, MixedDrawsAllFourShapes) {
  GrainParams p;
  p.shapes.assign(std::begin(kShapes), std::end(kShapes));
  p.count = 200;
  const auto grains = make_grains(p, 1);
  std::map<GrainShape, int> count;
  for (const Grain& g : grains) ++count[g.shape];
  for (GrainShape s : kShapes) EXPECT_NEAR(count[s], 50, 20) << shape_name(s);  // ~3.3 sigma
}

TEST(Grains, DeterministicForAnyThreadCount) {
  GrainParams p;
  p.count = 60;
  const auto a = make_grains(p, 42, 1), b = make_grains(p, 42, 2), c = make_grains(p, 43, 2);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].mesh.vertices, b[i].mesh.vertices);
    EXPECT_EQ(a[i].mesh.triangles, b[i].mesh.triangles);
  }
  EXPECT_NE(a[0].mesh.vertices, c[0].mesh.vertices);
}

TEST(Grains, InvalidParametersThrow) {
  GrainParams p;
  p.count = 0;
  EXPECT_THROW(make_grains(p, 1), std::invalid_argument);
  EXPECT_THROW(make_grain(GrainShape::Tetrahedron, -1.0, {}, 1, 0), std::invalid_argument);
  GrainRandomization r;
  r.corner_cut_depth_min = 0.8;
  r.corner_cut_depth_max = 0.2;
  EXPECT_THROW(make_grain(GrainShape::Tetrahedron, 1.0, r, 1, 0), std::invalid_argument);
  EXPECT_THROW(parse_shape("dodecahedron"), std::invalid_argument);
}

}  // namespace
}  // namespace vitrify
