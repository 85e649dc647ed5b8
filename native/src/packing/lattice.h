// Hexagonal close packing of equal spheres (paper, section 2 and Fig. 3): the
// packer's initial arrangement (private to the packer).
#pragma once

#include <vector>

#include "vitrify/geometry/vec.h"

namespace vitrify {

// `count` sites of a hexagonal close packing (ABAB stacking along z) of spheres of
// `radius`, centred on their centroid. With plane_axis = -1 they are the sites
// nearest the origin in the box-shaped metric max_k |x_k| / extent_k, a block shaped
// like the element (Fig. 3). With plane_axis = 0, 1 or 2 they are the sites over
// the element's footprint (in-plane |x_m| <= extent_m / 2), nearest the plane
// x_axis = 0 first: the arrangement for compaction toward that plane. Ties are
// broken deterministically.
std::vector<Vec3> hcp_sites(int count, double radius, const Vec3& extent, int plane_axis = -1);

// All HCP sites with centres inside `region` (for density checks).
std::vector<Vec3> hcp_sites_in(const Aabb& region, double radius);

}  // namespace vitrify
