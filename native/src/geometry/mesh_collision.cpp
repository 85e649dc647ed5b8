#include "geometry/mesh_collision.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "vitrify/geometry/distance.h"

namespace vitrify {
namespace {
constexpr std::int32_t kLeafSize = 4;
}  // namespace

SphereTree::SphereTree(const TriMesh& m) {
  const auto nt = static_cast<std::int32_t>(m.triangles.size());
  if (nt == 0) return;
  std::vector<Vec3> centroid(m.triangles.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const Triangle& tri = m.triangles[t];
    centroid[t] = (m.vertices[static_cast<std::size_t>(tri[0])] + m.vertices[static_cast<std::size_t>(tri[1])] +
                   m.vertices[static_cast<std::size_t>(tri[2])]) / 3.0;
  }
  order_.resize(m.triangles.size());
  std::iota(order_.begin(), order_.end(), 0);
  nodes_.reserve(2 * m.triangles.size() / kLeafSize + 2);
  build(m, centroid, 0, nt);
}

std::int32_t SphereTree::build(const TriMesh& m, const std::vector<Vec3>& centroid, std::int32_t first,
                               std::int32_t count) {
  // Bound: centre of the vertices' box, radius to the farthest vertex (no tighter
  // sphere is needed; the leaf test is exact either way).
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  for (std::int32_t k = first; k < first + count; ++k)
    for (std::int32_t v : m.triangles[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])]) {
      lo = cwise_min(lo, m.vertices[static_cast<std::size_t>(v)]);
      hi = cwise_max(hi, m.vertices[static_cast<std::size_t>(v)]);
    }
  Node node;
  node.center = (lo + hi) * 0.5;
  for (std::int32_t k = first; k < first + count; ++k)
    for (std::int32_t v : m.triangles[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])])
      node.radius = std::max(node.radius, distance(node.center, m.vertices[static_cast<std::size_t>(v)]));
  const auto index = static_cast<std::int32_t>(nodes_.size());
  nodes_.push_back(node);
  if (count <= kLeafSize) {
    nodes_[static_cast<std::size_t>(index)].first = first;
    nodes_[static_cast<std::size_t>(index)].count = count;
    return index;
  }
  // Median split of the triangle centroids along the longest extent of their box
  // (ties by index: the tree, and so every answer, is deterministic).
  Vec3 clo{1e300, 1e300, 1e300}, chi{-1e300, -1e300, -1e300};
  for (std::int32_t k = first; k < first + count; ++k) {
    clo = cwise_min(clo, centroid[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])]);
    chi = cwise_max(chi, centroid[static_cast<std::size_t>(order_[static_cast<std::size_t>(k)])]);
  }
  const Vec3 ext = chi - clo;
  const std::size_t axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
  const std::int32_t half = count / 2;
  auto b = order_.begin() + first;
  std::nth_element(b, b + half, b + count, [&](std::int32_t x, std::int32_t y) {
    const double cx = centroid[static_cast<std::size_t>(x)][axis], cy = centroid[static_cast<std::size_t>(y)][axis];
    return cx != cy ? cx < cy : x < y;
  });
  const std::int32_t l = build(m, centroid, first, half);
  const std::int32_t r = build(m, centroid, first + half, count - half);
  nodes_[static_cast<std::size_t>(index)].left = l;
  nodes_[static_cast<std::size_t>(index)].right = r;
  return index;
}

bool surfaces_separated_by(const PosedMesh& a, const PosedMesh& b, double gap) {
  const auto& na = a.tree->nodes();
  const auto& nb = b.tree->nodes();
  if (na.empty() || nb.empty()) return true;
  // Depth-first over node pairs; a pair whose spheres are gap apart is pruned.
  std::vector<std::pair<std::int32_t, std::int32_t>> stack;
  stack.reserve(64);
  stack.emplace_back(0, 0);
  while (!stack.empty()) {
    const auto [ia, ib] = stack.back();
    stack.pop_back();
    const SphereTree::Node& x = na[static_cast<std::size_t>(ia)];
    const SphereTree::Node& y = nb[static_cast<std::size_t>(ib)];
    const double reach = x.radius + y.radius + gap;
    if (norm2(a.pose.apply(x.center) - b.pose.apply(y.center)) >= reach * reach) continue;
    const bool leaf_x = x.left < 0, leaf_y = y.left < 0;
    if (leaf_x && leaf_y) {
      for (std::int32_t p = x.first; p < x.first + x.count; ++p) {
        const Triangle& s = (*a.triangles)[static_cast<std::size_t>(a.tree->order()[static_cast<std::size_t>(p)])];
        for (std::int32_t q = y.first; q < y.first + y.count; ++q) {
          const Triangle& t = (*b.triangles)[static_cast<std::size_t>(b.tree->order()[static_cast<std::size_t>(q)])];
          if (triangles_closer_than(a.world[s[0]], a.world[s[1]], a.world[s[2]], b.world[t[0]], b.world[t[1]],
                                    b.world[t[2]], gap))
            return false;
        }
      }
      continue;
    }
    // Open the larger sphere (the other one if it is a leaf).
    if (!leaf_x && (leaf_y || x.radius >= y.radius)) {
      stack.emplace_back(x.left, ib);
      stack.emplace_back(x.right, ib);
    } else {
      stack.emplace_back(ia, y.left);
      stack.emplace_back(ia, y.right);
    }
  }
  return true;
}

}  // namespace vitrify
