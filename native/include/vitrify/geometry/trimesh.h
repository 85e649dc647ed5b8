// Closed triangle meshes: the representation of grains in every stage.
// Mass properties follow the divergence theorem (exact for the polyhedron the
// triangles bound); validity checks are what TetGen and the bond stage rely on.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "vitrify/geometry/vec.h"

namespace vitrify {

using Triangle = std::array<std::int32_t, 3>;

struct TriMesh {
  std::vector<Vec3> vertices;
  std::vector<Triangle> triangles;  // counter-clockwise seen from outside

  std::size_t num_vertices() const { return vertices.size(); }
  std::size_t num_triangles() const { return triangles.size(); }
  Aabb bounds() const;
  // Returns a copy with every vertex mapped by `pose`.
  TriMesh transformed(const Pose& pose) const;
  void translate(const Vec3& d);
  void scale(double s);
};

// Volume, centroid and inertia of the solid bounded by a closed, outward-oriented
// mesh with unit density (Eberly, "Polyhedral Mass Properties", 2002).
struct MassProperties {
  double volume = 0.0;
  Vec3 centroid{};
  // Inertia tensor about the centroid (unit density), in the mesh's frame.
  Mat3 inertia = Mat3::zero();
};
MassProperties mass_properties(const TriMesh& mesh);
double signed_volume(const TriMesh& mesh);
double surface_area(const TriMesh& mesh);

// Mean width (mean caliper diameter) of a convex polyhedron:
//   b = 1/(4 pi) * sum_e l_e * psi_e,
// psi_e the exterior dihedral angle of edge e (0 across coplanar triangles, so a
// triangulated mesh gives the same value as its polygonal faces). Requires a closed,
// convex mesh.
double mean_width(const TriMesh& mesh);

// Sieve size of the convex hull of `points`: the side of the smallest square
// opening it passes through, i.e. the minimum over orthonormal pairs (e1, e2) of
// max(width(e1), width(e2)). This is how abrasive grain sizes are graded (FEPA /
// ISO 6106 sieve apertures) and is Vitrify's grain size (docs/grains.md). Computed
// by a global search over directions and in-plane angles with local refinement;
// accurate to about 1e-6 relative.
double sieve_size(const std::vector<Vec3>& points);
// Same for a closed convex mesh; its edges seed the search, which is faster.
double sieve_size(const TriMesh& convex);

// Width of the point set along the unit direction e.
double width_along(const std::vector<Vec3>& points, const Vec3& e);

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

// The pieces of a mesh not joined by shared vertices (a non-convex grain cut by the
// box can leave several), each with its own vertices, in a deterministic order.
std::vector<TriMesh> connected_pieces(const TriMesh& mesh);

// Merge vertices closer than `tolerance` and drop triangles that become degenerate.
TriMesh weld_vertices(const TriMesh& mesh, double tolerance);

}  // namespace vitrify
