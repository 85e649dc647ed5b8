// Bounded convex polytopes as lists of convex planar faces: clipping by half-spaces,
// volume and the area of a convex polygon clipped the same way. The exact volume of
// the bond solid (bond/solid.cpp) is assembled from intersections of such pieces;
// everything here is closed-form (no sampling, no mesh).
#pragma once

#include <cstdint>
#include <vector>

#include "vitrify/geometry/clip.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

struct ConvexPolytope {
  // Shared vertices, and each face a convex polygon of vertex indices,
  // counter-clockwise seen from outside. A clip computes each vertex's distance to
  // the plane once and each cut edge's new point once, for both faces of the edge.
  std::vector<Vec3> vertices;
  std::vector<std::vector<std::int32_t>> faces;

  bool empty() const { return faces.size() < 4; }
  double volume() const;
  Aabb bounds() const;
  // The half-spaces whose intersection is the polytope, one per face.
  std::vector<Plane> planes() const;
  // True if p lies inside every face plane (within tol, absolute length).
  bool contains(const Vec3& p, double tol = 0.0) const;
  // Face k's corners.
  std::vector<Vec3> face_points(std::size_t k) const;
};

// The convex hull of two parallel, homothetic convex polygons with corresponding
// vertices, both counter-clockwise about the direction from `lower` to `upper`: a
// prismatoid whose lateral faces are the trapezoids (l_k, l_k+1, u_k+1, u_k). A
// frustum of regular N-gons is the case of the bond bridges (eq. 16's rotations of
// eq. 14's profile).
ConvexPolytope prismatoid(const std::vector<Vec3>& lower, const std::vector<Vec3>& upper);

// Vertices this close to a clipping plane (absolute, um) count as on it: the bond's
// attachments have faces in the planes of grain faces, and a coplanar face must
// neither leave a sliver nor an open surface.
constexpr double kClipSnap = 1e-8;

// The part of the polytope in the half-space {x : dot(n, x) <= offset}. Vertices
// within `snap` of the plane count as on it.
ConvexPolytope clip(const ConvexPolytope& p, const Plane& plane, double snap = kClipSnap);
// Clipped by every plane in turn; empty as soon as nothing is left.
ConvexPolytope clip(const ConvexPolytope& p, const std::vector<Plane>& planes, double snap = kClipSnap);

// Sutherland-Hodgman: the part of a convex planar polygon in the half-space.
std::vector<Vec3> clip_polygon(const std::vector<Vec3>& polygon, const Plane& plane, double snap = kClipSnap);
// Area of a planar polygon.
double polygon_area(const std::vector<Vec3>& polygon);

// Volume of the part of a tetrahedron (a, b, c, d) inside the half-spaces, with sign
// of the tetrahedron's orientation (positive when (b - a, c - a, d - a) is right-handed).
double signed_tet_overlap(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const std::vector<Plane>& planes);

}  // namespace vitrify
