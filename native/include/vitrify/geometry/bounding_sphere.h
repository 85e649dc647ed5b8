// Smallest enclosing sphere of a point set by Welzl's move-to-front algorithm in the
// formulation of Gaertner ("Fast and robust smallest enclosing balls", 1999, the
// paper's ref. [10]). Exact up to floating point; the returned radius is the largest
// distance(p, center) over the input, so every point is contained by construction.
#pragma once

#include <vector>

#include "vitrify/geometry/vec.h"

namespace vitrify {

struct Sphere {
  Vec3 center{};
  double radius = 0.0;
};

Sphere min_enclosing_sphere(const std::vector<Vec3>& points);

// Smallest sphere through the given 1-4 points with all of them on its boundary
// (the circumsphere of their affine hull). Returns false if the points are
// affinely dependent.
bool circumsphere(const Vec3* points, int count, Sphere& out);

}  // namespace vitrify
