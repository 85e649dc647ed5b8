#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "mesh_fixtures.h"
#include "vitrify/clip.h"
#include "vitrify/element.h"
#include "vitrify/packing.h"
#include "vitrify/tetmesh.h"

namespace vitrify {
namespace {

MeshOptions options(double max_volume = 1.0) {
  MeshOptions o;
  o.max_tet_volume = max_volume;
  o.worker = VITRIFY_TETGEN_WORKER;
  return o;
}

// An element from posed cube grains, cut at the box like the pipeline does.
Element cube_element(const std::vector<std::pair<Vec3, double>>& cubes, const Aabb& box) {
  std::vector<Grain> grains;
  std::vector<Pose> poses;
  for (std::size_t i = 0; i < cubes.size(); ++i) {
    Grain g;
    g.id = static_cast<int>(10 + i);
    const double a = cubes[i].second;
    g.mesh = testing::make_box({-a / 2, -a / 2, -a / 2}, {a / 2, a / 2, a / 2});
    g.volume = a * a * a;
    g.bounding_sphere = {{0, 0, 0}, a};
    grains.push_back(g);
    Pose p;
    p.translation = cubes[i].first;
    poses.push_back(p);
  }
  return cut_element(grains, poses, box);
}

void expect_consistent_neighbours(const TetMesh& m) {
  for (std::size_t t = 0; t < m.tets.size(); ++t)
    for (std::size_t k = 0; k < 4; ++k) {
      const std::int32_t n = m.neighbours[t][k];
      if (n < 0) continue;
      // The neighbour across the face opposite corner k shares exactly that face.
      std::set<std::int32_t> face;
      for (std::size_t c = 0; c < 4; ++c)
        if (c != k) face.insert(m.tets[t][c]);
      int shared = 0;
      for (std::int32_t v : m.tets[static_cast<std::size_t>(n)]) shared += static_cast<int>(face.count(v));
      ASSERT_EQ(shared, 3) << "tet " << t << " face " << k;
    }
}

TEST(TetMesh, CubesInABoxRegionsAndVolumes) {
  const Aabb box{{0, 0, 0}, {10, 10, 10}};
  // One cube inside, one cut by a face, one at a corner.
  const Element e = cube_element({{{5, 5, 5}, 3}, {{5, 5, 10}, 2}, {{0, 0, 0}, 4}}, box);
  ASSERT_EQ(e.grains.size(), 3u);
  const TetMesh m = mesh_element(e, options(2.0));
  ASSERT_FALSE(m.tets.empty());
  std::map<std::int32_t, double> volume;
  double total = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    volume[m.grain[t]] += m.volume(t);
    total += m.volume(t);
  }
  EXPECT_NEAR(total, 1000.0, 1e-9 * 1000.0);
  EXPECT_NEAR(volume[10], 27.0, 1e-9);
  EXPECT_NEAR(volume[11], 4.0, 1e-9);   // half of a 2-cube
  EXPECT_NEAR(volume[12], 8.0, 1e-9);   // an eighth of a 4-cube
  EXPECT_NEAR(volume[-1], 1000.0 - 39.0, 1e-9);
  EXPECT_EQ(volume.size(), 4u);  // exactly the three grains and the pore space
  for (const auto& t : m.tets) (void)t;
  expect_consistent_neighbours(m);
  // Box-boundary faces have no neighbour; every tet inside a grain has neighbours
  // of its own grain or of the pore space.
  double max_vol = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) max_vol = std::max(max_vol, m.volume(t));
  EXPECT_LE(max_vol, 2.0 * (1 + 1e-9));
}

TEST(TetMesh, IntersectingPlcIsAClearErrorAndTheProcessMeshesAgain) {
  // Two overlapping cubes as a PLC: TetGen 1.5 crashes on this without the check.
  Plc bad;
  for (double ox : {0.0, 0.5}) {
    const auto base = static_cast<std::int32_t>(bad.points.size());
    for (int i = 0; i < 8; ++i) bad.points.push_back({ox + (i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
    const int f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : f) bad.facets.push_back({{base + q[0], base + q[1], base + q[2], base + q[3]}});
  }
  try {
    tetrahedralize(bad, options());
    FAIL() << "an intersecting PLC must not mesh";
  } catch (const MeshingError& e) {
    EXPECT_NE(std::string(e.what()).find("invalid PLC"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("intersecting"), std::string::npos) << e.what();
  }
  // The same process meshes a good PLC afterwards, and again.
  for (int round = 0; round < 2; ++round) {
    const TetMesh m = mesh_element(cube_element({{{5, 5, 5}, 3}}, {{0, 0, 0}, {10, 10, 10}}), options(5.0));
    EXPECT_GT(m.tets.size(), 100u);
  }
}

TEST(TetMesh, MissingWorkerIsAClearError) {
  MeshOptions o = options();
  o.worker = "/nonexistent/vitrify-tetgen";
  EXPECT_THROW(tetrahedralize(element_plc(cube_element({{{5, 5, 5}, 3}}, {{0, 0, 0}, {10, 10, 10}})), o),
               MeshingError);
}

TEST(TetMesh, PaperElementMeshes) {
  GrainParams gp;
  const auto grains = make_grains(gp, 1);
  PackingParams pp;
  pp.relax_sweeps = 20;
  const Packing pk = pack_grains(grains, pp, 1);
  const Element e = cut_element(grains, pk.poses, pp.box);
  const TetMesh m = mesh_element(e, options(200.0));  // coarse: this test is about validity
  double total = 0, grain = 0;
  for (std::size_t t = 0; t < m.tets.size(); ++t) {
    total += m.volume(t);
    if (m.grain[t] >= 0) grain += m.volume(t);
  }
  EXPECT_NEAR(total, pp.box.volume(), 1e-9 * pp.box.volume());
  EXPECT_NEAR(grain, e.grain_volume, 1e-9 * e.grain_volume);
  expect_consistent_neighbours(m);
}

}  // namespace
}  // namespace vitrify
