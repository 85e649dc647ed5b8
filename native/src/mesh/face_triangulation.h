// Triangulation of a box face for the mesher (private to mesh/plc.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace vitrify {

struct Point2 {
  double x = 0, y = 0;
};

// A constrained Delaunay triangulation of a planar straight-line graph: `points`
// (global ids `ids`), and constraint edges given as index pairs into `points`. The
// convex hull of the points is the region triangulated (a box face: its outline with
// every point on its edges, plus the caps of the grains cut there). Exact predicates
// (CGAL); throws std::runtime_error naming `what` if two constraints cross or a point
// lies inside a constraint, which a valid element never has. Triangles are returned as
// global ids, counter-clockwise in (x, y).
std::vector<std::array<std::int32_t, 3>> triangulate_face(const std::vector<Point2>& points,
                                                          const std::vector<std::int32_t>& ids,
                                                          const std::vector<std::pair<std::int32_t, std::int32_t>>& constraints,
                                                          const std::string& what);

// As triangulate_face, but only the triangles inside the region the constraints
// enclose (nesting depth odd from the outside): a planar polygon, possibly with
// holes, whose points may include points inside it.
std::vector<std::array<std::int32_t, 3>> triangulate_region(const std::vector<Point2>& points,
                                                            const std::vector<std::int32_t>& ids,
                                                            const std::vector<std::pair<std::int32_t, std::int32_t>>& constraints,
                                                            const std::string& what);

}  // namespace vitrify
