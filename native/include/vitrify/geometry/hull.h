// Convex hulls by Quickhull (Barber, Dobkin & Huhdanpaa 1996, the paper's ref. [1]),
// through the reentrant qhull library (libqhull_r) so it is safe to call from threads.
#pragma once

#include <vector>

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

// Triangulated convex hull of `points`, outward oriented, with only the hull's
// vertices kept (renumbered), as exact copies of the input points in the input's
// order (callers find their input indices by one walk). Throws std::invalid_argument if the points are fewer
// than four or (nearly) coplanar.
TriMesh convex_hull(const std::vector<Vec3>& points);

}  // namespace vitrify
