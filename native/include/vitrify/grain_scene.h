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

#include "vitrify/trimesh.h"
#include "vitrify/vec.h"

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
