#include "vitrify/element.h"

#include <stdexcept>

#include "vitrify/geometry/clip.h"
#include "vitrify/parallel.h"

namespace vitrify {

namespace {
constexpr double kNonConvexSnap = 2e-3;
}  // namespace

Element cut_element(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box,
                    int threads) {
  if (grains.size() != poses.size()) throw std::invalid_argument("cut_element: one pose per grain is required");
  std::vector<ElementGrain> clipped(grains.size());
  parallel_for(grains.size(), threads, [&](std::size_t i) {
    // Non-convex (CT) grains touch a box face with many vertices at sub-micrometre
    // distances; TetGen 1.5 cannot recover the facets of such hair-thin features at the
    // box edges (false "two segments intersect", then a crash). Vertices within
    // kNonConvexSnap of the grain size from a face are moved onto it: the surface
    // moves by at most 0.2 % of the grain size. Convex grains are cut exactly.
    const double snap = grains[i].convex ? 0.0 : kNonConvexSnap * grains[i].size;
    ClipResult r = clip_mesh_to_box(grains[i].mesh.transformed(poses[i]), box, snap, !grains[i].convex);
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
