#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>
#include <vector>

#include "geometry/collision.h"
#include "mesh_fixtures.h"
#include "vitrify/geometry/vec.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

using Points = std::vector<Vec3>;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------------------------
// Independent reference, sharing no code or idea with GJK:
//  * The hulls of finite point sets S, T are disjoint iff some axis separates their
//    projections (separating axis theorem). For polytopes the candidate axes are the
//    facet normals of either hull and the cross products of an edge of each; every
//    facet/edge of conv(S) is spanned by points of S, so using all triples / pairs
//    of input points covers them (exact for generic inputs).
//  * For disjoint polytopes a closest pair can be chosen with x on a face F of A and
//    y on a face G of B, dim F + dim G <= 2 (take a vertex of the polytope of closest
//    pairs). Faces are covered by triangles/segments of input points, so the distance
//    is the minimum of point-{point, segment, triangle} distances in both directions
//    and segment-segment distances, each computed in closed form below.
// ---------------------------------------------------------------------------------

double point_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double dd = norm2(d);
  const double t = dd > 0 ? std::clamp(dot(p - a, d) / dd, 0.0, 1.0) : 0.0;
  return distance(p, a + d * t);
}

// Inside the triangle the distance is to the plane; otherwise the closest point is on
// the boundary (Pythagoras on the in-plane projection), so the edges cover it.
double point_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  double best = std::min({point_segment(p, a, b), point_segment(p, b, c), point_segment(p, c, a)});
  const Vec3 n = cross(b - a, c - a);
  const double nn = norm2(n);
  if (nn > 1e-24 * norm2(b - a) * norm2(c - a) && dot(cross(b - a, p - a), n) >= 0 &&
      dot(cross(c - b, p - b), n) >= 0 && dot(cross(a - c, p - c), n) >= 0)
    best = std::min(best, std::abs(dot(p - a, n)) / std::sqrt(nn));
  return best;
}

// |p0 + s d1 - q0 - t d2|^2 is a convex quadratic on [0,1]^2: its minimum is the
// stationary point if that lies inside, else on a side of the square, where it is a
// point-segment distance.
double segment_segment(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  double best = std::min({point_segment(p0, q0, q1), point_segment(p1, q0, q1),
                          point_segment(q0, p0, p1), point_segment(q1, p0, p1)});
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = dot(d1, d1), b = dot(d1, d2), c = dot(d2, d2), d = dot(d1, r), e = dot(d2, r);
  const double det = a * c - b * b;
  if (det > 1e-14 * a * c) {
    const double s = (b * e - c * d) / det, t = (a * e - b * d) / det;
    if (s >= 0 && s <= 1 && t >= 0 && t <= 1) best = std::min(best, distance(p0 + d1 * s, q0 + d2 * t));
  }
  return best;
}

// min over points, segments and triangles of S: the distance from p to conv(S) when
// p is outside it (and an upper bound otherwise).
double point_features(const Vec3& p, const Points& s) {
  double best = kInf;
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n; ++i) {
    best = std::min(best, distance(p, s[i]));
    for (std::size_t j = i + 1; j < n; ++j) {
      best = std::min(best, point_segment(p, s[i], s[j]));
      for (std::size_t k = j + 1; k < n; ++k) best = std::min(best, point_triangle(p, s[i], s[j], s[k]));
    }
  }
  return best;
}

// Distance from p to conv(S), 0 inside: by Caratheodory an interior point lies in a
// tetrahedron of input points, tested with barycentric coordinates.
double point_hull_distance(const Vec3& p, const Points& s, double tol) {
  const double outside = point_features(p, s);
  if (outside <= tol) return outside;
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      for (std::size_t k = j + 1; k < n; ++k)
        for (std::size_t l = k + 1; l < n; ++l) {
          const Vec3 e1 = s[j] - s[i], e2 = s[k] - s[i], e3 = s[l] - s[i], q = p - s[i];
          const double det = dot(e1, cross(e2, e3));
          if (std::abs(det) < 1e-12) continue;
          const double l1 = dot(q, cross(e2, e3)) / det, l2 = dot(e1, cross(q, e3)) / det,
                       l3 = dot(e1, cross(e2, q)) / det;
          if (l1 >= -tol && l2 >= -tol && l3 >= -tol && l1 + l2 + l3 <= 1 + tol) return 0.0;
        }
  return outside;
}

bool sat_disjoint(const Points& a, const Points& b) {
  auto separates = [&](const Vec3& axis) {
    if (norm2(axis) < 1e-20) return false;
    double amin = kInf, amax = -kInf, bmin = kInf, bmax = -kInf;
    for (const Vec3& p : a) { amin = std::min(amin, dot(p, axis)); amax = std::max(amax, dot(p, axis)); }
    for (const Vec3& p : b) { bmin = std::min(bmin, dot(p, axis)); bmax = std::max(bmax, dot(p, axis)); }
    return amax < bmin || bmax < amin;
  };
  for (const Points* s : {&a, &b})
    for (std::size_t i = 0; i < s->size(); ++i)
      for (std::size_t j = i + 1; j < s->size(); ++j)
        for (std::size_t k = j + 1; k < s->size(); ++k)
          if (separates(cross((*s)[j] - (*s)[i], (*s)[k] - (*s)[i]))) return true;
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j)
      for (std::size_t k = 0; k < b.size(); ++k)
        for (std::size_t l = k + 1; l < b.size(); ++l)
          if (separates(cross(a[j] - a[i], b[l] - b[k]))) return true;
  return false;
}

double reference_distance(const Points& a, const Points& b) {
  if (!sat_disjoint(a, b)) return 0.0;
  double best = kInf;
  for (const Vec3& p : a) best = std::min(best, point_features(p, b));
  for (const Vec3& p : b) best = std::min(best, point_features(p, a));
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = i + 1; j < a.size(); ++j)
      for (std::size_t k = 0; k < b.size(); ++k)
        for (std::size_t l = k + 1; l < b.size(); ++l)
          best = std::min(best, segment_segment(a[i], a[j], b[k], b[l]));
  return best;
}

// Checks the returned witness points: each in its hull, |pa - pb| == distance, and
// (when separated) the plane through them normal to pb - pa has all of A on one side
// and all of B on the other -- a duality certificate that no closer pair exists.
void expect_valid_witness(const Points& a, const Points& b, const ConvexDistance& r, double tol) {
  EXPECT_LE(point_hull_distance(r.point_a, a, tol), tol);
  EXPECT_LE(point_hull_distance(r.point_b, b, tol), tol);
  EXPECT_NEAR(distance(r.point_a, r.point_b), r.distance, tol);
  if (r.distance <= tol) return;
  const Vec3 n = (r.point_b - r.point_a) / distance(r.point_a, r.point_b);
  double amax = -kInf, bmin = kInf;
  for (const Vec3& p : a) amax = std::max(amax, dot(n, p));
  for (const Vec3& p : b) bmin = std::min(bmin, dot(n, p));
  EXPECT_LE(amax, dot(n, r.point_a) + tol);
  EXPECT_GE(bmin, dot(n, r.point_b) - tol);
}

Points box(const Vec3& lo, const Vec3& hi) { return testing::make_box(lo, hi).vertices; }

Points transformed(const Points& s, const Mat3& rot, const Vec3& t) {
  Points out;
  for (const Vec3& p : s) out.push_back(rot * p + t);
  return out;
}

// n points on (or, for `solid`, inside) a randomly rotated ellipsoid of semi-axes in
// [0.25, 0.5] * size. Surface points are all extreme; solid ones include interior points.
Points random_polytope(Rng& rng, int n, const Vec3& center, bool solid, double size = 1.0) {
  const Mat3 rot = rng.rotation();
  const Vec3 axes{rng.uniform(0.25, 0.5) * size, rng.uniform(0.25, 0.5) * size, rng.uniform(0.25, 0.5) * size};
  Points out;
  for (int i = 0; i < n; ++i) {
    Vec3 u = rng.unit_vector();
    if (solid) u *= std::cbrt(rng.uniform());
    out.push_back(rot * Vec3{axes.x * u.x, axes.y * u.y, axes.z * u.z} + center);
  }
  return out;
}

// Random tetrahedron of size ~1 at a random pose.
Points random_tetrahedron(Rng& rng, const Vec3& center) {
  Points t;
  for (int i = 0; i < 4; ++i) t.push_back(Vec3{rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6)} + center);
  return t;
}

// ---------------------------------------------------------------------------------

TEST(Collision, FaceFaceCubes) {
  const Points a = box({0, 0, 0}, {1, 1, 1}), b = box({1.3, 0, 0}, {2.3, 1, 1});
  const ConvexDistance r = convex_distance(a, b);
  EXPECT_NEAR(r.distance, 0.3, 1e-12);
  EXPECT_NEAR(r.point_a.x, 1.0, 1e-12);
  EXPECT_NEAR(r.point_b.x, 1.3, 1e-12);
  EXPECT_NEAR(r.point_a.y, r.point_b.y, 1e-12);
  EXPECT_NEAR(r.point_a.z, r.point_b.z, 1e-12);
  expect_valid_witness(a, b, r, 1e-12);
  EXPECT_TRUE(separated_by(a, b, 0.29));
  EXPECT_FALSE(separated_by(a, b, 0.31));
}

TEST(Collision, ParallelEdgeEdgeCubes) {
  // Diagonal offset in x and y: only the vertical edges x = y = 1 and x = y = 1.2 face
  // each other; they overlap for z in [0.25, 1].
  const Points a = box({0, 0, 0}, {1, 1, 1}), b = box({1.2, 1.2, 0.25}, {2.2, 2.2, 1.25});
  const ConvexDistance r = convex_distance(a, b);
  EXPECT_NEAR(r.distance, 0.2 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(r.point_a.x, 1.0, 1e-12);
  EXPECT_NEAR(r.point_a.y, 1.0, 1e-12);
  EXPECT_GE(r.point_a.z, 0.25 - 1e-12);
  EXPECT_NEAR(r.point_b.x, 1.2, 1e-12);
  EXPECT_NEAR(r.point_b.z, r.point_a.z, 1e-12);
  expect_valid_witness(a, b, r, 1e-12);
}

TEST(Collision, CrossedEdgeEdgeCubes) {
  // A: unit cube rotated 45 deg about x, its top edge {(x, 0, 1/sqrt2)} is its highest
  // part. B: rotated 45 deg about y, lowest edge {(0.1, y, 1/sqrt2 + g)} after the shift.
  // The edges cross at right angles, so the closest points are unique.
  const double g = 0.25, h = 1.0 / std::sqrt(2.0);
  const Points cube = box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  const Points a = transformed(cube, rotation_about_axis({1, 0, 0}, kPi / 4), {0, 0, 0});
  const Points b = transformed(cube, rotation_about_axis({0, 1, 0}, kPi / 4), {0.1, -0.2, 2 * h + g});
  const ConvexDistance r = convex_distance(a, b);
  EXPECT_NEAR(r.distance, g, 1e-12);
  EXPECT_NEAR(distance(r.point_a, {0.1, 0, h}), 0.0, 1e-12);
  EXPECT_NEAR(distance(r.point_b, {0.1, 0, h + g}), 0.0, 1e-12);
  expect_valid_witness(a, b, r, 1e-12);
}

TEST(Collision, VertexFace) {
  const Points cube = box({0, 0, 0}, {1, 1, 1});
  // Square pyramid with its apex 0.4 above the centre of the cube's top face.
  const Points pyramid = {{0.5, 0.5, 1.4}, {0, 0, 2}, {1, 0, 2}, {1, 1, 2}, {0, 1, 2}};
  for (int swap = 0; swap < 2; ++swap) {
    const Points& a = swap ? pyramid : cube;
    const Points& b = swap ? cube : pyramid;
    const ConvexDistance r = convex_distance(a, b);
    EXPECT_NEAR(r.distance, 0.4, 1e-12);
    EXPECT_NEAR(distance(swap ? r.point_b : r.point_a, {0.5, 0.5, 1.0}), 0.0, 1e-12);
    EXPECT_NEAR(distance(swap ? r.point_a : r.point_b, {0.5, 0.5, 1.4}), 0.0, 1e-12);
    expect_valid_witness(a, b, r, 1e-12);
  }
}

TEST(Collision, OverlappingCubes) {
  const Points a = box({0, 0, 0}, {1, 1, 1}), b = box({0.5, 0.4, 0.3}, {1.5, 1.4, 1.3});
  const ConvexDistance r = convex_distance(a, b);
  EXPECT_EQ(r.distance, 0.0);
  expect_valid_witness(a, b, r, 1e-9);  // a common point of both cubes
  EXPECT_FALSE(separated_by(a, b, 0.0));
  EXPECT_FALSE(separated_by(a, b, 0.1));
  // Identical and nested hulls.
  EXPECT_EQ(convex_distance(a, a).distance, 0.0);
  EXPECT_FALSE(separated_by(a, box({0.2, 0.2, 0.2}, {0.8, 0.8, 0.8}), 0.0));
}

TEST(Collision, TouchingCubes) {
  const Points a = box({0, 0, 0}, {1, 1, 1});
  const Points face = box({1, 0, 0}, {2, 1, 1});
  const Points face_shifted = box({1, 0.5, 0.2}, {2, 1.5, 1.2});
  const Points edge = box({1, 1, 0.3}, {2, 2, 1.3});
  const Points vertex = box({1, 1, 1}, {2, 2, 2});
  for (const Points* b : {&face, &face_shifted, &edge, &vertex}) {
    EXPECT_LE(convex_distance(a, *b).distance, 1e-12);
    EXPECT_FALSE(separated_by(a, *b, 1e-6));
  }
  // Touching counts as separated for gap 0. Exact contact is at the limit of what
  // floating point can decide, so this is only guaranteed when a support plane is
  // hit exactly, as for the aligned pair (first support direction is the face normal).
  EXPECT_TRUE(separated_by(a, face, 0.0));
}

TEST(Collision, RandomTetrahedraMatchReference) {
  Rng rng(20240611);
  int overlapping = 0, separated = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Points a = random_tetrahedron(rng, {0, 0, 0});
    const Points b = random_tetrahedron(rng, rng.unit_vector() * rng.uniform(0.2, 2.0));
    const double ref = reference_distance(a, b);
    const ConvexDistance r = convex_distance(a, b);
    ASSERT_NEAR(r.distance, ref, 1e-9) << "trial " << trial;
    ASSERT_LT(r.iterations, 100);
    expect_valid_witness(a, b, r, 1e-9);
    EXPECT_EQ(separated_by(a, b, 0.0), ref > 0.0) << "trial " << trial;
    (ref > 0 ? separated : overlapping) += 1;
  }
  EXPECT_GT(overlapping, 200);
  EXPECT_GT(separated, 200);
}

TEST(Collision, RandomPolytopesMatchReference) {
  Rng rng(99);
  for (int trial = 0; trial < 150; ++trial) {
    const int n = 8 + static_cast<int>(rng.below(13));
    const Points a = random_polytope(rng, n, {0, 0, 0}, trial % 2 == 0);
    const Points b = random_polytope(rng, 20, rng.unit_vector() * rng.uniform(0.3, 1.6), trial % 3 == 0);
    const ConvexDistance r = convex_distance(a, b);
    ASSERT_NEAR(r.distance, reference_distance(a, b), 1e-9) << "trial " << trial;
    ASSERT_LT(r.iterations, 100);
    expect_valid_witness(a, b, r, 1e-9);
  }
}

TEST(Collision, LargeVertexCountsHaveCertifiedWitnesses) {
  // 60-vertex grains: too many for the brute-force distance, but the witness
  // certificate alone proves the distance.
  Rng rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    const Points a = random_polytope(rng, 60, {0, 0, 0}, false);
    const Points b = random_polytope(rng, 60, rng.unit_vector() * rng.uniform(0.55, 1.5), false);
    const ConvexDistance r = convex_distance(a, b);
    ASSERT_LT(r.iterations, 100);
    expect_valid_witness(a, b, r, 1e-9);
  }
}

TEST(Collision, NearContactPrecision) {
  // Translating B along the separating normal by t changes the distance by exactly t
  // (the support planes move apart by t and the witness pair by t along the normal),
  // so pairs can be placed at tiny known distances. Accuracy must stay absolute
  // (~1e-15 of the grain size), not relative to the distance.
  Rng rng(77);
  for (const double target : {1e-3, 1e-6, 1e-9, 1e-12}) {
    for (int trial = 0; trial < 300; ++trial) {
      const Points a = random_polytope(rng, 20, {0, 0, 0}, trial % 2 == 0);
      Points b = random_polytope(rng, 20, rng.unit_vector() * 3.0, false);
      const ConvexDistance far = convex_distance(a, b);
      const Vec3 n = (far.point_b - far.point_a) / far.distance;
      for (Vec3& p : b) p += n * (target - far.distance);
      const ConvexDistance r = convex_distance(a, b);
      ASSERT_NEAR(r.distance, target, 1e-13) << "target " << target << " trial " << trial;
      ASSERT_LT(r.iterations, 100);
      EXPECT_TRUE(separated_by(a, b, 0.5 * target));
      EXPECT_FALSE(separated_by(a, b, 2.0 * target));
    }
  }
}

TEST(Collision, SeparatedByAgreesWithDistanceAroundThreshold) {
  Rng rng(31337);
  int trues = 0, falses = 0, skipped = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const bool tetra = trial % 2 == 0;
    Points a, b;
    double d;
    if (tetra) {  // against the independent reference
      a = random_tetrahedron(rng, {0, 0, 0});
      b = random_tetrahedron(rng, rng.unit_vector() * rng.uniform(0.5, 2.5));
      d = reference_distance(a, b);
    } else {
      a = random_polytope(rng, 8 + static_cast<int>(rng.below(13)), {0, 0, 0}, trial % 4 == 1);
      b = random_polytope(rng, 20, rng.unit_vector() * rng.uniform(0.5, 2.5), false);
      d = convex_distance(a, b).distance;
    }
    // Half the gaps within +-2% of the distance (just above 0 for overlaps), half
    // uniform in [0, 2].
    const double near = d > 0 ? d * rng.uniform(0.98, 1.02) : rng.uniform(1e-6, 0.02);
    const double gap = rng.bernoulli(0.5) ? std::clamp(near, 0.0, 2.0) : rng.uniform(0.0, 2.0);
    if (std::abs(d - gap) <= 1e-9) { ++skipped; continue; }  // within rounding of the threshold
    const bool expected = d >= gap;
    EXPECT_EQ(separated_by(a, b, gap), expected) << "trial " << trial << " d=" << d << " gap=" << gap;
    (expected ? trues : falses) += 1;
  }
  EXPECT_GT(trues, 1000);
  EXPECT_GT(falses, 1000);
  EXPECT_LT(skipped, 5);
}

TEST(Collision, DegeneratePointsAndSegments) {
  const Points p = {{0, 0, 0}}, q = {{1, 2, 2}};
  ConvexDistance r = convex_distance(p, q);
  EXPECT_DOUBLE_EQ(r.distance, 3.0);
  EXPECT_EQ(r.point_a, p[0]);
  EXPECT_EQ(r.point_b, q[0]);
  EXPECT_EQ(convex_distance(p, p).distance, 0.0);

  const Points cube = box({0, 0, 0}, {1, 1, 1});
  r = convex_distance(Points{{2, 0.5, 0.25}}, cube);
  EXPECT_NEAR(r.distance, 1.0, 1e-12);
  EXPECT_NEAR(distance(r.point_b, {1, 0.5, 0.25}), 0.0, 1e-12);
  EXPECT_NEAR(convex_distance(Points{{2, 2, 2}}, cube).distance, std::sqrt(3.0), 1e-12);
  EXPECT_EQ(convex_distance(Points{{0.3, 0.6, 0.2}}, cube).distance, 0.0);

  // Crossed, collinear and parallel segments.
  r = convex_distance(Points{{-1, 0, 0}, {1, 0, 0}}, Points{{0, -1, 1}, {0, 1, 1}});
  EXPECT_NEAR(r.distance, 1.0, 1e-12);
  EXPECT_NEAR(distance(r.point_a, {0, 0, 0}), 0.0, 1e-12);
  EXPECT_NEAR(distance(r.point_b, {0, 0, 1}), 0.0, 1e-12);
  EXPECT_NEAR(convex_distance(Points{{0, 0, 0}, {1, 0, 0}}, Points{{3, 0, 0}, {2, 0, 0}}).distance, 1.0, 1e-12);
  r = convex_distance(Points{{0, 0, 0}, {2, 0, 0}}, Points{{1, 1, 0}, {3, 1, 0}});
  EXPECT_NEAR(r.distance, 1.0, 1e-12);
  EXPECT_NEAR(r.point_a.y, 0.0, 1e-12);
  EXPECT_NEAR(r.point_b.y, 1.0, 1e-12);
  EXPECT_NEAR(r.point_a.x, r.point_b.x, 1e-12);
  EXPECT_EQ(convex_distance(Points{{-1, 0, 0}, {1, 0, 0}}, Points{{0, -1, 0}, {0, 1, 0}}).distance, 0.0);

  // Segment above / through a triangle.
  const Points tri = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_NEAR(convex_distance(tri, Points{{0.2, 0.2, 0.5}, {0.2, 0.2, 2}}).distance, 0.5, 1e-12);
  EXPECT_EQ(convex_distance(tri, Points{{0.2, 0.2, -1}, {0.2, 0.3, 1}}).distance, 0.0);

  // Many collinear points against a point.
  Points line;
  for (int i = 0; i <= 10; ++i) line.push_back({0.1 * i, 0.2 * i, 0.0});
  EXPECT_NEAR(convex_distance(line, Points{{2, -1, 0}}).distance, std::sqrt(5.0), 1e-12);
}

TEST(Collision, CoplanarPointSets) {
  const Points sq1 = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const Points sq2 = {{1.5, 0, 0}, {2.5, 0, 0}, {2.5, 1, 0}, {1.5, 1, 0}};
  EXPECT_NEAR(convex_distance(sq1, sq2).distance, 0.5, 1e-12);
  EXPECT_EQ(convex_distance(sq1, Points{{0.5, 0.5, 0}, {1.5, 0.5, 0}, {1.5, 1.5, 0}}).distance, 0.0);
  // Flat discs with interior points, same plane and parallel planes.
  Rng rng(8);
  for (int trial = 0; trial < 100; ++trial) {
    Points a, b;
    const double sep = rng.uniform(0.0, 0.5);
    for (int i = 0; i < 15; ++i) {
      const double ra = std::sqrt(rng.uniform()), ta = rng.uniform(0, 2 * kPi);
      const double rb = std::sqrt(rng.uniform()), tb = rng.uniform(0, 2 * kPi);
      a.push_back({ra * std::cos(ta), ra * std::sin(ta), 0});
      b.push_back({2 + sep + rb * std::cos(tb), rb * std::sin(tb), 0});
    }
    // Same plane: a lies in x <= 1 and b in x >= 1 + sep, so the hulls are disjoint
    // and the feature minimum alone is the reference (no separating-axis test needed).
    double ref = kInf;
    for (const Vec3& p : a) ref = std::min(ref, point_features(p, b));
    for (const Vec3& p : b) ref = std::min(ref, point_features(p, a));
    const ConvexDistance r = convex_distance(a, b);
    EXPECT_NEAR(r.distance, ref, 1e-9) << "trial " << trial;
    expect_valid_witness(a, b, r, 1e-9);
    // Lift b to a parallel plane over a: the distance is the plane spacing.
    Points lifted = b;
    for (Vec3& p : lifted) p += Vec3{-2 - sep, 0, 0.7};
    EXPECT_NEAR(convex_distance(a, lifted).distance, 0.7, 1e-12);
  }
}

TEST(Collision, DuplicateVertices) {
  const Points cube = box({0, 0, 0}, {1, 1, 1}), other = box({1.3, 0.2, -0.1}, {2.3, 1.2, 0.9});
  Points dup;
  for (int rep = 0; rep < 3; ++rep)
    for (std::size_t i = 0; i < cube.size(); ++i) dup.push_back(cube[(i * 3 + static_cast<std::size_t>(rep)) % cube.size()]);
  EXPECT_NEAR(convex_distance(dup, other).distance, 0.3, 1e-12);
  EXPECT_NEAR(convex_distance(other, dup).distance, 0.3, 1e-12);
  EXPECT_TRUE(separated_by(dup, other, 0.29));
  EXPECT_FALSE(separated_by(dup, other, 0.31));
  const Points same_a(5, Vec3{0, 0, 0}), same_b(3, Vec3{0, 0, 2});
  EXPECT_DOUBLE_EQ(convex_distance(same_a, same_b).distance, 2.0);
}

TEST(Collision, EmptyInputIsInfinitelyFar) {
  const Points cube = box({0, 0, 0}, {1, 1, 1});
  EXPECT_EQ(convex_distance(Points{}, cube).distance, kInf);
  EXPECT_TRUE(separated_by(cube.data(), cube.size(), nullptr, 0, 1.0));
}

TEST(Collision, TranslationInvarianceAtLargeCoordinates) {
  Rng rng(4242);
  for (const double offset : {1e4, 1e6}) {
    // Coordinates of size `offset` carry rounding ~offset * 1.1e-16 per operation.
    const double tol = 1e-13 * offset;
    const Vec3 shift = Vec3{1.0, -0.6, 0.8} * offset;
    for (int trial = 0; trial < 200; ++trial) {
      const Points a = random_polytope(rng, 20, {0, 0, 0}, trial % 2 == 0);
      const Points b = random_polytope(rng, 20, rng.unit_vector() * rng.uniform(0.55, 1.5), false);
      const ConvexDistance r0 = convex_distance(a, b);
      const Points a1 = transformed(a, Mat3::identity(), shift), b1 = transformed(b, Mat3::identity(), shift);
      const ConvexDistance r1 = convex_distance(a1, b1);
      EXPECT_NEAR(r1.distance, r0.distance, tol) << "offset " << offset << " trial " << trial;
      EXPECT_NEAR(distance(r1.point_a, r1.point_b), r1.distance, tol);
      if (r0.distance > 1e-3) {
        EXPECT_TRUE(separated_by(a1, b1, r0.distance * 0.999));
        EXPECT_FALSE(separated_by(a1, b1, r0.distance * 1.001));
      }
    }
  }
}

TEST(Collision, DeterministicAndThreadSafe) {
  Rng rng(1);
  std::vector<std::pair<Points, Points>> pairs;
  for (int i = 0; i < 300; ++i) {
    Points a = random_polytope(rng, 20, {0, 0, 0}, false);
    Points b = random_polytope(rng, 20, rng.unit_vector() * rng.uniform(0.4, 1.5), true);
    pairs.emplace_back(std::move(a), std::move(b));
  }
  auto run = [&](std::vector<double>& out) {
    out.clear();
    for (const auto& [a, b] : pairs) {
      const ConvexDistance r = convex_distance(a, b);
      out.insert(out.end(), {r.distance, r.point_a.x, r.point_a.y, r.point_a.z, r.point_b.x, r.point_b.y,
                             r.point_b.z, separated_by(a, b, 0.1) ? 1.0 : 0.0});
    }
  };
  std::vector<double> reference;
  run(reference);
  std::vector<std::vector<double>> results(4);
  std::vector<std::thread> threads;
  for (auto& res : results) threads.emplace_back([&run, &res] { for (int k = 0; k < 5; ++k) run(res); });
  for (auto& t : threads) t.join();
  for (const auto& res : results) EXPECT_EQ(res, reference);  // bit-identical
}

}  // namespace
}  // namespace vitrify
