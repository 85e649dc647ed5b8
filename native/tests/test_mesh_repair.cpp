// Repair of imported grain meshes (mesh_repair.h) on meshes with known defects.
#include <gtest/gtest.h>

#include <algorithm>

#include "mesh_fixtures.h"
#include "vitrify/geometry/mesh_repair.h"
#include "vitrify/geometry/trimesh.h"

namespace vitrify {
namespace {
using namespace vitrify::testing;

// Every triangle with its own three vertices, as STL stores them.
TriMesh soup(const TriMesh& m) {
  TriMesh s;
  for (const Triangle& t : m.triangles) {
    const auto base = static_cast<std::int32_t>(s.vertices.size());
    for (std::int32_t v : t) s.vertices.push_back(m.vertices[static_cast<std::size_t>(v)]);
    s.triangles.push_back({base, base + 1, base + 2});
  }
  return s;
}

TEST(MeshRepair, SoupOfASphereIsWeldedAndValid) {
  const TriMesh sphere = make_uv_sphere(2.0, 12, 24);
  const RepairedMesh r = repair_grain_mesh(soup(sphere));
  ASSERT_TRUE(r.report.ok()) << r.report.errors.front();
  EXPECT_VALID_MESH(r.mesh);
  EXPECT_EQ(r.mesh.vertices.size(), sphere.vertices.size());
  EXPECT_NEAR(signed_volume(r.mesh), signed_volume(sphere), 1e-12 * signed_volume(sphere));
}

TEST(MeshRepair, FlippedAndInvertedTrianglesAreReoriented) {
  TriMesh m = make_uv_sphere(1.0, 8, 16);
  for (std::size_t t = 0; t < m.triangles.size(); t += 3) std::swap(m.triangles[t][1], m.triangles[t][2]);
  const RepairedMesh r = repair_grain_mesh(m);
  ASSERT_TRUE(r.report.ok());
  EXPECT_GT(r.report.flipped, 0);
  EXPECT_VALID_MESH(r.mesh);
  EXPECT_GT(signed_volume(r.mesh), 0);
}

TEST(MeshRepair, SmallHoleIsClosedAndLargeHoleIsAnError) {
  TriMesh cube = make_cube(1.0);
  TriMesh open = cube;
  open.triangles.erase(open.triangles.begin());  // a three-edge hole
  const RepairedMesh r = repair_grain_mesh(open);
  ASSERT_TRUE(r.report.ok());
  EXPECT_EQ(r.report.holes_filled, 1);
  EXPECT_NEAR(signed_volume(r.mesh), 1.0, 1e-12);

  TriMesh sphere = make_uv_sphere(1.0, 8, 16);
  // Remove every triangle touching the top pole: a hole of 16 edges.
  const std::int32_t pole = 0;
  sphere.triangles.erase(std::remove_if(sphere.triangles.begin(), sphere.triangles.end(),
                                        [&](const Triangle& t) { return t[0] == pole || t[1] == pole || t[2] == pole; }),
                         sphere.triangles.end());
  const RepairedMesh big = repair_grain_mesh(sphere);
  ASSERT_FALSE(big.report.ok());
  EXPECT_NE(big.report.errors.front().find("holes too large"), std::string::npos) << big.report.errors.front();
}

TEST(MeshRepair, SeveralPiecesAndNonManifoldEdgesAreErrors) {
  TriMesh two = make_cube(1.0);
  TriMesh second = make_box({2, 0, 0}, {3, 1, 1});
  const auto off = static_cast<std::int32_t>(two.vertices.size());
  two.vertices.insert(two.vertices.end(), second.vertices.begin(), second.vertices.end());
  for (Triangle t : second.triangles) two.triangles.push_back({t[0] + off, t[1] + off, t[2] + off});
  const RepairedMesh r = repair_grain_mesh(two);
  ASSERT_FALSE(r.report.ok());
  EXPECT_EQ(r.report.components, 2);

  TriMesh fin = make_cube(1.0);
  fin.vertices.push_back({0.5, 0.5, 3.0});  // a fin on an edge of the cube: three triangles on it
  const Triangle e = fin.triangles[0];
  fin.triangles.push_back({e[0], e[1], static_cast<std::int32_t>(fin.vertices.size() - 1)});
  const RepairedMesh nm = repair_grain_mesh(fin);
  ASSERT_FALSE(nm.report.ok());
  EXPECT_NE(nm.report.errors.front().find("non-manifold"), std::string::npos) << nm.report.errors.front();
}

TEST(MeshRepair, BadInputIsReportedNotThrown) {
  EXPECT_FALSE(repair_grain_mesh(TriMesh{}).report.ok());
  TriMesh bad = make_cube(1.0);
  bad.triangles[0][0] = 99;
  EXPECT_FALSE(repair_grain_mesh(bad).report.ok());
  RepairOptions small;
  small.max_triangles = 4;
  EXPECT_FALSE(repair_grain_mesh(make_cube(1.0), small).report.ok());
}

}  // namespace
}  // namespace vitrify
