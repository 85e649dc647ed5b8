// Mesh decimation to a face budget by quadric error (Garland-Heckbert), with
// OpenMesh's Decimater and its quadric module: the family of the paper's reference
// [13] (Kobbelt et al.), which section 2 uses to reduce marching-cubes grains.
#pragma once

#include <cstddef>

#include "vitrify/geometry/trimesh.h"

namespace vitrify {

struct DecimateOptions {
  std::size_t target_faces = 1000;
  // Collapses that turn a face normal by more than this are refused: they fold the
  // surface and make self-intersections.
  double max_normal_deviation_deg = 60.0;
};

// Decimates a closed, 2-manifold triangle mesh. The result stays closed and
// 2-manifold (OpenMesh only performs legal collapses); callers check it for
// self-intersections (check_mesh) and retry with a larger budget if needed.
TriMesh decimate(const TriMesh& mesh, const DecimateOptions& options);

}  // namespace vitrify
