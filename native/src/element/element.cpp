#include "vitrify/element.h"

#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>

#include "vitrify/geometry/clip.h"
#include "vitrify/parallel.h"

namespace vitrify {

namespace {
// Points of opposite faces of a periodic element within this share of the box's
// largest edge are one point. Cut points of a grain and of its image differ by
// rounding (about 1e-14 of the box); the clipper makes no feature smaller than 1e-6 of
// a grain (clip.h), so no two distinct points are this close.
constexpr double kPeriodicWeld = 1e-9;

// Which box face planes a point lies on, per axis: 0 none, 1 low, 2 high.
std::array<int, 3> faces_of(const Vec3& p, const Aabb& box) {
  std::array<int, 3> f{};
  for (std::size_t k = 0; k < 3; ++k) f[k] = p[k] == box.lo[k] ? 1 : p[k] == box.hi[k] ? 2 : 0;
  return f;
}

// A periodic element's points on the box faces, made periodic exactly: each point's
// position with its face coordinates moved to the low faces is its periodic key; all
// points whose keys agree within kPeriodicWeld take the in-plane coordinates of the
// first of them (in grain and vertex order, so deterministic), each keeping its own
// face coordinates. The points move by rounding only.
void weld_periodic_faces(Element& e) {
  const Aabb& box = e.box;
  const Vec3 size = box.size();
  const double tol = kPeriodicWeld * std::max({size.x, size.y, size.z});
  struct Rep {
    Vec3 key;
    std::array<int, 3> on;  // axes on a face plane (1), else 0
  };
  std::vector<Rep> reps;
  std::map<std::tuple<long long, long long, long long>, std::vector<std::size_t>> cells;
  const double h = 4.0 * tol;
  auto cell_of = [&](const Vec3& k) {
    return std::make_tuple(static_cast<long long>(std::floor(k.x / h)), static_cast<long long>(std::floor(k.y / h)),
                           static_cast<long long>(std::floor(k.z / h)));
  };
  for (ElementGrain& g : e.grains)
    for (Vec3& p : g.mesh.vertices) {
      const std::array<int, 3> f = faces_of(p, box);
      if (f[0] == 0 && f[1] == 0 && f[2] == 0) continue;
      Vec3 key = p;
      std::array<int, 3> on{};
      for (std::size_t k = 0; k < 3; ++k)
        if (f[k]) key[k] = box.lo[k], on[k] = 1;
      const auto [cx, cy, cz] = cell_of(key);
      const Rep* found = nullptr;
      for (long long dx = -1; dx <= 1 && !found; ++dx)
        for (long long dy = -1; dy <= 1 && !found; ++dy)
          for (long long dz = -1; dz <= 1 && !found; ++dz) {
            auto it = cells.find({cx + dx, cy + dy, cz + dz});
            if (it == cells.end()) continue;
            for (std::size_t r : it->second)
              if (reps[r].on == on && norm(reps[r].key - key) <= tol) { found = &reps[r]; break; }
          }
      if (!found) {
        cells[{cx, cy, cz}].push_back(reps.size());
        reps.push_back({key, on});
        continue;
      }
      for (std::size_t k = 0; k < 3; ++k)
        if (!on[k]) p[k] = found->key[k];
    }
}
}  // namespace

Element cut_element(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box,
                    int threads, bool periodic, const std::vector<std::int32_t>& image_of) {
  if (grains.size() != poses.size()) throw std::invalid_argument("cut_element: one pose per grain is required");
  if (image_of.size() > grains.size()) throw std::invalid_argument("cut_element: more images than grains");
  const std::size_t first_image = grains.size() - image_of.size();
  std::vector<ElementGrain> clipped(grains.size());
  parallel_for(grains.size(), threads, [&](std::size_t i) {
    ClipResult r = clip_grain_to_box(grains[i].mesh.transformed(poses[i]), box, grains[i].convex, grains[i].size);
    ElementGrain& g = clipped[i];
    g.id = grains[i].id;
    g.source_id = i < first_image ? g.id : grains.at(static_cast<std::size_t>(image_of[i - first_image])).id;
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
  if (periodic) {
    e.periodic = true;
    weld_periodic_faces(e);
  }
  return e;
}

}  // namespace vitrify
