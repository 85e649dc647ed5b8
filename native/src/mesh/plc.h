// The piecewise linear complex of a structure element, as TetGen takes it (private
// to the mesh stage and the worker, which reads it from the exchange file).
#pragma once

#include <cstdint>
#include <vector>

#include "vitrify/element.h"
#include "vitrify/geometry/vec.h"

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
  // The mesher may not split the box faces or the grains' surfaces (a periodic
  // element's opposite faces must keep the same triangles; TetGen's 'Y' switch).
  bool keep_surfaces = false;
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

// The PLC of a structure element. Grain regions get attribute id + 1, the pore
// space 0 (so that an unseeded region would show up as pore, never as grain 0).
// A periodic element's PLC is periodic_element_plc's (mesh/periodic_plc.h), its
// surfaces refined to about `face_spacing`.
Plc element_plc(const Element& element, double face_spacing = 0.0, double grain_spacing = 0.0);

// A point strictly inside the box and outside every grain, for the pore region's
// seed. Deterministic: a fixed random stream.
Vec3 pore_seed(const Element& e);

}  // namespace vitrify
