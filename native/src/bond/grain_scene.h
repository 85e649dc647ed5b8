// Geometric queries the bond stage asks of the grains (paper, section 3.3): where
// the bond bridge axis leaves a grain (eqs. 3-4), and how large a circle in the
// plane perpendicular to the axis can be without crossing the grain's faces or edges
// (eqs. 5-12). GrainScene answers them with Embree (one BVH over all grains, built
// once; queries are thread-safe); the *_plain functions are the paper's loops over
// the faces of one grain, kept as the reference the tests and the benchmark compare
// against.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

struct AxisHit {
  bool hit = false;
  Vec3 point{};       // x_i
  std::int32_t triangle = -1;
};

// Eqs. 3-4: the point where the segment from c_i toward c_j leaves grain i: the
// triangle with nonnegative u, v, w (the axis passes to the left of its three
// edges), tested only where the axis direction and the face normal point the same
// way. Returns the crossing nearest c_i.
AxisHit axis_exit_plain(const TriMesh& grain, const Vec3& ci, const Vec3& cj);

// One crossing of a segment p -> q with a grain's surface: s in [0, 1] along the
// segment, leaving when the segment goes from inside to outside there (the face
// normal and p -> q point the same way). A non-convex grain can be left and
// re-entered several times; eqs. 3-4 then need the right one (bridges.cpp).
struct AxisCrossing {
  double s = 0.0;
  bool leaving = false;
  Vec3 point{};
  std::int32_t triangle = -1;
};

// Every crossing of the segment with the grain (eq. 3's test for both orientations),
// sorted by s, then by triangle. A segment through an edge or a vertex may list the
// crossing once per triangle there; consumers must not rely on parity.
std::vector<AxisCrossing> axis_crossings_plain(const TriMesh& grain, const Vec3& p, const Vec3& q);

// Eqs. 6-12: the largest radius of a circle centred at c in the plane with unit
// normal n that crosses no edge (eqs. 7-8) and no face (eqs. 9-12) of the grain;
// at most r_max.
double circle_clearance_plain(const TriMesh& grain, const Vec3& c, const Vec3& n, double r_max);

class GrainScene {
 public:
  // The grains in world coordinates; grain k is geometry k.
  explicit GrainScene(const std::vector<TriMesh>& grains);
  ~GrainScene();
  GrainScene(const GrainScene&) = delete;
  GrainScene& operator=(const GrainScene&) = delete;

  // As axis_exit_plain: an Embree ray from c_i toward c_j that accepts only grain
  // k's triangles; the hit point is then computed in double by eq. 4 on the hit
  // triangle.
  AxisHit axis_exit(std::size_t k, const Vec3& ci, const Vec3& cj) const;
  // As axis_crossings_plain, from one Embree ray that records every hit on grain k.
  std::vector<AxisCrossing> axis_crossings(std::size_t k, const Vec3& p, const Vec3& q) const;
  // As circle_clearance_plain: an Embree point query around c that visits only the
  // triangles of grain k near c, shrinking its radius with each crossing found.
  double circle_clearance(std::size_t k, const Vec3& c, const Vec3& n, double r_max) const;

  // True if the segment from p to q crosses a grain other than grains a and b (an
  // Embree occlusion ray that ignores those two).
  bool segment_blocked(std::size_t a, std::size_t b, const Vec3& p, const Vec3& q) const;

  const TriMesh& grain(std::size_t k) const { return grains_[k]; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const std::vector<TriMesh>& grains_;
};

}  // namespace vitrify
