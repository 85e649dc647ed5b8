#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "mesh_fixtures.h"
#include "vitrify/geometry/clip.h"
#include "vitrify/geometry/hull.h"
#include "vitrify/grains.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {
using namespace testing;  // the fixtures of mesh_fixtures.h

TEST(ClipMesh, AnyPlaneThroughCubeCentreHalvesIt) {
  Rng rng(17);
  const TriMesh cube = make_box({-1, -1, -1}, {1, 1, 1});
  for (int i = 0; i < 200; ++i) {
    const Vec3 n = rng.unit_vector();
    const ClipResult r = clip_mesh(cube, {n, 0.0});
    ASSERT_TRUE(r.cut);
    ASSERT_VALID_MESH(r.mesh);
    EXPECT_NEAR(signed_volume(r.mesh), 4.0, 1e-12);
  }
}

TEST(ClipMesh, ComplementaryHalvesSumToTotal) {
  Rng rng(3);
  const TriMesh sphere = make_uv_sphere(1.0, 16, 24);
  const double total = signed_volume(sphere);
  for (int i = 0; i < 200; ++i) {
    const Vec3 n = rng.unit_vector();
    const double off = rng.uniform(-0.9, 0.9);
    const ClipResult a = clip_mesh(sphere, {n, off});
    const ClipResult b = clip_mesh(sphere, {-n, -off});
    ASSERT_VALID_MESH(a.mesh);
    ASSERT_VALID_MESH(b.mesh);
    EXPECT_NEAR(signed_volume(a.mesh) + signed_volume(b.mesh), total, 1e-12);
  }
}

// A torus about z (genus 1): a plane z = c with |c| < r cuts it in an annulus, a cap
// with a hole.
TriMesh torus(double R, double r, int nu, int nv) {
  TriMesh m;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * kPi * i / nu, v = 2 * kPi * (j + 0.5) / nv;
      m.vertices.push_back({(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
    }
  auto id = [&](int i, int j) { return ((i + nu) % nu) * nv + (j + nv) % nv; };
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return m;
}

TEST(ClipMesh, CapWithAHoleIsBridged) {
  const TriMesh t = torus(3.0, 1.0, 32, 16);
  ASSERT_VALID_MESH(t);
  const double total = signed_volume(t);
  // The vertex rings sit at v = (j + 1/2) 2 pi / 16, symmetric about z = 0: the
  // plane through the middle halves the polyhedron exactly.
  const ClipResult half = clip_mesh(t, {{0, 0, 1}, 0.0});
  ASSERT_VALID_MESH(half.mesh);
  EXPECT_NEAR(signed_volume(half.mesh), total / 2, 1e-12 * total);
  for (double c : {-0.7, -0.2, 0.35, 0.8}) {
    const ClipResult a = clip_mesh(t, {{0, 0, 1}, c}), b = clip_mesh(t, {{0, 0, -1}, -c});
    ASSERT_VALID_MESH(a.mesh);
    ASSERT_VALID_MESH(b.mesh);
    EXPECT_NEAR(signed_volume(a.mesh) + signed_volume(b.mesh), total, 1e-12 * total) << c;
  }
  // Tilted planes through the hole, and through the tube only (two separate loops).
  Rng rng(8);
  for (int k = 0; k < 50; ++k) {
    const Vec3 n = rng.unit_vector_within({0, 0, 1}, 0.25);
    const double off = rng.uniform(-0.5, 0.5);
    const ClipResult a = clip_mesh(t, {n, off}), b = clip_mesh(t, {-n, -off});
    ASSERT_VALID_MESH(a.mesh);
    ASSERT_VALID_MESH(b.mesh);
    EXPECT_NEAR(signed_volume(a.mesh) + signed_volume(b.mesh), total, 1e-12 * total) << k;
  }
}

TEST(ClipToBox, NonConvexGrainAtACornerIsRecappedValid) {
  // A lumpy (non-convex) grain across a box corner: three caps, each triangulated
  // again from its outline; the volume equals the fan-capped volume_inside_box.
  Rng rng(12);
  int recapped = 0;
  for (int k = 0; k < 40; ++k) {
    const TriMesh g = testing::make_lumpy_sphere(10.0, 0.35, 0.4 * k, 14, 20);
    Pose p;
    p.rotation = rng.rotation();
    p.translation = Vec3{rng.uniform(-6, 6), rng.uniform(-6, 6), rng.uniform(-6, 6)};
    const TriMesh w = g.transformed(p);
    const Aabb box{{0, 0, 0}, {40, 40, 40}};
    const ClipResult r = clip_mesh_to_box(w, box, 0.0, true);
    if (r.mesh.triangles.empty()) continue;
    ASSERT_VALID_MESH(r.mesh);
    ASSERT_EQ(r.tags.size(), r.mesh.triangles.size());
    EXPECT_NEAR(signed_volume(r.mesh), volume_inside_box(w, box), 1e-9 * signed_volume(w)) << k;
    std::set<std::int32_t> faces(r.tags.begin(), r.tags.end());
    recapped += faces.size() >= 3;  // -1 plus at least two caps
  }
  EXPECT_GT(recapped, 10);
}

TEST(ClipMesh, SphericalCapVolume) {
  // Cap of height h of a fine sphere: V = pi h^2 (3r - h) / 3.
  const TriMesh sphere = make_uv_sphere(1.0, 200, 400);
  const double h = 0.6;
  const ClipResult r = clip_mesh(sphere, {{0, 0, -1}, -(1.0 - h)});
  EXPECT_NEAR(signed_volume(r.mesh) / (kPi * h * h * (3 - h) / 3), 1.0, 1e-3);
}

TEST(ClipMesh, TetrahedronCornerScalesCubically) {
  // Cutting a regular tetrahedron parallel to a face at fraction t of its height
  // keeps a similar tetrahedron with volume t^3.
  const TriMesh t = make_regular_tetrahedron(2.0);
  const Vec3 apex = t.vertices[0];
  const Vec3 n = normalized(apex);  // face opposite vertex 0 has normal -apex
  const double height = dot(n, apex) - dot(n, t.vertices[1]);
  const double v = signed_volume(t);
  for (double frac : {0.1, 0.35, 0.8}) {
    const ClipResult r = clip_mesh(t, {-n, -(dot(n, apex) - frac * height)});
    ASSERT_VALID_MESH(r.mesh);
    EXPECT_NEAR(signed_volume(r.mesh), v * frac * frac * frac, 1e-12);
  }
}

TEST(ClipMesh, PlaneThroughVerticesAndEdgesExactly) {
  const TriMesh cube = make_cube(1.0);
  // Plane x + y = 1 passes exactly through two vertical edges.
  const ClipResult r = clip_mesh(cube, {{1, 1, 0}, 1.0});
  ASSERT_VALID_MESH(r.mesh);
  EXPECT_NEAR(signed_volume(r.mesh), 0.5, 1e-14);
  // Plane through one corner region only: x + y + z <= 1 keeps the corner tetrahedron.
  const ClipResult c = clip_mesh(cube, {{1, 1, 1}, 1.0});
  ASSERT_VALID_MESH(c.mesh);
  EXPECT_NEAR(signed_volume(c.mesh), 1.0 / 6.0, 1e-14);
  // A plane on a face keeps everything or nothing.
  const ClipResult all = clip_mesh(cube, {{0, 0, 1}, 1.0});
  EXPECT_TRUE(all.cut);  // touching counts as cut
  EXPECT_FALSE(clip_mesh(cube, {{0, 0, 1}, 1.5}).cut);
  EXPECT_NEAR(signed_volume(all.mesh), 1.0, 1e-15);
  const ClipResult none = clip_mesh(cube, {{0, 0, 1}, 0.0});
  EXPECT_TRUE(none.mesh.triangles.empty());
}

TEST(ClipMesh, SnapAvoidsSlivers) {
  // A plane 1e-9 below the top face: without snapping the cut leaves a 1e-9 slab
  // boundary; with snap = 1e-6 the top vertices move onto the plane.
  const TriMesh cube = make_cube(1.0);
  const ClipResult r = clip_mesh(cube, {{0, 0, 1}, 1.0 - 1e-9}, 1e-6);
  ASSERT_VALID_MESH(r.mesh);
  EXPECT_EQ(r.mesh.num_vertices(), 8u);
  EXPECT_NEAR(signed_volume(r.mesh), 1.0 - 1e-9, 1e-14);
}

TEST(ClipToBox, ShiftedCube) {
  const TriMesh cube = make_box({0.3, 0.2, 0.1}, {1.3, 1.2, 1.1});
  const Aabb box{{0, 0, 0}, {1, 1, 1}};
  const ClipResult r = clip_mesh_to_box(cube, box);
  ASSERT_VALID_MESH(r.mesh);
  EXPECT_NEAR(signed_volume(r.mesh), 0.7 * 0.8 * 0.9, 1e-14);
  EXPECT_NEAR(volume_inside_box(cube, box), 0.7 * 0.8 * 0.9, 1e-14);
  EXPECT_EQ(volume_inside_box(make_box({2, 2, 2}, {3, 3, 3}), box), 0.0);
}

TEST(ClipToBox, RandomConvexPolyhedraMatchMonteCarlo) {
  Rng rng(99);
  const Aabb box{{0, 0, 0}, {1, 1, 1}};
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Vec3> pts;
    const Vec3 c{rng.uniform(0.5, 1.2), rng.uniform(-0.2, 0.5), rng.uniform(0.3, 0.7)};
    for (int i = 0; i < 30; ++i) pts.push_back(c + rng.unit_vector() * rng.uniform(0.2, 0.6));
    const TriMesh hull = convex_hull(pts);
    const ClipResult r = clip_mesh_to_box(hull, box);
    ASSERT_VALID_MESH(r.mesh);
    // Monte Carlo over the box with a point-in-convex test by face planes.
    const int n = 400000;
    int inside = 0;
    for (int i = 0; i < n; ++i) {
      const Vec3 p{rng.uniform(), rng.uniform(), rng.uniform()};
      bool in = true;
      for (const Triangle& t : hull.triangles) {
        const Vec3& a = hull.vertices[static_cast<std::size_t>(t[0])];
        if (dot(cross(hull.vertices[static_cast<std::size_t>(t[1])] - a, hull.vertices[static_cast<std::size_t>(t[2])] - a), p - a) > 0) {
          in = false;
          break;
        }
      }
      inside += in;
    }
    const double mc = double(inside) / n;
    EXPECT_NEAR(signed_volume(r.mesh), mc, 4 * std::sqrt(mc * (1 - mc) / n) + 1e-4);
    EXPECT_NEAR(volume_inside_box(hull, box), signed_volume(r.mesh), 1e-14);
  }
}

// Randomized robustness: grains placed so that a vertex lies exactly on a box face,
// or within 1e-12 or 1e-7 of it (where cut points cluster), must still give closed,
// valid meshes whose volumes add up with the complementary cut.
TEST(ClipToBox, GrainsWithVerticesOnAndNearFacesStayValid) {
  std::vector<Grain> pool;
  for (int i = 0; i < 40; ++i) pool.push_back(make_grain(static_cast<GrainShape>(i % 4), 40.0, {}, 9, i));
  Rng rng(123);
  const Aabb box{{0, 0, 0}, {160, 160, 160}};
  int checked = 0;
  for (int it = 0; it < 3000; ++it) {
    const Grain& g = pool[rng.below(pool.size())];
    Pose p;
    p.rotation = rng.rotation();
    p.translation = {rng.uniform(-30, 190), rng.uniform(-30, 190), rng.uniform(-30, 190)};
    const int mode = static_cast<int>(rng.below(4));
    const std::size_t axis = rng.below(3);
    const double face = rng.bernoulli(0.5) ? 0.0 : 160.0;
    if (mode > 0) {
      const Vec3 v = p.rotation * g.mesh.vertices[rng.below(g.mesh.vertices.size())];
      const double eps = (mode == 1 ? 0.0 : mode == 2 ? 1e-12 : 1e-7) * (rng.bernoulli(0.5) ? 1 : -1);
      p.translation[axis] = face - v[axis] + eps;
    }
    const TriMesh w = g.mesh.transformed(p);
    const ClipResult r = clip_mesh_to_box(w, box);
    if (r.mesh.triangles.empty()) continue;
    ++checked;
    ASSERT_VALID_MESH(r.mesh) << "iteration " << it << ", mode " << mode;
    // Volume of the part inside plus the part beyond the face plane = whole grain, up
    // to the clipper's snap floor (vertices move by <= 1e-6 of the size: ~1e-9 in volume).
    const Vec3 n = axis == 0 ? Vec3{1, 0, 0} : axis == 1 ? Vec3{0, 1, 0} : Vec3{0, 0, 1};
    const ClipResult below = clip_mesh(w, {n, face}), above = clip_mesh(w, {-n, -face});
    EXPECT_NEAR(signed_volume(below.mesh) + signed_volume(above.mesh), g.volume, 1e-8 * g.volume);
  }
  EXPECT_GT(checked, 500);
}

}  // namespace
}  // namespace vitrify
