// The regions of the element's tetrahedral mesh mapped back to grains and checked
// against the element (private to the mesh stage).
#pragma once

#include "vitrify/element.h"
#include "vitrify/tetmesh.h"

namespace vitrify {

// TetGen gives a region without a seed the next free attribute. Such a region is a
// pore pocket closed off by a non-convex grain and a box face, or a piece of a grain
// whose seed went to another piece (two pieces of a cut grain that touch at a vertex
// are one piece for element_plc). Sets the `grain` of such tets to the grain that
// contains the region, or -1 (pore).
void label_unseeded_regions(TetMesh& mesh, const Element& element);

// Checks that the region attributes are exactly one per grain in the box plus the
// pore space and that each grain region has its clipped grain's volume (to
// kGrainRegionTolerance); sets mesh.grain_region_error. Throws MeshingError.
void check_grain_regions(TetMesh& mesh, const Element& element);

}  // namespace vitrify
