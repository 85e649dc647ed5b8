// Micro-benchmarks of the stages' building blocks and of the paper's case. Speed is
// shown here and in scripts/bench.py, never asserted in tests.
#include <benchmark/benchmark.h>

#include "vitrify/bounding_sphere.h"
#include "vitrify/clip.h"
#include "vitrify/element.h"
#include "vitrify/grains.h"
#include "vitrify/hull.h"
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
