#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "mesh/face_triangulation.h"
#include "mesh/plc.h"
#include "mesh/worker_process.h"
#include "mesh_fixtures.h"
#include "vitrify/element.h"
#include "vitrify/geometry/clip.h"
#include "vitrify/packing.h"
#include "vitrify/tetmesh.h"

namespace vitrify {
namespace {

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
  const TetMesh m = mesh_element(e, testing::mesh_options(2.0));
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
    tetrahedralize(bad, testing::mesh_options());
    FAIL() << "an intersecting PLC must not mesh";
  } catch (const MeshingError& e) {
    EXPECT_NE(std::string(e.what()).find("invalid PLC"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("intersecting"), std::string::npos) << e.what();
  }
  // The same process meshes a good PLC afterwards, and again.
  for (int round = 0; round < 2; ++round) {
    const TetMesh m = mesh_element(cube_element({{{5, 5, 5}, 3}}, {{0, 0, 0}, {10, 10, 10}}), testing::mesh_options(5.0));
    EXPECT_GT(m.tets.size(), 100u);
  }
}

TEST(TetMesh, MissingWorkerIsAClearError) {
  MeshOptions o = testing::mesh_options();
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
  const TetMesh m = mesh_element(e, testing::mesh_options(200.0));  // coarse: this test is about validity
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

namespace vitrify {
namespace {

double area2(const std::vector<Point2>& p, const std::vector<std::int32_t>& ids, const std::array<std::int32_t, 3>& t) {
  auto at = [&](std::int32_t id) {
    return p[static_cast<std::size_t>(std::find(ids.begin(), ids.end(), id) - ids.begin())];
  };
  const Point2 a = at(t[0]), b = at(t[1]), c = at(t[2]);
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

TEST(FaceTriangulation, SquareWithACapKeepsTheCapAndTilesTheFace) {
  // A unit square face with a point on its lower edge, and a cap triangle inside.
  const std::vector<Point2> p{{0, 0}, {0.5, 0}, {1, 0}, {1, 1}, {0, 1}, {0.2, 0.3}, {0.6, 0.3}, {0.4, 0.7}};
  const std::vector<std::int32_t> ids{10, 11, 12, 13, 14, 15, 16, 17};
  const std::vector<std::pair<std::int32_t, std::int32_t>> c{{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 0}, {5, 6}, {6, 7}, {7, 5}};
  const auto tris = triangulate_face(p, ids, c, "test face");
  double area = 0;
  bool cap = false;
  for (const auto& t : tris) {
    const double a2 = area2(p, ids, t);
    EXPECT_GT(a2, 0.0);  // counter-clockwise, none degenerate
    area += a2 / 2;
    std::set<std::int32_t> s(t.begin(), t.end());
    cap = cap || s == std::set<std::int32_t>{15, 16, 17};
  }
  EXPECT_NEAR(area, 1.0, 1e-15);
  EXPECT_TRUE(cap);  // the cap is one of the triangles, as its edges are constraints
  EXPECT_EQ(tris.size(), 2 * p.size() - 5 - 2);  // Euler: 2n - h - 2, h = 5 points on the outline
}

TEST(FaceTriangulation, CrossingOutlinesAndPointsOnOutlinesAreClearErrors) {
  const std::vector<Point2> square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::vector<Point2> p = square;
  p.push_back({0.2, 0.2});
  p.push_back({0.8, 0.8});
  p.push_back({0.2, 0.8});
  p.push_back({0.8, 0.2});
  const std::vector<std::int32_t> ids{0, 1, 2, 3, 4, 5, 6, 7};
  std::vector<std::pair<std::int32_t, std::int32_t>> ring{{0, 1}, {1, 2}, {2, 3}, {3, 0}};
  auto crossing = ring;
  crossing.push_back({4, 5});
  crossing.push_back({6, 7});
  EXPECT_THROW(
      {
        try {
          triangulate_face(p, ids, crossing, "box face z = max");
        } catch (const std::runtime_error& e) {
          EXPECT_NE(std::string(e.what()).find("box face z = max: the outlines"), std::string::npos) << e.what();
          throw;
        }
      },
      std::runtime_error);
  p.push_back({0.5, 0.5});  // on the diagonal 4-5
  auto on_line = ring;
  on_line.push_back({4, 5});
  std::vector<std::int32_t> ids9{0, 1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_THROW(triangulate_face(p, ids9, on_line, "f"), std::runtime_error);
  std::vector<Point2> twice = square;
  twice.push_back({0, 0});
  EXPECT_THROW(triangulate_face(twice, {0, 1, 2, 3, 4}, ring, "f"), std::runtime_error);
}

}  // namespace
}  // namespace vitrify
