#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "vitrify/geometry/bounding_sphere.h"
#include "vitrify/geometry/vec.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

// ---------------------------------------------------------------------------------
// Reference implementation, deliberately independent of the one under test: the
// circumcentre c = p0 + sum_i l_i a_i (a_i = p_i - p0) from the Gram system
// (a_i . a_j) l_j = |a_i|^2 / 2, solved by Gaussian elimination with partial
// pivoting, and the minimum ball by exhaustive search over all 1..4-point subsets
// (the minimum ball is the circumball of an affinely independent subset of at most
// four points).
// ---------------------------------------------------------------------------------

bool ref_circumsphere(const std::vector<Vec3>& s, Sphere& out) {
  const std::size_t k = s.size() - 1;
  if (k == 0) {
    out = Sphere{s[0], 0.0};
    return true;
  }
  std::vector<Vec3> a(k);
  for (std::size_t i = 0; i < k; ++i) a[i] = s[i + 1] - s[0];
  double g[3][4] = {};
  double diag_product = 1.0;
  for (std::size_t i = 0; i < k; ++i) {
    for (std::size_t j = 0; j < k; ++j) g[i][j] = dot(a[i], a[j]);
    g[i][k] = 0.5 * dot(a[i], a[i]);
    diag_product *= g[i][i];
  }
  if (!(diag_product > 0.0)) return false;
  double det = 1.0;
  for (std::size_t col = 0; col < k; ++col) {
    std::size_t piv = col;
    for (std::size_t r = col + 1; r < k; ++r)
      if (std::abs(g[r][col]) > std::abs(g[piv][col])) piv = r;
    if (piv != col)
      for (std::size_t c = 0; c <= k; ++c) std::swap(g[col][c], g[piv][c]);
    det *= g[col][col];
    if (g[col][col] == 0.0) return false;
    for (std::size_t r = col + 1; r < k; ++r) {
      const double f = g[r][col] / g[col][col];
      for (std::size_t c = col; c <= k; ++c) g[r][c] -= f * g[col][c];
    }
  }
  // Hadamard ratio det(G) / prod(G_ii): a product of squared sines; tiny means flat.
  if (!(std::abs(det) / diag_product > 1e-20)) return false;
  double l[3] = {};
  for (std::size_t ii = k; ii-- > 0;) {
    double v = g[ii][k];
    for (std::size_t c = ii + 1; c < k; ++c) v -= g[ii][c] * l[c];
    l[ii] = v / g[ii][ii];
  }
  Vec3 x{};
  for (std::size_t i = 0; i < k; ++i) x += a[i] * l[i];
  out.center = s[0] + x;
  out.radius = norm(x);
  return true;
}

double extent_of(const std::vector<Vec3>& pts) {
  Vec3 lo = pts[0], hi = pts[0];
  for (const Vec3& p : pts) {
    lo = cwise_min(lo, p);
    hi = cwise_max(hi, p);
  }
  return norm(hi - lo);
}

// Works in a frame at pts[0] (for a small cloud far from the origin the subtraction
// is exact by Sterbenz' lemma), so the containment tolerance can be relative to the
// cloud's extent rather than to the magnitude of its coordinates.
Sphere brute_force(const std::vector<Vec3>& input) {
  const std::size_t n = input.size();
  std::vector<Vec3> pts;
  for (const Vec3& p : input) pts.push_back(p - input[0]);
  const double tol = 1e-12 * std::max(extent_of(pts), 1e-300);
  Sphere best;
  best.radius = std::numeric_limits<double>::infinity();
  bool found = false;
  std::vector<Vec3> subset;
  auto consider = [&]() {
    Sphere s;
    if (!ref_circumsphere(subset, s) || !(s.radius < best.radius)) return;
    for (const Vec3& p : pts)
      if (distance(p, s.center) > s.radius + tol) return;
    best = s;
    found = true;
  };
  for (std::size_t i = 0; i < n; ++i) {
    subset = {pts[i]};
    consider();
    for (std::size_t j = i + 1; j < n; ++j) {
      subset = {pts[i], pts[j]};
      consider();
      for (std::size_t k = j + 1; k < n; ++k) {
        subset = {pts[i], pts[j], pts[k]};
        consider();
        for (std::size_t l = k + 1; l < n; ++l) {
          subset = {pts[i], pts[j], pts[k], pts[l]};
          consider();
        }
      }
    }
  }
  EXPECT_TRUE(found);
  best.center += input[0];
  return best;
}

// ---------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------

// Exact containment, as documented: no tolerance.
void expect_contains_all(const std::vector<Vec3>& pts, const Sphere& s) {
  for (std::size_t i = 0; i < pts.size(); ++i)
    ASSERT_LE(distance(pts[i], s.center), s.radius) << "point " << i << " outside";
}

void expect_matches(const Sphere& got, const Sphere& want, double rtol_radius, double rtol_center) {
  const double scale = std::max(want.radius, 1e-300);
  EXPECT_LE(std::abs(got.radius - want.radius), rtol_radius * scale)
      << "radius " << got.radius << " vs " << want.radius;
  EXPECT_LE(distance(got.center, want.center), rtol_center * scale)
      << "centre off by " << distance(got.center, want.center) << " (radius " << want.radius << ")";
}

Sphere solve_checked(const std::vector<Vec3>& pts) {
  const Sphere s = min_enclosing_sphere(pts);
  expect_contains_all(pts, s);
  return s;
}

std::vector<Vec3> transformed(const std::vector<Vec3>& pts, const Mat3& r, const Vec3& t, double scale = 1.0) {
  std::vector<Vec3> out;
  for (const Vec3& p : pts) out.push_back(r * (p * scale) + t);
  return out;
}

template <class T>
void deterministic_shuffle(std::vector<T>& v, Rng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[rng.below(i)]);
}

// Random anisotropic cloud: a base distribution (Gaussian, box, ellipsoid surface,
// clustered) stretched along random axes by up to ~400:1, rotated and translated.
std::vector<Vec3> random_cloud(Rng& rng, int n) {
  const Mat3 rot = rng.rotation();
  Vec3 axes{std::exp(rng.uniform(-3, 3)), std::exp(rng.uniform(-3, 3)), std::exp(rng.uniform(-3, 3))};
  if (rng.bernoulli(0.1)) axes.z *= 1e-4;  // nearly flat plate
  const Vec3 t{rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100)};
  const std::uint64_t kind = rng.below(4);
  std::vector<Vec3> pts;
  Vec3 cluster_centres[3] = {rng.unit_vector(), rng.unit_vector(), rng.unit_vector()};
  for (int i = 0; i < n; ++i) {
    Vec3 b;
    switch (kind) {
      case 0: b = {rng.normal(), rng.normal(), rng.normal()}; break;
      case 1: b = {rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)}; break;
      case 2: b = rng.unit_vector(); break;
      default: b = cluster_centres[rng.below(3)] + rng.unit_vector() * (0.2 * rng.uniform()); break;
    }
    pts.push_back(rot * Vec3{b.x * axes.x, b.y * axes.y, b.z * axes.z} + t);
  }
  return pts;
}

std::vector<Vec3> regular_tetrahedron() { return {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}}; }

// ---------------------------------------------------------------------------------
// Basic cases with closed-form answers
// ---------------------------------------------------------------------------------

TEST(BoundingSphere, EmptyInputThrows) {
  EXPECT_THROW(min_enclosing_sphere({}), std::invalid_argument);
}

TEST(BoundingSphere, NonFiniteInputThrows) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_THROW(min_enclosing_sphere({{0, 0, 0}, {inf, 0, 0}}), std::invalid_argument);
  EXPECT_THROW(min_enclosing_sphere({{0, std::nan(""), 0}}), std::invalid_argument);
}

TEST(BoundingSphere, SinglePoint) {
  const Sphere s = solve_checked({{3.5, -2, 1e4}});
  EXPECT_EQ(s.radius, 0.0);
  EXPECT_EQ(s.center, (Vec3{3.5, -2, 1e4}));
}

TEST(BoundingSphere, TwoPoints) {
  const Vec3 a{1, 2, 3}, b{-4, 6, 0.5};
  const Sphere s = solve_checked({a, b});
  EXPECT_NEAR(s.radius, 0.5 * distance(a, b), 1e-14 * distance(a, b));
  EXPECT_LE(distance(s.center, (a + b) * 0.5), 1e-14 * distance(a, b));
}

TEST(BoundingSphere, EquilateralTriangleGivesCircumcircle) {
  Rng rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const double a = std::exp(rng.uniform(-3, 3));
    const std::vector<Vec3> base = {{0, 0, 0}, {a, 0, 0}, {0.5 * a, 0.5 * std::sqrt(3.0) * a, 0}};
    const Vec3 centroid = (base[0] + base[1] + base[2]) / 3.0;
    const Mat3 r = rng.rotation();
    const Vec3 t{rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50)};
    const Sphere s = solve_checked(transformed(base, r, t));
    expect_matches(s, Sphere{r * centroid + t, a / std::sqrt(3.0)}, 1e-12, 1e-12);
  }
}

TEST(BoundingSphere, RegularTetrahedronCircumradius) {
  Rng rng(12);
  const double edge = 2.0 * std::sqrt(2.0);  // of regular_tetrahedron()
  for (int trial = 0; trial < 20; ++trial) {
    const double scale = std::exp(rng.uniform(-3, 3));
    const Mat3 r = rng.rotation();
    const Vec3 t{rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50)};
    const Sphere s = solve_checked(transformed(regular_tetrahedron(), r, t, scale));
    const double want = scale * edge * std::sqrt(6.0) / 4.0;
    EXPECT_NEAR(want, scale * std::sqrt(3.0), 1e-14 * scale);  // the formula itself
    expect_matches(s, Sphere{t, want}, 1e-12, 1e-12);
  }
}

TEST(BoundingSphere, CubeCorners) {
  Rng rng(13);
  for (int trial = 0; trial < 20; ++trial) {
    const double side = std::exp(rng.uniform(-3, 3));
    std::vector<Vec3> cube;
    for (int i = 0; i < 8; ++i) cube.push_back({(i & 1) ? side : 0.0, (i & 2) ? side : 0.0, (i & 4) ? side : 0.0});
    const Mat3 r = trial == 0 ? Mat3::identity() : rng.rotation();
    const Vec3 t{rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50)};
    const Sphere s = solve_checked(transformed(cube, r, t));
    const Vec3 centre = r * Vec3{0.5 * side, 0.5 * side, 0.5 * side} + t;
    expect_matches(s, Sphere{centre, 0.5 * std::sqrt(3.0) * side}, 1e-12, 1e-12);
  }
}

TEST(BoundingSphere, PointsOnSpherePlusInteriorPoints) {
  Rng rng(14);
  for (int trial = 0; trial < 20; ++trial) {
    const double radius = std::exp(rng.uniform(-2, 4));
    const Vec3 c{rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100)};
    std::vector<Vec3> pts;
    // The six axis points contain the centre in their hull, so the sphere is minimal.
    for (int axis = 0; axis < 3; ++axis)
      for (double sign : {-1.0, 1.0}) {
        Vec3 d{};
        d[static_cast<std::size_t>(axis)] = sign;
        pts.push_back(c + d * radius);
      }
    for (int i = 0; i < 30; ++i) pts.push_back(c + rng.unit_vector() * radius);
    for (int i = 0; i < 60; ++i) pts.push_back(c + rng.unit_vector() * (radius * 0.999 * std::cbrt(rng.uniform())));
    deterministic_shuffle(pts, rng);
    const Sphere s = solve_checked(pts);
    expect_matches(s, Sphere{c, radius}, 1e-12, 1e-9);
  }
}

TEST(BoundingSphere, ObtuseTriangleUsesLongestEdgeAsDiameter) {
  const Vec3 a{0, 0, 0}, b{10, 0, 0}, c{2, 1, 0};  // obtuse at c
  Sphere cc;
  ASSERT_TRUE(circumsphere(std::vector<Vec3>{a, b, c}.data(), 3, cc));
  ASSERT_GT(cc.radius, 5.0 + 1e-3);  // the circumcircle would be too big
  for (const auto& order : {std::vector<Vec3>{a, b, c}, std::vector<Vec3>{c, a, b}, std::vector<Vec3>{b, c, a}}) {
    const Sphere s = solve_checked(order);
    expect_matches(s, Sphere{{5, 0, 0}, 5.0}, 1e-14, 1e-14);
  }
  // Same in 3-D with a fourth point inside the diametral sphere.
  const Sphere s = solve_checked({a, b, c, {5, 1, 3}});
  expect_matches(s, Sphere{{5, 0, 0}, 5.0}, 1e-14, 1e-14);
}

// ---------------------------------------------------------------------------------
// Comparison with the exhaustive reference
// ---------------------------------------------------------------------------------

TEST(BoundingSphere, RandomCloudsMatchBruteForce) {
  Rng rng(2024);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 5 + static_cast<int>(rng.below(36));  // 5..40
    const std::vector<Vec3> pts = random_cloud(rng, n);
    const Sphere got = solve_checked(pts);
    const Sphere want = brute_force(pts);
    SCOPED_TRACE("trial " + std::to_string(trial) + ", n = " + std::to_string(n));
    expect_matches(got, want, 1e-9, 1e-7);
  }
}

TEST(BoundingSphere, DuplicatePoints) {
  // All identical.
  const std::vector<Vec3> same(7, Vec3{1.25, -3, 8});
  const Sphere s0 = solve_checked(same);
  EXPECT_EQ(s0.radius, 0.0);
  EXPECT_EQ(s0.center, same[0]);

  // Tetrahedron vertices, each repeated, interleaved.
  std::vector<Vec3> tet;
  for (int rep = 0; rep < 4; ++rep)
    for (const Vec3& p : regular_tetrahedron()) tet.push_back(p + Vec3{7, 7, 7});
  expect_matches(solve_checked(tet), Sphere{{7, 7, 7}, std::sqrt(3.0)}, 1e-12, 1e-12);

  // Random clouds with many duplicates vs the reference.
  Rng rng(15);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<Vec3> pts = random_cloud(rng, 4 + static_cast<int>(rng.below(10)));
    const std::size_t base = pts.size();
    for (std::size_t i = 0; i < base; ++i)
      if (rng.bernoulli(0.6)) pts.push_back(pts[i]);
    deterministic_shuffle(pts, rng);
    expect_matches(solve_checked(pts), brute_force(pts), 1e-9, 1e-7);
  }
}

TEST(BoundingSphere, CollinearPoints) {
  Rng rng(16);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 origin{rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100)};
    const Vec3 dir = rng.unit_vector() * std::exp(rng.uniform(-3, 3));
    std::vector<Vec3> pts;
    double tmin = 1e300, tmax = -1e300;
    const int n = 3 + static_cast<int>(rng.below(20));
    for (int i = 0; i < n; ++i) {
      const double t = rng.uniform(-1, 1);
      tmin = std::min(tmin, t);
      tmax = std::max(tmax, t);
      pts.push_back(origin + dir * t);
    }
    const Sphere want{origin + dir * (0.5 * (tmin + tmax)), 0.5 * (tmax - tmin) * norm(dir)};
    const Sphere got = solve_checked(pts);
    expect_matches(got, want, 1e-12, 1e-9);
    expect_matches(got, brute_force(pts), 1e-9, 1e-7);
  }
}

TEST(BoundingSphere, CoplanarPoints) {
  Rng rng(17);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 4 + static_cast<int>(rng.below(30));
    std::vector<Vec3> pts;
    const double sx = std::exp(rng.uniform(-2, 2)), sy = std::exp(rng.uniform(-2, 2));
    for (int i = 0; i < n; ++i) pts.push_back({sx * rng.uniform(-1, 1), sy * rng.uniform(-1, 1), 0.0});
    // Half exactly in z = 0, half rotated (coplanar only up to round-off).
    if (trial % 2 == 1) pts = transformed(pts, rng.rotation(), {rng.uniform(-9, 9), 3, -4});
    const Sphere got = solve_checked(pts);
    expect_matches(got, brute_force(pts), 1e-9, 1e-7);
    // Centre stays in the plane of the points.
    if (trial % 2 == 0) {
      EXPECT_LE(std::abs(got.center.z), 1e-12 * got.radius);
    }
  }
  // Regular polygon: all vertices on the circumcircle.
  std::vector<Vec3> hex;
  for (int i = 0; i < 6; ++i) hex.push_back({2 * std::cos(i * kPi / 3), 2 * std::sin(i * kPi / 3), 5});
  expect_matches(solve_checked(hex), Sphere{{0, 0, 5}, 2}, 1e-14, 1e-14);
}

// ---------------------------------------------------------------------------------
// Invariances and robustness
// ---------------------------------------------------------------------------------

TEST(BoundingSphere, TranslationBy1e4) {
  Rng rng(18);
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<Vec3> pts = random_cloud(rng, 4 + static_cast<int>(rng.below(40)));
    // Recentre the cloud at the origin first so the translation is the dominant term.
    const Sphere s0 = solve_checked(pts);
    for (Vec3& p : pts) p -= s0.center;
    const Sphere a = solve_checked(pts);
    const Vec3 shift{1e4, -1e4 * rng.uniform(), 1e4 * (2 * rng.uniform() - 1)};
    std::vector<Vec3> moved;
    for (const Vec3& p : pts) moved.push_back(p + shift);
    const Sphere b = solve_checked(moved);
    expect_matches(Sphere{b.center - shift, b.radius}, a, 1e-9, 1e-7);
    if (pts.size() <= 30) {
      expect_matches(b, brute_force(moved), 1e-9, 1e-7);
    }
  }
}

TEST(BoundingSphere, InputOrderDoesNotChangeRadius) {
  Rng rng(19);
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<Vec3> pts = trial % 10 == 0 ? transformed(regular_tetrahedron(), rng.rotation(), {1, 2, 3})
                                            : random_cloud(rng, 4 + static_cast<int>(rng.below(100)));
    const Sphere ref = solve_checked(pts);
    for (int perm = 0; perm < 8; ++perm) {
      if (perm == 0) {
        std::reverse(pts.begin(), pts.end());
      } else {
        deterministic_shuffle(pts, rng);
      }
      const Sphere s = solve_checked(pts);
      EXPECT_LE(std::abs(s.radius - ref.radius), 1e-12 * ref.radius) << "trial " << trial;
      EXPECT_LE(distance(s.center, ref.center), 1e-9 * ref.radius) << "trial " << trial;
    }
  }
}

TEST(BoundingSphere, DeterministicForSameInput) {
  Rng rng(20);
  const std::vector<Vec3> pts = random_cloud(rng, 150);
  const Sphere a = min_enclosing_sphere(pts), b = min_enclosing_sphere(pts);
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.center, b.center);
}

// For clouds too large for the exhaustive reference (grain vertex counts up to 200):
// the centre must be a minimiser of f(c) = max_i |p_i - c|. By the convexity of f
// (and f(c)^2 >= r*^2 + |c - c*|^2), moving the centre in any direction cannot
// reduce f; a centre off by d would let some probe reduce f by ~d.
TEST(BoundingSphere, LargeCloudsAreLocallyOptimal) {
  Rng rng(21);
  for (int trial = 0; trial < 40; ++trial) {
    const std::vector<Vec3> pts = random_cloud(rng, 100 + static_cast<int>(rng.below(101)));
    const Sphere s = solve_checked(pts);
    auto f = [&](const Vec3& c) {
      double m = 0.0;
      for (const Vec3& p : pts) m = std::max(m, distance(p, c));
      return m;
    };
    for (int probe = 0; probe < 200; ++probe) {
      const double step = s.radius * std::pow(10.0, rng.uniform(-6, -2));
      EXPECT_GE(f(s.center + rng.unit_vector() * step), s.radius * (1 - 1e-13)) << "trial " << trial;
    }
    // And no smaller sphere through a support of the reference on a 40-point subset
    // can contain all points: the subset's ball is a lower bound.
    const std::vector<Vec3> sub(pts.begin(), pts.begin() + 40);
    EXPECT_LE(brute_force(sub).radius, s.radius * (1 + 1e-12));
  }
}

TEST(BoundingSphere, GrainScaleCoordinates) {
  // Grain vertices at coordinates up to 1e4 with grain radii from 1e-2 to 1e3. The
  // smallest grains are the hard case: a tolerance or a formula that scales with the
  // magnitude of the coordinates instead of the grain size shows up there. (Below
  // ~1e-2 the 1e-9 relative target is out of reach for any implementation: the
  // returned centre itself can only be stored to an ulp of 1e4, ~1.8e-12.)
  Rng rng(22);
  for (double radius : {1e-2, 1e-1, 1.0, 1e1, 1e3}) {
    for (int trial = 0; trial < 15; ++trial) {
      std::vector<Vec3> pts = random_cloud(rng, 4 + static_cast<int>(rng.below(30)));
      const Vec3 at{rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4)};
      const Sphere s0 = min_enclosing_sphere(pts);
      for (Vec3& p : pts) p = (p - s0.center) * (radius / s0.radius) + at;
      SCOPED_TRACE("radius " + std::to_string(radius) + ", trial " + std::to_string(trial));
      expect_matches(solve_checked(pts), brute_force(pts), 1e-9, 1e-7);
    }
  }
}

// A point just outside the ball of the other points must enter the support set: the
// containment tolerance has to be far below the accuracy promised. Points (+-1, 0, 0)
// and (0, 1 + eps, 0): the exact circle has centre (0, y, 0) with
// y = ((1 + eps)^2 - 1) / (2 (1 + eps)) and radius 1 + eps - y; ignoring the third
// point would give radius 1 + eps.
TEST(BoundingSphere, PointJustOutsideEntersSupport) {
  Rng rng(25);
  for (double eps : {1e-2, 1e-4, 1e-6, 1e-8, 1e-10, 1e-11}) {
    for (int variant = 0; variant < 4; ++variant) {
      std::vector<Vec3> pts = {{-1, 0, 0}, {1, 0, 0}, {0, 1 + eps, 0}, {0, -0.5, 0.5}, {0.3, 0.2, -0.7}};
      const double y = ((1 + eps) * (1 + eps) - 1) / (2 * (1 + eps));
      Sphere want{{0, y, 0}, 1 + eps - y};
      if (variant % 2 == 1) {  // rotated copy, in a different order
        const Mat3 r = rng.rotation();
        pts = transformed(pts, r, {});
        want.center = r * want.center;
        deterministic_shuffle(pts, rng);
      }
      if (variant >= 2) std::reverse(pts.begin(), pts.end());
      const Sphere got = solve_checked(pts);
      SCOPED_TRACE("eps " + std::to_string(eps) + ", variant " + std::to_string(variant));
      EXPECT_LE(std::abs(got.radius - want.radius), 1e-14);
      EXPECT_LE(distance(got.center, want.center), 1e-13);
    }
  }
}

// ---------------------------------------------------------------------------------
// circumsphere()
// ---------------------------------------------------------------------------------

TEST(Circumsphere, RejectsBadCounts) {
  const Vec3 p[5] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  Sphere s;
  EXPECT_FALSE(circumsphere(p, 0, s));
  EXPECT_FALSE(circumsphere(p, 5, s));
  EXPECT_FALSE(circumsphere(nullptr, 2, s));
}

TEST(Circumsphere, SmallCountsClosedForm) {
  Sphere s;
  const Vec3 p[3] = {{1, 2, 3}, {3, 2, 3}, {1, 4, 3}};
  ASSERT_TRUE(circumsphere(p, 1, s));
  EXPECT_EQ(s.radius, 0.0);
  EXPECT_EQ(s.center, p[0]);
  ASSERT_TRUE(circumsphere(p, 2, s));
  EXPECT_EQ(s.center, (Vec3{2, 2, 3}));
  EXPECT_DOUBLE_EQ(s.radius, 1.0);
  // Right triangle: circumcentre is the hypotenuse midpoint.
  ASSERT_TRUE(circumsphere(p, 3, s));
  EXPECT_LE(distance(s.center, Vec3{2, 3, 3}), 1e-15);
  EXPECT_NEAR(s.radius, std::sqrt(2.0), 1e-15);
}

TEST(Circumsphere, RandomSetsAreEquidistantAndInAffineHull) {
  Rng rng(23);
  for (int trial = 0; trial < 500; ++trial) {
    const int count = 2 + static_cast<int>(rng.below(3));
    std::vector<Vec3> p;
    const Vec3 t{rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4)};
    for (int i = 0; i < count; ++i) p.push_back(t + rng.unit_vector() * rng.uniform(0.1, 10));
    Sphere s, ref;
    ASSERT_TRUE(circumsphere(p.data(), count, s));
    ASSERT_TRUE(ref_circumsphere(p, ref));
    for (const Vec3& q : p) {
      EXPECT_NEAR(distance(q, s.center), s.radius, 1e-9 * s.radius);
      EXPECT_LE(distance(q, s.center), s.radius);  // radius is the max over the points
    }
    expect_matches(s, ref, 1e-8, 1e-8);
    // Centre in the affine hull: orthogonal to the normal of the plane (count 3) or on
    // the line (count 2).
    if (count == 3) {
      const Vec3 n = normalized(cross(p[1] - p[0], p[2] - p[0]));
      EXPECT_LE(std::abs(dot(s.center - p[0], n)), 1e-9 * s.radius);
    } else if (count == 2) {
      EXPECT_LE(distance(s.center, (p[0] + p[1]) * 0.5), 1e-12 * s.radius);
    }
  }
}

TEST(Circumsphere, AffinelyDependentSetsAreRejected) {
  Sphere s;
  const Vec3 dup[2] = {{1, 2, 3}, {1, 2, 3}};
  EXPECT_FALSE(circumsphere(dup, 2, s));
  const Vec3 far_dup[2] = {{1e4, 1e4, 1e4}, {1e4, 1e4, std::nextafter(1e4, 2e4)}};
  EXPECT_FALSE(circumsphere(far_dup, 2, s));  // distinct only in the last ulp
  const Vec3 col[3] = {{0, 0, 0}, {1, 1, 1}, {3, 3, 3}};
  EXPECT_FALSE(circumsphere(col, 3, s));
  const Vec3 tri_dup[3] = {{0, 0, 0}, {1, 0, 0}, {1, 0, 0}};
  EXPECT_FALSE(circumsphere(tri_dup, 3, s));
  const Vec3 copl[4] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  EXPECT_FALSE(circumsphere(copl, 4, s));  // cocircular, still dependent
  const Vec3 copl2[4] = {{0, 0, 0}, {4, 0, 0}, {0, 1, 0}, {3, 7, 0}};
  EXPECT_FALSE(circumsphere(copl2, 4, s));
  // Relative: a rotated, translated coplanar set (coplanar only to round-off).
  Rng rng(24);
  for (int trial = 0; trial < 100; ++trial) {
    const Mat3 r = rng.rotation();
    const Vec3 t{rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4), rng.uniform(-1e4, 1e4)};
    const double sc = std::exp(rng.uniform(-3, 3));
    Vec3 q[4];
    for (auto& v : q) v = r * Vec3{sc * rng.uniform(-1, 1), sc * rng.uniform(-1, 1), 0.0} + t;
    EXPECT_FALSE(circumsphere(q, 4, s)) << trial;
    Vec3 l[3];
    const Vec3 d = rng.unit_vector();
    for (auto& v : l) v = t + d * (sc * rng.uniform(-1, 1));
    EXPECT_FALSE(circumsphere(l, 3, s)) << trial;
  }
  // The relative threshold (1e-12 of the longest edge) near the origin, where the
  // round-off floor is negligible: a height of 1e-13 L is dependent, 1e-9 L is not.
  for (double sc : {1e-3, 1.0, 1e3}) {
    const Vec3 tri_flat[3] = {{-sc, 0, 0}, {sc, 0, 0}, {0.3 * sc, 2e-13 * sc, 0}};
    EXPECT_FALSE(circumsphere(tri_flat, 3, s)) << sc;
    const Vec3 tri_ok[3] = {{-sc, 0, 0}, {sc, 0, 0}, {0.3 * sc, 2e-9 * sc, 0}};
    EXPECT_TRUE(circumsphere(tri_ok, 3, s)) << sc;
    const Vec3 tet_flat[4] = {{-sc, 0, 0}, {sc, 0, 0}, {0, sc, 0}, {0.1 * sc, 0.2 * sc, 2e-13 * sc}};
    EXPECT_FALSE(circumsphere(tet_flat, 4, s)) << sc;
    const Vec3 tet_ok[4] = {{-sc, 0, 0}, {sc, 0, 0}, {0, sc, 0}, {0.1 * sc, 0.2 * sc, 2e-9 * sc}};
    EXPECT_TRUE(circumsphere(tet_ok, 4, s)) << sc;
  }
  // But the regular tetrahedron, however small or far away, is fine.
  for (double sc : {1e-3, 1.0, 1e3}) {
    std::vector<Vec3> tet = transformed(regular_tetrahedron(), Mat3::identity(), {1e4, 1e4, 1e4}, sc);
    ASSERT_TRUE(circumsphere(tet.data(), 4, s));
    EXPECT_NEAR(s.radius, sc * std::sqrt(3.0), 1e-9 * sc);
  }
}

}  // namespace
}  // namespace vitrify
