// Tests of the triangle/segment primitives against analytic configurations and
// independent brute-force references (dense sampling, separating-axis test).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "mesh_fixtures.h"
#include "vitrify/distance.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {
using testing::make_box;
using testing::make_cube;
using testing::make_uv_sphere;

using Tri = std::array<Vec3, 3>;

Vec3 random_point(Rng& rng, double lo, double hi) {
  return {rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi)};
}

Tri random_triangle(Rng& rng, const Vec3& offset) {
  return {offset + random_point(rng, -1, 1), offset + random_point(rng, -1, 1),
          offset + random_point(rng, -1, 1)};
}

// Grid of points on triangle t with n subdivisions per edge.
std::vector<Vec3> sample_triangle(const Tri& t, int n) {
  std::vector<Vec3> pts;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j)
      pts.push_back(t[0] + (t[1] - t[0]) * (double(i) / n) + (t[2] - t[0]) * (double(j) / n));
  return pts;
}

double max_edge(const Tri& t) {
  return std::max({distance(t[0], t[1]), distance(t[1], t[2]), distance(t[2], t[0])});
}

double ttd(const Tri& a, const Tri& b) {
  return triangle_triangle_distance(a[0], a[1], a[2], b[0], b[1], b[2]);
}
bool tti(const Tri& a, const Tri& b) { return triangles_intersect(a[0], a[1], a[2], b[0], b[1], b[2]); }

// Independent intersection reference for triangles in general position: the
// separating axis theorem with the two normals and the nine edge-edge cross products.
// Returns the largest separation found (> 0: disjoint, < 0: overlapping).
double sat_separation(const Tri& a, const Tri& b) {
  std::vector<Vec3> axes = {cross(a[1] - a[0], a[2] - a[0]), cross(b[1] - b[0], b[2] - b[0])};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      axes.push_back(cross(a[(i + 1) % 3] - a[i], b[(j + 1) % 3] - b[j]));
  double best = -std::numeric_limits<double>::infinity();
  for (const Vec3& n0 : axes) {
    if (norm(n0) < 1e-12) continue;
    const Vec3 n = normalized(n0);
    double alo = 1e300, ahi = -1e300, blo = 1e300, bhi = -1e300;
    for (const Vec3& p : a) alo = std::min(alo, dot(n, p)), ahi = std::max(ahi, dot(n, p));
    for (const Vec3& p : b) blo = std::min(blo, dot(n, p)), bhi = std::max(bhi, dot(n, p));
    best = std::max(best, std::max(blo - ahi, alo - bhi));
  }
  return best;
}

// triangles_intersect must not depend on argument order or vertex labelling.
void expect_intersect_all_orders(const Tri& a, const Tri& b, bool expected) {
  const int perm[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  for (const auto& pa : perm)
    for (const auto& pb : perm) {
      const Tri a2{a[pa[0]], a[pa[1]], a[pa[2]]}, b2{b[pb[0]], b[pb[1]], b[pb[2]]};
      EXPECT_EQ(tti(a2, b2), expected);
      EXPECT_EQ(tti(b2, a2), expected);
    }
}

Tri shifted(const Tri& t, const Vec3& d) { return {t[0] + d, t[1] + d, t[2] + d}; }

const Tri kA{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}};  // unit right triangle in z = 0
constexpr double kEps = 1e-9;

TEST(ClosestPointOnTriangle, AnalyticRegions) {
  const Vec3 a{0, 0, 0}, b{2, 0, 0}, c{0, 2, 0};
  struct Case {
    Vec3 p, expected;
  };
  const Case cases[] = {
      {{0.5, 0.5, 3}, {0.5, 0.5, 0}},  // face
      {{-1, -1, 1}, a},                // vertex regions
      {{3, -1, 0}, b},
      {{-1, 3, 2}, c},
      {{1, -2, 1}, {1, 0, 0}},   // edge AB
      {{-3, 1, 0}, {0, 1, 0}},   // edge AC
      {{2, 2, 5}, {1, 1, 0}},    // edge BC
      {{0.3, 0.4, 0}, {0.3, 0.4, 0}},  // on the triangle
  };
  for (const Case& k : cases) {
    const Vec3 q = closest_point_on_triangle(k.p, a, b, c);
    EXPECT_NEAR(distance(q, k.expected), 0.0, 1e-14) << k.p.x << " " << k.p.y << " " << k.p.z;
  }
}

TEST(ClosestPointOnTriangle, MatchesDenseSampling) {
  Rng rng(12345);
  for (int iter = 0; iter < 100; ++iter) {
    const Tri t = random_triangle(rng, {});
    const Vec3 p = random_point(rng, -2, 2);
    const Vec3 q = closest_point_on_triangle(p, t[0], t[1], t[2]);
    // q lies on the triangle: in its plane with barycentrics in [0, 1].
    const Vec3 n = cross(t[1] - t[0], t[2] - t[0]);
    const double area2 = norm2(n);
    const double u = dot(cross(t[1] - q, t[2] - q), n) / area2;
    const double v = dot(cross(t[2] - q, t[0] - q), n) / area2;
    EXPECT_NEAR(dot(q - t[0], n) / norm(n), 0.0, 1e-12);
    EXPECT_GE(u, -1e-9);
    EXPECT_GE(v, -1e-9);
    EXPECT_LE(u + v, 1 + 1e-9);
    // No sample is closer; the closest sample is within the grid spacing.
    const int n_sub = 200;
    double best = 1e300;
    for (const Vec3& s : sample_triangle(t, n_sub)) best = std::min(best, distance(p, s));
    const double d = distance(p, q);
    EXPECT_LE(d, best + 1e-12);
    EXPECT_GE(d, best - max_edge(t) / n_sub);
  }
}

TEST(ClosestPointOnTriangle, DegenerateTriangleIsItsLongestEdge) {
  // Collinear: b lies beyond c, so the point set is the segment [a, b].
  const Vec3 a{0, 0, 0}, b{4, 0, 0}, c{1, 0, 0};
  EXPECT_NEAR(distance(closest_point_on_triangle({3, 2, 0}, a, b, c), {3, 0, 0}), 0.0, 1e-14);
  EXPECT_NEAR(distance(closest_point_on_triangle({6, 0, 1}, a, b, c), b), 0.0, 1e-14);
  // Fully collapsed to a point.
  EXPECT_NEAR(distance(closest_point_on_triangle({1, 1, 1}, a, a, a), a), 0.0, 0.0);
  // Random collinear triangles (round-off makes them only nearly so): the answer is
  // the closest point of the segment spanned by the extreme vertices.
  Rng rng(3);
  for (int iter = 0; iter < 2000; ++iter) {
    const Vec3 o = random_point(rng, -1, 1), d = rng.unit_vector();
    const double t0 = rng.uniform(-1, 1), t1 = rng.uniform(-1, 1), t2 = rng.uniform(-1, 1);
    const Vec3 p = random_point(rng, -2, 2);
    const double s = std::clamp(dot(p - o, d), std::min({t0, t1, t2}), std::max({t0, t1, t2}));
    const Vec3 q = closest_point_on_triangle(p, o + d * t0, o + d * t1, o + d * t2);
    EXPECT_NEAR(distance(q, o + d * s), 0.0, 1e-9) << iter;
  }
}

TEST(SegmentDistance, AnalyticConfigurations) {
  // Parallel, overlapping in projection.
  EXPECT_NEAR(segment_segment_distance2({0, 0, 0}, {2, 0, 0}, {1, 1, 0}, {3, 1, 0}), 1.0, 1e-14);
  // Parallel and anti-parallel, not overlapping: endpoint to endpoint.
  EXPECT_NEAR(segment_segment_distance2({0, 0, 0}, {1, 0, 0}, {2, 1, 0}, {3, 1, 0}), 2.0, 1e-14);
  EXPECT_NEAR(segment_segment_distance2({0, 0, 0}, {1, 0, 0}, {3, 1, 0}, {2, 1, 0}), 2.0, 1e-14);
  // Collinear disjoint and collinear overlapping.
  EXPECT_NEAR(segment_segment_distance2({0, 0, 0}, {1, 0, 0}, {3, 0, 0}, {4, 0, 0}), 4.0, 1e-14);
  EXPECT_NEAR(segment_segment_distance2({0, 0, 0}, {2, 0, 0}, {1, 0, 0}, {4, 0, 0}), 0.0, 1e-14);
  // Skew, interior closest points; skew with clamping at an end.
  EXPECT_NEAR(segment_segment_distance2({-1, 0, 0}, {1, 0, 0}, {0, -1, 1}, {0, 1, 1}), 1.0, 1e-14);
  EXPECT_NEAR(segment_segment_distance2({0, 0, 0}, {1, 0, 0}, {2, -1, 1}, {2, 1, 1}), 2.0, 1e-14);
  // Crossing and T-touching.
  EXPECT_NEAR(segment_segment_distance2({-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}), 0.0, 1e-14);
  EXPECT_NEAR(segment_segment_distance2({-1, 0, 0}, {1, 0, 0}, {0.5, 0, 0}, {0.5, 1, 3}), 0.0, 1e-14);
  // Degenerate: point-point, point-segment in both argument positions.
  EXPECT_NEAR(segment_segment_distance2({1, 2, 3}, {1, 2, 3}, {4, 6, 3}, {4, 6, 3}), 25.0, 1e-13);
  EXPECT_NEAR(segment_segment_distance2({0, 1, 0}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 0}), 1.0, 1e-14);
  EXPECT_NEAR(segment_segment_distance2({-1, 0, 0}, {1, 0, 0}, {3, 1, 0}, {3, 1, 0}), 5.0, 1e-14);
  // Nearly parallel long segments: the minimum is at the left ends, exactly 1.
  EXPECT_NEAR(segment_segment_distance2({0, 0, 0}, {1e3, 0, 0}, {0, 1, 0}, {1e3, 1 + 1e-9, 0}), 1.0,
              1e-9);
}

TEST(SegmentDistance, MatchesBruteForceSampling) {
  Rng rng(777);
  const int n = 1000;
  for (int iter = 0; iter < 40; ++iter) {
    Vec3 p1 = random_point(rng, -1, 1), q1 = random_point(rng, -1, 1);
    Vec3 p2 = random_point(rng, -1, 1), q2 = random_point(rng, -1, 1);
    if (iter % 4 == 1) q2 = p2 + (q1 - p1) * rng.uniform(-1.5, 1.5);  // parallel
    if (iter % 4 == 2) q2 = p2 + (q1 - p1) * 0.7 + Vec3{1e-7, -2e-7, 1e-7};  // nearly parallel
    if (iter % 8 == 3) q1 = p1;                                            // degenerate
    double best = 1e300;
    for (int i = 0; i <= n; ++i) {
      const Vec3 a = p1 + (q1 - p1) * (double(i) / n);
      for (int j = 0; j <= n; ++j) best = std::min(best, norm2(a - (p2 + (q2 - p2) * (double(j) / n))));
    }
    const double d = std::sqrt(segment_segment_distance2(p1, q1, p2, q2));
    const double h = (distance(p1, q1) + distance(p2, q2)) / n;
    EXPECT_LE(d, std::sqrt(best) + 1e-12) << iter;
    EXPECT_GE(d, std::sqrt(best) - h) << iter;
  }
}

TEST(TrianglesIntersect, CrossingAndPiercing) {
  const Tri b{Vec3{0.25, 0.25, -1}, Vec3{0.25, 0.25, 1}, Vec3{3, 3, 0}};
  expect_intersect_all_orders(kA, b, true);
  expect_intersect_all_orders(kA, shifted(b, {0, 0, 1 + kEps}), false);
}

TEST(TrianglesIntersect, VertexOnFaceAndVertexOnVertex) {
  const Tri on_face{Vec3{0.25, 0.25, 0}, Vec3{0.25, 0.25, 2}, Vec3{3, 3, 1}};
  expect_intersect_all_orders(kA, on_face, true);
  expect_intersect_all_orders(kA, shifted(on_face, {0, 0, kEps}), false);
  const Tri on_vertex{Vec3{1, 0, 0}, Vec3{2, 0, 1}, Vec3{2, 1, 0}};
  expect_intersect_all_orders(kA, on_vertex, true);
  expect_intersect_all_orders(kA, shifted(on_vertex, {kEps, 0, 0}), false);
  // Vertex of b on the hypotenuse of a, b leaning away in the plane z = x + y - 1.
  const Tri on_edge{Vec3{0.5, 0.5, 0}, Vec3{1, 1, 1}, Vec3{2, 0, 1}};
  expect_intersect_all_orders(kA, on_edge, true);
  expect_intersect_all_orders(kA, shifted(on_edge, {0, 0, kEps}), false);
}

TEST(TrianglesIntersect, EdgeOnFaceAndEdgeAcrossEdge) {
  const Tri edge_on_face{Vec3{0.2, 0.2, 0}, Vec3{0.4, 0.2, 0}, Vec3{0.3, 0.2, 1}};
  expect_intersect_all_orders(kA, edge_on_face, true);
  expect_intersect_all_orders(kA, shifted(edge_on_face, {0, 0, kEps}), false);
  // b in the plane x = 0.5 on the y <= 0 side; its vertical edge crosses a's edge y = 0.
  const Tri edge_edge{Vec3{0.5, 0, -1}, Vec3{0.5, 0, 1}, Vec3{0.5, -1, 0}};
  expect_intersect_all_orders(kA, edge_edge, true);
  expect_intersect_all_orders(kA, shifted(edge_edge, {0, -kEps, 0}), false);
}

TEST(TrianglesIntersect, Coplanar) {
  const Tri overlapping{Vec3{0.2, 0.2, 0}, Vec3{2, 0.2, 0}, Vec3{0.2, 2, 0}};
  expect_intersect_all_orders(kA, overlapping, true);
  const Tri contained{Vec3{0.1, 0.1, 0}, Vec3{0.3, 0.1, 0}, Vec3{0.1, 0.3, 0}};  // no edge crossings
  expect_intersect_all_orders(kA, contained, true);
  const Tri disjoint{Vec3{1, 1, 0}, Vec3{2, 1, 0}, Vec3{1, 2, 0}};
  expect_intersect_all_orders(kA, disjoint, false);
  // Mirror image across the hypotenuse: touching along it, then an epsilon apart.
  const Tri mirror{Vec3{1, 0, 0}, Vec3{1, 1, 0}, Vec3{0, 1, 0}};
  expect_intersect_all_orders(kA, mirror, true);
  const Tri mirror_apart{Vec3{1, kEps, 0}, Vec3{1, 1, 0}, Vec3{kEps, 1, 0}};
  expect_intersect_all_orders(kA, mirror_apart, false);
  const Tri vertex_touch{Vec3{1, 0, 0}, Vec3{2, 0, 0}, Vec3{1, -1, 0}};
  expect_intersect_all_orders(kA, vertex_touch, true);
  expect_intersect_all_orders(kA, shifted(vertex_touch, {kEps, 0, 0}), false);
  // Parallel planes an epsilon apart.
  expect_intersect_all_orders(kA, shifted(kA, {0, 0, kEps}), false);
}

TEST(TrianglesIntersect, DegenerateTriangles) {
  // Collinear "triangles" (segments) against a proper triangle and against each other.
  const Tri needle{Vec3{0.25, 0.25, -1}, Vec3{0.25, 0.25, 1}, Vec3{0.25, 0.25, 0.5}};
  expect_intersect_all_orders(kA, needle, true);
  expect_intersect_all_orders(kA, shifted(needle, {1, 0, 0}), false);
  const Tri s1{Vec3{-1, 0, 0}, Vec3{1, 0, 0}, Vec3{0.5, 0, 0}};
  const Tri s2{Vec3{0, -1, 0}, Vec3{0, 1, 0}, Vec3{0, 0.5, 0}};
  expect_intersect_all_orders(s1, s2, true);
  expect_intersect_all_orders(s1, shifted(s2, {0, 0, kEps}), false);
  const Tri s3{Vec3{0, -1, -1}, Vec3{0, 1, 1}, Vec3{0, 0.5, 0.5}};  // boxes overlap
  expect_intersect_all_orders(s1, s3, true);
  expect_intersect_all_orders(s1, shifted(s3, {0, 0, 1.0 / 1024}), false);
  const Tri point{Vec3{0.5, 0, 0}, Vec3{0.5, 0, 0}, Vec3{0.5, 0, 0}};
  expect_intersect_all_orders(s1, point, true);
  expect_intersect_all_orders(kA, point, true);
  expect_intersect_all_orders(kA, shifted(point, {0, -kEps, 0}), false);
}

TEST(TrianglesIntersect, AgreesWithSeparatingAxisOnRandomTriangles) {
  Rng rng(2024);
  int n_hit = 0, n_miss = 0;
  for (int iter = 0; iter < 5000; ++iter) {
    const Tri a = random_triangle(rng, {});
    const Tri b = random_triangle(rng, random_point(rng, -0.8, 0.8));
    const double sep = sat_separation(a, b);
    if (std::abs(sep) < 1e-9) continue;  // too close to touching for the reference
    const bool hit = tti(a, b);
    EXPECT_EQ(hit, sep < 0) << iter;
    (hit ? n_hit : n_miss)++;
  }
  EXPECT_GT(n_hit, 500);  // both outcomes well represented
  EXPECT_GT(n_miss, 500);
}

TEST(TriangleTriangleDistance, AnalyticConfigurations) {
  EXPECT_NEAR(ttd(kA, shifted(kA, {0, 0, 2})), 2.0, 1e-14);
  // Coplanar, hypotenuse parallel to an edge of b at distance 0.5 / sqrt(2).
  const Tri b{Vec3{1, 0.5, 0}, Vec3{1, 1, 0}, Vec3{0.5, 1, 0}};
  EXPECT_NEAR(ttd(kA, b), 0.5 / std::sqrt(2.0), 1e-14);
  // Edge-edge skew closest pair: b's vertical edge at x = 0.5 one unit below y = 0.
  const Tri c{Vec3{0.5, -1, -1}, Vec3{0.5, -1, 1}, Vec3{0.5, -2, 0}};
  EXPECT_NEAR(ttd(kA, c), 1.0, 1e-14);
  EXPECT_EQ(ttd(kA, Tri{Vec3{0.25, 0.25, -1}, Vec3{0.25, 0.25, 1}, Vec3{3, 3, 0}}), 0.0);
}

TEST(TriangleTriangleDistance, MatchesBruteForceOnRandomTriangles) {
  Rng rng(99);
  int n_positive = 0;
  for (int iter = 0; iter < 60; ++iter) {
    const Tri a = random_triangle(rng, {});
    const Tri b = random_triangle(rng, random_point(rng, -2.5, 2.5));
    const double d = ttd(a, b);
    EXPECT_EQ(d == 0.0, tti(a, b)) << iter;
    // Reference: dense samples of each triangle against the exact point-triangle
    // distance to the other (which is verified against sampling above).
    const int n = 150;
    double best = 1e300;
    for (const Vec3& p : sample_triangle(a, n))
      best = std::min(best, distance(p, closest_point_on_triangle(p, b[0], b[1], b[2])));
    for (const Vec3& p : sample_triangle(b, n))
      best = std::min(best, distance(p, closest_point_on_triangle(p, a[0], a[1], a[2])));
    EXPECT_LE(d, best + 1e-12) << iter;
    EXPECT_GE(d, best - std::max(max_edge(a), max_edge(b)) / n) << iter;
    // Fully independent, coarser: all sample pairs.
    double coarse = 1e300;
    const std::vector<Vec3> sa = sample_triangle(a, 25), sb = sample_triangle(b, 25);
    for (const Vec3& p : sa)
      for (const Vec3& q : sb) coarse = std::min(coarse, distance(p, q));
    EXPECT_LE(d, coarse + 1e-12) << iter;
    EXPECT_GE(d, coarse - (max_edge(a) + max_edge(b)) / 25) << iter;
    if (d > 0.1) ++n_positive;
  }
  EXPECT_GT(n_positive, 15);
}

TEST(MeshSurfaceDistance, Boxes) {
  const TriMesh a = make_cube(1.0);
  EXPECT_NEAR(mesh_surface_distance(a, make_box({1.5, 0, 0}, {2.5, 1, 1})), 0.5, 1e-14);
  EXPECT_NEAR(mesh_surface_distance(a, make_box({1.5, 1.5, 1.5}, {2, 2, 2})), 0.5 * std::sqrt(3.0),
              1e-14);
  EXPECT_EQ(mesh_surface_distance(a, make_box({0.5, 0.5, 0.5}, {2, 2, 2})), 0.0);  // overlapping
  EXPECT_EQ(mesh_surface_distance(a, make_box({1, 0, 0}, {2, 1, 1})), 0.0);        // touching
  // Nested: the surfaces are one unit apart although the solids overlap.
  EXPECT_NEAR(mesh_surface_distance(make_box({0, 0, 0}, {3, 3, 3}), make_box({1, 1, 1}, {2, 2, 2})),
              1.0, 1e-14);
}

TEST(MeshSurfaceDistance, SphereToBox) {
  // Rings and segments even: (1, 0, 0) is a vertex, the sphere's nearest point to x = 2.
  const TriMesh s = make_uv_sphere(1.0, 8, 16);
  EXPECT_NEAR(mesh_surface_distance(s, make_box({2, -0.5, -0.5}, {3, 0.5, 0.5})), 1.0, 1e-12);
}

TEST(WindingNumber, InsideOutsideCubeAndSphere) {
  const TriMesh cube = make_cube(1.0);
  const TriMesh sphere = make_uv_sphere(1.0, 12, 24);
  Rng rng(5);
  for (int i = 0; i < 50; ++i) {
    const Vec3 in = random_point(rng, 0.01, 0.99);
    EXPECT_NEAR(winding_number(cube, in), 1.0, 1e-10);
    const Vec3 dir = rng.unit_vector();
    EXPECT_NEAR(winding_number(cube, Vec3{0.5, 0.5, 0.5} + dir * rng.uniform(0.9, 5.0)), 0.0, 1e-10);
    EXPECT_NEAR(winding_number(sphere, dir * rng.uniform(0.0, 0.9)), 1.0, 1e-10);
    EXPECT_NEAR(winding_number(sphere, dir * rng.uniform(1.01, 5.0)), 0.0, 1e-10);
  }
  TriMesh inverted = cube;
  for (auto& t : inverted.triangles) std::swap(t[1], t[2]);
  EXPECT_NEAR(winding_number(inverted, {0.5, 0.5, 0.5}), -1.0, 1e-12);
  // Half-space test near a face: just inside / just outside.
  EXPECT_NEAR(winding_number(cube, {0.5, 0.5, 1 - 1e-6}), 1.0, 1e-9);
  EXPECT_NEAR(winding_number(cube, {0.5, 0.5, 1 + 1e-6}), 0.0, 1e-9);
}

}  // namespace
}  // namespace vitrify
