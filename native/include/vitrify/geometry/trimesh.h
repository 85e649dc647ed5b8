// Closed triangle meshes: the representation of grains in every stage.
// Mass properties follow the divergence theorem (exact for the polyhedron the
// triangles bound). Shape measures are in shape_measures.h, validity checks in
// mesh_validity.h.
#pragma once

#include <array>
#include <cstdint>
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

// The pieces of a mesh not joined by shared vertices (a non-convex grain cut by the
// box can leave several), each with its own vertices, in a deterministic order.
std::vector<TriMesh> connected_pieces(const TriMesh& mesh);

}  // namespace vitrify
