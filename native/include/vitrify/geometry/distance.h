// Exact-in-floating-point primitives on triangles and segments. They serve two
// purposes: the self-intersection check of meshes, and an independent reference
// (triangle-by-triangle) against which the packer's GJK collision code is tested.
#pragma once

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c);

// Squared distance between segments [p1,q1] and [p2,q2] (Ericson 5.1.9), robust for
// degenerate (zero-length) and parallel segments.
double segment_segment_distance2(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2);

// True when the closed triangles share at least one point (including touching and
// coplanar overlap).
bool triangles_intersect(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0,
                         const Vec3& b1, const Vec3& b2);

// Euclidean distance between two closed triangles; 0 when they intersect.
double triangle_triangle_distance(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0,
                                  const Vec3& b1, const Vec3& b2);

// triangle_triangle_distance(a, b) < gap, answered without the distance for most
// pairs: two cheap tests that can only prove the triangles at least gap apart (their
// bounding boxes gap apart; or one triangle wholly beyond gap on one side of the
// other's plane) settle far pairs; the others get the exact distance. The packer's
// collision test of non-convex grains spends its time here (docs/ct.md).
bool triangles_closer_than(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0, const Vec3& b1,
                           const Vec3& b2, double gap);

// Minimum distance between the surfaces of two meshes by brute force over all
// triangle pairs (with a bounding-box cull). O(n*m): a reference for tests, not
// for the packer.
double mesh_surface_distance(const TriMesh& a, const TriMesh& b);

// Generalised winding number of a closed mesh around p (1 inside, 0 outside for an
// outward mesh), by the solid-angle sum of van Oosterom & Strackee.
double winding_number(const TriMesh& mesh, const Vec3& p);

// A point well inside a closed, outward-oriented mesh, convex or not: the centroid
// when it is inside (winding number), else the middle of the longest inward chord
// from the centre of one of the largest triangles. TetGen's region seeds need one
// (the centroid of a bent grain can lie outside it). Throws if none is found.
Vec3 interior_point(const TriMesh& mesh);

}  // namespace vitrify
