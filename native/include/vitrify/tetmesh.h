// Stage 4: the tetrahedral mesh of the structure element (paper, sections 2 and 3.6),
// by TetGen. The PLC is the six box faces with the grains' cap polygons embedded in
// them, plus the grains' surfaces; every grain is a region whose attribute is its
// id, and the pore space one more region.
//
// TetGen 1.5 as packaged by Debian frees memory twice on its error path and keeps
// global state (its predicates), so it runs in a separate worker process
// (vitrify-tetgen): a failure there cannot take down the caller, and the same
// process can mesh again.
#pragma once

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "vitrify/element.h"
#include "vitrify/geometry/vec.h"
#include "vitrify/progress.h"

namespace vitrify {

// A piecewise linear complex in TetGen's terms: each facet is a set of coplanar
// polygons (vertex index rings); region seeds carry an attribute.
struct Plc {
  std::vector<Vec3> points;
  std::vector<std::vector<std::vector<std::int32_t>>> facets;
  // Per facet (empty: none): is_grain_surface for a grain's own surface, kBoxFace for
  // a triangle of a box face (caps included).
  std::vector<std::int32_t> facet_markers;
  struct Region {
    Vec3 seed;
    double attribute = 0.0;
  };
  std::vector<Region> regions;
};

// Facet markers. A grain's own triangles carry one of four markers (kGrainSurface to
// kGrainSurface + 3, 4 colours suffice as each triangle has 3 neighbours) so that no two
// neighbouring triangles share one: TetGen merges adjacent facets of equal marker
// within 0.1 degrees of coplanar and may then flip their edge, which would move a
// curved (CT) grain's surface. Box-face triangles may merge: they are coplanar.
constexpr std::int32_t kGrainSurface = 1, kGrainSurfaceColours = 4, kBoxFace = kGrainSurface + kGrainSurfaceColours;
inline bool is_grain_surface(std::int32_t marker) {
  return marker >= kGrainSurface && marker < kGrainSurface + kGrainSurfaceColours;
}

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

// The PLC of a structure element. Grain regions get attribute id + 1, the pore
// space 0 (so that an unseeded region would show up as pore, never as grain 0).
Plc element_plc(const Element& element);

// Checks the PLC for intersecting facets (TetGen's 'd' switch) and, if there are
// none, tetrahedralizes it, both in the worker process. Throws MeshingError.
// `progress` gets an estimate while the worker runs (from the expected number of
// tetrahedra: TetGen reports none), about every 0.1 s; returning false kills the
// worker and throws Cancelled.
TetMesh tetrahedralize(const Plc& plc, const MeshOptions& options, const ProgressCallback& progress = {});

// Meshes an element: element_plc + tetrahedralize, mapping region attributes back
// to grain ids, and checks that the attributes are exactly the expected set (one
// per grain in the box, plus the pore space) and that each grain region's volume
// equals its clipped grain's volume.
TetMesh mesh_element(const Element& element, const MeshOptions& options, const ProgressCallback& progress = {});

}  // namespace vitrify
