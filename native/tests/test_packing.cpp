#include <gtest/gtest.h>

#include <cmath>

#include "mesh_fixtures.h"
#include "packing/lattice.h"
#include "vitrify/element.h"
#include "vitrify/geometry/distance.h"
#include "vitrify/packing.h"

namespace vitrify {
namespace {

// Spheres per volume in the half-open box [lo, hi): the box is a whole number of
// lattice periods, so the count is exact, not a boundary-dependent estimate.
double hcp_density_in_periods(double r, int nx, int ny, int nz, const Vec3& shift) {
  const double a = 2 * r;
  const Vec3 size{nx * a, ny * a * std::sqrt(3.0), nz * 2 * a * std::sqrt(2.0 / 3.0)};
  const Aabb region{shift, shift + size};
  const Aabb grown{region.lo - Vec3{a, a, a}, region.hi + Vec3{a, a, a}};
  std::size_t n = 0;
  for (const Vec3& p : hcp_sites_in(grown, r))
    n += p.x >= region.lo.x && p.x < region.hi.x && p.y >= region.lo.y && p.y < region.hi.y &&
         p.z >= region.lo.z && p.z < region.hi.z;
  return static_cast<double>(n) * 4.0 / 3.0 * kPi * r * r * r / region.volume();
}

TEST(Lattice, CloseSpherePackingDensity) {
  // Spheres on the HCP lattice fill pi / sqrt(18) = 0.7405 of space.
  EXPECT_NEAR(hcp_density_in_periods(1.0, 12, 7, 5, {0.3, 0.2, 0.1}), kPi / std::sqrt(18.0), 1e-12);
  EXPECT_NEAR(hcp_density_in_periods(2.5, 20, 11, 9, {-7.1, 3.3, 0.9}), kPi / std::sqrt(18.0), 1e-12);
  // A large box not commensurate with the lattice (anchored off the box): within 1 %.
  const double r = 1.0;
  const Aabb region{{0, 0, 0}, {100, 100, 100}};
  std::size_t n = 0;
  for (const Vec3& p : hcp_sites_in({{-2.74, -3.22, -2.58}, {103, 103, 103}}, r)) n += region.contains(p);
  const double density = static_cast<double>(n) * 4.0 / 3.0 * kPi * r * r * r / region.volume();
  EXPECT_NEAR(density / (kPi / std::sqrt(18.0)), 1.0, 0.01);
}

TEST(Lattice, TwelveTouchingNeighbours) {
  const double r = 1.5;
  const auto sites = hcp_sites(300, r, {1, 1, 1});
  ASSERT_EQ(sites.size(), 300u);
  Vec3 c{};
  for (const Vec3& p : sites) c += p;
  EXPECT_NEAR(norm(c / 300.0), 0.0, 1e-9);
  // Nearest-neighbour distance is exactly 2r; the innermost site has 12 neighbours.
  double dmin = 1e300;
  for (std::size_t i = 0; i < sites.size(); ++i)
    for (std::size_t j = i + 1; j < sites.size(); ++j) dmin = std::min(dmin, distance(sites[i], sites[j]));
  EXPECT_NEAR(dmin, 2 * r, 1e-9);
  std::size_t centre = 0;
  for (std::size_t i = 0; i < sites.size(); ++i)
    if (norm(sites[i]) < norm(sites[centre])) centre = i;
  int touching = 0;
  for (std::size_t j = 0; j < sites.size(); ++j)
    touching += j != centre && std::abs(distance(sites[centre], sites[j]) - 2 * r) < 1e-9;
  EXPECT_EQ(touching, 12);
}

TEST(Lattice, BlockFollowsTheBoxShape) {
  // For an elongated box the block of sites is elongated the same way.
  const auto sites = hcp_sites(400, 1.0, {4, 1, 1});
  Vec3 lo{1e300, 1e300, 1e300}, hi = -lo;
  for (const Vec3& p : sites) { lo = cwise_min(lo, p); hi = cwise_max(hi, p); }
  const Vec3 s = hi - lo;
  EXPECT_GT(s.x / s.y, 3.0);
  EXPECT_LT(s.x / s.y, 5.0);
}

std::vector<Grain> grains_for(GrainShape shape, int count, double size, std::uint64_t seed) {
  GrainParams p;
  p.shapes = {shape};
  p.count = count;
  p.size = size;
  return make_grains(p, seed, 1);
}

// Independent check of a packing: for every pair of grains, the minimum distance
// between their surfaces (triangle by triangle, not GJK) is at least the gap, and
// neither contains the other (winding number of a vertex).
// Returns the number of grain pairs close enough to need the triangle test.
int expect_gap_respected(const std::vector<Grain>& grains, const std::vector<Pose>& poses, double gap) {
  std::vector<TriMesh> world;
  std::vector<Vec3> centres;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    world.push_back(grains[i].mesh.transformed(poses[i]));
    centres.push_back(poses[i].apply(grains[i].bounding_sphere.center));
  }
  double smallest = 1e300;
  int pairs_checked = 0;
  for (std::size_t i = 0; i < grains.size(); ++i)
    for (std::size_t j = i + 1; j < grains.size(); ++j) {
      const double reach = grains[i].bounding_sphere.radius + grains[j].bounding_sphere.radius + gap;
      if (distance(centres[i], centres[j]) >= reach) continue;
      ++pairs_checked;
      const double d = mesh_surface_distance(world[i], world[j]);
      smallest = std::min(smallest, d);
      EXPECT_GE(d, gap * (1 - 1e-9)) << "grains " << i << " and " << j;
      EXPECT_LT(winding_number(world[j], world[i].vertices[0]), 0.5);
      EXPECT_LT(winding_number(world[i], world[j].vertices[0]), 0.5);
    }
  EXPECT_GT(pairs_checked, 0);
  ::testing::Test::RecordProperty("smallest_gap", std::to_string(smallest));
  return pairs_checked;
}

TEST(Packing, PaperCaseReachesFortyPercentWithGaps) {
  // Paper, Fig. 16 left: 125 randomized tetrahedra, 46 um, 40 % in a 160 um cube.
  const auto grains = grains_for(GrainShape::Tetrahedron, 125, 46.0, 1);
  PackingParams p;
  const Packing pk = pack_grains(grains, p, 1);
  EXPECT_NEAR(pk.stats.fraction, 0.40, 1e-6);
  EXPECT_NEAR(box_fraction(grains, pk.poses, p.box), 0.40, 1e-6);  // recomputed independently
  EXPECT_GT(pk.stats.compaction_sweeps, 0);
  EXPECT_GT(pk.stats.relaxed_grains, 0);
  // Dense: more grain pairs within reach of each other than there are grains.
  EXPECT_GT(expect_gap_respected(grains, pk.poses, p.min_gap), 125);
  EXPECT_EQ(pk.stats.face_clearance_violations, 0);
  const Element e = cut_element(grains, pk.poses, p.box);
  EXPECT_NEAR(e.grain_fraction, 0.40, 0.002);
  // The paper reports 111 grains left after the cut; with the nominal (FEPA) grain
  // size the same case gives 105-113 over seeds 1-10, mean 108 (docs/grains.md).
  EXPECT_GE(e.grains.size(), 100u);
  EXPECT_LE(e.grains.size(), 120u);
}

TEST(Packing, PaperGrainsTowardAPlane) {
  // The column arrangement over the element's footprint lets compaction along the
  // plane's normal fill the element; it jams earlier than compaction toward the
  // centre (0.33-0.37 against 0.45-0.49 for seeds 1-4, docs/packing.md), so 30 %.
  const auto grains = grains_for(GrainShape::Tetrahedron, 125, 46.0, 1);
  PackingParams p;
  p.compact_toward = CompactionTarget::Plane;
  p.volume_fraction = 0.30;
  p.relax_sweeps = 20;
  for (int axis : {0, 2}) {
    p.plane_axis = axis;
    const Packing pk = pack_grains(grains, p, 1);
    EXPECT_NEAR(box_fraction(grains, pk.poses, p.box), 0.30, 0.002) << "axis " << axis;
    expect_gap_respected(grains, pk.poses, p.min_gap);
  }
}

TEST(Packing, RotationsMakeCompactionDenser) {
  // Translations alone jam earlier (paper: rotations make compaction "more
  // efficient"): a target both reach, and the jamming fraction with and without.
  const auto grains = grains_for(GrainShape::Tetrahedron, 125, 46.0, 2);
  PackingParams p;
  p.rotations = false;
  p.volume_fraction = 0.30;
  p.relax = false;
  const Packing pk = pack_grains(grains, p, 2);
  EXPECT_NEAR(box_fraction(grains, pk.poses, p.box), 0.30, 0.002);
  expect_gap_respected(grains, pk.poses, p.min_gap);
  auto jammed_at = [&](bool rotations) {
    PackingParams q = p;
    q.rotations = rotations;
    q.volume_fraction = 0.7;
    try {
      pack_grains(grains, q, 2);
    } catch (const UnreachableTarget& e) {
      return e.best;
    }
    return 1.0;
  };
  EXPECT_GT(jammed_at(true), jammed_at(false) + 0.02);
}

struct OtherSpec {
  GrainShape shape;
  double fraction;
  Vec3 box;
  CompactionTarget compact_toward;
  int count;
};

class PackingSpecs : public ::testing::TestWithParam<OtherSpec> {};

TEST_P(PackingSpecs, ReachTargetWithGaps) {
  const OtherSpec s = GetParam();
  const auto grains = grains_for(s.shape, s.count, 40.0, 7);
  PackingParams p;
  p.box = {{0, 0, 0}, s.box};
  p.volume_fraction = s.fraction;
  p.compact_toward = s.compact_toward;
  p.relax_sweeps = 30;
  const Packing pk = pack_grains(grains, p, 7);
  EXPECT_NEAR(box_fraction(grains, pk.poses, p.box), s.fraction, 0.002);
  expect_gap_respected(grains, pk.poses, p.min_gap);
  const Element e = cut_element(grains, pk.poses, p.box);
  EXPECT_NEAR(e.grain_fraction, s.fraction, 0.002);
}

INSTANTIATE_TEST_SUITE_P(
    OtherSolidsFractionsBoxes, PackingSpecs,
    ::testing::Values(OtherSpec{GrainShape::Octahedron, 0.35, {150, 150, 150}, CompactionTarget::Center, 110},
                      OtherSpec{GrainShape::Hexahedron, 0.45, {180, 140, 120}, CompactionTarget::Center, 120},
                      OtherSpec{GrainShape::Icosahedron, 0.30, {140, 140, 140}, CompactionTarget::Plane, 120}),
    [](const ::testing::TestParamInfo<OtherSpec>& param_info) {
      const OtherSpec& s = param_info.param;
      return std::string(shape_name(s.shape)) + "_" +
             std::to_string(static_cast<int>(std::lround(100 * s.fraction))) + "percent_" +
             (s.compact_toward == CompactionTarget::Center ? "centre" : "plane");
    });

TEST(Packing, ScalingMeetsALowerFractionExactly) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 125, 46.0, 2);
  PackingParams p;
  p.volume_fraction = 0.03;  // below the close packing's ~0.06: the lattice is scaled up
  p.relax = false;
  const Packing pk = pack_grains(grains, p, 2);
  EXPECT_GT(pk.stats.initial_fraction, 0.03);
  EXPECT_GT(pk.stats.lattice_scale, 1.0);
  EXPECT_EQ(pk.stats.compaction_sweeps, 0);
  EXPECT_NEAR(box_fraction(grains, pk.poses, p.box), 0.03, 1e-9);
}

TEST(Packing, RelaxationMovesOnlyInnerGrainsAndKeepsTheFraction) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 125, 46.0, 3);
  PackingParams fixed;
  fixed.relax = false;
  PackingParams relaxed;
  const Packing a = pack_grains(grains, fixed, 3), b = pack_grains(grains, relaxed, 3);
  const Aabb inner{fixed.box.lo + Vec3{1, 1, 1} * fixed.min_gap, fixed.box.hi - Vec3{1, 1, 1} * fixed.min_gap};
  int moved = 0;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    const TriMesh w = grains[i].mesh.transformed(a.poses[i]);
    bool is_inner = true;
    for (const Vec3& v : w.vertices) is_inner = is_inner && inner.contains(v);
    const bool same = a.poses[i].translation == b.poses[i].translation && a.poses[i].rotation.m == b.poses[i].rotation.m;
    if (!is_inner) {
      EXPECT_TRUE(same) << "grain " << i << " is cut by the box (or outside) and must stay fixed";
    }
    moved += !same;
  }
  EXPECT_GT(moved, 0);
  EXPECT_LE(moved, b.stats.relaxed_grains);  // only inner grains may move (checked above)
  EXPECT_NEAR(box_fraction(grains, b.poses, relaxed.box), box_fraction(grains, a.poses, fixed.box), 1e-12);
  expect_gap_respected(grains, b.poses, relaxed.min_gap);
  double sum = 0;
  for (double o : b.stats.octant_grain_fractions) sum += o;
  EXPECT_NEAR(sum / 8.0, b.stats.fraction, 1e-9);  // octants partition the box
}

TEST(Packing, UnreachableFractionIsReportedWithBestFound) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 125, 46.0, 1);
  PackingParams p;
  p.volume_fraction = 0.9;
  try {
    pack_grains(grains, p, 1);
    FAIL() << "0.9 cannot be reached";
  } catch (const UnreachableTarget& e) {
    EXPECT_GT(e.best, 0.0);
    EXPECT_LT(e.best, 0.9);
    EXPECT_NE(std::string(e.what()).find("0.900"), std::string::npos);
  }
  // Jamming (enough total volume, but the grains cannot pack that densely).
  const auto big = grains_for(GrainShape::Tetrahedron, 125, 60.0, 1);
  p.volume_fraction = 0.75;
  p.max_sweeps = 300;
  EXPECT_THROW(pack_grains(big, p, 1), UnreachableTarget);
}

TEST(Packing, DeterministicForSameSeed) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 60, 46.0, 4);
  PackingParams p;
  p.box = {{0, 0, 0}, {130, 130, 130}};
  const Packing a = pack_grains(grains, p, 4), b = pack_grains(grains, p, 4), c = pack_grains(grains, p, 5);
  for (std::size_t i = 0; i < grains.size(); ++i) {
    EXPECT_EQ(a.poses[i].translation, b.poses[i].translation);
    EXPECT_EQ(a.poses[i].rotation.m, b.poses[i].rotation.m);
  }
  EXPECT_NE(a.poses[0].translation, c.poses[0].translation);
}

TEST(Packing, CancelledByProgressCallback) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 125, 46.0, 1);
  PackingParams p;
  int calls = 0;
  EXPECT_THROW(pack_grains(grains, p, 1, [&](const std::string& stage, double) {
                 EXPECT_EQ(stage, "packing");
                 return ++calls < 3;
               }),
               Cancelled);
  EXPECT_EQ(calls, 3);
}

TEST(Packing, InvalidParametersThrow) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 10, 46.0, 1);
  PackingParams p;
  p.min_gap = 0;
  EXPECT_THROW(pack_grains(grains, p, 1), std::invalid_argument);
  p = PackingParams{};
  p.volume_fraction = 1.2;
  EXPECT_THROW(pack_grains(grains, p, 1), std::invalid_argument);
  p = PackingParams{};
  p.box = {{0, 0, 0}, {0, 1, 1}};
  EXPECT_THROW(pack_grains(grains, p, 1), std::invalid_argument);
}

TEST(MonteCarloPacking, PaperCaseMeetsTheFractionWithGaps) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 125, 46.0, 1);
  PackingParams p;
  p.method = PackingMethod::MonteCarlo;
  const Packing pk = pack_grains(grains, p, 1);
  const std::vector<Grain> all = with_images(grains, pk);
  ASSERT_EQ(all.size(), pk.poses.size());
  EXPECT_EQ(all.size(), grains.size() + pk.image_of.size());
  EXPECT_EQ(pk.stats.images, static_cast<int>(pk.image_of.size()));
  EXPECT_NEAR(pk.stats.fraction, 0.40, 1e-9);
  EXPECT_NEAR(box_fraction(all, pk.poses, p.box), 0.40, 1e-9);  // recomputed
  // The cell held every grain at the target and is at least the box.
  double total = 0;
  for (const Grain& g : grains) total += g.volume;
  const Vec3 c = pk.stats.cell_size;
  EXPECT_NEAR(total / (c.x * c.y * c.z), 0.40, 1e-9);
  EXPECT_GE(c.x, p.box.size().x);
  EXPECT_GT(expect_gap_respected(all, pk.poses, p.min_gap), 125);  // exact surface distances
  EXPECT_EQ(pk.stats.face_clearance_violations, 0);
  const Element e = cut_element(all, pk.poses, p.box);
  EXPECT_NEAR(e.grain_fraction, 0.40, 1e-9);
  EXPECT_GE(e.grains.size(), 100u);
  EXPECT_LE(e.grains.size(), 150u);
}

TEST(MonteCarloPacking, DenseEndUnderPressure) {
  // Hexahedra at 0.62 with the 1 um gap (60 grains of 40 um, a 100 um box): the
  // shrinking compression stalls below it (0.593); the isobaric sweeps after it reach
  // it, and every pair keeps the gap. (The other shapes' dense end: the Python grid.)
  {
    const double target = 0.62;
    const auto grains = grains_for(GrainShape::Hexahedron, 60, 40.0, 11);
    PackingParams p;
    p.method = PackingMethod::MonteCarlo;
    p.box = {{0, 0, 0}, {100, 100, 100}};
    p.volume_fraction = target;
    p.max_sweeps = 500000;  // the spec's default for this method (0)
    const Packing pk = pack_grains(grains, p, 11);
    EXPECT_GT(pk.stats.pressure_sweeps, 0) << target;
    EXPECT_GT(pk.stats.volume_moves_accepted, 0) << target;
    EXPECT_GT(pk.stats.final_pressure, 0.0) << target;
    const std::vector<Grain> all = with_images(grains, pk);
    EXPECT_NEAR(box_fraction(all, pk.poses, p.box), target, 1e-9);
    expect_gap_respected(all, pk.poses, p.min_gap);
    EXPECT_EQ(pk.stats.face_clearance_violations, 0);
  }
  // Loose, the shrinking compression meets the target alone.
  const auto grains = grains_for(GrainShape::Octahedron, 60, 40.0, 11);
  PackingParams p;
  p.method = PackingMethod::MonteCarlo;
  p.box = {{0, 0, 0}, {100, 100, 100}};
  p.volume_fraction = 0.40;
  EXPECT_EQ(pack_grains(grains, p, 11).stats.pressure_sweeps, 0);
}

TEST(MonteCarloPacking, DeterministicForSameSeed) {
  const auto grains = grains_for(GrainShape::Octahedron, 60, 40.0, 4);
  PackingParams p;
  p.method = PackingMethod::MonteCarlo;
  p.box = {{0, 0, 0}, {110, 110, 110}};
  p.volume_fraction = 0.3;
  const Packing a = pack_grains(grains, p, 4), b = pack_grains(grains, p, 4), c = pack_grains(grains, p, 5);
  ASSERT_EQ(a.poses.size(), b.poses.size());
  for (std::size_t i = 0; i < a.poses.size(); ++i) {
    EXPECT_EQ(a.poses[i].translation, b.poses[i].translation);
    EXPECT_EQ(a.poses[i].rotation.m, b.poses[i].rotation.m);
  }
  EXPECT_EQ(a.image_of, b.image_of);
  EXPECT_NE(a.poses[0].translation, c.poses[0].translation);
}

TEST(MonteCarloPacking, TooFewGrainsAndJammingAreReported) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 40, 46.0, 1);
  PackingParams p;
  p.method = PackingMethod::MonteCarlo;
  try {
    pack_grains(grains, p, 1);
    ADD_FAILURE() << "40 grains cannot fill 40 % of a 160 um box";
  } catch (const UnreachableTarget& e) {
    EXPECT_NE(std::string(e.what()).find("grains.count: at least"), std::string::npos) << e.what();
    EXPECT_LT(e.best, 0.4);
  }
  const auto many = grains_for(GrainShape::Tetrahedron, 150, 46.0, 1);
  p.box = {{0, 0, 0}, {130, 130, 130}};
  p.volume_fraction = 0.75;  // beyond any random packing of these grains with a gap
  p.max_sweeps = 300;
  try {
    pack_grains(many, p, 1);
    ADD_FAILURE() << "0.75 reached";
  } catch (const UnreachableTarget& e) {
    EXPECT_NE(std::string(e.what()).find("Monte Carlo compression"), std::string::npos) << e.what();
    EXPECT_GT(e.best, 0.15);  // compressed beyond the random start (0.10)
    EXPECT_LT(e.best, 0.75);
  }
}

TEST(MonteCarloPacking, WithImagesCopiesGrainsWithNewIds) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 3, 46.0, 1);
  Packing pk;
  pk.poses.resize(5);
  pk.image_of = {2, 0};
  const std::vector<Grain> all = with_images(grains, pk);
  ASSERT_EQ(all.size(), 5u);
  EXPECT_EQ(all[3].id, grains[2].id + 1);
  EXPECT_EQ(all[4].id, grains[2].id + 2);
  EXPECT_EQ(all[3].mesh.vertices, grains[2].mesh.vertices);
  EXPECT_EQ(all[4].volume, grains[0].volume);
  EXPECT_EQ(with_images(grains, Packing{}).size(), 3u);
}


TEST(PeriodicPacking, GrainsFillingSumToTheVolumeExactly) {
  const auto grains = grains_for(GrainShape::Tetrahedron, 50, 46.0, 2);
  double total = 0;
  for (const Grain& g : grains) total += g.volume;
  const double volume = 0.6 * total;
  const std::size_t k = grains_filling_count(grains, volume);
  double before = 0;
  for (std::size_t i = 0; i + 1 < k; ++i) before += grains[i].volume;
  // The prefix nearest the volume: one grain fewer or more is farther from it.
  const double with_k = before + grains[k - 1].volume;
  EXPECT_LE(std::abs(with_k - volume), std::abs(before - volume));
  EXPECT_LE(std::abs(with_k - volume), std::abs(with_k + grains[k].volume - volume));
  const std::vector<Grain> filled = grains_filling(grains, volume);
  ASSERT_EQ(filled.size(), k);
  double sum = 0;
  for (const Grain& g : filled) sum += g.volume;
  EXPECT_NEAR(sum / volume, 1.0, 1e-13);
  const double s = std::cbrt(volume / with_k);
  EXPECT_NEAR(filled[3].size, grains[3].size * s, 1e-12);
  EXPECT_NEAR(filled[3].bounding_sphere.radius, grains[3].bounding_sphere.radius * s, 1e-12);
  EXPECT_NEAR(signed_volume(filled[3].mesh), grains[3].volume * s * s * s, 1e-9);
  EXPECT_EQ(grains_filling_count(grains, 2.0 * total), 0u);
  EXPECT_THROW(grains_filling(grains, 2.0 * total), std::invalid_argument);
}

TEST(PeriodicPacking, ImagesOfAGrainAtACornerAndInTheMiddle) {
  const auto grains = grains_for(GrainShape::Octahedron, 2, 40.0, 3);
  const Aabb box{{0, 0, 0}, {100, 100, 100}};
  std::vector<Pose> poses(2);
  poses[0].translation = {101.0, -1.0, 199.0};  // wraps to (1, 99, 99): a corner, 7 images
  poses[1].translation = {50.0, 50.0, 50.0};    // clear of every face: none
  const Packing pk = periodic_images(grains, poses, box);
  EXPECT_EQ(pk.image_of, std::vector<std::int32_t>(7, 0));
  EXPECT_NEAR(pk.poses[0].translation.x, 1.0, 1e-12);
  EXPECT_NEAR(pk.poses[0].translation.y, 99.0, 1e-12);
  EXPECT_NEAR(pk.poses[0].translation.z, 99.0, 1e-12);
  const std::vector<Grain> all = with_images(grains, pk);
  // The grain's pieces in the box add up to the whole grain.
  EXPECT_NEAR(box_fraction(all, pk.poses, box) * box.volume(), grains[0].volume + grains[1].volume, 1e-9);
}

TEST(PeriodicPacking, FillsTheCellWithGapsAcrossItsFaces) {
  const auto created = grains_for(GrainShape::Tetrahedron, 80, 46.0, 1);
  PackingParams p;
  p.method = PackingMethod::MonteCarlo;
  p.periodic = true;
  const std::vector<Grain> grains = grains_filling(created, p.volume_fraction * p.box.volume());
  const Packing pk = pack_grains(grains, p, 1);
  const std::vector<Grain> all = with_images(grains, pk);
  EXPECT_NEAR(pk.stats.fraction, 0.40, 1e-12);
  EXPECT_NEAR(box_fraction(all, pk.poses, p.box), 0.40, 1e-12);
  EXPECT_GT(pk.image_of.size(), 20u);
  // The periodic face rule: no vertex of a (convex) grain within half the gap of a
  // face plane, at the grain's place in the cell and so at every image.
  for (std::size_t i = 0; i < grains.size(); ++i)
    for (const Vec3& v : grains[i].mesh.vertices) {
      const Vec3 w = pk.poses[i].apply(v);
      for (std::size_t k = 0; k < 3; ++k) {
        EXPECT_GE(std::abs(w[k] - p.box.lo[k]), 0.5 * p.min_gap) << "grain " << i;
        EXPECT_GE(std::abs(w[k] - p.box.hi[k]), 0.5 * p.min_gap) << "grain " << i;
      }
    }
  // Exact surface distances between every grain and image near each other: the gaps
  // hold across the faces.
  EXPECT_GT(expect_gap_respected(all, pk.poses, p.min_gap), 100);
  const Element e = cut_element(all, pk.poses, p.box, 0, true, pk.image_of);
  EXPECT_TRUE(e.periodic);
  EXPECT_NEAR(e.grain_fraction, 0.40, 1e-12);
  for (const ElementGrain& g : e.grains)
    if (g.id >= static_cast<int>(grains.size())) {
      EXPECT_LT(g.source_id, static_cast<int>(grains.size()));
    }
  // Grains that do not fill the cell are refused.
  std::vector<Grain> fewer(grains.begin(), grains.end() - 1);
  EXPECT_THROW(pack_grains(fewer, p, 1), std::invalid_argument);
}

}  // namespace
}  // namespace vitrify
