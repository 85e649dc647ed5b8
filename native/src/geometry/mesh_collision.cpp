#include "geometry/mesh_collision.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "vitrify/geometry/distance.h"

namespace vitrify {
namespace {
constexpr std::int32_t kLeafSize = 8;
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
  // Depth-first over node pairs, each with its two sphere centres already posed; a pair
  // whose spheres are gap apart is pruned. The nearer child pair is opened first, so
  // that a pair of grains that is too close is found after a few leaves.
  struct Item {
    std::int32_t ia, ib;
    Vec3 ca, cb;  // world centres of the two spheres
  };
  thread_local std::vector<Item> stack;
  stack.clear();
  stack.push_back({0, 0, a.pose.apply(na[0].center), b.pose.apply(nb[0].center)});
  struct Box {
    Vec3 lo, hi;
  };
  auto box_of = [](const Vec3* w, const Triangle& t) {
    const Vec3 &p = w[t[0]], &q = w[t[1]], &r = w[t[2]];
    return Box{cwise_min(p, cwise_min(q, r)), cwise_max(p, cwise_max(q, r))};
  };
  // Squared distance from a box to a point (0 inside): a lower bound of the distance
  // from anything in the box to the point.
  auto box_point2 = [](const Box& x, const Vec3& c) {
    double d2 = 0.0;
    for (std::size_t k = 0; k < 3; ++k) {
      const double g = std::max(x.lo[k] - c[k], c[k] - x.hi[k]);
      if (g > 0.0) d2 += g * g;
    }
    return d2;
  };
  // The leaf's triangles whose boxes come within `reach` of the other leaf's sphere
  // centre, with their boxes; their count.
  auto near_triangles = [&](const PosedMesh& m, const SphereTree::Node& leaf, const Vec3& other_centre,
                            double reach, Box* boxes, const Triangle** tris) {
    int k = 0;
    for (std::int32_t p = leaf.first; p < leaf.first + leaf.count; ++p) {
      const Triangle& t = (*m.triangles)[static_cast<std::size_t>(m.tree->order()[static_cast<std::size_t>(p)])];
      const Box bx = box_of(m.world, t);
      if (box_point2(bx, other_centre) >= reach * reach) continue;
      boxes[k] = bx;
      tris[k++] = &t;
    }
    return k;
  };
  Box boxes_a[kLeafSize], boxes_b[kLeafSize];
  const Triangle* tris_a[kLeafSize];
  const Triangle* tris_b[kLeafSize];
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    const SphereTree::Node& x = na[static_cast<std::size_t>(it.ia)];
    const SphereTree::Node& y = nb[static_cast<std::size_t>(it.ib)];
    const bool leaf_x = x.left < 0, leaf_y = y.left < 0;
    if (leaf_x && leaf_y) {
      // Only the triangles whose boxes come within reach of the other leaf's sphere,
      // then pairs whose boxes are closer than the gap (both lower bounds of the
      // triangle distance) go to the exact test.
      const int ka = near_triangles(a, x, it.cb, y.radius + gap, boxes_a, tris_a);
      if (ka == 0) continue;
      const int kb = near_triangles(b, y, it.ca, x.radius + gap, boxes_b, tris_b);
      for (int p = 0; p < ka; ++p)
        for (int q = 0; q < kb; ++q) {
          double box2 = 0.0;
          for (std::size_t k = 0; k < 3; ++k) {
            const double g = std::max(boxes_b[q].lo[k] - boxes_a[p].hi[k], boxes_a[p].lo[k] - boxes_b[q].hi[k]);
            if (g > 0.0) box2 += g * g;
          }
          if (box2 >= gap * gap) continue;
          const Triangle& s = *tris_a[p];
          const Triangle& t = *tris_b[q];
          if (triangles_closer_than(a.world[s[0]], a.world[s[1]], a.world[s[2]], b.world[t[0]], b.world[t[1]],
                                    b.world[t[2]], gap))
            return false;
        }
      continue;
    }
    // Open the larger sphere (the other one if it is a leaf); children within reach
    // are pushed farther first.
    Item c1, c2;
    double d1, d2, r1, r2;
    if (!leaf_x && (leaf_y || x.radius >= y.radius)) {
      const SphereTree::Node &l = na[static_cast<std::size_t>(x.left)], &r = na[static_cast<std::size_t>(x.right)];
      c1 = {x.left, it.ib, a.pose.apply(l.center), it.cb};
      c2 = {x.right, it.ib, a.pose.apply(r.center), it.cb};
      d1 = norm2(c1.ca - it.cb), d2 = norm2(c2.ca - it.cb);
      r1 = l.radius + y.radius + gap, r2 = r.radius + y.radius + gap;
    } else {
      const SphereTree::Node &l = nb[static_cast<std::size_t>(y.left)], &r = nb[static_cast<std::size_t>(y.right)];
      c1 = {it.ia, y.left, it.ca, b.pose.apply(l.center)};
      c2 = {it.ia, y.right, it.ca, b.pose.apply(r.center)};
      d1 = norm2(c1.cb - it.ca), d2 = norm2(c2.cb - it.ca);
      r1 = x.radius + l.radius + gap, r2 = x.radius + r.radius + gap;
    }
    const bool in1 = d1 < r1 * r1, in2 = d2 < r2 * r2;
    if (in1 && in2) {
      // Nearer by the spheres' separation (centre distance less both radii).
      const bool first_is_1 = std::sqrt(d1) - r1 <= std::sqrt(d2) - r2;
      stack.push_back(first_is_1 ? c2 : c1);
      stack.push_back(first_is_1 ? c1 : c2);
    } else if (in1) {
      stack.push_back(c1);
    } else if (in2) {
      stack.push_back(c2);
    }
  }
  return true;
}

}  // namespace vitrify
