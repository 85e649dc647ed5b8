// The mesh stage: the element's PLC, TetGen in the worker process, and the regions
// mapped back to grains and checked.
#include "vitrify/tetmesh.h"

#include <cmath>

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

TetMesh mesh_element(const Element& element, const MeshOptions& options, const ProgressCallback& progress) {
  TetMesh mesh = tetrahedralize(element_plc(element), options, progress);
  label_unseeded_regions(mesh, element);
  check_grain_regions(mesh, element);
  return mesh;
}

}  // namespace vitrify
