// The mesh stage: the element's PLC, TetGen in the worker process, and the regions
// mapped back to grains and checked.
#include "vitrify/tetmesh.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "mesh/plc.h"
#include "mesh/regions.h"
#include "mesh/worker_process.h"

namespace vitrify {

double TetMesh::volume(std::size_t t) const {
  const auto& q = tets[t];
  const Vec3& a = points[static_cast<std::size_t>(q[0])];
  return std::abs(dot(points[static_cast<std::size_t>(q[1])] - a,
                      cross(points[static_cast<std::size_t>(q[2])] - a, points[static_cast<std::size_t>(q[3])] - a))) /
         6.0;
}

Vec3 TetMesh::centroid(std::size_t t) const {
  const auto& q = tets[t];
  return (points[static_cast<std::size_t>(q[0])] + points[static_cast<std::size_t>(q[1])] +
          points[static_cast<std::size_t>(q[2])] + points[static_cast<std::size_t>(q[3])]) *
         0.25;
}

namespace {

constexpr double kPeriodicSpacing = 0.7;

// A periodic element's mesh: every node on a box face has its copy (the same in-plane
// coordinates, exactly) on the opposite face. The PLC is built so and TetGen's 'Y'
// keeps the faces; this checks the result.
void check_periodic_faces(const TetMesh& mesh, const Aabb& box) {
  for (std::size_t n = 0; n < 3; ++n) {
    const std::size_t a = (n + 1) % 3, b = (n + 2) % 3;
    std::vector<std::pair<double, double>> low, high;
    for (const Vec3& p : mesh.points) {
      if (p[n] == box.lo[n]) low.emplace_back(p[a], p[b]);
      else if (p[n] == box.hi[n]) high.emplace_back(p[a], p[b]);
    }
    std::sort(low.begin(), low.end());
    std::sort(high.begin(), high.end());
    if (low != high)
      throw MeshingError(std::string("the periodic element's mesh has unmatched nodes on its faces ") + "xyz"[n] +
                         " = min and max (" + std::to_string(low.size()) + " and " + std::to_string(high.size()) + ")");
  }
}

}  // namespace

TetMesh mesh_element(const Element& element, const MeshOptions& options, const ProgressCallback& progress) {
  // A periodic element's surfaces are refined to 0.7 of the edge of a regular
  // tetrahedron of the largest volume, (6 sqrt(2) V)^(1/3), since the mesher keeps them
  // and cannot refine next to a surface triangle much larger than its tetrahedra
  // (measured, octahedra at 40 %: tetrahedra above the bound hold 24 % of the volume
  // at 1.0, 11 % at 0.7, 9 % at 0.5, where the worst 1 % get flatter: docs/packing.md).
  const double spacing =
      element.periodic ? kPeriodicSpacing * std::cbrt(6.0 * std::sqrt(2.0) * options.max_tet_volume) : 0.0;
  // mesh.max_grain_face_area: the side of an equilateral triangle of that area.
  const double grain_spacing =
      element.periodic && options.max_grain_face_area > 0 ? std::sqrt(4.0 * options.max_grain_face_area / std::sqrt(3.0)) : 0.0;
  TetMesh mesh = tetrahedralize(element_plc(element, spacing, grain_spacing), options, progress);
  if (element.periodic) check_periodic_faces(mesh, element.box);
  label_unseeded_regions(mesh, element);
  check_grain_regions(mesh, element);
  return mesh;
}

}  // namespace vitrify
