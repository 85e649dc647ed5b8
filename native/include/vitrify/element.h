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
};

struct Element {
  Aabb box;
  std::vector<ElementGrain> grains;  // ascending id; grains wholly outside the box are dropped
  double grain_volume = 0.0;
  double grain_fraction = 0.0;       // grain_volume / box volume
};

// Clips each posed grain at the box (clip_mesh_to_box with the clipper's own snap
// floor only: snapping vertices further onto the faces can fold nearly flat grain
// surfaces). Deterministic for any thread count.
Element cut_element(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box,
                    int threads = 0);

}  // namespace vitrify
