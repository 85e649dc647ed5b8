// Validity of closed triangle meshes: what TetGen and the bond stage rely on.
#pragma once

#include <string>
#include <vector>

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

// Result of the validity checks. `ok()` is what downstream stages require.
struct MeshValidity {
  bool closed = false;            // every edge has exactly two incident triangles
  bool manifold = false;          // edges shared by two triangles, single fan per vertex
  bool consistently_oriented = false;  // each edge used once in each direction
  bool outward = false;           // positive enclosed volume
  bool no_degenerate_triangles = false;
  bool self_intersection_free = false;
  std::vector<std::string> problems;  // human-readable reasons, empty when ok()

  bool ok() const {
    return closed && manifold && consistently_oriented && outward && no_degenerate_triangles &&
           self_intersection_free;
  }
};

// Full check. `area_tolerance` is relative to the squared bounding-box diagonal.
MeshValidity check_mesh(const TriMesh& mesh, double area_tolerance = 1e-14);

// Merge vertices closer than `tolerance` and drop triangles that become degenerate.
TriMesh weld_vertices(const TriMesh& mesh, double tolerance);

}  // namespace vitrify
