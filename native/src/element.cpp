#include "vitrify/element.h"

#include <stdexcept>

#include "vitrify/clip.h"
#include "vitrify/parallel.h"

namespace vitrify {

Element cut_element(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box,
                    int threads) {
  if (grains.size() != poses.size()) throw std::invalid_argument("cut_element: one pose per grain is required");
  std::vector<ElementGrain> clipped(grains.size());
  parallel_for(grains.size(), threads, [&](std::size_t i) {
    ClipResult r = clip_mesh_to_box(grains[i].mesh.transformed(poses[i]), box, 0.0, !grains[i].convex);
    ElementGrain& g = clipped[i];
    g.id = grains[i].id;
    g.cut = r.cut;
    g.volume = r.mesh.triangles.empty() ? 0.0 : signed_volume(r.mesh);
    g.mesh = std::move(r.mesh);
    g.face_tags = std::move(r.tags);
  });
  Element e;
  e.box = box;
  for (ElementGrain& g : clipped) {
    if (g.mesh.triangles.empty() || g.volume <= 0.0) continue;
    e.grain_volume += g.volume;
    e.grains.push_back(std::move(g));
  }
  e.grain_fraction = e.grain_volume / box.volume();
  return e;
}

}  // namespace vitrify
