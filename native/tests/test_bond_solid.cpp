// The bond solid (bond/solid.h): convex pieces, the exact volume of their union minus
// the grains, checked against closed forms, quadrature and an independent Monte
// Carlo estimate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "bond/solid.h"
#include "geometry/convex_polytope.h"
#include "mesh_shapes.h"

namespace vitrify {
namespace {

std::vector<Vec3> regular_ring(const Vec3& c, const Vec3& u, const Vec3& v, double r, int n) {
  std::vector<Vec3> q;
  for (int k = 0; k < n; ++k) {
    const double phi = 2 * kPi * k / n;
    q.push_back(c + (u * std::cos(phi) + v * std::sin(phi)) * r);
  }
  return q;
}

double divergence_volume(const BondSurface& s) {
  double v = 0;
  for (const Triangle& t : s.mesh.triangles)
    v += dot(s.mesh.vertices[static_cast<std::size_t>(t[0])],
             cross(s.mesh.vertices[static_cast<std::size_t>(t[1])], s.mesh.vertices[static_cast<std::size_t>(t[2])]));
  return v / 6;
}

// Area of the surface's triangles on grain `g`.
double surface_area(const BondSurface& s, int g) {
  double a = 0;
  for (std::size_t k = 0; k < s.mesh.triangles.size(); ++k)
    if (s.grain[k] == g) {
      const Triangle& t = s.mesh.triangles[k];
      const Vec3& p = s.mesh.vertices[static_cast<std::size_t>(t[0])];
      a += 0.5 * norm(cross(s.mesh.vertices[static_cast<std::size_t>(t[1])] - p, s.mesh.vertices[static_cast<std::size_t>(t[2])] - p));
    }
  return a;
}

// Area of a regular n-gon of circumradius r.
double ngon_area(double r, int n) { return 0.5 * n * std::sin(2 * kPi / n) * r * r; }


std::vector<SolidPiece> random_frusta(std::mt19937_64& rng, int count) {
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<SolidPiece> out;
  for (int k = 0; k < count; ++k) {
    const Vec3 c{U(rng) * 10, U(rng) * 10, U(rng) * 10};
    const Vec3 a = normalized(Vec3{U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5});
    Vec3 u, v;
    orthonormal_basis(a, u, v);
    out.push_back(solid_piece(prismatoid(regular_ring(c, u, v, 3 + 3 * U(rng), 30), regular_ring(c + a * 8, u, v, 2 + 2 * U(rng), 30)), k));
  }
  return out;
}

TEST(ConvexPolytope, FrustumVolumeIsTheClosedForm) {
  const int n = 30;
  const double r1 = 3, r2 = 1.5, h = 4;
  const ConvexPolytope f = prismatoid(regular_ring({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, r1, n),
                                      regular_ring({0, 0, h}, {1, 0, 0}, {0, 1, 0}, r2, n));
  // A frustum of similar polygons: h (A1 + sqrt(A1 A2) + A2) / 3.
  const double a1 = ngon_area(r1, n), a2 = ngon_area(r2, n);
  EXPECT_NEAR(f.volume(), h * (a1 + std::sqrt(a1 * a2) + a2) / 3, 1e-12 * f.volume());
  // Cut in half by the plane z = h/2: the lower part is the frustum from r1 to the mean radius.
  const double rm = 0.5 * (r1 + r2), am = ngon_area(rm, n);
  EXPECT_NEAR(clip(f, Plane{{0, 0, 1}, h / 2}).volume(), h / 2 * (a1 + std::sqrt(a1 * am) + am) / 3, 1e-12 * f.volume());
  EXPECT_TRUE(clip(f, Plane{{0, 0, 1}, -1}).empty());
  EXPECT_DOUBLE_EQ(clip(f, Plane{{0, 0, 1}, h + 1}).volume(), f.volume());
}

// A plane through a face within the snap, slightly tilted: the face lies on the cut
// and must not be kept beside the cap (it would count that area twice).
TEST(ConvexPolytope, FaceOnTheCutPlaneIsNotKeptBesideTheCap) {
  const ConvexPolytope cube = prismatoid({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}});
  ASSERT_NEAR(cube.volume(), 1.0, 1e-15);
  const Vec3 n = normalized(Vec3{1.8e-8, 1.8e-8, 1});
  const ConvexPolytope c = clip(cube, Plane{n, dot(n, Vec3{0, 0, 1 + 0.9e-8})});
  EXPECT_NEAR(c.volume(), 1.0, 1e-7);
  EXPECT_EQ(c.faces.size(), 6u);
  // Closed: every edge in exactly two faces, once each way.
  std::map<std::pair<int, int>, int> edges;
  for (const auto& f : c.faces)
    for (std::size_t k = 0; k < f.size(); ++k) ++edges[{f[k], f[(k + 1) % f.size()]}];
  for (const auto& [e, count] : edges) {
    EXPECT_EQ(count, 1);
    EXPECT_EQ(edges.count({e.second, e.first}), 1u);
  }
}

TEST(ConvexPolytope, OverlapOfATetrahedronKeepsItsSign) {
  const ConvexPolytope cube = prismatoid(regular_ring({0, 0, -5}, {1, 0, 0}, {0, 1, 0}, 20, 4),
                                         regular_ring({0, 0, 5}, {1, 0, 0}, {0, 1, 0}, 20, 4));
  const auto planes = cube.planes();
  const Vec3 a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0}, d{0, 0, 1};
  EXPECT_NEAR(signed_tet_overlap(a, b, c, d, planes), 1.0 / 6, 1e-15);
  EXPECT_NEAR(signed_tet_overlap(a, c, b, d, planes), -1.0 / 6, 1e-15);
  // Half of the tetrahedron (0,0,0) (0,0,10) ... lies above z = 5: its overlap is 1 - 1/8.
  EXPECT_NEAR(signed_tet_overlap(a, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}, planes), 1000.0 / 6 * (1 - 0.125), 1e-9);
}

TEST(SolidVolume, MatchesMonteCarloForOverlappingPiecesAndGrains) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0, 1);
  for (bool convex : {true, false}) {
    const std::vector<SolidPiece> pieces = random_frusta(rng, 6);
    const std::vector<SolidGrain> grains{solid_grain(0, testing::make_box({4, 4, 4}, {9, 9, 9}), convex, {6.5, 6.5, 6.5})};
    const double exact = solid_volume(pieces, grains, 1);
    // An independent estimate: points in a box around everything, inside some piece's
    // half-spaces and outside the cube.
    const long n = 1000000;
    long in = 0;
    const double side = 50;
    for (long s = 0; s < n; ++s) {
      const Vec3 p{-20 + side * U(rng), -20 + side * U(rng), -20 + side * U(rng)};
      if (p.x > 4 && p.x < 9 && p.y > 4 && p.y < 9 && p.z > 4 && p.z < 9) continue;
      for (const SolidPiece& q : pieces)
        if (std::all_of(q.planes.begin(), q.planes.end(), [&](const Plane& pl) { return dot(pl.normal, p) <= pl.offset; })) {
          ++in;
          break;
        }
    }
    const double mc = static_cast<double>(in) / n * side * side * side;
    const double sigma = mc / std::sqrt(static_cast<double>(in));
    EXPECT_NEAR(exact, mc, 4 * sigma) << (convex ? "convex" : "non-convex") << " grain";
  }
}

TEST(SolidVolume, IndependentOfPieceOrderAndThreads) {
  std::mt19937_64 rng(3);
  std::vector<SolidPiece> pieces = random_frusta(rng, 8);
  const std::vector<SolidGrain> grains{solid_grain(0, testing::make_box({4, 4, 4}, {9, 9, 9}), false, {6.5, 6.5, 6.5})};
  const double v1 = solid_volume(pieces, grains, 1);
  EXPECT_EQ(v1, solid_volume(pieces, grains, 2));  // bit for bit
  std::shuffle(pieces.begin(), pieces.end(), rng);
  for (std::size_t k = 0; k < pieces.size(); ++k) pieces[k].bridge = static_cast<int>(k);
  EXPECT_NEAR(solid_volume(pieces, grains, 2), v1, 1e-10 * v1);
  // The cone decomposition of a non-convex grain agrees with clipping by a convex one.
  const std::vector<SolidGrain> convex{solid_grain(0, testing::make_box({4, 4, 4}, {9, 9, 9}), true, {6.5, 6.5, 6.5})};
  EXPECT_NEAR(solid_volume(pieces, convex, 1), v1, 1e-10 * v1);
}

// Many pieces through one point (2^12 sets for inclusion-exclusion, past its budget):
// the disjoint-parts share gives the volume the surface encloses, and the same volume
// as inclusion-exclusion of a subset small enough for it.
TEST(SolidVolume, ManyOverlappingPiecesTakeTheDisjointParts) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<SolidPiece> pieces;
  for (int k = 0; k < 12; ++k) {
    const Vec3 a = normalized(Vec3{U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5});
    Vec3 u, v;
    orthonormal_basis(a, u, v);
    const Vec3 c = a * -4.0;
    pieces.push_back(solid_piece(prismatoid(regular_ring(c, u, v, 3, 30), regular_ring(c + a * 8, u, v, 2.5, 30)), k));
  }
  const std::vector<SolidGrain> grains{solid_grain(0, testing::make_box({2, 2, 2}, {6, 6, 6}), false, {4, 4, 4})};
  const double v = solid_volume(pieces, grains, 1);
  EXPECT_NEAR(divergence_volume(solid_surface(pieces, grains, 1)), v, 1e-9 * v);
  EXPECT_EQ(v, solid_volume(pieces, grains, 2));
  // A few of the same pieces stay within inclusion-exclusion's budget; the surface agrees.
  const std::vector<SolidPiece> few(pieces.begin(), pieces.begin() + 5);
  const double w = solid_volume(few, grains, 1);
  EXPECT_NEAR(divergence_volume(solid_surface(few, grains, 1)), w, 1e-9 * w);
  EXPECT_LT(w, v);
}

TEST(AttachmentSteps, FollowAlgorithmTwosAngleRules) {
  BondParams p;  // alpha1 30, 60, 90; alpha2 30
  int steps, layers;
  attachment_steps(p, 10, steps, layers);
  EXPECT_EQ(steps, 3);
  EXPECT_EQ(layers, 1);  // the first step, alpha1 = 30 <= alpha2
  attachment_steps(p, 45, steps, layers);
  EXPECT_EQ(steps, 2);
  EXPECT_EQ(layers, 0);
  attachment_steps(p, 95, steps, layers);
  EXPECT_EQ(steps, 0);
}

// Two cubes face to face, 6 um apart, joined by one bridge on the axis through their
// centres: the bond is the body of revolution between the faces plus a collar on
// each face, a union of coaxial, aligned N-gon frusta, whose volume is a 1D
// integral of the N-gon area of the larger radius.
TEST(BridgePieces, TwoCubesFaceToFaceMatchQuadrature) {
  const double gap = 6, half = 10;
  const SolidGrain gi = solid_grain(0, testing::make_box({-2 * half, -half, -half}, {0, half, half}), true, {-half, 0, 0});
  const SolidGrain gj = solid_grain(1, testing::make_box({gap, -half, -half}, {gap + 2 * half, half, half}), true, {gap + half, 0, 0});
  Bridge b;
  b.grain_i = 0;
  b.grain_j = 1;
  b.ci = {-half, 0, 0};
  b.cj = {gap + half, 0, 0};
  b.circle_i = {-5, 0, 0};
  b.circle_j = {gap + 5, 0, 0};
  b.ri = 4;
  b.rj = 3;
  b.xi = {0, 0, 0};
  b.xj = {gap, 0, 0};
  b.ni = {1, 0, 0};
  b.nj = {-1, 0, 0};
  b.normal = {0, 1, 0};
  BondParams params;
  for (double f : {0.3, 0.6, 1.0}) {
    b.profile = bridge_profile(b.ri, b.rj, f, params.subdivisions);
    const Aabb box{{-100, -100, -100}, {100, 100, 100}};
    const std::vector<SolidPiece> pieces = bridge_pieces(b, 0, params, box, gi, gj);
    const double v = solid_volume(pieces, {gi, gj}, 1);
    // The reference: x from face to face, the radius the larger of the body's
    // profile (eq. 19 at t(x)) and each collar's, which tapers linearly over its height H
    // from R to min(R, body radius at H) (solid.h); both faces are normal to the axis,
    // so every collar has all three growth steps and one extra layer.
    const double len = distance(b.circle_i, b.circle_j);
    auto body = [&](double x) { return profile_radius(b.profile, (x + 5) / len); };
    const double rn = bridge_neck_radius(b);
    const double R_i = body(0) + 3 * params.attachment_width * rn, R_j = body(gap) + 3 * params.attachment_width * rn;
    const double H = 2 * params.attachment_thickness * rn;
    const double rt_i = std::min(R_i, body(H)), rt_j = std::min(R_j, body(gap - H));
    auto radius = [&](double x) {
      double r = body(x);
      if (x <= H) r = std::max(r, R_i + (rt_i - R_i) * x / H);
      if (x >= gap - H) r = std::max(r, R_j + (rt_j - R_j) * (gap - x) / H);
      return r;
    };
    // Composite Simpson on a fine grid: the integrand is piecewise quadratic with a
    // few kinks, so 2e5 panels give far better than 1e-6.
    const int m = 200000;
    double q = 0;
    for (int k = 0; k < m; ++k) {
      const double x0 = gap * k / m, x1 = gap * (k + 1) / m;
      q += (x1 - x0) / 6 * (ngon_area(radius(x0), params.rotations) + 4 * ngon_area(radius(0.5 * (x0 + x1)), params.rotations) +
                            ngon_area(radius(x1), params.rotations));
    }
    EXPECT_NEAR(v, q, 1e-6 * q) << "f = " << f;
    // The non-convex path (tetrahedra from the centre) gives the same.
    SolidGrain ni = gi, nj = gj;
    ni.convex = nj.convex = false;
    EXPECT_NEAR(solid_volume(bridge_pieces(b, 0, params, box, ni, nj), {ni, nj}, 1), v, 1e-9 * v);
    // The collars cover the faces: contact area is the collar's N-gon on each face.
    EXPECT_NEAR(solid_contact_area(pieces, gi), ngon_area(R_i, params.rotations), 1e-9 * R_i * R_i);
    EXPECT_NEAR(solid_contact_area(pieces, gj), ngon_area(R_j, params.rotations), 1e-9 * R_j * R_j);
    // The surface: its divergence volume is the quadrature's too, and its part on
    // each grain is the collar's N-gon.
    const BondSurface s = solid_surface(pieces, {gi, gj}, 1);
    EXPECT_NEAR(divergence_volume(s), q, 1e-6 * q) << "f = " << f;
    EXPECT_NEAR(surface_area(s, 0), ngon_area(R_i, params.rotations), 1e-9 * R_i * R_i);
    EXPECT_NEAR(surface_area(s, 1), ngon_area(R_j, params.rotations), 1e-9 * R_j * R_j);
  }
}

// The bond surface encloses exactly the solid: its divergence volume equals the
// inclusion-exclusion volume (two independent constructions), for overlapping pieces
// with a convex and a non-convex grain, on 1 and 2 threads.
TEST(SolidSurface, EnclosesTheSolidsVolume) {
  std::mt19937_64 rng(11);
  for (bool convex : {true, false}) {
    const std::vector<SolidPiece> pieces = random_frusta(rng, 7);
    const std::vector<SolidGrain> grains{solid_grain(0, testing::make_box({4, 4, 4}, {9, 9, 9}), convex, {6.5, 6.5, 6.5}),
                                         solid_grain(1, testing::make_box({-6, -6, -6}, {-1, 0, 2}), convex, {-3.5, -3, -2})};
    const double v = solid_volume(pieces, grains, 1);
    const BondSurface s = solid_surface(pieces, grains, 1);
    EXPECT_NEAR(divergence_volume(s), v, 1e-9 * v) << (convex ? "convex" : "non-convex");
    const BondSurface s2 = solid_surface(pieces, grains, 2);
    EXPECT_EQ(s.mesh.vertices.size(), s2.mesh.vertices.size());
    EXPECT_EQ(divergence_volume(s), divergence_volume(s2));
    // Every triangle on a grain lies on that grain's surface.
    for (std::size_t t = 0; t < s.mesh.triangles.size(); ++t) {
      if (s.grain[t] < 0) continue;
      const Aabb b = grains[static_cast<std::size_t>(s.grain[t])].bounds;
      for (std::int32_t i : s.mesh.triangles[t]) {
        const Vec3& p = s.mesh.vertices[static_cast<std::size_t>(i)];
        const double d = std::min({p.x - b.lo.x, b.hi.x - p.x, p.y - b.lo.y, b.hi.y - p.y, p.z - b.lo.z, b.hi.z - p.z});
        EXPECT_NEAR(d, 0.0, 1e-9);
      }
    }
  }
}

}  // namespace
}  // namespace vitrify
