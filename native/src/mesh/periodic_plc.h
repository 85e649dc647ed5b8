// The PLC of a periodic element (private to the mesh stage; element_plc calls it).
//
// Opposite faces of a periodic element must carry the same triangles, node for node,
// so that a finite element solution can be made periodic by tying each node to its
// copy. The mesher (TetGen 1.5) only guarantees that with its 'Y' switch, under which
// it puts no Steiner point on the box faces and the segments on them, merges no
// facets, and inserts none next to a surface triangle whose diametral sphere the
// point would encroach (docs/packing.md, periodic elements). So this PLC is refined
// by itself, to about `spacing`:
//  - each planar part of a grain's surface (its triangles coplanar to rounding, as a
//    convex grain's faces and their clipped pieces are) is triangulated afresh, a
//    constrained Delaunay triangulation of its outline with the outline's edges split
//    to at most `spacing` and grid points inside; the surface does not move;
//  - each pair of opposite box faces is triangulated once, from the union of the
//    points both carry (on the faces and on each class of four parallel edges) and
//    the grains' cap outlines of both, with grid points clear of the outlines, and
//    the triangles are used on both faces.
#pragma once

#include "mesh/plc.h"

namespace vitrify {

// grain_spacing > 0: the grains' surfaces at most that fine instead (the edge of an
// equilateral triangle of mesh.max_grain_face_area).
Plc periodic_element_plc(const Element& element, double spacing, double grain_spacing = 0.0);

}  // namespace vitrify
