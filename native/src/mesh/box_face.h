// Points of a box face for its triangulation (private to the PLC builders: plc.cpp
// for the box cut, periodic_plc.cpp for periodic elements).
#pragma once

#include <cstdint>
#include <map>
#include <tuple>
#include <utility>
#include <vector>

#include "mesh/face_triangulation.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

// The PLC's points on the box surface, by exact position (shared by the grains' caps
// and the faces: a point is one point wherever it is met).
using BoxSurfacePoints = std::map<std::tuple<double, double, double>, std::int32_t>;

// The points of the box edge along axis `along` through `on_line` (the other two
// coordinates), in ascending order along it, both corners included.
std::vector<std::int32_t> box_edge_points(const BoxSurfacePoints& surface, const std::vector<Vec3>& points,
                                          std::size_t along, const Vec3& on_line);

// The outline of the box face normal to axis n at `plane` (box.lo[n] or box.hi[n]):
// every point on its four edges, once, in order c0 -> c1 along a = (n + 1) % 3 (b low),
// c1 -> c2 along b = (n + 2) % 3 (a high), back along a (b high), back along b (a low).
std::vector<std::int32_t> box_face_ring(const BoxSurfacePoints& surface, const std::vector<Vec3>& points,
                                        const Vec3& lo, const Vec3& hi, std::size_t n, double plane);

// A planar graph's points in 2D for triangulate_face / triangulate_region: add(id)
// gives a global point's local index, adding it (projected) the first time.
template <class Project>
class PlanarPoints {
 public:
  PlanarPoints(const std::vector<Vec3>& world, Project project) : world_(world), project_(project) {}
  std::int32_t add(std::int32_t id) {
    auto [it, inserted] = local_.try_emplace(id, static_cast<std::int32_t>(ids.size()));
    if (inserted) {
      points.push_back(project_(world_[static_cast<std::size_t>(id)]));
      ids.push_back(id);
    }
    return it->second;
  }
  std::vector<Point2> points;
  std::vector<std::int32_t> ids;

 private:
  const std::vector<Vec3>& world_;
  Project project_;
  std::map<std::int32_t, std::int32_t> local_;
};

}  // namespace vitrify
