// Region attributes of the tetrahedral mesh mapped back to grain ids, and the
// regions checked against the element's grains.
#include "mesh/regions.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <string>

#include "vitrify/geometry/distance.h"

namespace vitrify {

void label_unseeded_regions(TetMesh& mesh, const Element& element) {
  // A region lies wholly inside one grain or outside all, so the centre of its
  // largest tetrahedron says which: the grain whose winding number there is 1, else
  // pore. check_grain_regions still holds every grain region to its clipped volume.
  std::int32_t max_id = -1;
  for (const ElementGrain& g : element.grains) max_id = std::max(max_id, g.id);
  std::map<std::int32_t, std::size_t> largest;  // unseeded attribute -> its largest tetrahedron
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    const std::int32_t a = mesh.grain[t];
    if (a <= max_id) continue;
    auto it = largest.find(a);
    if (it == largest.end()) largest.emplace(a, t);
    else if (mesh.volume(t) > mesh.volume(it->second)) it->second = t;
  }
  std::map<std::int32_t, std::int32_t> label;
  for (const auto& [a, t] : largest) {
    const Vec3 c = mesh.centroid(t);
    std::int32_t owner = -1;
    for (const ElementGrain& g : element.grains) {
      Vec3 lo = g.mesh.vertices.front(), hi = lo;
      for (const Vec3& v : g.mesh.vertices) {
        lo = cwise_min(lo, v);
        hi = cwise_max(hi, v);
      }
      if (c.x < lo.x || c.y < lo.y || c.z < lo.z || c.x > hi.x || c.y > hi.y || c.z > hi.z) continue;
      if (winding_number(g.mesh, c) > 0.5) {
        owner = g.id;
        break;
      }
    }
    label[a] = owner;
  }
  for (std::int32_t& g : mesh.grain)
    if (g > max_id) g = label[g];
}

void check_grain_regions(TetMesh& mesh, const Element& element) {
  // The region attributes must be exactly one per grain in the box plus the pore
  // space, and each grain region must have its grain's volume: a seed outside its
  // grain, or a leaking region, would break one of the two.
  std::map<std::int32_t, double> volume;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) volume[mesh.grain[t]] += mesh.volume(t);
  std::set<std::int32_t> expected{-1};
  for (const ElementGrain& g : element.grains) expected.insert(g.id);
  std::set<std::int32_t> found;
  for (const auto& entry : volume) found.insert(entry.first);
  if (found != expected)
    throw MeshingError("tetrahedral mesh regions do not match the grains: " + std::to_string(found.size()) +
                       " region attributes for " + std::to_string(expected.size()) + " expected");
  for (const ElementGrain& g : element.grains) {
    const double v = volume[g.id], error = std::abs(v - g.volume) / g.volume;
    if (!(error <= kGrainRegionTolerance))
      throw MeshingError("tetrahedral mesh region of grain " + std::to_string(g.id) + " has volume " +
                         std::to_string(v) + " instead of " + std::to_string(g.volume));
    mesh.grain_region_error = std::max(mesh.grain_region_error, error);
  }
}

}  // namespace vitrify
