// Distance between convex polytopes given by their vertices, by the GJK algorithm
// (Gilbert, Johnson & Keerthi 1988) with the signed-volumes sub-algorithm of
// Montanari, Petrinic & Barbieri (2017) for the closest point of the simplex. The packer only
// needs to decide "distance >= gap", so `separated_by` stops as soon as a lower bound
// proves the gap or an upper bound refutes it: usually after two or three iterations.
#pragma once

#include <cstddef>
#include <vector>

#include "vitrify/geometry/vec.h"

namespace vitrify {

struct ConvexDistance {
  double distance = 0.0;  // 0 when the polytopes intersect
  Vec3 point_a{};         // closest points (meaningful when distance > 0)
  Vec3 point_b{};
  int iterations = 0;
};

// Euclidean distance between conv(a[0..na)) and conv(b[0..nb)).
ConvexDistance convex_distance(const Vec3* a, std::size_t na, const Vec3* b, std::size_t nb);

// True iff the distance between the hulls is >= gap (gap >= 0). For gap == 0 this
// is a pure non-overlap test (touching counts as separated).
bool separated_by(const Vec3* a, std::size_t na, const Vec3* b, std::size_t nb, double gap);

inline ConvexDistance convex_distance(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  return convex_distance(a.data(), a.size(), b.data(), b.size());
}
inline bool separated_by(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double gap) {
  return separated_by(a.data(), a.size(), b.data(), b.size(), gap);
}

}  // namespace vitrify
