// Micro-benchmarks of the stages' building blocks and of the paper's case. Speed is
// shown here and in scripts/bench.py, never asserted in tests.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "bond/grain_scene.h"
#include "mesh_shapes.h"
#include "vitrify/element.h"
#include "vitrify/geometry/bounding_sphere.h"
#include "vitrify/geometry/clip.h"
#include "vitrify/geometry/hull.h"
#include "vitrify/geometry/shape_measures.h"
#include "vitrify/grains.h"
#include "vitrify/packing.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

void BM_MakeGrain(benchmark::State& state) {
  const auto shape = static_cast<GrainShape>(state.range(0));
  int id = 0;
  for (auto _ : state) benchmark::DoNotOptimize(make_grain(shape, 46.0, {}, 1, id++));
  state.SetLabel(shape_name(shape));
}
BENCHMARK(BM_MakeGrain)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

void BM_SieveSize(benchmark::State& state) {
  const Grain g = make_grain(GrainShape::Tetrahedron, 46.0, {}, 1, 0);
  for (auto _ : state) benchmark::DoNotOptimize(sieve_size(g.mesh));
}
BENCHMARK(BM_SieveSize)->Unit(benchmark::kMicrosecond);

void BM_ConvexHull(benchmark::State& state) {
  Rng rng(3);
  std::vector<Vec3> pts;
  for (int i = 0; i < state.range(0); ++i) pts.push_back(rng.unit_vector() * rng.uniform(0.5, 1.0));
  for (auto _ : state) benchmark::DoNotOptimize(convex_hull(pts));
}
BENCHMARK(BM_ConvexHull)->Arg(16)->Arg(64)->Unit(benchmark::kMicrosecond);

void BM_MinEnclosingSphere(benchmark::State& state) {
  const Grain g = make_grain(GrainShape::Icosahedron, 46.0, {}, 1, 0);
  for (auto _ : state) benchmark::DoNotOptimize(min_enclosing_sphere(g.mesh.vertices));
}
BENCHMARK(BM_MinEnclosingSphere);

// A grain straddling a box corner: three clips with caps.
void BM_ClipToBoxCorner(benchmark::State& state) {
  Grain g = make_grain(GrainShape::Tetrahedron, 46.0, {}, 1, 0);
  const TriMesh m = g.mesh.transformed({Mat3::identity(), {2, 3, 4}});
  const Aabb box{{0, 0, 0}, {160, 160, 160}};
  for (auto _ : state) benchmark::DoNotOptimize(clip_mesh_to_box(m, box));
}
BENCHMARK(BM_ClipToBoxCorner);

// The paper's case, packing stage only (grains made once).
void BM_PackPaperCase(benchmark::State& state) {
  const auto grains = make_grains(GrainParams{}, 1, 0);
  for (auto _ : state) benchmark::DoNotOptimize(pack_grains(grains, PackingParams{}, 1));
}
BENCHMARK(BM_PackPaperCase)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vitrify

// --- bond queries: the paper's plain loops against Embree, by grain resolution ------
namespace vitrify {
namespace {

// A scene of 27 grains (a 3 x 3 x 3 block of spheres with `faces` triangles each), as
// the bond stage builds it; queries go to the middle grain.
struct QueryScene {
  std::vector<TriMesh> grains;
  std::unique_ptr<GrainScene> scene;
  explicit QueryScene(int rings) {
    for (int i = 0; i < 27; ++i) {
      const Vec3 c{40.0 * (i % 3), 40.0 * ((i / 3) % 3), 40.0 * (i / 9)};
      grains.push_back(testing::make_uv_sphere(18.0, rings, 2 * rings, c));
    }
    scene = std::make_unique<GrainScene>(grains);
  }
};

// Axis exits (eqs. 3-4): Embree ray or the plain loop; by grain resolution.
void BM_AxisExit(benchmark::State& state) {
  const bool embree = state.range(0) != 0;
  const QueryScene qs(static_cast<int>(state.range(1)));
  const std::size_t k = 13;  // the middle grain
  const Vec3 c{40, 40, 40};
  Rng rng(1);
  std::vector<Vec3> targets;
  for (int i = 0; i < 64; ++i) targets.push_back(c + rng.unit_vector() * 40.0);
  std::size_t i = 0;
  for (auto _ : state) {
    const Vec3& t = targets[i++ % targets.size()];
    benchmark::DoNotOptimize(embree ? qs.scene->axis_exit(k, c, t) : axis_exit_plain(qs.grains[k], c, t));
  }
  state.SetLabel(std::string(embree ? "embree" : "plain") + ", " + std::to_string(qs.grains[k].num_triangles()) +
                 " triangles per grain");
}
BENCHMARK(BM_AxisExit)->ArgsProduct({{0, 1}, {4, 16, 64}});

// Circle clearances (eqs. 6-12): Embree point query or the plain loop.
void BM_CircleClearance(benchmark::State& state) {
  const bool embree = state.range(0) != 0;
  const QueryScene qs(static_cast<int>(state.range(1)));
  const std::size_t k = 13;
  const Vec3 c{40, 40, 40};
  Rng rng(2);
  std::vector<std::pair<Vec3, Vec3>> queries;
  for (int i = 0; i < 64; ++i) queries.emplace_back(c + rng.unit_vector() * 8.0, rng.unit_vector());
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [q, n] = queries[i++ % queries.size()];
    benchmark::DoNotOptimize(embree ? qs.scene->circle_clearance(k, q, n, 40.0)
                                    : circle_clearance_plain(qs.grains[k], q, n, 40.0));
  }
  state.SetLabel(std::string(embree ? "embree" : "plain") + ", " + std::to_string(qs.grains[k].num_triangles()) +
                 " triangles per grain");
}
BENCHMARK(BM_CircleClearance)->ArgsProduct({{0, 1}, {4, 16, 64}});

}  // namespace
}  // namespace vitrify
