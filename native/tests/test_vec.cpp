#include <gtest/gtest.h>

#include <cmath>

#include "vitrify/geometry/vec.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

TEST(Vec, RotationAboutAxisIsOrthonormalAndRotates) {
  const Mat3 r = rotation_about_axis({0, 0, 1}, kPi / 2);
  const Vec3 x = r * Vec3{1, 0, 0};
  EXPECT_NEAR(x.x, 0.0, 1e-15);
  EXPECT_NEAR(x.y, 1.0, 1e-15);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-15);
}

TEST(Vec, SymmetricEigenRecoversKnownSpectrum) {
  Rng rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const Mat3 q = rng.rotation();
    const Vec3 lambda{rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-3, 3)};
    const Mat3 a = q * Mat3::diagonal(lambda) * q.transposed();
    const SymmetricEigen e = symmetric_eigen(a);
    double sorted[3] = {lambda.x, lambda.y, lambda.z};
    std::sort(sorted, sorted + 3);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(e.values[static_cast<std::size_t>(i)], sorted[i], 1e-12);
    for (int i = 0; i < 3; ++i) {
      const Vec3 v = e.vectors.col(i);
      const Vec3 av = a * v;
      EXPECT_NEAR(norm(av - v * e.values[static_cast<std::size_t>(i)]), 0.0, 1e-11);
      EXPECT_NEAR(norm(v), 1.0, 1e-13);
    }
    EXPECT_NEAR(e.vectors.determinant(), 1.0, 1e-12);
  }
}

TEST(Random, SameSeedSameStreamDifferentSeedDifferentStream) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 10; ++i) {
    const auto x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    EXPECT_NE(x, c.next_u64());
  }
  // Derived streams are independent of each other and reproducible.
  EXPECT_EQ(Rng(1, Stream::Grains, 5).next_u64(), Rng(1, Stream::Grains, 5).next_u64());
  EXPECT_NE(Rng(1, Stream::Grains, 5).next_u64(), Rng(1, Stream::Grains, 6).next_u64());
  EXPECT_NE(Rng(1, Stream::Grains, 5).next_u64(), Rng(1, Stream::Packing, 5).next_u64());
}

TEST(Random, UniformAndNormalMoments) {
  Rng rng(3);
  const int n = 200000;
  double s = 0, s2 = 0, ns = 0, ns2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    s += u; s2 += u * u;
    const double g = rng.normal();
    ns += g; ns2 += g * g;
  }
  EXPECT_NEAR(s / n, 0.5, 3e-3);
  EXPECT_NEAR(s2 / n - 0.25, 1.0 / 12, 2e-3);
  EXPECT_NEAR(ns / n, 0.0, 1e-2);
  EXPECT_NEAR(ns2 / n, 1.0, 1e-2);
}

TEST(Random, RotationsAreUniform) {
  // For uniform rotations, R * e_z is uniform on the sphere: each coordinate has mean 0
  // and second moment 1/3.
  Rng rng(11);
  const int n = 100000;
  double mz = 0, mz2 = 0;
  for (int i = 0; i < n; ++i) {
    const Mat3 r = rng.rotation();
    ASSERT_NEAR(r.determinant(), 1.0, 1e-12);
    const Vec3 v = r * Vec3{0, 0, 1};
    mz += v.z; mz2 += v.z * v.z;
  }
  EXPECT_NEAR(mz / n, 0.0, 1e-2);
  EXPECT_NEAR(mz2 / n, 1.0 / 3, 1e-2);
}

}  // namespace
}  // namespace vitrify
