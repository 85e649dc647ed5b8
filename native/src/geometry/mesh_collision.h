// Exact gap tests between non-convex closed meshes (CT grains, imported grains):
// a bounding-sphere tree per mesh, built once in the mesh's local frame and carried
// along by the pose, so a trial placement during packing costs no rebuild. The leaf
// test is the exact triangle-triangle distance of distance.h; the tree only decides
// which pairs need it. Node pairs are opened nearer first (a pair too close is found
// after a few leaves) and a leaf's triangles are pruned against the other leaf's sphere
// before any triangle pair is tested.
//
// Why spheres rather than boxes: a sphere's bound is invariant under rotation, so a
// node of a posed grain is bounded by transforming one point, while an axis-aligned
// box would have to be re-fitted (or turned into an oriented box) per pose.
#pragma once

#include <cstdint>
#include <vector>

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

class SphereTree {
 public:
  SphereTree() = default;
  explicit SphereTree(const TriMesh& local);

  struct Node {
    Vec3 center{};          // local frame
    double radius = 0.0;
    std::int32_t left = -1;  // children (both -1 at a leaf)
    std::int32_t right = -1;
    std::int32_t first = 0;  // leaf: triangles order_[first, first + count)
    std::int32_t count = 0;
  };
  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<std::int32_t>& order() const { return order_; }
  bool empty() const { return nodes_.empty(); }

 private:
  std::int32_t build(const TriMesh& m, const std::vector<Vec3>& centroid, std::int32_t first, std::int32_t count);
  std::vector<Node> nodes_;
  std::vector<std::int32_t> order_;  // triangle indices, grouped by leaf
};

// One posed mesh as the gap test sees it: its tree, its triangles, its vertices in
// world coordinates and the pose that maps the tree's local frame to the world.
struct PosedMesh {
  const SphereTree* tree;
  const std::vector<Triangle>* triangles;
  const Vec3* world;  // vertices, already posed
  Pose pose;
};

// True iff every triangle of `a` is at least `gap` (> 0) from every triangle of `b`:
// the surfaces keep the gap. For closed meshes neither of which lies inside the
// other, that is the solids keeping the gap; the paper method's packer rules out
// nesting by moving grains in steps shorter than the gap from a separated start, the
// Monte Carlo packer tests a vertex of each grain against the other.
bool surfaces_separated_by(const PosedMesh& a, const PosedMesh& b, double gap);

}  // namespace vitrify
