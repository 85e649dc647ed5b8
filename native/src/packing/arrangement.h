// The mutable state of a grain arrangement during packing (private to the packer):
// poses plus the world-space data the constraint checks need.
#pragma once

#include <vector>

#include "geometry/mesh_collision.h"
#include "geometry/spatial_grid.h"
#include "vitrify/grains.h"
#include "vitrify/packing.h"

namespace vitrify {

class Arrangement {
 public:
  Arrangement(const std::vector<Grain>& grains, const PackingParams& params);

  static double max_radius(const std::vector<Grain>& grains);

  // A trial placement of one grain.
  struct Candidate {
    Pose pose;
    std::vector<Vec3> world;  // vertices
    Vec3 center;              // bounding-sphere centre
  };
  void make_candidate(std::size_t i, const Pose& pose, Candidate& c) const;

  void place(std::size_t i, const Pose& pose);  // initial placement
  void commit(std::size_t i, Candidate& c, double volume_inside);

  // At least min_gap from every other grain. GJK on the vertices decides for convex
  // pairs; it also proves separation of any pair whose hulls keep the gap. The other
  // pairs with a non-convex grain are decided triangle by triangle (mesh_collision.h).
  bool separated(std::size_t i, const Candidate& c) const;
  // Along each axis the grain's extent ends at least min_gap away from both box
  // face planes, on either side: it is clear of a face or crosses it by at least the
  // gap; and every grain triangle a face plane cuts meets it at 10 degrees or more.
  // No grain then ends in a sliver gap against a box face, no piece of a grain cut
  // by a face is thinner than the gap, and no grazing cut leaves a needle wedge.
  // A non-convex grain can also touch a face plane with a local bump or dent away
  // from its extent: no vertex within min_gap of a face plane may be a local
  // extreme of its coordinate across the plane (TetGen would refine without end in
  // the sliver, or fail on a vertex snapped onto the face), and no vertex may lie
  // within min_gap / 20 of a face plane (cap edges of nanometres, on which TetGen's
  // triangulation of the box face fails).
  bool clear_of_faces(std::size_t i, const Candidate& c) const;
  // The straight motion from the current pose to `c` (translation and rotation
  // interpolated) stays collision-free: intermediate poses are checked so that no
  // surface point moves more than min_gap between checks; with every check at least
  // min_gap apart, no two surfaces come closer than min_gap / 2 on the way.
  bool path_separated(std::size_t i, const Candidate& c, const Vec3& axis, double angle, Candidate& scratch) const;

  double volume_in_box(std::size_t i, const Candidate& c) const;

  double total_inside() const;
  double inside(std::size_t i) const { return inside_[i]; }
  const Pose& pose(std::size_t i) const { return poses_[i]; }
  const std::vector<Vec3>& world(std::size_t i) const { return world_[i]; }
  const std::vector<Pose>& poses() const { return poses_; }

 private:
  const std::vector<Grain>& grains_;
  const PackingParams& params_;
  bool pair_separated(std::size_t i, const Candidate& c, std::size_t j) const;
  SpatialGrid grid_;
  std::vector<SphereTree> trees_;  // per grain, only when some grain is non-convex
  // Per non-convex grain: vertex neighbours (CSR), for clear_of_faces' bump test.
  std::vector<std::vector<std::int32_t>> ring_start_, ring_;
  std::vector<Pose> poses_;
  std::vector<std::vector<Vec3>> world_;
  std::vector<Vec3> center_;
  std::vector<double> inside_;
};

}  // namespace vitrify
