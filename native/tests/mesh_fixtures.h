// Shared test fixtures: the small meshes of mesh_shapes.h, grains and mesh options
// for the stage tests, the mesh-validity assertion every geometry test uses (closed,
// manifold, oriented, positive volume, no self-intersection) and the names of the
// checks a mesh fails.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "mesh_shapes.h"
#include "vitrify/geometry/mesh_validity.h"
#include "vitrify/geometry/trimesh.h"
#include "vitrify/grains.h"
#include "vitrify/tetmesh.h"

namespace vitrify::testing {

// A cube grain of edge a centred on its local origin (its bounding sphere and sieve
// size in closed form).
inline Grain cube_grain(int id, double a) {
  Grain g;
  g.id = id;
  g.mesh = make_box({-a / 2, -a / 2, -a / 2}, {a / 2, a / 2, a / 2});
  g.volume = a * a * a;
  g.size = a;
  g.bounding_sphere = {{0, 0, 0}, a * std::sqrt(3.0) / 2};
  return g;
}

// Mesh options for the test's worker (VITRIFY_TETGEN_WORKER, set by CMake).
inline MeshOptions mesh_options(double max_tet_volume = 1.0) {
  MeshOptions o;
  o.max_tet_volume = max_tet_volume;
  o.worker = VITRIFY_TETGEN_WORKER;
  return o;
}

// The checks of check_mesh that fail, by field name in declaration order ("" when
// none): a test of one failure mode states the failing check and, by leaving them
// out, that every other check passes.
inline std::string failed_checks(const MeshValidity& v) {
  std::string out;
  auto add = [&](bool ok, const char* name) {
    if (!ok) out += (out.empty() ? "" : " ") + std::string(name);
  };
  add(v.closed, "closed");
  add(v.manifold, "manifold");
  add(v.consistently_oriented, "consistently_oriented");
  add(v.outward, "outward");
  add(v.no_degenerate_triangles, "no_degenerate_triangles");
  add(v.self_intersection_free, "self_intersection_free");
  return out;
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
