// Tests of check_mesh (one failure mode at a time, with the other flags as controls)
// and of weld_vertices.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "mesh_fixtures.h"
#include "vitrify/geometry/distance.h"
#include "vitrify/geometry/mesh_validity.h"
#include "vitrify/geometry/trimesh.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {
using namespace testing;  // the fixtures of mesh_fixtures.h

// Disjoint union of two meshes (no vertices shared).
TriMesh combine(const TriMesh& a, const TriMesh& b) {
  TriMesh m = a;
  const auto off = static_cast<std::int32_t>(a.vertices.size());
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const Triangle& t : b.triangles) m.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
  return m;
}

bool mentions(const MeshValidity& v, const std::string& needle) {
  for (const auto& p : v.problems)
    if (p.find(needle) != std::string::npos) return true;
  return false;
}

void expect_all_ok(const MeshValidity& v) {
  EXPECT_EQ(failed_checks(v), "");
  EXPECT_TRUE(v.problems.empty());
}

TEST(CheckMesh, ValidMeshesPass) {
  expect_all_ok(check_mesh(make_cube(1.0)));
  expect_all_ok(check_mesh(make_box({-3, 1, 2}, {5, 1.5, 2.01})));
  expect_all_ok(check_mesh(make_regular_tetrahedron(2.0)));
  expect_all_ok(check_mesh(make_uv_sphere(1.0, 16, 32, {1, 2, 3})));
  EXPECT_VALID_MESH(make_tetrahedron({0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}));
  // Two disjoint components are fine.
  EXPECT_VALID_MESH(combine(make_cube(1.0), make_box({2, 0, 0}, {3, 1, 1})));
}

TEST(CheckMesh, MissingTriangleFailsClosed) {
  TriMesh m = make_cube(1.0);
  m.triangles.erase(m.triangles.begin() + 5);
  const MeshValidity v = check_mesh(m);
  EXPECT_EQ(failed_checks(v), "closed");
  EXPECT_FALSE(v.ok());
  EXPECT_TRUE(mentions(v, "3 edges with one incident triangle"));
}

TEST(CheckMesh, FlippedTriangleFailsOrientation) {
  TriMesh m = make_uv_sphere(1.0, 8, 12);
  std::swap(m.triangles[20][1], m.triangles[20][2]);
  const MeshValidity v = check_mesh(m);
  EXPECT_EQ(failed_checks(v), "consistently_oriented");
  EXPECT_TRUE(mentions(v, "3 edges used twice in the same direction"));
}

TEST(CheckMesh, InvertedMeshFailsOutward) {
  TriMesh m = make_cube(2.0);
  for (auto& t : m.triangles) std::swap(t[1], t[2]);
  const MeshValidity v = check_mesh(m);
  EXPECT_EQ(failed_checks(v), "outward");  // consistently oriented: inward
  EXPECT_TRUE(mentions(v, "volume -8.0"));
}

TEST(CheckMesh, BowtieVertexFailsManifold) {
  // Cubes [0,1]^3 and [1,2]^3 sharing the vertex (1,1,1) by index.
  const TriMesh a = make_cube(1.0), b = make_box({1, 1, 1}, {2, 2, 2});
  TriMesh m = a;
  for (std::size_t i = 1; i < 8; ++i) m.vertices.push_back(b.vertices[i]);
  auto remap = [](std::int32_t i) { return i == 0 ? 6 : 7 + i; };
  for (const Triangle& t : b.triangles) m.triangles.push_back({remap(t[0]), remap(t[1]), remap(t[2])});
  const MeshValidity v = check_mesh(m);
  // Closed (every edge still has two triangles), and touching only at the shared
  // vertex is not an intersection.
  EXPECT_EQ(failed_checks(v), "manifold");
  EXPECT_TRUE(mentions(v, "1 pinched vertices"));
}

TEST(CheckMesh, DentThroughOppositeFaceFailsSelfIntersection) {
  TriMesh m = make_uv_sphere(1.0, 12, 16);
  m.vertices[0] = {0, 0, 0.5};  // a dent that stays inside: still valid
  EXPECT_VALID_MESH(m);
  m.vertices[0] = {0, 0, -1.5};  // pushed through the south cap
  const MeshValidity v = check_mesh(m);
  EXPECT_EQ(failed_checks(v), "self_intersection_free");
  EXPECT_TRUE(mentions(v, "self-intersection between triangles"));
}

TEST(CheckMesh, OverlappingCubesFailSelfIntersection) {
  const MeshValidity v = check_mesh(combine(make_cube(1.0), make_box({0.5, 0.5, 0.5}, {1.5, 1.5, 1.5})));
  EXPECT_EQ(failed_checks(v), "self_intersection_free");
  // Nested cubes: the surfaces are disjoint, so no intersection is reported (whether
  // nesting is acceptable is not this flag's business).
  EXPECT_TRUE(check_mesh(combine(make_box({0, 0, 0}, {3, 3, 3}), make_box({1, 1, 1}, {2, 2, 2})))
                  .self_intersection_free);
}

TEST(CheckMesh, DegenerateTriangles) {
  TriMesh m = make_cube(1.0);
  m.triangles.push_back({0, 0, 1});
  MeshValidity v = check_mesh(m);
  EXPECT_EQ(failed_checks(v), "no_degenerate_triangles");  // the repeated-index triangle is left out of the topology
  EXPECT_TRUE(mentions(v, "1 degenerate triangles"));
  // A zero-area sliver closing a split edge: M = (0.5, 0, 0) on edge (0, 1).
  TriMesh t;
  t.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.5, 0, 0}};
  t.triangles = {{0, 2, 1}, {0, 4, 3}, {4, 1, 3}, {1, 2, 3}, {2, 0, 3}, {0, 1, 4}};
  v = check_mesh(t);
  // The zero-area sliver lies along the edge (0, 1) of the triangle beside it,
  // which the pair test reports as an intersection.
  EXPECT_EQ(failed_checks(v), "no_degenerate_triangles self_intersection_free");
  // A thin but valid sliver passes with the default tolerance and fails a coarse one.
  t.vertices[4] = {0.5, -1e-3, 0};
  EXPECT_TRUE(check_mesh(t).no_degenerate_triangles);
  EXPECT_FALSE(check_mesh(t, 1e-3).no_degenerate_triangles);
}

// Two-triangle (open) meshes exercise each shared-vertex class of the pair test.
bool pair_intersects(const std::vector<Vec3>& verts, const Triangle& s, const Triangle& t) {
  TriMesh m;
  m.vertices = verts;
  m.triangles = {s, t};
  return !check_mesh(m).self_intersection_free;
}

TEST(CheckMesh, PairClassesBySharedVertices) {
  const Vec3 o{0, 0, 0}, x{1, 0, 0}, y{0, 1, 0};
  // One shared vertex (index 0).
  EXPECT_TRUE(pair_intersects({o, x, y, {0.5, 0.5, 1}, {0.5, 0.5, -1}}, {0, 1, 2}, {0, 3, 4}));
  EXPECT_FALSE(pair_intersects({o, x, y, {-1, 0, 1}, {0, -1, 1}}, {0, 1, 2}, {0, 3, 4}));
  // Only the second triangle's opposite edge pierces the first: both orders.
  const std::vector<Vec3> pierce{o, x, y, {0.3, 0.3, 1}, {0.3, 0.3, -1}};
  EXPECT_TRUE(pair_intersects(pierce, {0, 1, 2}, {0, 3, 4}));
  EXPECT_TRUE(pair_intersects(pierce, {0, 3, 4}, {0, 1, 2}));
  // Same with the pierced triangle first in sweep order (lowest x).
  const std::vector<Vec3> pierce2{o, {4, -1, 0}, {-1, 4, 0}, {0.3, 0.3, 1}, {0.3, 0.3, -1}};
  EXPECT_TRUE(pair_intersects(pierce2, {0, 1, 2}, {0, 3, 4}));
  EXPECT_TRUE(pair_intersects(pierce2, {0, 3, 4}, {0, 1, 2}));
  EXPECT_TRUE(pair_intersects({o, x, y, {1, 0.5, 0}, {0.5, 1, 0}}, {0, 1, 2}, {0, 3, 4}));  // coplanar wedge
  EXPECT_FALSE(pair_intersects({o, x, y, {-1, 0, 0}, {0, -1, 0}}, {0, 1, 2}, {0, 3, 4}));
  // Shared edge (0, 1): bent is fine, coplanar fold onto the same side is not.
  EXPECT_FALSE(pair_intersects({o, x, y, {0, 0, 1}}, {0, 1, 2}, {1, 0, 3}));
  EXPECT_FALSE(pair_intersects({o, x, y, {0.5, -1, 0}}, {0, 1, 2}, {1, 0, 3}));
  EXPECT_TRUE(pair_intersects({o, x, y, {0.3, 0.3, 0}}, {0, 1, 2}, {1, 0, 3}));
  // No shared index but a coincident position: the components touch.
  EXPECT_TRUE(pair_intersects({o, x, y, {1, 0, 0}, {2, 0, 0}, {2, 1, 1}}, {0, 1, 2}, {3, 4, 5}));
  EXPECT_FALSE(pair_intersects({o, x, y, {1.1, 0, 0}, {2, 0, 0}, {2, 1, 1}}, {0, 1, 2}, {3, 4, 5}));
  // Duplicated triangle.
  EXPECT_TRUE(pair_intersects({o, x, y}, {0, 1, 2}, {0, 2, 1}));
}

TEST(CheckMesh, FlattenedTetrahedronFoldsOntoItself) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0.25, 0.25, 0}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  const MeshValidity v = check_mesh(m);
  EXPECT_EQ(failed_checks(v), "outward self_intersection_free");
}

TEST(CheckMesh, BadIndicesAndEmptyMeshAreReported) {
  TriMesh m = make_cube(1.0);
  m.triangles[3][1] = 8;
  MeshValidity v = check_mesh(m);
  EXPECT_FALSE(v.ok());
  EXPECT_TRUE(mentions(v, "out of range"));
  v = check_mesh(TriMesh{});
  EXPECT_FALSE(v.ok());
  EXPECT_TRUE(mentions(v, "no triangles"));
}

TEST(CheckMesh, RepeatedMessagesAreCapped) {
  // Two coincident-but-rotated spheres: hundreds of crossing pairs.
  const TriMesh a = make_uv_sphere(1.0, 12, 24);
  const TriMesh b = a.transformed({rotation_about_axis({1, 0.3, 0.2}, 0.4), {0.01, 0, 0}});
  const MeshValidity v = check_mesh(combine(a, b));
  EXPECT_FALSE(v.self_intersection_free);
  EXPECT_LE(v.problems.size(), 8u);
  EXPECT_TRUE(mentions(v, "more self-intersecting triangle pairs"));
}

// Number of intersecting pairs reported by check_mesh ("self-intersection between"
// lines plus the "... N more" tail).
std::size_t reported_pairs(const MeshValidity& v) {
  std::size_t n = 0;
  for (const auto& p : v.problems) {
    if (p.rfind("self-intersection between", 0) == 0) ++n;
    if (p.rfind("... ", 0) == 0) n += std::stoul(p.substr(4));
  }
  return n;
}

TEST(CheckMesh, SweepFindsExactlyTheBruteForcePairs) {
  // Random tetrahedra of very different sizes (so boxes span many sweep columns);
  // components share no vertices and a tetrahedron's own faces meet properly, so the
  // intersecting pairs are exactly the cross-component pairs triangles_intersect finds.
  Rng rng(8);
  TriMesh m;
  std::vector<int> component;
  for (int k = 0; k < 60; ++k) {
    const double size = k % 10 == 0 ? 3.0 : rng.uniform(0.05, 0.4);
    const Vec3 c{rng.uniform(0, 5), rng.uniform(0, 5), rng.uniform(0, 1)};
    auto corner = [&] { return c + rng.unit_vector() * size; };
    const Vec3 p0 = corner(), p1 = corner(), p2 = corner(), p3 = corner();
    m = combine(m, make_tetrahedron(p0, p1, p2, p3));
    component.insert(component.end(), 4, k);
  }
  std::size_t expected = 0;
  for (std::size_t f = 0; f < m.num_triangles(); ++f)
    for (std::size_t g = f + 1; g < m.num_triangles(); ++g) {
      if (component[f] == component[g]) continue;
      const Triangle &s = m.triangles[f], &t = m.triangles[g];
      const auto& V = m.vertices;
      if (triangles_intersect(V[std::size_t(s[0])], V[std::size_t(s[1])], V[std::size_t(s[2])],
                              V[std::size_t(t[0])], V[std::size_t(t[1])], V[std::size_t(t[2])]))
        ++expected;
    }
  ASSERT_GT(expected, 20u);
  EXPECT_EQ(reported_pairs(check_mesh(m)), expected);
}

TEST(CheckMesh, LargeMeshIsFast) {
  const TriMesh m = make_uv_sphere(1.0, 224, 224);
  ASSERT_GE(m.num_triangles(), 99000u);
  const auto t0 = std::chrono::steady_clock::now();
  const MeshValidity v = check_mesh(m);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  expect_all_ok(v);
#ifdef __OPTIMIZE__  // the timing bound is for optimised builds (CMake's default Release)
  EXPECT_LT(seconds, 1.0);
#else
  (void)seconds;
#endif
}

// Triangle soup: every triangle gets its own three vertices.
TriMesh soup(const TriMesh& m) {
  TriMesh s;
  for (const Triangle& t : m.triangles) {
    const auto base = static_cast<std::int32_t>(s.vertices.size());
    for (const std::int32_t v : t) s.vertices.push_back(m.vertices[static_cast<std::size_t>(v)]);
    s.triangles.push_back({base, base + 1, base + 2});
  }
  return s;
}

TEST(WeldVertices, TriangleSoupCubeBecomesValid) {
  const TriMesh cube = make_cube(1.0);
  const TriMesh s = soup(cube);
  ASSERT_EQ(s.num_vertices(), 36u);
  EXPECT_FALSE(check_mesh(s).closed);
  const TriMesh w = weld_vertices(s, 1e-9);
  EXPECT_EQ(w.num_vertices(), 8u);
  EXPECT_EQ(w.num_triangles(), 12u);
  EXPECT_VALID_MESH(w);
  EXPECT_NEAR(signed_volume(w), 1.0, 1e-14);
  // Triangles keep their geometry and order; vertices appear in first-use order.
  for (std::size_t f = 0; f < 12; ++f)
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_EQ(w.vertices[static_cast<std::size_t>(w.triangles[f][k])], s.vertices[3 * f + k]);
  std::int32_t next = 0;
  for (const Triangle& t : w.triangles)
    for (const std::int32_t v : t) {
      EXPECT_LE(v, next);
      if (v == next) ++next;
    }
}

TEST(WeldVertices, JitteredSoupKeepsLowestIndexPositions) {
  TriMesh s = soup(make_uv_sphere(1.0, 6, 10));
  const TriMesh exact = s;
  Rng rng(31);
  for (std::size_t i = 0; i < s.vertices.size(); ++i)
    if (i % 3 != 0) s.vertices[i] += Vec3{rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)} * 1e-7;
  const TriMesh w = weld_vertices(s, 1e-5);
  EXPECT_EQ(w.num_vertices(), 2u + 5u * 10u);
  EXPECT_VALID_MESH(w);
  // Every surviving vertex is bit-identical to some original vertex; the lowest index
  // of each cluster is the first occurrence of that (unjittered-equal) position.
  for (const Vec3& v : w.vertices) {
    std::size_t first = s.vertices.size();
    for (std::size_t i = 0; i < exact.vertices.size() && first == s.vertices.size(); ++i)
      if (distance(exact.vertices[i], v) < 1e-6) first = i;
    ASSERT_LT(first, s.vertices.size());
    EXPECT_EQ(v, s.vertices[first]);
  }
}

TEST(WeldVertices, DropsCollapsedTrianglesAndUnusedVertices) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 1e-12}, {5, 5, 5}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 3, 5}, {0, 3, 5}};
  const TriMesh w = weld_vertices(m, 1e-6);
  ASSERT_EQ(w.num_vertices(), 4u);
  EXPECT_EQ(w.vertices[0], m.vertices[0]);
  EXPECT_EQ(w.vertices[1], m.vertices[1]);
  EXPECT_EQ(w.vertices[2], m.vertices[2]);
  EXPECT_EQ(w.vertices[3], m.vertices[5]);
  ASSERT_EQ(w.num_triangles(), 2u);
  EXPECT_EQ(w.triangles[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(w.triangles[1], (Triangle{0, 1, 3}));
}

TEST(WeldVertices, NoChainingAndExactDuplicatesAtZeroTolerance) {
  // Points 0.6 apart with tolerance 1: 0.0 <- 0.6, 1.2 <- 1.8 (not one chain).
  TriMesh m;
  // 0.65 is within tolerance of both survivors 0.0 and 1.2: the lower index wins.
  m.vertices = {{0, 0, 0}, {0.6, 0, 0}, {1.2, 0, 0}, {1.8, 0, 0}, {0, 5, 0}, {0, 0, 5}, {0.65, 0, 0}};
  m.triangles = {{1, 3, 4}, {0, 2, 5}, {6, 4, 5}};
  TriMesh w = weld_vertices(m, 1.0);
  ASSERT_EQ(w.num_vertices(), 4u);
  EXPECT_EQ(w.vertices[1], m.vertices[2]);
  EXPECT_EQ(w.triangles[0], (Triangle{0, 1, 2}));
  EXPECT_EQ(w.triangles[1], (Triangle{0, 1, 3}));
  EXPECT_EQ(w.triangles[2], (Triangle{0, 2, 3}));
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}, {1, 1e-300, 0}};
  m.triangles = {{0, 1, 2}, {0, 3, 2}, {0, 4, 2}};
  w = weld_vertices(m, 0.0);
  EXPECT_EQ(w.num_vertices(), 4u);
  EXPECT_EQ(w.triangles[1], (Triangle{0, 1, 2}));
  EXPECT_THROW(weld_vertices(m, -1.0), std::invalid_argument);
}

}  // namespace
}  // namespace vitrify
