// Shape measures of grains: mean width and sieve size (docs/grains.md).
#pragma once

#include <vector>

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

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

}  // namespace vitrify
