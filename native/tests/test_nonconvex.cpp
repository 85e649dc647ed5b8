// Non-convex grains through the pipeline (CT grains, imported meshes): grains from
// meshes, the exact gap test of mesh_collision.h, packing, axis crossings that
// leave and re-enter a grain, and bond cells kept out of a dent (paper, Fig. 12).
// The references are independent: brute-force triangle-pair distances, winding
// numbers, and closed-form positions of the faces of a U-shaped prism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "bond/grain_scene.h"
#include "geometry/collision.h"
#include "geometry/mesh_collision.h"
#include "mesh_fixtures.h"
#include "vitrify/bond.h"
#include "vitrify/element.h"
#include "vitrify/geometry/distance.h"
#include "vitrify/geometry/hull.h"
#include "vitrify/geometry/shape_measures.h"
#include "vitrify/grains.h"
#include "vitrify/packing.h"
#include "vitrify/random.h"
#include "vitrify/tetmesh.h"

namespace vitrify {
namespace {

using namespace testing;  // the fixtures of mesh_fixtures.h

PosedMesh posed(const SphereTree& tree, const TriMesh& local, const Pose& pose, std::vector<Vec3>& world) {
  world.clear();
  for (const Vec3& v : local.vertices) world.push_back(pose.apply(v));
  return PosedMesh{&tree, &local.triangles, world.data(), pose};
}

// ---------------------------------------------------------------- grains from meshes

TEST(GrainFromMesh, UPrismIsNonConvexWithItsCentreInside) {
  const TriMesh u = make_u_prism(10.0);
  const Grain g = grain_from_mesh(u, 2.0, 7);
  EXPECT_EQ(g.id, 7);
  EXPECT_EQ(g.shape, GrainShape::Mesh);
  EXPECT_FALSE(g.convex);
  EXPECT_NEAR(g.volume, 7 * 1000.0 * 8.0, 1e-6);  // seven cubes of 10 um, scaled by 2
  const MassProperties mp = mass_properties(g.mesh);
  EXPECT_NEAR(norm(mp.centroid), 0.0, 1e-9);        // local frame: centroid at the origin
  EXPECT_LT(winding_number(g.mesh, {0, 0, 0}), 0.5);  // the centroid is in the slot ...
  EXPECT_GT(winding_number(g.mesh, g.center), 0.5);   // ... so c_i is another point
  // The grain size is the sieve size of the hull: a sieve sees only that.
  EXPECT_NEAR(g.size, sieve_size(convex_hull(g.mesh.vertices)), 1e-9);
}

TEST(GrainFromMesh, BoxIsConvexWithItsCentroidAsCentre) {
  const Grain g = grain_from_mesh(make_box({1, 2, 3}, {5, 4, 9}), 1.0, 0);
  EXPECT_TRUE(g.convex);
  EXPECT_EQ(norm(g.center), 0.0);
  EXPECT_NEAR(g.volume, 48.0, 1e-12);
}

TEST(GrainFromMesh, LibraryIsScaledToTheMeanSieveSize) {
  std::vector<TriMesh> meshes;
  for (int k = 0; k < 5; ++k) meshes.push_back(make_lumpy_sphere(5.0 + k, 0.2, k));
  const std::vector<Grain> g = grains_from_meshes(meshes, 91.0, 2);
  double mean = 0;
  for (const Grain& x : g) mean += x.size;
  EXPECT_NEAR(mean / 5, kMeanSieveOfNominalSize * 91.0, 1e-9);
  // One factor for all: the size ratios of the library are kept.
  EXPECT_NEAR(g[4].size / g[0].size, sieve_size(meshes[4].vertices) / sieve_size(meshes[0].vertices), 1e-6);
  const std::vector<Grain> g1 = grains_from_meshes(meshes, 91.0, 1);
  for (std::size_t i = 0; i < g.size(); ++i) EXPECT_EQ(g[i].mesh.vertices, g1[i].mesh.vertices);
}

TEST(DrawFromLibrary, WithoutReplacementThenWholePermutations) {
  const std::vector<int> a = draw_from_library(50, 30, 9), b = draw_from_library(50, 30, 9);
  EXPECT_EQ(a, b);
  EXPECT_EQ(std::set<int>(a.begin(), a.end()).size(), 30u);  // no grain twice
  const std::vector<int> longer = draw_from_library(50, 120, 9);
  EXPECT_TRUE(std::equal(a.begin(), a.end(), longer.begin()));  // more grains extend the draw
  for (int round = 0; round < 2; ++round)  // each full round is a permutation
    EXPECT_EQ(std::set<int>(longer.begin() + 50 * round, longer.begin() + 50 * (round + 1)).size(), 50u);
  EXPECT_NE(draw_from_library(50, 30, 10), a);
  EXPECT_THROW(draw_from_library(0, 3, 1), std::invalid_argument);
}

// ---------------------------------------------------------------- exact gap test

TEST(SphereTree, AgreesWithBruteForceTrianglePairs) {
  const TriMesh a = make_lumpy_sphere(10.0, 0.3, 0.0), b = make_lumpy_sphere(8.0, 0.3, 1.0);
  const SphereTree ta(a), tb(b);
  std::vector<Vec3> wa, wb;
  int separated = 0, close = 0;
  for (int k = 0; k < 300; ++k) {
    Rng rng(5, Stream::Packing, static_cast<std::uint64_t>(k));
    Pose pa, pb;
    pa.rotation = rng.rotation();
    pb.rotation = rng.rotation();
    pb.translation = rng.unit_vector() * rng.uniform(14.0, 24.0);
    const PosedMesh ma = posed(ta, a, pa, wa), mb = posed(tb, b, pb, wb);
    const double d = mesh_surface_distance(a.transformed(pa), b.transformed(pb));
    for (double gap : {0.5, 2.0}) {
      if (std::abs(d - gap) < 1e-9) continue;
      const bool expected = d >= gap;
      EXPECT_EQ(surfaces_separated_by(ma, mb, gap), expected) << "pose " << k << " gap " << gap << " d " << d;
      (expected ? separated : close) += 1;
    }
  }
  EXPECT_GT(separated, 50);
  EXPECT_GT(close, 50);
}

TEST(SphereTree, BarInTheSlotIsApartThoughTheHullsOverlap) {
  const TriMesh u = make_u_prism(10.0);
  const TriMesh bar = make_box({12, 15, 2}, {18, 40, 8});  // 2 um from the arms and the base
  const SphereTree tu(u), tb(bar);
  std::vector<Vec3> wu, wb;
  const PosedMesh mu = posed(tu, u, Pose{}, wu), mb = posed(tb, bar, Pose{}, wb);
  EXPECT_FALSE(separated_by(wu, wb, 0.0));  // GJK: the hull of the U holds part of the bar
  EXPECT_TRUE(surfaces_separated_by(mu, mb, 1.9));
  EXPECT_FALSE(surfaces_separated_by(mu, mb, 2.1));
  EXPECT_NEAR(mesh_surface_distance(u, bar), 2.0, 1e-12);
}

// ---------------------------------------------------------------- packing

struct LumpyPacking {
  std::vector<Grain> grains;
  PackingParams params;
};

LumpyPacking lumpy_packing() {
  LumpyPacking p;
  std::vector<TriMesh> meshes;
  for (int k = 0; k < 27; ++k) meshes.push_back(make_lumpy_sphere(1.0, 0.35, 0.7 * k, 10, 14));
  p.grains = grains_from_meshes(meshes, 20.0, 1);
  p.params.box = {{0, 0, 0}, {60, 60, 60}};
  p.params.volume_fraction = 0.30;
  p.params.min_gap = 0.5;
  p.params.relax_sweeps = 10;
  return p;
}

TEST(NonConvexPacking, MeetsTheFractionAndKeepsTheGapExactly) {
  const LumpyPacking lp = lumpy_packing();
  for (const Grain& g : lp.grains) ASSERT_FALSE(g.convex);
  const Packing pk = pack_grains(lp.grains, lp.params, 3);
  EXPECT_NEAR(pk.stats.fraction, 0.30, 1e-6);
  EXPECT_NEAR(box_fraction(lp.grains, pk.poses, lp.params.box), 0.30, 1e-6);
  // Independent check over all pairs: brute-force surface distance and no nesting.
  std::vector<TriMesh> world;
  for (std::size_t i = 0; i < lp.grains.size(); ++i) world.push_back(lp.grains[i].mesh.transformed(pk.poses[i]));
  int hulls_closer_than_gap = 0;
  for (std::size_t i = 0; i < world.size(); ++i)
    for (std::size_t j = i + 1; j < world.size(); ++j) {
      const double d = mesh_surface_distance(world[i], world[j]);
      EXPECT_GE(d, lp.params.min_gap * (1 - 1e-9)) << i << " " << j;
      EXPECT_LT(winding_number(world[j], world[i].vertices[0]), 0.5);
      EXPECT_LT(winding_number(world[i], world[j].vertices[0]), 0.5);
      hulls_closer_than_gap += !separated_by(world[i].vertices, world[j].vertices, lp.params.min_gap);
    }
  // The grains sit closer than their convex hulls would allow: the exact test is used.
  EXPECT_GT(hulls_closer_than_gap, 0);
  ::testing::Test::RecordProperty("pairs_with_hulls_closer_than_gap", hulls_closer_than_gap);
}

TEST(NonConvexPacking, SameSeedSamePoses) {
  const LumpyPacking lp = lumpy_packing();
  const Packing a = pack_grains(lp.grains, lp.params, 11), b = pack_grains(lp.grains, lp.params, 11);
  ASSERT_EQ(a.poses.size(), b.poses.size());
  for (std::size_t i = 0; i < a.poses.size(); ++i) {
    EXPECT_EQ(a.poses[i].translation, b.poses[i].translation);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(a.poses[i].rotation(r, c), b.poses[i].rotation(r, c));
  }
}

// ---------------------------------------------------------------- axis crossings

TEST(AxisCrossings, EmbreeAndPlainLoopsAgree) {
  const std::vector<TriMesh> grains{make_lumpy_sphere(10.0, 0.35, 0.3), make_u_prism(10.0)};
  const GrainScene scene(grains);
  int multiple = 0;
  for (std::size_t k = 0; k < grains.size(); ++k)
    for (int n = 0; n < 200; ++n) {
      Rng rng(2, Stream::Bond, k, static_cast<std::uint64_t>(n));
      const Vec3 centre = k == 0 ? Vec3{} : Vec3{15, 15, 5};
      const Vec3 p = centre + rng.unit_vector() * rng.uniform(0.0, 12.0);
      // For the U, the far end lies beyond the slot often (x > 20 at y > 10).
      const Vec3 q = k == 0 ? rng.unit_vector() * 40.0 : Vec3{rng.uniform(25, 40), rng.uniform(12, 28), rng.uniform(2, 8)};
      const auto plain = axis_crossings_plain(grains[k], p, q), fast = scene.axis_crossings(k, p, q);
      ASSERT_EQ(plain.size(), fast.size()) << k << " " << n;
      for (std::size_t c = 0; c < plain.size(); ++c) {
        EXPECT_EQ(plain[c].triangle, fast[c].triangle);
        EXPECT_EQ(plain[c].leaving, fast[c].leaving);
        EXPECT_NEAR(plain[c].s, fast[c].s, 1e-12);
      }
      multiple += plain.size() > 2;
    }
  EXPECT_GT(multiple, 10);  // segments that leave and re-enter a grain were tested
}

TEST(AxisCrossings, ThroughBothArmsOfTheU) {
  const TriMesh u = make_u_prism(10.0);
  auto c = axis_crossings_plain(u, {-10, 20, 5}, {40, 20, 5});
  // The axis runs through the diagonals of two side quads: those crossings are
  // listed once per triangle. Distinct ones:
  c.erase(std::unique(c.begin(), c.end(), [](const AxisCrossing& a, const AxisCrossing& b) {
            return std::abs(a.s - b.s) < 1e-12 && a.leaving == b.leaving;
          }), c.end());
  ASSERT_EQ(c.size(), 4u);
  const double x[4] = {0, 10, 20, 30};
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(-10 + 50 * c[static_cast<std::size_t>(k)].s, x[k], 1e-12);
    EXPECT_EQ(c[static_cast<std::size_t>(k)].leaving, k % 2 == 1);
  }
}

// A cube (grain 0) facing the U (grain 1) along x at y = 20, z = 5; the U's centre
// point is in its far arm, so the axis from it leaves into the slot (a dent),
// re-enters the near arm and leaves it at x = 0 toward the cube.
struct CubeAndU {
  std::vector<Grain> grains;
  std::vector<Pose> poses;
  Aabb box{{-30, -4, -8}, {34, 34, 18}};
};

CubeAndU cube_and_u() {
  CubeAndU s;
  s.grains.push_back(grain_from_mesh(make_box({-24, 10, -5}, {-4, 30, 15}), 1.0, 0));
  const TriMesh u = make_u_prism(10.0);
  s.grains.push_back(grain_from_mesh(u, 1.0, 1));
  for (int k = 0; k < 2; ++k) {
    Pose p;
    p.translation = k == 0 ? Vec3{-14, 20, 5} : mass_properties(u).centroid;
    s.poses.push_back(p);
  }
  s.grains[1].center = Vec3{25, 20, 5} - s.poses[1].translation;
  return s;
}

Bridge cube_u_bridge(const CubeAndU& s, const GrainScene& scene, const BondParams& params) {
  std::vector<Bridge> bridges(1);
  bridges[0].grain_i = 0;
  bridges[0].grain_j = 1;
  bridges[0].ci = s.poses[0].apply(s.grains[0].center);
  bridges[0].cj = s.poses[1].apply(s.grains[1].center);
  init_bridges(bridges, {0, 1}, scene, {s.grains[0].bounding_sphere.radius, s.grains[1].bounding_sphere.radius},
               params, 1);
  EXPECT_EQ(bridges.size(), 1u);
  return bridges.at(0);
}

TEST(AxisCrossings, BridgeStartsAtTheLastExitBeforeTheGap) {
  const CubeAndU s = cube_and_u();
  std::vector<TriMesh> world;
  for (int k = 0; k < 2; ++k) world.push_back(s.grains[static_cast<std::size_t>(k)].mesh.transformed(s.poses[static_cast<std::size_t>(k)]));
  const GrainScene scene(world);
  for (auto q : {BondParams::Queries::Plain, BondParams::Queries::Embree}) {
    BondParams params;
    params.queries = q;
    params.skip_unspannable = false;
    const Bridge b = cube_u_bridge(s, scene, params);
    EXPECT_NEAR(b.xi.x, -4.0, 1e-9);
    EXPECT_NEAR(b.xj.x, 0.0, 1e-9);  // not x = 20, the first exit from the U's centre
    // The end circle is inside an arm, never in the slot.
    EXPECT_TRUE(b.circle_j.x <= 10 || b.circle_j.x >= 20) << b.circle_j.x;
    EXPECT_NEAR(b.rj, 5.0, 1e-9);  // the arm's half height
  }
}

TEST(BondCells, StayOutOfTheDent) {
  const CubeAndU s = cube_and_u();
  std::vector<TriMesh> world;
  for (int k = 0; k < 2; ++k) world.push_back(s.grains[static_cast<std::size_t>(k)].mesh.transformed(s.poses[static_cast<std::size_t>(k)]));
  const GrainScene scene(world);
  BondParams params;
  params.skip_unspannable = false;
  std::vector<Bridge> bridges{cube_u_bridge(s, scene, params)};
  const Element e = cut_element(s.grains, s.poses, s.box);
  const MeshOptions mo = testing::mesh_options(2.0);
  const TetMesh mesh = mesh_element(e, mo);
  const auto topo = bond_topology(mesh);
  auto in_slot = [](const Vec3& c) { return c.x > 10 && c.x < 20 && c.y > 10 && c.z > 0 && c.z < 10; };
  // The test means something: the cylinder of the bridge passes through the slot,
  // so seeding from the cylinder alone would put bond there (Fig. 12's isle).
  int slot_cells_in_cylinder = 0;
  bridges[0].profile = bridge_profile(bridges[0].ri, bridges[0].rj, 0.5, params.subdivisions);
  double r_cyl = 1e300;
  for (const Vec2& q : bridges[0].profile) r_cyl = std::min(r_cyl, q.y);
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (mesh.grain[t] >= 0) continue;
    double tt, d;
    bridge_coordinates(bridges[0], mesh.centroid(t), tt, d);
    slot_cells_in_cylinder += in_slot(mesh.centroid(t)) && tt >= 0 && tt <= 1 && d < r_cyl;
  }
  ASSERT_GT(slot_cells_in_cylinder, 0);
  for (bool growth : {false, true}) {
    BondParams p = params;
    if (!growth) p.alpha1_deg.clear();
    const BondCells cells = evaluate_bond(mesh, *topo, bridges, p, 0.5, 1);
    int bond = 0, in_dent = 0;
    for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
      if (cells.cell_bridge[t] < 0) continue;
      ++bond;
      in_dent += in_slot(mesh.centroid(t));
    }
    EXPECT_GT(bond, 50) << "growth " << growth;
    EXPECT_EQ(in_dent, 0) << "growth " << growth;
  }
}

TEST(NonConvexMesh, GrainCutIntoTwoPiecesGetsOneRegionSeedEach) {
  // The box cuts the U's base off: its two arms are separate pieces of one grain.
  const TriMesh u = make_u_prism(10.0);
  std::vector<Grain> grains{grain_from_mesh(u, 1.0, 0)};
  Pose pose;
  pose.translation = mass_properties(u).centroid;
  const Element e = cut_element(grains, {pose}, {{-5, 12, -5}, {35, 35, 15}});
  ASSERT_EQ(e.grains.size(), 1u);
  EXPECT_EQ(connected_pieces(e.grains[0].mesh).size(), 2u);
  EXPECT_NEAR(e.grains[0].volume, 2 * 10 * 18 * 10, 1e-9);
  const MeshOptions mo = testing::mesh_options(5.0);
  const TetMesh mesh = mesh_element(e, mo);  // checks regions against the grains itself
  double grain = 0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t)
    if (mesh.grain[t] == 0) grain += mesh.volume(t);
  EXPECT_NEAR(grain, 3600.0, 1e-6);
}

TEST(NonConvexMesh, GrainPiecesTouchingAtAVertexKeepTheirGrain) {
  // Two cubes of one grain that share a corner vertex are one piece to
  // connected_pieces, so only one gets a region seed; TetGen numbers the other as an
  // unseeded region. It lies inside the grain, so it must come out as grain (not as
  // pore, which the volume check would refuse).
  TriMesh a = make_box({0, 0, 0}, {4, 4, 4});
  const TriMesh b = make_box({4, 4, 4}, {8, 8, 8});
  std::int32_t corner_a = -1;
  for (std::size_t v = 0; v < a.vertices.size(); ++v)
    if (a.vertices[v] == Vec3{4, 4, 4}) corner_a = static_cast<std::int32_t>(v);
  ASSERT_GE(corner_a, 0);
  std::vector<std::int32_t> index(b.vertices.size());
  for (std::size_t v = 0; v < b.vertices.size(); ++v) {
    if (b.vertices[v] == Vec3{4, 4, 4}) {
      index[v] = corner_a;
    } else {
      index[v] = static_cast<std::int32_t>(a.vertices.size());
      a.vertices.push_back(b.vertices[v]);
    }
  }
  for (const Triangle& t : b.triangles) a.triangles.push_back({index[t[0]], index[t[1]], index[t[2]]});
  ASSERT_EQ(connected_pieces(a).size(), 1u);
  Element e;
  e.box = {{-2, -2, -2}, {10, 10, 10}};
  ElementGrain g;
  g.id = 0;
  g.mesh = a;
  g.face_tags.assign(a.triangles.size(), -1);
  g.volume = 128.0;
  e.grains.push_back(g);
  e.grain_volume = 128.0;
  e.grain_fraction = 128.0 / 1728.0;
  const MeshOptions mo = testing::mesh_options(2.0);
  const TetMesh mesh = mesh_element(e, mo);  // throws if a cube went to the pore
  double grain = 0, pore = 0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) (mesh.grain[t] == 0 ? grain : pore) += mesh.volume(t);
  EXPECT_NEAR(grain, 128.0, 1e-9);
  EXPECT_NEAR(pore, 1728.0 - 128.0, 1e-9);
}

TEST(NonConvexMesh, PorePocketClosedByABoxFaceIsPore) {
  // A cup whose rim the box's top face cuts: the cavity is a pore pocket closed off by
  // the grain and the face, a region without a seed, which TetGen numbers beyond the
  // grains. It must come out as pore, and every volume must add up.
  const TriMesh cup = make_cup(10.0, 6.0, 12.0, 4.0);
  ASSERT_VALID_MESH(cup);
  ASSERT_NEAR(signed_volume(cup), 4 * 100 * 12 - 4 * 36 * 8, 1e-9);
  std::vector<Grain> grains{grain_from_mesh(cup, 1.0, 3)};
  ASSERT_FALSE(grains[0].convex);
  Pose pose;
  pose.translation = mass_properties(cup).centroid;  // the grain's centroid is its origin
  const Aabb box{{-20, -20, -5}, {20, 20, 10}};
  const Element e = cut_element(grains, {pose}, box);
  ASSERT_EQ(e.grains.size(), 1u);
  const double grain_in_box = 4 * 100 * 10 - 4 * 36 * 6;  // z in [0, 10]
  EXPECT_NEAR(e.grains[0].volume, grain_in_box, 1e-9);
  const MeshOptions mo = testing::mesh_options(20.0);
  const TetMesh mesh = mesh_element(e, mo);
  double grain = 0, pore = 0, pocket = 0;
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    ASSERT_TRUE(mesh.grain[t] == -1 || mesh.grain[t] == 3) << mesh.grain[t];
    (mesh.grain[t] == 3 ? grain : pore) += mesh.volume(t);
    const Vec3 c = mesh.centroid(t);
    if (mesh.grain[t] == -1 && std::abs(c.x) < 6 && std::abs(c.y) < 6 && c.z > 4) pocket += mesh.volume(t);
  }
  EXPECT_NEAR(grain, grain_in_box, 1e-6);
  EXPECT_NEAR(pore, box.volume() - grain_in_box, 1e-6);
  EXPECT_NEAR(pocket, 12.0 * 12.0 * 6.0, 1e-6);  // the cavity between its floor and the face
}

TEST(NonConvexMesh, NearlyFlatCurvedSurfaceKeepsItsVolume) {
  // Neighbouring top triangles are 0.01-0.05 degrees from coplanar: TetGen would merge
  // and flip them (moving the surface) unless their facet markers differ.
  const TriMesh bent = make_bent_box(10.0, 6.0, 12, 2e-3);
  ASSERT_VALID_MESH(bent);
  std::vector<Grain> grains{grain_from_mesh(bent, 1.0, 0)};
  ASSERT_FALSE(grains[0].convex);
  Pose pose;
  pose.translation = mass_properties(bent).centroid;
  for (const Aabb& box : {Aabb{{-3, -3, -3}, {13, 13, 9}}, Aabb{{-3, -3, 1}, {8, 8, 9}}}) {  // whole, and cut
    const Element e = cut_element(grains, {pose}, box);
    const MeshOptions mo = testing::mesh_options(2.0);
    const TetMesh mesh = mesh_element(e, mo);  // refuses a grain region 1e-8 off its volume
    double grain = 0;
    for (std::size_t t = 0; t < mesh.tets.size(); ++t)
      if (mesh.grain[t] == 0) grain += mesh.volume(t);
    EXPECT_NEAR(grain, e.grains[0].volume, 1e-9 * e.grains[0].volume);
  }
}

}  // namespace
}  // namespace vitrify
