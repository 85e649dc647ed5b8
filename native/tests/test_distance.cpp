// Tests of the triangle/segment primitives against analytic configurations and
// independent brute-force references (dense sampling, separating-axis test).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "exact_integer.h"
#include "mesh_fixtures.h"
#include "vitrify/geometry/distance.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {
using namespace testing;  // the fixtures of mesh_fixtures.h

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

TEST(TrianglesCloserThan, AgreesWithTheDistanceOnRandomPairs) {
  // The cheap rejections may only settle pairs that are at least gap apart: over
  // random pairs at random offsets, with gaps around their distances, the answer
  // is always that of the exact distance. Both rejections must fire often, or the
  // test says nothing about them.
  Rng rng(2024);
  int closer = 0, far = 0, by_box = 0, by_plane = 0;
  for (int iter = 0; iter < 200000; ++iter) {
    const Tri a = random_triangle(rng, {});
    const Tri b = random_triangle(rng, random_point(rng, -2.5, 2.5));
    const double d = ttd(a, b);
    const double gap = iter % 4 == 0 ? d : d * rng.uniform(0.5, 1.5) + rng.uniform(0.0, 0.05);
    const bool expected = d < gap;
    ASSERT_EQ(triangles_closer_than(a[0], a[1], a[2], b[0], b[1], b[2], gap), expected) << iter << " gap " << gap;
    (expected ? closer : far) += 1;
    double box2 = 0.0;
    for (std::size_t k = 0; k < 3; ++k) {
      const double lo_a = std::min({a[0][k], a[1][k], a[2][k]}), hi_a = std::max({a[0][k], a[1][k], a[2][k]});
      const double lo_b = std::min({b[0][k], b[1][k], b[2][k]}), hi_b = std::max({b[0][k], b[1][k], b[2][k]});
      const double g = std::max(lo_b - hi_a, lo_a - hi_b);
      if (g > 0) box2 += g * g;
    }
    // Which cheap test settles the pair, computed here independently (normalised
    // plane distances): counted only when it applies, so that a rejection that never
    // fired would fail the counts below.
    const auto beyond = [gap](const Tri& p, const Tri& q) {
      const Vec3 n = cross(p[1] - p[0], p[2] - p[0]);
      const double len = norm(n);
      if (len == 0.0) return false;
      const Vec3 u = n / len;
      double lo = 1e300, hi = -1e300;
      for (const Vec3& v : q) {
        lo = std::min(lo, dot(u, v - p[0]));
        hi = std::max(hi, dot(u, v - p[0]));
      }
      return lo >= gap || hi <= -gap;
    };
    if (box2 >= gap * gap) ++by_box;
    else if (beyond(a, b) || beyond(b, a)) ++by_plane;
  }
  EXPECT_GT(closer, 20000);
  EXPECT_GT(far, 20000);
  EXPECT_GT(by_box, 10000);
  EXPECT_GT(by_plane, 10000);
  // Exactly at the distance the answer is "not closer" (d < d is false).
  const Tri a{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}};
  const Tri b{Vec3{0, 0, 0.5}, Vec3{1, 0, 0.5}, Vec3{0, 1, 0.5}};
  EXPECT_FALSE(triangles_closer_than(a[0], a[1], a[2], b[0], b[1], b[2], 0.5));
  EXPECT_TRUE(triangles_closer_than(a[0], a[1], a[2], b[0], b[1], b[2], 0.5000001));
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

// ---- Exact configurations: slivers and nearly coplanar neighbours -----------------
//
// Independent exact oracle: coordinates as exact integers (a common power-of-two
// scaling of the doubles) and the separating-axis test in arbitrary precision.


using namespace testing;  // the fixtures of mesh_fixtures.h

struct BigVec {
  BigInt x, y, z;
};
BigVec operator-(const BigVec& a, const BigVec& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
BigVec big_cross(const BigVec& a, const BigVec& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
BigInt big_dot(const BigVec& a, const BigVec& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
bool is_zero(const BigVec& a) { return a.x.sgn == 0 && a.y.sgn == 0 && a.z.sgn == 0; }

std::array<std::array<BigVec, 3>, 2> to_big(const Tri& a, const Tri& b) {
  std::vector<double> xs;
  for (const Tri* t : {&a, &b})
    for (const Vec3& p : *t) xs.insert(xs.end(), {p.x, p.y, p.z});
  const std::vector<BigInt> v = to_common_integers(xs);
  std::array<std::array<BigVec, 3>, 2> out;
  for (std::size_t t = 0; t < 2; ++t)
    for (std::size_t i = 0; i < 3; ++i)
      out[t][i] = {v[9 * t + 3 * i], v[9 * t + 3 * i + 1], v[9 * t + 3 * i + 2]};
  return out;
}

// Exact: some axis among the two normals and the nine edge-edge cross products
// strictly separates the closed triangles (or segments, given as (p, q, q)). A
// separating axis proves disjointness. Conversely, for non-degenerate triangles that
// are not coplanar these axes include every facet normal of the Minkowski difference,
// so "no separating axis" proves that they intersect.
bool exact_separated(const Tri& a, const Tri& b) {
  const auto big = to_big(a, b);
  const auto& A = big[0];
  const auto& B = big[1];
  std::vector<BigVec> axes = {big_cross(A[1] - A[0], A[2] - A[0]), big_cross(B[1] - B[0], B[2] - B[0])};
  for (std::size_t i = 0; i < 3; ++i)
    for (std::size_t j = 0; j < 3; ++j)
      axes.push_back(big_cross(A[(i + 1) % 3] - A[i], B[(j + 1) % 3] - B[j]));
  for (const BigVec& n : axes) {
    if (is_zero(n)) continue;
    std::array<BigInt, 3> pa, pb;
    for (std::size_t i = 0; i < 3; ++i) {
      pa[i] = big_dot(n, A[i]);
      pb[i] = big_dot(n, B[i]);
    }
    auto less = [](const BigInt& x, const BigInt& y) { return (x - y).sgn < 0; };
    const BigInt amin = std::min({pa[0], pa[1], pa[2]}, less), amax = std::max({pa[0], pa[1], pa[2]}, less);
    const BigInt bmin = std::min({pb[0], pb[1], pb[2]}, less), bmax = std::max({pb[0], pb[1], pb[2]}, less);
    if (less(amax, bmin) || less(bmax, amin)) return true;
  }
  return false;
}

// Exact classification of a pair for the oracle: both proper triangles and not coplanar.
bool exact_general_position(const Tri& a, const Tri& b) {
  const auto big = to_big(a, b);
  const BigVec na = big_cross(big[0][1] - big[0][0], big[0][2] - big[0][0]);
  const BigVec nb = big_cross(big[1][1] - big[1][0], big[1][2] - big[1][0]);
  if (is_zero(na) || is_zero(nb)) return false;
  for (const BigVec& p : big[1])
    if (big_dot(na, p - big[0][0]).sgn != 0) return true;
  return false;
}

TEST(TrianglesIntersect, SliverTrianglesFromPlaneClippingAreDisjoint) {
  // A real false positive of the self-intersection check: two slivers (the last two
  // vertices of `a` are 6e-7 apart on a 40-unit triangle) from a clipped convex
  // polyhedron. Every vertex of `a` lies >= 2.5e-13 below the plane of `b`, and `b`
  // lies >= 3.7e-10 above the plane of `a` (exact values). The first margin is
  // inside the old 1e-12 relative dead band; for the second, the sliver's tiny normal
  // (|n| ~ 4e-6 against edge products ~1600) makes plain double orient3d against
  // its plane mostly rounding noise.
  const Tri a{Vec3{0, 154.30268232378538, 72.182610122439115},
              Vec3{39.956349558643282, 160, 87.68383869917335},
              Vec3{39.956348925822986, 160, 87.683838453378698}};
  const Tri b{Vec3{0, 154.50007233341603, 72.181976953881502},
              Vec3{36.377895029612688, 160, 86.293925967818822},
              Vec3{0, 154.51224396336264, 72.181937910905646}};
  ASSERT_TRUE(exact_general_position(a, b));
  ASSERT_TRUE(exact_separated(a, b));  // independent exact certificate of disjointness
  expect_intersect_all_orders(a, b, false);
  EXPECT_GT(ttd(a, b), 0.0);
  // Controls: sharing a vertex, the slivers do meet.
  expect_intersect_all_orders(a, Tri{a[0], b[1], b[2]}, true);
  expect_intersect_all_orders(Tri{b[0], a[2], b[2]}, b, true);
}

TEST(TrianglesIntersect, NearlyCoplanarFacetNeighboursSharingAVertex) {
  // Two triangles of one triangulated (nearly planar) facet of a convex polyhedron,
  // sharing vertex P4. check_mesh tests the edge opposite the shared vertex in each
  // against the other triangle; neither may touch. The edges lie ~1e-14 (relative)
  // off the other triangle's plane, so plain double orient3d classifies their sides
  // and Pluecker signs by rounding noise (and reports a crossing), which the old
  // code papered over with a 1e-12 dead band; the exact predicates need none.
  const Vec3 p1{19.34878306964475, 22.409706731662556, 17.045272155678205};
  const Vec3 p2{17.459369988728621, 13.537956345796998, 23.769689015365604};
  const Vec3 p4{-21.570381134236115, 21.557801034861601, -18.742898910924811};
  const Vec3 p5{-16.259553697321856, -17.015419183910513, 22.59077760197659};
  const Vec3 p10{-25.707966817211997, 17.740904252943007, -18.823305327422219};
  const Tri s{p2, p1, p4}, t{p5, p4, p10};
  const Tri s_opposite{p2, p1, p1}, t_opposite{p10, p5, p5};  // edges as degenerate triangles
  ASSERT_TRUE(exact_separated(s_opposite, t));  // independent exact certificates
  ASSERT_TRUE(exact_separated(t_opposite, s));
  EXPECT_FALSE(triangles_intersect(p2, p1, p1, p5, p4, p10));
  EXPECT_FALSE(triangles_intersect(p10, p5, p5, p2, p1, p4));
  expect_intersect_all_orders(s_opposite, t, false);
  expect_intersect_all_orders(t_opposite, s, false);
  expect_intersect_all_orders(s, t, true);  // the shared vertex itself
}

TEST(TrianglesIntersect, ExactCoplanarTouchOnTiltedPlaneFarFromOrigin) {
  // Triangles in the plane z = x + 2 y, translated by 2^30 (exact). b's first vertex
  // is the midpoint of a's edge (8,0,8)-(0,8,16): they touch in exactly one point.
  const Vec3 off{1 << 30, 1 << 30, 3.0 * (1 << 30)};  // keeps z = x + 2y
  const Tri a{off + Vec3{0, 0, 0}, off + Vec3{8, 0, 8}, off + Vec3{0, 8, 16}};
  const Vec3 touch = off + Vec3{4, 4, 12};
  const Tri b{touch, off + Vec3{8, 8, 24}, off + Vec3{12, 4, 20}};
  expect_intersect_all_orders(a, b, true);
  // Slide the touching vertex within the plane by 2^-21 (one ulp of its z, exact in
  // x and z): into a (overlap) or away from it (a coplanar gap of 2^-21).
  const double d = std::ldexp(1.0, -21);
  expect_intersect_all_orders(a, Tri{touch + Vec3{-d, 0, -d}, b[1], b[2]}, true);
  expect_intersect_all_orders(a, Tri{touch + Vec3{d, 0, d}, b[1], b[2]}, false);
  // Lift it off the plane by one ulp (up or down): b then meets a's plane only along
  // its far edge, outside a.
  for (double dir : {-1.0, 1.0}) {
    Vec3 lifted = touch;
    lifted.z = std::nextafter(lifted.z, dir * 1e300);
    expect_intersect_all_orders(a, Tri{lifted, b[1], b[2]}, false);
  }
  // A triangle crossing a's plane with a vertex on a's edge: touching; shifted by
  // one ulp off the edge (outwards, within the plane), disjoint.
  expect_intersect_all_orders(a, Tri{touch, off + Vec3{8, 8, 0}, off + Vec3{9, 9, 40}}, true);
  expect_intersect_all_orders(
      a, Tri{touch + Vec3{d, 0, d}, off + Vec3{8, 8, 0} + Vec3{d, 0, d}, off + Vec3{9, 9, 40} + Vec3{d, 0, d}}, false);
}

TEST(TrianglesIntersect, SliversAndNearlyCoplanarPairsMatchExactOracle) {
  // Random near-degenerate pairs (slivers with vertices ~1e-7 apart, and triangles
  // laid into the plane of the other in floating point, i.e. a rounding error off
  // it), compared with the exact separating-axis oracle in general position.
  Rng rng(77);
  int n_hit = 0, n_miss = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    const Vec3 base = random_point(rng, -50, 50);
    Tri a, b;
    if (iter % 2 == 0) {
      // Sliver a; b a sliver or a proper triangle through the neighbourhood of a.
      a[0] = base + random_point(rng, -20, 20);
      a[1] = base + random_point(rng, -20, 20);
      a[2] = a[1] + random_point(rng, -1e-7, 1e-7);
      const Vec3 mid = a[0] + (a[1] - a[0]) * rng.uniform(0, 1);
      b[0] = mid + random_point(rng, -1e-6, 1e-6);
      b[1] = a[1] + random_point(rng, -1e-6, 1e-6) + (iter % 4 == 0 ? random_point(rng, -5, 5) : Vec3{});
      b[2] = b[1] + random_point(rng, -1e-7, 1e-7);
    } else {
      // b in a's plane up to rounding, overlapping a's edge region.
      a = {base + random_point(rng, -20, 20), base + random_point(rng, -20, 20),
           base + random_point(rng, -20, 20)};
      const Vec3 u = a[1] - a[0], v = a[2] - a[0];
      for (Vec3& p : b) {
        const double s = rng.uniform(-0.5, 1.2), t = rng.uniform(-0.5, 1.2);
        p = a[0] + u * s + v * t;
      }
    }
    if (!exact_general_position(a, b)) continue;
    const bool separated = exact_separated(a, b);
    ASSERT_EQ(tti(a, b), !separated) << iter;
    ASSERT_EQ(tti(b, a), !separated) << iter;
    (separated ? n_miss : n_hit)++;
  }
  EXPECT_GT(n_hit, 300);
  EXPECT_GT(n_miss, 300);
}

}  // namespace
}  // namespace vitrify

namespace vitrify {
namespace {

TriMesh u_prism() { return testing::make_u_prism(); }

TEST(InteriorPoint, BentGrainWhoseCentroidIsOutside) {
  const TriMesh u = u_prism();
  EXPECT_VALID_MESH(u);
  EXPECT_LT(winding_number(u, mass_properties(u).centroid), 0.5);  // the centroid is in the gap
  const Vec3 p = interior_point(u);
  EXPECT_GT(winding_number(u, p), 0.5);
  EXPECT_GT(std::min({p.z, 1.0 - p.z}), 0.1);  // well inside, not on a face
}

TEST(InteriorPoint, ConvexGrainGivesItsCentroid) {
  const TriMesh cube = testing::make_cube(2.0);
  const Vec3 p = interior_point(cube);
  EXPECT_NEAR(p.x, 1.0, 1e-12);
  EXPECT_NEAR(p.y, 1.0, 1e-12);
  EXPECT_NEAR(p.z, 1.0, 1e-12);
}

}  // namespace
}  // namespace vitrify
