// Cutting closed meshes by planes and capping the cut, the geometric core of the
// box cut (paper section 2: "cutting out the contents of a bounding box") and of the
// grain randomization (cut-off corners and edges).
#pragma once

#include <cstdint>
#include <vector>

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

// Half-space {x : dot(normal, x) <= offset}; `normal` need not be unit length.
struct Plane {
  Vec3 normal{};
  double offset = 0.0;
  double signed_distance(const Vec3& p) const { return (dot(normal, p) - offset) / norm(normal); }
};

struct ClipResult {
  TriMesh mesh;       // closed and capped; empty if nothing is kept
  bool cut = false;   // the plane crossed or touched the mesh (within snap)
  // One tag per triangle of `mesh`: triangles cut from an input triangle keep its
  // tag (-1 when no tags were given), cap triangles get the cap tag.
  std::vector<std::int32_t> tags;
};

// Box faces as cap tags of clip_mesh_to_box (-1: the grain's own surface).
enum BoxFace : std::int32_t { kXMin = 0, kXMax = 1, kYMin = 2, kYMax = 3, kZMin = 4, kZMax = 5 };

// Keep the part of the closed, outward mesh inside the half-space and close it
// with a cap in the plane. Vertices within `snap` (absolute length, at least 1e-6 of
// the mesh's bounding-box diagonal) of the plane are moved onto it, so that no
// sliver thinner than `snap` is created. The cap is the
// triangulation of the closed boundary loops left by the cut; loops nested inside
// others (a cap with holes, possible only for non-convex meshes) are joined to the
// loop around them by a bridge edge first.
ClipResult clip_mesh(const TriMesh& mesh, const Plane& plane, double snap = 0.0,
                     const std::vector<std::int32_t>* tags = nullptr, std::int32_t cap_tag = 0);

// The part of the mesh inside an axis-aligned box, capped on each box face; cap
// triangles are tagged with their BoxFace, the rest -1.
// With recap_caps, a mesh cut by two or more faces gets each cap triangulated again
// from its final outline (the box cut does this for non-convex grains, whose
// ear-clipped caps the later planes would cut into slivers).
ClipResult clip_mesh_to_box(const TriMesh& mesh, const Aabb& box, double snap = 0.0, bool recap_caps = false);

// A posed grain cut at the box as the element cuts it: a convex grain exactly; a
// non-convex (CT) grain, which touches a face with many vertices at sub-micrometre
// distances, with vertices within 0.2 % of `size` of a face moved onto it (TetGen 1.5
// cannot recover the facets of hair-thin features at the box edges: false "two
// segments intersect", then a crash) and its caps re-triangulated. Throws
// std::runtime_error where a cut loop cannot be capped.
ClipResult clip_grain_to_box(const TriMesh& posed, const Aabb& box, bool convex, double size);

// Volume of mesh-inside-box, with a fast path for meshes wholly inside; used in the packer's
// inner loop. Same value as signed_volume(clip_mesh_to_box(...).mesh).
double volume_inside_box(const TriMesh& mesh, const Aabb& box);

}  // namespace vitrify
