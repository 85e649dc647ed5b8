#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "bond/grain_scene.h"
#include "mesh_fixtures.h"
#include "vitrify/bond.h"
#include "vitrify/element.h"
#include "vitrify/packing.h"
#include "vitrify/tetmesh.h"

namespace vitrify {
namespace {

TEST(Subdivision, MasksOfEquationFourteen) {
  // One round on p_i, p_m, p_j: q_im = (p_i + p_m)/2, q_m = p_i/8 + 3 p_m/4 + p_j/8.
  const std::vector<Vec2> p{{0, 8}, {16, 64}, {48, 0}};
  const std::vector<Vec2> q = subdivide(p, 1);
  ASSERT_EQ(q.size(), 5u);
  EXPECT_EQ(q[0].x, 0);   EXPECT_EQ(q[0].y, 8);     // fixed end
  EXPECT_EQ(q[1].x, 8);   EXPECT_EQ(q[1].y, 36);    // 1:1
  EXPECT_EQ(q[2].x, 18);  EXPECT_EQ(q[2].y, 49);    // 1:6:1 -> (0 + 96 + 48)/8, (8 + 384 + 0)/8
  EXPECT_EQ(q[3].x, 32);  EXPECT_EQ(q[3].y, 32);
  EXPECT_EQ(q[4].x, 48);  EXPECT_EQ(q[4].y, 0);     // fixed end
  // Three rounds: 17 points, ends fixed; dyadic inputs keep every value exact.
  const std::vector<Vec2> r = subdivide(p, 3);
  ASSERT_EQ(r.size(), 17u);
  EXPECT_EQ(r.front().y, 8);
  EXPECT_EQ(r.back().x, 48);
  // Each round preserves a straight line (the masks reproduce linear functions).
  for (const Vec2& v : subdivide({{0, 1}, {1, 3}, {2, 5}}, 3)) EXPECT_DOUBLE_EQ(v.y, 1 + 2 * v.x);
}

TEST(BridgeProfile, SeventeenPointsAnd960Faces) {
  const std::vector<Vec2> prof = bridge_profile(10.0, 8.0, 0.5, 3);
  ASSERT_EQ(prof.size(), 17u);
  EXPECT_EQ(prof.front().x, 0.0);
  EXPECT_EQ(prof.front().y, 10.0);
  EXPECT_EQ(prof.back().x, 1.0);
  EXPECT_EQ(prof.back().y, 8.0);
  for (std::size_t k = 1; k < prof.size(); ++k) EXPECT_GT(prof[k].x, prof[k - 1].x);
  Bridge b;
  b.circle_i = {0, 0, 0};
  b.circle_j = {0, 0, 30};
  b.normal = {1, 0, 0};
  b.profile = prof;
  const TriMesh s = bridge_surface(b, 30);
  EXPECT_EQ(s.num_vertices(), 17u * 30u);
  EXPECT_EQ(s.num_triangles(), 960u);  // 2 (17 - 1) 30 (paper, section 3.5)
  // Every vertex lies at its profile distance from the axis.
  for (std::size_t k = 0; k < s.vertices.size(); ++k) {
    const Vec3& v = s.vertices[k];
    EXPECT_NEAR(std::hypot(v.x, v.y), prof[k % 17].y, 1e-12);
  }
}

// Two cubes of edge a on the x axis with a gap between their facing faces.
struct CubePair {
  std::vector<Grain> grains;
  std::vector<Pose> poses;
  Aabb box;
};
CubePair cube_pair(double a, double gap) {
  CubePair p;
  for (int k = 0; k < 2; ++k) {
    p.grains.push_back(testing::cube_grain(k, a));
    Pose pose;
    pose.translation = {k == 0 ? 0.0 : a + gap, 0, 0};
    p.poses.push_back(pose);
  }
  p.box = {{-0.6 * a, -0.6 * a, -0.6 * a}, {1.6 * a + gap, 0.6 * a, 0.6 * a}};
  return p;
}

// Volume of the solid of revolution of the piecewise-linear profile between axial
// positions x0 and x1 (frusta: pi h (r1^2 + r1 r2 + r2^2) / 3).
double revolved_volume(const Bridge& b, double x0, double x1) {
  const double len = distance(b.circle_i, b.circle_j);
  double v = 0;
  for (std::size_t k = 0; k + 1 < b.profile.size(); ++k) {
    const double a0 = b.circle_i.x + b.profile[k].x * len, a1 = b.circle_i.x + b.profile[k + 1].x * len;
    const double lo = std::max(a0, x0), hi = std::min(a1, x1);
    if (hi <= lo) continue;
    const double r0 = profile_radius(b.profile, (lo - b.circle_i.x) / len);
    const double r1 = profile_radius(b.profile, (hi - b.circle_i.x) / len);
    v += kPi * (hi - lo) * (r0 * r0 + r0 * r1 + r1 * r1) / 3;
  }
  return v;
}

TEST(BondCells, SyntheticPairMatchesTheSolidOfRevolution) {
  const double a = 20.0, gap = 4.0;
  const CubePair pair = cube_pair(a, gap);
  const Element e = cut_element(pair.grains, pair.poses, pair.box);
  BondParams params;
  params.alpha1_deg.clear();  // profile cells only: section 3.6
  std::vector<int> ids{0, 1};
  std::vector<Vec3> centres{pair.poses[0].translation, pair.poses[1].translation};
  std::vector<TriMesh> world{pair.grains[0].mesh.transformed(pair.poses[0]), pair.grains[1].mesh.transformed(pair.poses[1])};
  const GrainScene scene(world);
  std::vector<Bridge> bridges = find_bridges(ids, centres, pair.grains[0].bounding_sphere.radius, params, 1);
  ASSERT_EQ(bridges.size(), 1u);
  init_bridges(bridges, ids, scene, {a, a}, params, 1);
  ASSERT_EQ(bridges.size(), 1u);
  EXPECT_NEAR(bridges[0].ri, a / 2, 1e-12);  // the cube's inscribed circle
  EXPECT_NEAR(bridges[0].xi.x, a / 2, 1e-9);
  EXPECT_NEAR(bridges[0].xj.x, a / 2 + gap, 1e-9);
  double previous_error = 1e300;
  // From cells much coarser than the gap down to cells of 0.5 um (volume 0.125).
  for (double max_volume : {64.0, 8.0, 1.0, 0.125}) {
    const MeshOptions mo = testing::mesh_options(max_volume);
    const TetMesh mesh = mesh_element(e, mo);
    const auto topo = bond_topology(mesh);
    const BondCells cells = evaluate_bond(mesh, *topo, bridges, params, 0.5, 1);
    // The bridge's pore part is the solid of revolution between the facing faces.
    const double exact = revolved_volume(bridges[0], a / 2, a / 2 + gap);
    const double error = std::abs(cells.volume - exact) / exact;
    ::testing::Test::RecordProperty("error_at_" + std::to_string(max_volume), std::to_string(error));
    // Converges as the cells shrink, down to the level where which side of the
    // surface single cell centres fall dominates (a few 1e-4 of this 300 um^3 bridge,
    // a 0.125 um^3 cell being 4e-4 of it).
    EXPECT_TRUE(error < previous_error || error < 5e-4) << "max volume " << max_volume << ": " << error;
    previous_error = error;
  }
  EXPECT_LT(previous_error, 0.002);
}

TEST(BondGrowth, AddsCellsAtTheGrainsOnly) {
  const CubePair pair = cube_pair(20.0, 4.0);
  const Element e = cut_element(pair.grains, pair.poses, pair.box);
  const MeshOptions mo = testing::mesh_options(1.0);
  const TetMesh mesh = mesh_element(e, mo);
  const auto topo = bond_topology(mesh);
  BondParams with, without;
  without.alpha1_deg.clear();
  std::vector<int> ids{0, 1};
  std::vector<Vec3> centres{pair.poses[0].translation, pair.poses[1].translation};
  std::vector<TriMesh> world{pair.grains[0].mesh.transformed(pair.poses[0]), pair.grains[1].mesh.transformed(pair.poses[1])};
  const GrainScene scene(world);
  std::vector<Bridge> bridges = find_bridges(ids, centres, pair.grains[0].bounding_sphere.radius, with, 1);
  init_bridges(bridges, ids, scene, {20.0, 20.0}, with, 1);
  const BondCells grown = evaluate_bond(mesh, *topo, bridges, with, 0.5, 1);
  const BondCells plain = evaluate_bond(mesh, *topo, bridges, without, 0.5, 1);
  EXPECT_GT(grown.volume, plain.volume);
  // Growth keeps every profile cell and adds only pore cells in the gap region.
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (plain.cell_bridge[t] >= 0) {
      EXPECT_EQ(grown.cell_bridge[t], plain.cell_bridge[t]);
    }
    if (grown.cell_bridge[t] >= 0) {
      EXPECT_LT(mesh.grain[t], 0);
      const Vec3 c = mesh.centroid(t);
      EXPECT_GE(c.x, 10.0);
      EXPECT_LE(c.x, 14.0);
    }
  }
}

class PaperElement : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    grains_ = new std::vector<Grain>(make_grains(GrainParams{}, 1));
    PackingParams pp;
    pp.relax_sweeps = 20;
    packing_ = new Packing(pack_grains(*grains_, pp, 1));
    element_ = new Element(cut_element(*grains_, packing_->poses, pp.box));
    const MeshOptions mo = testing::mesh_options(20.0);
    mesh_ = new TetMesh(mesh_element(*element_, mo));
  }
  static void TearDownTestSuite() {
    delete mesh_;
    delete element_;
    delete packing_;
    delete grains_;
  }
  static std::vector<Grain>* grains_;
  static Packing* packing_;
  static Element* element_;
  static TetMesh* mesh_;
};
std::vector<Grain>* PaperElement::grains_ = nullptr;
Packing* PaperElement::packing_ = nullptr;
Element* PaperElement::element_ = nullptr;
TetMesh* PaperElement::mesh_ = nullptr;

TEST_F(PaperElement, DeterministicWithThreads) {
  BondParams p;
  p.volume_fraction = 0.25;
  const BondResult a = make_bond(*mesh_, *element_, *grains_, packing_->poses, p, 1, 1);
  const BondResult b = make_bond(*mesh_, *element_, *grains_, packing_->poses, p, 1, 2);
  EXPECT_EQ(a.cell_bridge, b.cell_bridge);
  ASSERT_EQ(a.iterations.size(), b.iterations.size());
  for (std::size_t k = 0; k < a.iterations.size(); ++k) EXPECT_EQ(a.iterations[k].fraction, b.iterations[k].fraction);
  EXPECT_TRUE(a.converged);
  EXPECT_NEAR(a.bond_fraction, 0.25, p.tolerance);
  EXPECT_LE(a.iterations.size(), 6u);
  // The first factors follow section 3.8.
  EXPECT_EQ(a.iterations[0].factor, 0.5);
  EXPECT_EQ(a.iterations[1].factor, a.iterations[0].fraction < 0.25 ? 0.75 : 0.25);
  // Cells are pore cells, and each bridge's grains are in the element.
  for (std::size_t t = 0; t < mesh_->tets.size(); ++t)
    if (a.cell_bridge[t] >= 0) {
      ASSERT_LT(mesh_->grain[t], 0);
    }
}

TEST_F(PaperElement, BridgesFollowEquationOne) {
  BondParams p;
  const BondResult r = make_bond(*mesh_, *element_, *grains_, packing_->poses, p, 1);
  double r_max = 0;
  for (const Grain& g : *grains_) r_max = std::max(r_max, g.bounding_sphere.radius);
  ASSERT_FALSE(r.bridges.empty());
  for (const Bridge& b : r.bridges) {
    EXPECT_LT(b.grain_i, b.grain_j);
    EXPECT_GE(b.adjacency_factor, 1.5);
    EXPECT_LE(b.adjacency_factor, 2.5);
    EXPECT_LT(distance(b.ci, b.cj), b.adjacency_factor * r_max);  // eq. 1
    EXPECT_GT(b.ri, 0);
    EXPECT_GT(b.rj, 0);
    EXPECT_EQ(b.profile.size(), 17u);
    // The ends lie on the axis between the centre and the exit point (eq. 5).
    EXPECT_LE(distance(b.ci, b.circle_i), distance(b.ci, b.xi) + 1e-9);
  }
}

TEST_F(PaperElement, EmbreeQueriesMatchThePlainLoops) {
  BondParams fast, plain;
  fast.queries = BondParams::Queries::Embree;
  plain.queries = BondParams::Queries::Plain;
  fast.max_iterations = plain.max_iterations = 2;
  const BondResult a = make_bond(*mesh_, *element_, *grains_, packing_->poses, fast, 1);
  const BondResult b = make_bond(*mesh_, *element_, *grains_, packing_->poses, plain, 1);
  ASSERT_EQ(a.bridges.size(), b.bridges.size());
  for (std::size_t k = 0; k < a.bridges.size(); ++k) {
    EXPECT_EQ(a.bridges[k].grain_i, b.bridges[k].grain_i);
    EXPECT_NEAR(distance(a.bridges[k].xi, b.bridges[k].xi), 0.0, 1e-6);
    EXPECT_NEAR(distance(a.bridges[k].xj, b.bridges[k].xj), 0.0, 1e-6);
    EXPECT_NEAR(a.bridges[k].ri, b.bridges[k].ri, 1e-9);
    EXPECT_NEAR(a.bridges[k].rj, b.bridges[k].rj, 1e-9);
  }
  EXPECT_NEAR(a.iterations[0].fraction, b.iterations[0].fraction, 1e-9);
}

TEST_F(PaperElement, UnreachableBondIsAnError) {
  BondParams p;
  p.volume_fraction = 0.65;  // more than the pore space (0.60)
  EXPECT_THROW(make_bond(*mesh_, *element_, *grains_, packing_->poses, p, 1), UnreachableTarget);
  p.volume_fraction = 0.55;  // less than the pore space, more than bridges can hold
  EXPECT_THROW(make_bond(*mesh_, *element_, *grains_, packing_->poses, p, 1), UnreachableTarget);
}

// The solid model needs no mesh: bridges, iteration and measures without one, then
// the cells of any mesh labelled, are make_bond's result bit for bit.
TEST_F(PaperElement, SolidBondWithoutTheMeshIsMakeBonds) {
  BondParams p;
  p.model = BondParams::Model::Solid;
  p.volume_fraction = 0.15;
  const BondResult a = make_bond(*mesh_, *element_, *grains_, packing_->poses, p, 1);
  BondResult b = make_solid_bond(*element_, *grains_, packing_->poses, p, 1);
  EXPECT_TRUE(b.cell_bridge.empty());
  ASSERT_EQ(a.iterations.size(), b.iterations.size());
  for (std::size_t k = 0; k < a.iterations.size(); ++k) {
    EXPECT_EQ(a.iterations[k].factor, b.iterations[k].factor);
    EXPECT_EQ(a.iterations[k].fraction, b.iterations[k].fraction);
  }
  ASSERT_EQ(a.measures.size(), b.measures.size());
  for (std::size_t k = 0; k < a.measures.size(); ++k) EXPECT_EQ(a.measures[k].volume, b.measures[k].volume);
  EXPECT_NEAR(b.bond_fraction, 0.15, p.tolerance);
  label_bond_cells(b, *mesh_);
  EXPECT_EQ(a.cell_bridge, b.cell_bridge);
  // The paper's model grows in cells: it needs the mesh.
  p.model = BondParams::Model::Paper;
  p.volume_fraction = 0.2;
  EXPECT_THROW(make_solid_bond(*element_, *grains_, packing_->poses, p, 1), std::invalid_argument);
  BondResult paper = make_bond(*mesh_, *element_, *grains_, packing_->poses, p, 1);
  EXPECT_THROW(label_bond_cells(paper, *mesh_), std::invalid_argument);
}

}  // namespace
}  // namespace vitrify
