// Stage 4: the tetrahedral mesh of the structure element (paper, sections 2 and 3.6),
// by TetGen. The PLC is the six box faces with the grains' cap polygons embedded in
// them, plus the grains' surfaces; every grain is a region whose attribute is its
// id, and the pore space one more region. Inside the core: the PLC in
// src/mesh/plc.h, the worker process in src/mesh/worker_process.h, the region
// labels and checks in src/mesh/regions.h.
//
// TetGen 1.5 as packaged by Debian frees memory twice on its error path and keeps
// global state (its predicates), so it runs in a separate worker process
// (vitrify-tetgen): a failure there cannot take down the caller, and the same
// process can mesh again.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "vitrify/element.h"
#include "vitrify/geometry/vec.h"
#include "vitrify/progress.h"

namespace vitrify {

struct TetMesh {
  std::vector<Vec3> points;
  std::vector<std::array<std::int32_t, 4>> tets;
  std::vector<std::int32_t> grain;  // per tet: grain id, or -1 in the pore space
  // Per tet: the tet across the face opposite corner k, or -1 on the box boundary.
  std::vector<std::array<std::int32_t, 4>> neighbours;
  // Set by mesh_element: the largest |region volume - clipped volume| / clipped volume
  // over the grains (at most kGrainRegionTolerance, see there).
  double grain_region_error = 0.0;

  double volume(std::size_t t) const;
  Vec3 centroid(std::size_t t) const;
};

// How far a grain's region in the mesh may differ from its clipped volume (relative):
// rounding only. Measured: 1e-14 on the CT element, with the worker's O2/3 (see there).
constexpr double kGrainRegionTolerance = 1e-8;

struct MeshOptions {
  double max_tet_volume = 50.0;  // um^3 ('a' switch)
  // Largest triangle on the grains' surfaces (um^2; 0 = no bound). It sets the size
  // of the cells at the grains, and so the thickness of the cell layers bond growth
  // (Algorithm 2) adds, independently of max_tet_volume (docs/bond.md).
  double max_grain_face_area = 0.0;
  double radius_edge = 2.0;      // quality bound ('q' switch)
  std::string worker;            // path of the vitrify-tetgen executable
  double timeout_s = 1800.0;     // the worker is killed after this long
};

// The mesher failed (invalid PLC, TetGen error or crash, timeout). `what()` says which.
struct MeshingError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Meshes an element: its PLC (element_plc), TetGen in the worker process
// (tetrahedralize), region attributes mapped back to grain ids, and checks that the
// attributes are exactly the expected set (one per grain in the box, plus the pore
// space) and that each grain region's volume equals its clipped grain's volume.
TetMesh mesh_element(const Element& element, const MeshOptions& options, const ProgressCallback& progress = {});

}  // namespace vitrify
