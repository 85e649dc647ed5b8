// Shared test fixtures: small meshes with known closed-form properties, and the
// mesh-validity assertion every geometry test uses (closed, manifold, oriented,
// positive volume, no self-intersection).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "vitrify/trimesh.h"

namespace vitrify::testing {

// Axis-aligned box [lo, hi], outward oriented, 12 triangles.
inline TriMesh make_box(const Vec3& lo, const Vec3& hi) {
  TriMesh m;
  m.vertices = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                 {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  return m;
}

inline TriMesh make_cube(double a) { return make_box({0, 0, 0}, {a, a, a}); }

// Tetrahedron with the given corners; orientation fixed so that it is outward.
inline TriMesh make_tetrahedron(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  TriMesh m;
  m.vertices = {a, b, c, d};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  if (signed_volume(m) < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

// Regular tetrahedron with edge length a, centred at the origin.
inline TriMesh make_regular_tetrahedron(double a) {
  const double s = a / (2.0 * std::sqrt(2.0));
  return make_tetrahedron({s, s, s}, {s, -s, -s}, {-s, s, -s}, {-s, -s, s});
}

// UV sphere (closed, manifold) of radius r with the given resolution.
inline TriMesh make_uv_sphere(double r, int rings, int segments, const Vec3& c = {}) {
  TriMesh m;
  m.vertices.push_back(c + Vec3{0, 0, r});
  for (int i = 1; i < rings; ++i) {
    const double th = kPi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * kPi * j / segments;
      m.vertices.push_back(c + Vec3{r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph),
                                    r * std::cos(th)});
    }
  }
  m.vertices.push_back(c + Vec3{0, 0, -r});
  const int south = static_cast<int>(m.vertices.size()) - 1;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i < rings - 1; ++i)
    for (int j = 0; j < segments; ++j) {
      m.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  for (int j = 0; j < segments; ++j)
    m.triangles.push_back({south, ring(rings - 1, j + 1), ring(rings - 1, j)});
  return m;
}

inline ::testing::AssertionResult IsValidMesh(const TriMesh& mesh) {
  const MeshValidity v = check_mesh(mesh);
  if (v.ok()) return ::testing::AssertionSuccess();
  std::string why;
  for (const auto& p : v.problems) why += p + "; ";
  return ::testing::AssertionFailure() << "invalid mesh: " << why;
}

}  // namespace vitrify::testing

#define EXPECT_VALID_MESH(m) EXPECT_TRUE(::vitrify::testing::IsValidMesh(m))
#define ASSERT_VALID_MESH(m) ASSERT_TRUE(::vitrify::testing::IsValidMesh(m))
