// GJK distance / separation queries on grain-like convex point sets.
//
// Each benchmark cycles over 64 pre-built pairs (random ellipsoidal point sets of
// size ~1 in random poses), so the branch predictor cannot learn a single case. The
// pairs are placed at an exact surface distance: B is first put far away, then moved
// along the GJK normal n = (pb - pa)/d by (target - d); translating one body along
// the separating normal changes the distance by exactly that amount.
#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <vector>

#include "geometry/collision.h"
#include "vitrify/geometry/vec.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

constexpr std::size_t kPairs = 64;

struct Pair {
  std::vector<Vec3> a, b;
};

std::vector<Vec3> ellipsoid_points(Rng& rng, int n, const Vec3& center) {
  const Mat3 rot = rng.rotation();
  const Vec3 axes{rng.uniform(0.25, 0.5), rng.uniform(0.25, 0.5), rng.uniform(0.25, 0.5)};
  std::vector<Vec3> pts;
  for (int i = 0; i < n; ++i) {
    const Vec3 u = rng.unit_vector();
    pts.push_back(rot * Vec3{axes.x * u.x, axes.y * u.y, axes.z * u.z} + center);
  }
  return pts;
}

// `target` >= 0: exact surface distance. target < 0: B pushed |target| past contact
// along the normal (overlapping).
std::vector<Pair> make_pairs(int n, double target) {
  Rng rng(0xC0111DE, Stream::Packing, static_cast<std::uint64_t>(n));
  std::vector<Pair> pairs;
  for (std::size_t i = 0; i < kPairs; ++i) {
    Pair p;
    p.a = ellipsoid_points(rng, n, {0, 0, 0});
    p.b = ellipsoid_points(rng, n, rng.unit_vector() * 3.0);
    const ConvexDistance r = convex_distance(p.a, p.b);
    const Vec3 shift = (r.point_b - r.point_a) / r.distance * (target - r.distance);
    for (Vec3& v : p.b) v += shift;
    pairs.push_back(std::move(p));
  }
  return pairs;
}

constexpr double kNearContact = 0.05;  // 5% of the grain size: a typical packing gap

void BM_ConvexDistance(benchmark::State& state) {
  const auto pairs = make_pairs(static_cast<int>(state.range(0)), kNearContact);
  std::size_t i = 0;
  long iterations = 0;
  for (auto _ : state) {
    const Pair& p = pairs[i++ % kPairs];
    const ConvexDistance r = convex_distance(p.a.data(), p.a.size(), p.b.data(), p.b.size());
    iterations += r.iterations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["gjk_iters"] =
      benchmark::Counter(static_cast<double>(iterations), benchmark::Counter::kAvgIterations);
}

// range(1): gap in permille of the grain size; range(2): distance in permille
// (negative = overlap depth).
void BM_SeparatedBy(benchmark::State& state) {
  const double gap = static_cast<double>(state.range(1)) * 1e-3;
  const auto pairs = make_pairs(static_cast<int>(state.range(0)), static_cast<double>(state.range(2)) * 1e-3);
  std::size_t i = 0;
  long separated = 0;
  for (auto _ : state) {
    const Pair& p = pairs[i++ % kPairs];
    const bool s = separated_by(p.a.data(), p.a.size(), p.b.data(), p.b.size(), gap);
    separated += s;
    benchmark::DoNotOptimize(s);
  }
  state.counters["true_frac"] =
      benchmark::Counter(static_cast<double>(separated), benchmark::Counter::kAvgIterations);
}

BENCHMARK(BM_ConvexDistance)->ArgName("verts")->Arg(8)->Arg(20)->Arg(60);
BENCHMARK(BM_SeparatedBy)
    ->ArgNames({"verts", "gap_pm", "dist_pm"})
    ->Args({20, 30, 50})    // gap clearly kept: lower-bound exit
    ->Args({20, 70, 50})    // gap clearly violated: upper-bound exit
    ->Args({20, 49, 50})    // 2% below the distance
    ->Args({20, 51, 50})    // 2% above the distance
    ->Args({20, 50, 500})   // far apart
    ->Args({20, 50, -100})  // overlapping
    ->Args({8, 30, 50})
    ->Args({60, 30, 50});

}  // namespace
}  // namespace vitrify
