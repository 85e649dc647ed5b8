// Tests of the exact orientation predicates against independent exact integer
// evaluations (__int128 for small integer / dyadic inputs, a minimal arbitrary-
// precision integer for wide-ranging doubles), on degenerate and one-ulp-perturbed
// configurations where plain double evaluation gets the sign wrong.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "exact_integer.h"
#include "geometry/predicates.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

using predicates_detail::orient2d_exact;
using predicates_detail::orient3d_exact;

// 128-bit integers (a GCC/Clang extension; __extension__ keeps -Wpedantic quiet).
__extension__ typedef __int128 I128;
__extension__ typedef unsigned __int128 U128;

int sign(double v) { return (v > 0.0) - (v < 0.0); }
int sign(I128 v) { return (v > 0) - (v < 0); }

// ---- Independent exact references -----------------------------------------------

using namespace testing;  // the fixtures of mesh_fixtures.h

int big_orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  const std::vector<BigInt> v = to_common_integers({ax, ay, bx, by, cx, cy});
  const BigInt ux = v[2] - v[0], uy = v[3] - v[1], wx = v[4] - v[0], wy = v[5] - v[1];
  return (ux * wy - uy * wx).sgn;
}

int big_orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const std::vector<BigInt> v = to_common_integers({a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z, d.x, d.y, d.z});
  const BigInt ux = v[3] - v[0], uy = v[4] - v[1], uz = v[5] - v[2];
  const BigInt vx = v[6] - v[0], vy = v[7] - v[1], vz = v[8] - v[2];
  const BigInt wx = v[9] - v[0], wy = v[10] - v[1], wz = v[11] - v[2];
  return (ux * (vy * wz - vz * wy) + uy * (vz * wx - vx * wz) + uz * (vx * wy - vy * wx)).sgn;
}

// __int128 references for integer coordinates (|coordinate| small enough that the
// determinant cannot overflow: < 2^61 for orient2d, < 2^40 for orient3d).
int int_orient2d(I128 ax, I128 ay, I128 bx, I128 by, I128 cx, I128 cy) {
  return sign((bx - ax) * (cy - ay) - (by - ay) * (cx - ax));
}
int int_orient3d(const std::array<I128, 3>& a, const std::array<I128, 3>& b,
                 const std::array<I128, 3>& c, const std::array<I128, 3>& d) {
  const I128 ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const I128 vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  const I128 wx = d[0] - a[0], wy = d[1] - a[1], wz = d[2] - a[2];
  return sign(ux * (vy * wz - vz * wy) + uy * (vz * wx - vx * wz) + uz * (vx * wy - vy * wx));
}

// The textbook double evaluation, to show that the test cases defeat it.
double naive_orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}
double naive_orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return dot(cross(b - a, c - a), d - a);
}

std::int64_t rand_int(Rng& rng, std::int64_t lo, std::int64_t hi) {  // inclusive
  return lo + static_cast<std::int64_t>(rng.next_u64() % static_cast<std::uint64_t>(hi - lo + 1));
}

// Signs of both the filtered predicate and the bare exact stage.
void expect_orient3d_sign(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, int expected) {
  EXPECT_EQ(sign(orient3d(a, b, c, d)), expected);
  EXPECT_EQ(sign(orient3d_exact(a, b, c, d)), expected);
}
void expect_orient2d_sign(double ax, double ay, double bx, double by, double cx, double cy,
                          int expected) {
  EXPECT_EQ(sign(orient2d(ax, ay, bx, by, cx, cy)), expected);
  EXPECT_EQ(sign(orient2d_exact(ax, ay, bx, by, cx, cy)), expected);
}

// ---- Tests ------------------------------------------------------------------------

TEST(Predicates, ConventionsOnSimpleCases) {
  EXPECT_GT(orient2d(0, 0, 1, 0, 0, 1), 0.0);  // counter-clockwise
  EXPECT_LT(orient2d(0, 0, 0, 1, 1, 0), 0.0);
  EXPECT_EQ(orient2d(0, 0, 1, 1, 2, 2), 0.0);
  EXPECT_DOUBLE_EQ(orient2d(0, 0, 2, 0, 0, 3), 6.0);
  const double a[2] = {0, 0}, b[2] = {1, 0}, c[2] = {0, 1};
  EXPECT_GT(orient2d(a, b, c), 0.0);
  // d above the plane z = 0 of the counter-clockwise (seen from +z) triangle.
  const Vec3 o{0, 0, 0}, x{1, 0, 0}, y{0, 1, 0};
  EXPECT_DOUBLE_EQ(orient3d(o, x, y, Vec3{0, 0, 1}), 1.0);
  EXPECT_LT(orient3d(o, x, y, Vec3{5, -3, -1}), 0.0);
  EXPECT_EQ(orient3d(o, x, y, Vec3{5, -3, 0}), 0.0);
  // The exact stage agrees in value on exactly representable results.
  EXPECT_EQ(orient3d_exact(o, x, y, Vec3{0, 0, 1}), 1.0);
  EXPECT_EQ(orient2d_exact(0, 0, 2, 0, 0, 3), 6.0);
}

TEST(Predicates, RandomSmallIntegersMatchInt128) {
  Rng rng(101);
  int zeros3 = 0, zeros2 = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    // Small ranges give many exactly degenerate cases; large ones many rounded products.
    const std::int64_t r = iter % 3 == 0 ? 3 : (iter % 3 == 1 ? 1000 : (std::int64_t{1} << 38));
    std::array<std::array<I128, 3>, 4> p;
    std::array<Vec3, 4> q;
    for (int i = 0; i < 4; ++i)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::int64_t v = rand_int(rng, -r, r);
        p[static_cast<std::size_t>(i)][k] = v;
        q[static_cast<std::size_t>(i)][k] = static_cast<double>(v);
      }
    const int e3 = int_orient3d(p[0], p[1], p[2], p[3]);
    expect_orient3d_sign(q[0], q[1], q[2], q[3], e3);
    zeros3 += e3 == 0;
    const int e2 = int_orient2d(p[0][0], p[0][1], p[1][0], p[1][1], p[2][0], p[2][1]);
    expect_orient2d_sign(q[0].x, q[0].y, q[1].x, q[1].y, q[2].x, q[2].y, e2);
    zeros2 += e2 == 0;
  }
  EXPECT_GT(zeros3, 300);  // the degenerate outcome is well represented
  EXPECT_GT(zeros2, 300);
}

TEST(Predicates, RandomDyadicMatchInt128) {
  // Coordinates n * 2^-k with |n| <= 2^12 and k in [0, 28]: exactly integers after
  // scaling by 2^28, small enough (< 2^40) for the __int128 determinant.
  Rng rng(202);
  for (int iter = 0; iter < 20000; ++iter) {
    std::array<std::array<I128, 3>, 4> p;
    std::array<Vec3, 4> q;
    for (int i = 0; i < 4; ++i)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::int64_t n = rand_int(rng, -4096, 4096);
        const int e = static_cast<int>(rand_int(rng, 0, 28));
        p[static_cast<std::size_t>(i)][k] = I128{n} * (I128{1} << (28 - e));
        q[static_cast<std::size_t>(i)][k] = std::ldexp(static_cast<double>(n), -e);
      }
    expect_orient3d_sign(q[0], q[1], q[2], q[3], int_orient3d(p[0], p[1], p[2], p[3]));
    expect_orient2d_sign(q[0].x, q[0].y, q[1].x, q[1].y, q[2].x, q[2].y,
                         int_orient2d(p[0][0], p[0][1], p[1][0], p[1][1], p[2][0], p[2][1]));
  }
}

TEST(Predicates, RandomRealInputsMatchBigIntReference) {
  // Generic doubles over many binades, plus translated copies (so that the
  // coordinate differences are rounded).
  Rng rng(303);
  for (int iter = 0; iter < 5000; ++iter) {
    const double spread = std::ldexp(1.0, static_cast<int>(rand_int(rng, -30, 30)));
    const Vec3 offset{rng.uniform(-1e6, 1e6), rng.uniform(-1e6, 1e6), rng.uniform(-1e6, 1e6)};
    std::array<Vec3, 4> q;
    for (Vec3& v : q) v = offset + Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)} * spread;
    expect_orient3d_sign(q[0], q[1], q[2], q[3], big_orient3d(q[0], q[1], q[2], q[3]));
    expect_orient2d_sign(q[0].x, q[0].y, q[1].x, q[1].y, q[2].x, q[2].y,
                         big_orient2d(q[0].x, q[0].y, q[1].x, q[1].y, q[2].x, q[2].y));
  }
}

// Points i*u + j*v (integer lattice in a plane / on a line) scaled by 2^-20 and
// translated by a large dyadic offset. Coordinates are multiples of 2^-20 below 2^33
// in magnitude (< 2^53 units: exact), but differences between far-apart points can
// need 54 bits and are then rounded in double (nonzero Two-Diff tails).
struct Lattice {
  std::array<std::int64_t, 3> u, v;
  int s;
  Vec3 offset;
  Vec3 point(std::int64_t i, std::int64_t j) const {
    Vec3 p;
    for (std::size_t k = 0; k < 3; ++k)
      p[k] = offset[k] + std::ldexp(static_cast<double>(i * u[k] + j * v[k]), -s);
    return p;
  }
};

Lattice random_lattice(Rng& rng) {
  Lattice l;
  for (std::size_t k = 0; k < 3; ++k) {
    l.u[k] = rand_int(rng, -7, 7);
    l.v[k] = rand_int(rng, -7, 7);
  }
  l.s = 20;
  for (std::size_t k = 0; k < 3; ++k)  // multiples of 2^-20 up to 2^31
    l.offset[k] = std::ldexp(static_cast<double>(rand_int(rng, -(std::int64_t{1} << 51), std::int64_t{1} << 51)), -20);
  return l;
}

// A lattice point with exactly representable coordinates: |i u + j v| < 14 * 2^48
// < 2^52 units, plus the offset's 2^51 units, stays below 2^53 units of 2^-20.
Vec3 lattice_point(Rng& rng, const Lattice& l) {
  const std::int64_t range = std::int64_t{1} << 48;
  return l.point(rand_int(rng, -range, range), rand_int(rng, -range, range));
}

// Points offset + i * u (units of 2^-20) on a planar lattice line with |u_k| in
// [8, 15], |i| <= 2^49 and |offset| <= 2^48: coordinates stay below 15.5 * 2^49 <
// 2^53 units (exact), while differences of far-apart points (up to ~2^54 units)
// often need 54 bits and are rounded.
struct Line2 {
  double ox, oy;
  std::int64_t ux, uy;
  std::array<double, 2> point(Rng& rng) const {
    const std::int64_t i = rand_int(rng, -(std::int64_t{1} << 49), std::int64_t{1} << 49);
    return {ox + std::ldexp(static_cast<double>(i * ux), -20), oy + std::ldexp(static_cast<double>(i * uy), -20)};
  }
};

Line2 random_line(Rng& rng) {
  auto component = [&]() { return rand_int(rng, 8, 15) * (rng.bernoulli(0.5) ? 1 : -1); };
  auto offset = [&]() {
    return std::ldexp(static_cast<double>(rand_int(rng, -(std::int64_t{1} << 48), std::int64_t{1} << 48)), -20);
  };
  const double ox = offset(), oy = offset();
  const std::int64_t ux = component(), uy = component();
  return {ox, oy, ux, uy};
}

TEST(Predicates, ExactlyCoplanarAndCollinearLatticePointsGiveZero) {
  Rng rng(404);
  int naive_nonzero3 = 0, naive_nonzero2 = 0;
  for (int iter = 0; iter < 3000; ++iter) {
    const Lattice l = random_lattice(rng);
    const Vec3 a = lattice_point(rng, l), b = lattice_point(rng, l), c = lattice_point(rng, l);
    const Vec3 d = lattice_point(rng, l);
    // Precondition: the construction really is exact (the points are representable).
    ASSERT_EQ(big_orient3d(a, b, c, d), 0);
    expect_orient3d_sign(a, b, c, d, 0);
    naive_nonzero3 += naive_orient3d(a, b, c, d) != 0.0;
    // Scaling by powers of two keeps the configuration exact and coplanar.
    for (int e : {-200, -60, 60, 200})
      expect_orient3d_sign(a * std::ldexp(1.0, e), b * std::ldexp(1.0, e), c * std::ldexp(1.0, e),
                           d * std::ldexp(1.0, e), 0);

    // Collinear in the plane.
    const Line2 line = random_line(rng);
    const auto p = line.point(rng), q = line.point(rng), r = line.point(rng);
    ASSERT_EQ(big_orient2d(p[0], p[1], q[0], q[1], r[0], r[1]), 0);
    expect_orient2d_sign(p[0], p[1], q[0], q[1], r[0], r[1], 0);
    for (int e : {-200, 200}) {
      const double f = std::ldexp(1.0, e);
      expect_orient2d_sign(p[0] * f, p[1] * f, q[0] * f, q[1] * f, r[0] * f, r[1] * f, 0);
    }
    naive_nonzero2 += naive_orient2d(p[0], p[1], q[0], q[1], r[0], r[1]) != 0.0;
  }
  // The configurations defeat the plain double evaluation (it reports a side).
  EXPECT_GT(naive_nonzero3, 300);
  EXPECT_GT(naive_nonzero2, 50);  // (needs a rounded difference: ~5% of cases)
}

TEST(Predicates, OneUlpPerturbationsOfDegenerateConfigurations) {
  Rng rng(505);
  int wrong_naive = 0, decided = 0;
  for (int iter = 0; iter < 2000; ++iter) {
    const Lattice l = random_lattice(rng);
    const Vec3 a = lattice_point(rng, l), b = lattice_point(rng, l), c = lattice_point(rng, l);
    const Vec3 d0 = lattice_point(rng, l);
    for (std::size_t k = 0; k < 3; ++k)
      for (double dir : {-1e300, 1e300}) {
        Vec3 d = d0;
        d[k] = std::nextafter(d[k], dir);
        const int expected = big_orient3d(a, b, c, d);
        expect_orient3d_sign(a, b, c, d, expected);
        wrong_naive += sign(naive_orient3d(a, b, c, d)) != expected;
        decided += expected != 0;
        // Perturbing a point of the triangle instead of the apex.
        Vec3 b1 = b;
        b1[k] = std::nextafter(b1[k], dir);
        expect_orient3d_sign(a, b1, c, d0, big_orient3d(a, b1, c, d0));
      }
    const Line2 line = random_line(rng);
    const auto p = line.point(rng), q = line.point(rng), r0 = line.point(rng);
    for (std::size_t k = 0; k < 2; ++k)
      for (double dir : {-1e300, 1e300}) {
        auto r = r0;
        r[k] = std::nextafter(r[k], dir);
        const int expected = big_orient2d(p[0], p[1], q[0], q[1], r[0], r[1]);
        expect_orient2d_sign(p[0], p[1], q[0], q[1], r[0], r[1], expected);
        wrong_naive += sign(naive_orient2d(p[0], p[1], q[0], q[1], r[0], r[1])) != expected;
        decided += expected != 0;
      }
  }
  EXPECT_GT(decided, 15000);     // the nudges do move points off the plane / line
  EXPECT_GT(wrong_naive, 1000);  // and plain doubles misjudge many of them
}

TEST(Predicates, OneUlpPerturbationsSmallConfigurationsMatchInt128) {
  // Points of a small plane patch (differences up to 2^-10) at a large offset
  // (~2^12); nudging by one ulp of the offset (2^-40) keeps everything an integer
  // multiple of 2^-40, and the differences (< 2^31 such units) give an exact
  // __int128 determinant.
  Rng rng(606);
  int nonzero = 0;
  for (int iter = 0; iter < 5000; ++iter) {
    std::array<std::int64_t, 3> u, v, o;
    for (std::size_t k = 0; k < 3; ++k) {
      u[k] = rand_int(rng, -7, 7);
      v[k] = rand_int(rng, -7, 7);
      // Units of 2^-40: values in [2^12 + 2^-10, 2^12 + 2^-7], so that the points
      // (within 2^-12 of the offset) all lie in the binade [2^12, 2^13).
      o[k] = (std::int64_t{1} << 52) + (std::int64_t{1} << 30) + (rand_int(rng, 0, 1 << 20) << 12);
    }
    auto make = [&](std::int64_t i, std::int64_t j, std::array<I128, 3>& pi, Vec3& pd) {
      for (std::size_t k = 0; k < 3; ++k) {
        const std::int64_t units = o[k] + (i * u[k] + j * v[k]) * 4096;  // lattice step 2^-28
        pi[k] = units;
        pd[k] = std::ldexp(static_cast<double>(units), -40);
      }
    };
    std::array<std::array<I128, 3>, 4> p;
    std::array<Vec3, 4> q;
    for (int n = 0; n < 4; ++n)
      make(rand_int(rng, -4096, 4096), rand_int(rng, -4096, 4096), p[static_cast<std::size_t>(n)],
           q[static_cast<std::size_t>(n)]);
    expect_orient3d_sign(q[0], q[1], q[2], q[3], 0);
    for (std::size_t k = 0; k < 3; ++k)
      for (int dir : {-1, 1}) {
        std::array<I128, 3> pd = p[3];
        Vec3 qd = q[3];
        qd[k] = std::nextafter(qd[k], dir * 1e300);
        pd[k] += dir;  // one ulp of a value in [2^12, 2^13) is 2^-40, one unit
        ASSERT_EQ(std::ldexp(static_cast<double>(pd[k]), -40), qd[k]);
        const int expected = int_orient3d(p[0], p[1], p[2], pd);
        expect_orient3d_sign(q[0], q[1], q[2], qd, expected);
        nonzero += expected != 0;
      }
  }
  EXPECT_GT(nonzero, 20000);
}

TEST(Predicates, ClassicOrient2dNearDiagonalGrid) {
  // Shewchuk's / Kettner et al.'s experiment: a = (0.5 + i ulp, 0.5 + j ulp) against
  // the line through (12, 12) and (24, 24); plain doubles give a noisy pattern.
  const double ulp = std::ldexp(1.0, -53);
  int wrong_naive = 0;
  for (int i = 0; i < 64; ++i)
    for (int j = 0; j < 64; ++j) {
      const double ax = 0.5 + i * ulp, ay = 0.5 + j * ulp;
      const int expected = (j > i) - (j < i);  // above the diagonal: counter-clockwise
      EXPECT_EQ(big_orient2d(12, 12, 24, 24, ax, ay), expected);
      expect_orient2d_sign(12, 12, 24, 24, ax, ay, expected);
      expect_orient2d_sign(ax, ay, 12, 12, 24, 24, expected);
      wrong_naive += sign(naive_orient2d(12, 12, 24, 24, ax, ay)) != expected;
    }
  EXPECT_GT(wrong_naive, 100);
}

// Near-degenerate test inputs: perturbed lattice configurations.
std::array<Vec3, 4> near_degenerate(Rng& rng) {
  const Lattice l = random_lattice(rng);
  std::array<Vec3, 4> q{lattice_point(rng, l), lattice_point(rng, l), lattice_point(rng, l),
                        lattice_point(rng, l)};
  const auto k = static_cast<std::size_t>(rand_int(rng, 0, 2));
  const auto which = static_cast<std::size_t>(rand_int(rng, 0, 4));  // 4: unperturbed
  if (which < 4) q[which][k] = std::nextafter(q[which][k], rng.bernoulli(0.5) ? 1e300 : -1e300);
  return q;
}

TEST(Predicates, AntisymmetryUnderPermutations) {
  Rng rng(707);
  const int perms[24][4] = {{0, 1, 2, 3}, {0, 1, 3, 2}, {0, 2, 1, 3}, {0, 2, 3, 1}, {0, 3, 1, 2},
                            {0, 3, 2, 1}, {1, 0, 2, 3}, {1, 0, 3, 2}, {1, 2, 0, 3}, {1, 2, 3, 0},
                            {1, 3, 0, 2}, {1, 3, 2, 0}, {2, 0, 1, 3}, {2, 0, 3, 1}, {2, 1, 0, 3},
                            {2, 1, 3, 0}, {2, 3, 0, 1}, {2, 3, 1, 0}, {3, 0, 1, 2}, {3, 0, 2, 1},
                            {3, 1, 0, 2}, {3, 1, 2, 0}, {3, 2, 0, 1}, {3, 2, 1, 0}};
  for (int iter = 0; iter < 1000; ++iter) {
    const std::array<Vec3, 4> q = near_degenerate(rng);
    const int s = sign(orient3d(q[0], q[1], q[2], q[3]));
    EXPECT_EQ(s, big_orient3d(q[0], q[1], q[2], q[3]));
    for (const auto& p : perms) {
      int inversions = 0;
      for (int i = 0; i < 4; ++i)
        for (int j = i + 1; j < 4; ++j) inversions += p[i] > p[j];
      const int parity = inversions % 2 == 0 ? 1 : -1;
      const auto at = [&](int i) { return q[static_cast<std::size_t>(p[i])]; };
      EXPECT_EQ(sign(orient3d(at(0), at(1), at(2), at(3))), parity * s);
    }
    // orient2d on the xy projections: cyclic shifts keep, swaps flip the sign.
    const int s2 = sign(orient2d(q[0].x, q[0].y, q[1].x, q[1].y, q[3].x, q[3].y));
    EXPECT_EQ(s2, big_orient2d(q[0].x, q[0].y, q[1].x, q[1].y, q[3].x, q[3].y));
    EXPECT_EQ(sign(orient2d(q[1].x, q[1].y, q[3].x, q[3].y, q[0].x, q[0].y)), s2);
    EXPECT_EQ(sign(orient2d(q[3].x, q[3].y, q[0].x, q[0].y, q[1].x, q[1].y)), s2);
    EXPECT_EQ(sign(orient2d(q[1].x, q[1].y, q[0].x, q[0].y, q[3].x, q[3].y)), -s2);
    EXPECT_EQ(sign(orient2d(q[0].x, q[0].y, q[3].x, q[3].y, q[1].x, q[1].y)), -s2);
  }
}

TEST(Predicates, ExactTranslationByPowersOfTwoPreservesSign) {
  Rng rng(808);
  int checked = 0;
  for (int iter = 0; iter < 1000; ++iter) {
    const std::array<Vec3, 4> q = near_degenerate(rng);
    const int s3 = big_orient3d(q[0], q[1], q[2], q[3]);
    const int s2 = big_orient2d(q[0].x, q[0].y, q[1].x, q[1].y, q[2].x, q[2].y);
    for (int e : {-3, 0, 8, 20, 31}) {
      const Vec3 t = Vec3{static_cast<double>(rand_int(rng, -3, 3)), static_cast<double>(rand_int(rng, -3, 3)),
                          static_cast<double>(rand_int(rng, -3, 3))} *
                     std::ldexp(1.0, e);
      std::array<Vec3, 4> m;
      bool exact = true;
      for (std::size_t i = 0; i < 4; ++i) {
        m[i] = q[i] + t;
        exact = exact && (m[i] - t) == q[i];
      }
      if (!exact) continue;  // translation rounded: not the same configuration
      ++checked;
      expect_orient3d_sign(m[0], m[1], m[2], m[3], s3);
      expect_orient2d_sign(m[0].x, m[0].y, m[1].x, m[1].y, m[2].x, m[2].y, s2);
    }
  }
  EXPECT_GT(checked, 2000);
}

TEST(Predicates, ExtremeMagnitudesWithinDocumentedRange) {
  // Whole configurations at 2^+-250, and mixtures of huge and tiny coordinates.
  Rng rng(909);
  for (int iter = 0; iter < 2000; ++iter) {
    std::array<Vec3, 4> q = near_degenerate(rng);
    const int expected = big_orient3d(q[0], q[1], q[2], q[3]);
    for (int e : {-250, 230}) {
      std::array<Vec3, 4> m;
      for (std::size_t i = 0; i < 4; ++i) m[i] = q[i] * std::ldexp(1.0, e);
      expect_orient3d_sign(m[0], m[1], m[2], m[3], expected);
    }
    std::array<Vec3, 4> r;
    for (Vec3& v : r)
      for (std::size_t k = 0; k < 3; ++k)
        v[k] = std::ldexp(rng.uniform(0.5, 1.0) * (rng.bernoulli(0.5) ? 1 : -1),
                          static_cast<int>(rand_int(rng, -250, 250)));
    expect_orient3d_sign(r[0], r[1], r[2], r[3], big_orient3d(r[0], r[1], r[2], r[3]));
    expect_orient2d_sign(r[0].x, r[0].y, r[1].x, r[1].y, r[2].x, r[2].y,
                         big_orient2d(r[0].x, r[0].y, r[1].x, r[1].y, r[2].x, r[2].y));
  }
}

TEST(Predicates, FilterAgreesWithExactStageOnGenericInputs) {
  // Where the filter decides, its sign must equal the exact stage's (a check of
  // the error bound and of the sign convention of the fast path).
  Rng rng(1010);
  for (int iter = 0; iter < 20000; ++iter) {
    std::array<Vec3, 4> q;
    for (Vec3& v : q) v = Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)};
    ASSERT_EQ(sign(orient3d(q[0], q[1], q[2], q[3])), sign(orient3d_exact(q[0], q[1], q[2], q[3])));
    ASSERT_EQ(sign(orient2d(q[0].x, q[0].y, q[1].x, q[1].y, q[2].x, q[2].y)),
              sign(orient2d_exact(q[0].x, q[0].y, q[1].x, q[1].y, q[2].x, q[2].y)));
    // Magnitudes are approximations of the determinant.
    const double naive = naive_orient3d(q[0], q[1], q[2], q[3]);
    EXPECT_NEAR(orient3d_exact(q[0], q[1], q[2], q[3]), naive, 1e-14);
  }
}

}  // namespace
}  // namespace vitrify
