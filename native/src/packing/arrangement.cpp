#include "packing/arrangement.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "geometry/collision.h"
#include "vitrify/geometry/clip.h"

namespace vitrify {
namespace {
// Grain faces must cross a box face plane at 10 degrees or more (clear_of_faces).
const double kCosMinCrossingAngle = std::cos(10.0 * kPi / 180.0);
// Non-convex grains: no vertex closer to a face plane than this fraction of min_gap.
constexpr double kMinVertexFaceDistanceOfGap = 0.05;
}  // namespace

Arrangement::Arrangement(const std::vector<Grain>& grains, const PackingParams& params)
    : grains_(grains), params_(params), grid_(2.0 * max_radius(grains) + params.min_gap) {
  const std::size_t n = grains.size();
  poses_.resize(n);
  world_.resize(n);
  center_.resize(n);
  inside_.assign(n, 0.0);
  if (std::any_of(grains.begin(), grains.end(), [](const Grain& g) { return !g.convex; })) {
    trees_.reserve(n);
    for (const Grain& g : grains) trees_.emplace_back(g.mesh);
  }
  ring_start_.resize(n);
  ring_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (grains[i].convex) continue;
    const TriMesh& m = grains[i].mesh;
    std::vector<std::vector<std::int32_t>> adj(m.vertices.size());
    for (const Triangle& t : m.triangles)
      for (std::size_t k = 0; k < 3; ++k) adj[static_cast<std::size_t>(t[k])].push_back(t[(k + 1) % 3]);
    ring_start_[i].push_back(0);
    for (const auto& a : adj) {
      ring_[i].insert(ring_[i].end(), a.begin(), a.end());
      ring_start_[i].push_back(static_cast<std::int32_t>(ring_[i].size()));
    }
  }
}

double Arrangement::max_radius(const std::vector<Grain>& grains) {
  double r = 0;
  for (const Grain& g : grains) r = std::max(r, g.bounding_sphere.radius);
  return r;
}

void Arrangement::make_candidate(std::size_t i, const Pose& pose, Candidate& c) const {
  c.pose = pose;
  const auto& local = grains_[i].mesh.vertices;
  c.world.resize(local.size());
  for (std::size_t k = 0; k < local.size(); ++k) c.world[k] = pose.apply(local[k]);
  c.center = pose.apply(grains_[i].bounding_sphere.center);
}

void Arrangement::place(std::size_t i, const Pose& pose) {
  Candidate c;
  make_candidate(i, pose, c);
  grid_.insert(static_cast<int>(i), c.center);
  center_[i] = c.center;  // commit() moves the grid entry from here
  commit(i, c, volume_in_box(i, c));
}

void Arrangement::commit(std::size_t i, Candidate& c, double volume_inside) {
  grid_.move(static_cast<int>(i), center_[i], c.center);
  poses_[i] = c.pose;
  std::swap(world_[i], c.world);
  center_[i] = c.center;
  inside_[i] = volume_inside;
}

bool Arrangement::separated(std::size_t i, const Candidate& c) const {
  const double ri = grains_[i].bounding_sphere.radius, gap = params_.min_gap;
  return grid_.all_neighbours(c.center, [&](int jj) {
    const auto j = static_cast<std::size_t>(jj);
    if (j == i) return true;
    const double rr = ri + grains_[j].bounding_sphere.radius + gap;
    if (norm2(c.center - center_[j]) >= rr * rr) return true;  // bounding spheres apart
    return pair_separated(i, c, j);
  });
}

bool Arrangement::pair_separated(std::size_t i, const Candidate& c, std::size_t j) const {
  const double gap = params_.min_gap;
  const bool hulls = separated_by(c.world.data(), c.world.size(), world_[j].data(), world_[j].size(), gap);
  if (hulls || (grains_[i].convex && grains_[j].convex)) return hulls;
  const PosedMesh a{&trees_[i], &grains_[i].mesh.triangles, c.world.data(), c.pose};
  const PosedMesh b{&trees_[j], &grains_[j].mesh.triangles, world_[j].data(), poses_[j]};
  return surfaces_separated_by(a, b, gap);
}

bool Arrangement::clear_of_faces(std::size_t i, const Candidate& c) const {
  const Aabb& box = params_.box;
  const double gap = params_.min_gap;
  Vec3 lo = c.world.front(), hi = lo;
  for (const Vec3& p : c.world) {
    lo = cwise_min(lo, p);
    hi = cwise_max(hi, p);
  }
  for (std::size_t k = 0; k < 3; ++k)
    for (const double face : {box.lo[k], box.hi[k]}) {
      if (std::abs(lo[k] - face) < gap || std::abs(hi[k] - face) < gap) return false;
      if (lo[k] >= face || hi[k] <= face) continue;  // does not cross this face plane
      // Crossing: every grain triangle the plane cuts must meet it at a real angle.
      // A face crossing at a grazing angle leaves a wedge of grain or pore, thinner
      // than any gap near the cut, which the mesher can only fill with needles.
      for (const Triangle& t : grains_[i].mesh.triangles) {
        const Vec3& a = c.world[static_cast<std::size_t>(t[0])];
        const Vec3& b = c.world[static_cast<std::size_t>(t[1])];
        const Vec3& d = c.world[static_cast<std::size_t>(t[2])];
        const double tlo = std::min({a[k], b[k], d[k]}), thi = std::max({a[k], b[k], d[k]});
        if (tlo >= face || thi <= face) continue;
        const Vec3 n = cross(b - a, d - a);
        if (std::abs(n[k]) > kCosMinCrossingAngle * norm(n)) return false;
      }
    }
  if (grains_[i].convex) return true;
  const auto& start = ring_start_[i];
  const auto& ring = ring_[i];
  for (std::size_t v = 0; v < c.world.size(); ++v)
    for (std::size_t k = 0; k < 3; ++k)
      for (const double face : {box.lo[k], box.hi[k]}) {
        const double x = c.world[v][k];
        if (std::abs(x - face) >= gap) continue;
        // So close that the cut leaves cap edges of a few nanometres, which TetGen's
        // triangulation of the box face cannot take (docs/ct.md).
        if (std::abs(x - face) < kMinVertexFaceDistanceOfGap * gap) return false;
        bool all_above = true, all_below = true;  // along axis k, of the neighbours
        for (std::int32_t r = start[v]; r < start[v + 1]; ++r) {
          const double y = c.world[static_cast<std::size_t>(ring[static_cast<std::size_t>(r)])][k];
          all_above = all_above && y >= x;
          all_below = all_below && y <= x;
        }
        if (all_above || all_below) return false;
      }
  return true;
}

bool Arrangement::path_separated(std::size_t i, const Candidate& c, const Vec3& axis, double angle,
                                 Candidate& scratch) const {
  const Pose& from = poses_[i];
  const double reach = norm(c.pose.translation - from.translation) +
                       std::abs(angle) * grains_[i].bounding_sphere.radius;
  const int steps = static_cast<int>(std::ceil(reach / params_.min_gap));
  for (int s = 1; s < steps; ++s) {
    const double lambda = static_cast<double>(s) / steps;
    Pose p;
    p.rotation = rotation_about_axis(axis, angle * lambda) * from.rotation;
    p.translation = from.translation + (c.pose.translation - from.translation) * lambda;
    make_candidate(i, p, scratch);
    if (!separated(i, scratch)) return false;
  }
  return true;
}

double Arrangement::volume_in_box(std::size_t i, const Candidate& c) const {
  const Aabb& box = params_.box;
  const Vec3& ctr = c.center;
  const double r = grains_[i].bounding_sphere.radius;
  // Fast paths: bounding sphere wholly inside, or wholly outside, the box.
  if (ctr.x - r >= box.lo.x && ctr.y - r >= box.lo.y && ctr.z - r >= box.lo.z && ctr.x + r <= box.hi.x &&
      ctr.y + r <= box.hi.y && ctr.z + r <= box.hi.z)
    return grains_[i].volume;
  const Vec3 q = cwise_max(box.lo, cwise_min(ctr, box.hi));
  if (norm2(q - ctr) >= r * r) return 0.0;
  TriMesh m;
  m.vertices = c.world;
  m.triangles = grains_[i].mesh.triangles;
  return volume_inside_box(m, box);
}

double Arrangement::total_inside() const { return std::accumulate(inside_.begin(), inside_.end(), 0.0); }

}  // namespace vitrify
