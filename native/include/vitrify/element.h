// Stage 3: the volumetric structure element, "cutting out the contents of a
// bounding box" (paper, section 2): every grain is clipped at the box and capped,
// keeps its id, and the grain volume fraction is computed from the clipped meshes.
#pragma once

#include <vector>

#include "vitrify/geometry/vec.h"
#include "vitrify/grains.h"

namespace vitrify {

struct ElementGrain {
  int id = 0;              // the grain's id from stage 1
  TriMesh mesh;            // closed, in world coordinates, inside the box
  // Per triangle: the BoxFace (clip.h) its cap lies on, or -1 for the grain's own
  // surface. The mesher embeds the caps in the box faces by these tags.
  std::vector<std::int32_t> face_tags;
  double volume = 0.0;     // of the clipped mesh
  bool cut = false;        // crossed (or touched) a box face
  int source_id = 0;       // the grain this one is an image of (Packing::image_of), else its own id
};

struct Element {
  Aabb box;
  std::vector<ElementGrain> grains;  // ascending id; grains wholly outside the box are dropped
  double grain_volume = 0.0;
  double grain_fraction = 0.0;       // grain_volume / box volume
  // A periodic element (the box is the packing's periodic cell): every point on a box
  // face has its copy, shifted by the box's size, on the opposite face, and the mesher
  // gives opposite faces the same triangles.
  bool periodic = false;
};

// Clips each posed grain at the box (clip_mesh_to_box with the clipper's own snap
// floor only: snapping vertices further onto the faces can fold nearly flat grain
// surfaces). Deterministic for any thread count.
// periodic: the grains are a periodic packing of the box with their images
// (PackingParams::periodic); the cut points a grain and its image leave on opposite
// faces, equal up to rounding, are made equal exactly.
// image_of: as Packing::image_of, for the last image_of.size() grains (their
// ElementGrain::source_id).
Element cut_element(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box,
                    int threads = 0, bool periodic = false, const std::vector<std::int32_t>& image_of = {});

}  // namespace vitrify
