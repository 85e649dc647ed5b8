#include "mesh/box_face.h"

#include <algorithm>

namespace vitrify {

std::vector<std::int32_t> box_edge_points(const BoxSurfacePoints& surface, const std::vector<Vec3>& points,
                                          std::size_t along, const Vec3& on_line) {
  const std::size_t a1 = (along + 1) % 3, a2 = (along + 2) % 3;
  std::vector<std::pair<double, std::int32_t>> on_edge;
  for (const auto& entry : surface) {
    const Vec3& p = points[static_cast<std::size_t>(entry.second)];
    if (p[a1] == on_line[a1] && p[a2] == on_line[a2]) on_edge.emplace_back(p[along], entry.second);
  }
  std::sort(on_edge.begin(), on_edge.end());
  std::vector<std::int32_t> ids;
  for (const auto& pr : on_edge) ids.push_back(pr.second);
  return ids;
}

std::vector<std::int32_t> box_face_ring(const BoxSurfacePoints& surface, const std::vector<Vec3>& points,
                                        const Vec3& lo, const Vec3& hi, std::size_t n, double plane) {
  const std::size_t a = (n + 1) % 3, b = (n + 2) % 3;
  Vec3 p;
  p[n] = plane;
  p[b] = lo[b];
  std::vector<std::int32_t> e0 = box_edge_points(surface, points, a, p);
  p[a] = hi[a];
  std::vector<std::int32_t> e1 = box_edge_points(surface, points, b, p);
  p[b] = hi[b];
  std::vector<std::int32_t> e2 = box_edge_points(surface, points, a, p);
  p[a] = lo[a];
  std::vector<std::int32_t> e3 = box_edge_points(surface, points, b, p);
  std::reverse(e2.begin(), e2.end());
  std::reverse(e3.begin(), e3.end());
  std::vector<std::int32_t> ring;
  for (const auto* edge : {&e0, &e1, &e2, &e3}) ring.insert(ring.end(), edge->begin(), edge->end() - 1);
  return ring;
}

}  // namespace vitrify
