#include <gtest/gtest.h>

#include "mesh_fixtures.h"
#include "vitrify/element.h"
#include "vitrify/geometry/clip.h"
#include "vitrify/packing.h"

namespace vitrify {
namespace {

using namespace testing;  // the fixtures of mesh_fixtures.h

TEST(Element, CutsCornerEdgeAndFaceGrainsExactly) {
  const Aabb box{{0, 0, 0}, {10, 10, 10}};
  std::vector<Grain> grains = {cube_grain(7, 2), cube_grain(8, 2), cube_grain(9, 2), cube_grain(10, 2), cube_grain(11, 2)};
  std::vector<Pose> poses(5);
  poses[0].translation = {0, 0, 0};    // at a corner: 1/8 inside
  poses[1].translation = {5, 0, 10};   // on an edge: 1/4 inside
  poses[2].translation = {5, 5, 10};   // on a face: 1/2 inside
  poses[3].translation = {5, 5, 5};    // wholly inside
  poses[4].translation = {20, 5, 5};   // wholly outside: dropped
  const Element e = cut_element(grains, poses, box);
  ASSERT_EQ(e.grains.size(), 4u);
  const double expected[] = {1.0, 2.0, 4.0, 8.0};
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(e.grains[i].id, 7 + static_cast<int>(i));  // identity kept
    EXPECT_VALID_MESH(e.grains[i].mesh);
    EXPECT_NEAR(e.grains[i].volume, expected[i], 1e-12);
    EXPECT_EQ(e.grains[i].cut, i < 3);
  }
  EXPECT_NEAR(e.grain_fraction, 15.0 / 1000.0, 1e-15);
  // The corner grain's caps: a 1 x 1 square on each of the faces x=0, y=0, z=0,
  // tagged with its face; the rest of its surface is tagged -1.
  const ElementGrain& corner = e.grains[0];
  ASSERT_EQ(corner.face_tags.size(), corner.mesh.triangles.size());
  double area[6] = {0, 0, 0, 0, 0, 0}, surface = 0;
  for (std::size_t t = 0; t < corner.mesh.triangles.size(); ++t) {
    const Triangle& tri = corner.mesh.triangles[t];
    const Vec3& a = corner.mesh.vertices[static_cast<std::size_t>(tri[0])];
    const Vec3& b = corner.mesh.vertices[static_cast<std::size_t>(tri[1])];
    const Vec3& c = corner.mesh.vertices[static_cast<std::size_t>(tri[2])];
    const double ar = 0.5 * norm(cross(b - a, c - a));
    const int tag = corner.face_tags[t];
    if (tag < 0) { surface += ar; continue; }
    area[tag] += ar;
    const std::size_t axis = static_cast<std::size_t>(tag / 2);
    const double plane = tag % 2 ? box.hi[axis] : box.lo[axis];
    EXPECT_EQ(a[axis], plane);
    EXPECT_EQ(b[axis], plane);
    EXPECT_EQ(c[axis], plane);
  }
  EXPECT_NEAR(area[kXMin], 1.0, 1e-12);
  EXPECT_NEAR(area[kYMin], 1.0, 1e-12);
  EXPECT_NEAR(area[kZMin], 1.0, 1e-12);
  EXPECT_EQ(area[kXMax] + area[kYMax] + area[kZMax], 0.0);
  EXPECT_NEAR(surface, 3.0, 1e-12);
  // The wholly inside grain has no caps.
  for (int tag : e.grains[3].face_tags) EXPECT_EQ(tag, -1);
}

TEST(Element, PaperCaseGrainsAreClosedAndInside) {
  GrainParams gp;
  const auto grains = make_grains(gp, 1, 2);
  PackingParams pp;
  pp.relax_sweeps = 20;
  const Packing pk = pack_grains(grains, pp, 1);
  const Element a = cut_element(grains, pk.poses, pp.box, 1);
  const Element b = cut_element(grains, pk.poses, pp.box, 2);
  ASSERT_EQ(a.grains.size(), b.grains.size());
  double sum = 0;
  int last_id = -1;
  for (std::size_t i = 0; i < a.grains.size(); ++i) {
    const ElementGrain& g = a.grains[i];
    EXPECT_VALID_MESH(g.mesh);
    EXPECT_GT(g.id, last_id);
    last_id = g.id;
    EXPECT_EQ(g.mesh.vertices, b.grains[i].mesh.vertices);  // thread count does not matter
    for (const Vec3& v : g.mesh.vertices) {
      ASSERT_GE(v.x, pp.box.lo.x); ASSERT_LE(v.x, pp.box.hi.x);
      ASSERT_GE(v.y, pp.box.lo.y); ASSERT_LE(v.y, pp.box.hi.y);
      ASSERT_GE(v.z, pp.box.lo.z); ASSERT_LE(v.z, pp.box.hi.z);
    }
    EXPECT_NEAR(signed_volume(g.mesh), g.volume, 1e-9 * g.volume);
    sum += g.volume;
  }
  EXPECT_NEAR(a.grain_fraction, sum / pp.box.volume(), 1e-15);
  // The packer's running fraction and the clipped meshes agree (only the clipper's
  // 1e-6 relative snap floor separates them).
  EXPECT_NEAR(a.grain_fraction, pk.stats.fraction, 1e-6);
}

}  // namespace
}  // namespace vitrify
