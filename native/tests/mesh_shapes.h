// Small meshes with known closed-form properties, for the tests and the benchmarks
// (no GoogleTest here: mesh_fixtures.h adds the assertions).
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify::testing {

// Axis-aligned box [lo, hi], outward oriented, 12 triangles.
inline TriMesh make_box(const Vec3& lo, const Vec3& hi) {
  TriMesh m;
  m.vertices = {{lo.x, lo.y, lo.z}, {hi.x, lo.y, lo.z}, {hi.x, hi.y, lo.z}, {lo.x, hi.y, lo.z},
                {lo.x, lo.y, hi.z}, {hi.x, lo.y, hi.z}, {hi.x, hi.y, hi.z}, {lo.x, hi.y, hi.z}};
  m.triangles = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                 {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  return m;
}

inline TriMesh make_cube(double a) { return make_box({0, 0, 0}, {a, a, a}); }

// Tetrahedron with the given corners; orientation fixed so that it is outward.
inline TriMesh make_tetrahedron(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  TriMesh m;
  m.vertices = {a, b, c, d};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {2, 0, 3}};
  if (signed_volume(m) < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

// Regular tetrahedron with edge length a, centred at the origin.
inline TriMesh make_regular_tetrahedron(double a) {
  const double s = a / (2.0 * std::sqrt(2.0));
  return make_tetrahedron({s, s, s}, {s, -s, -s}, {-s, s, -s}, {-s, -s, s});
}

// UV sphere (closed, manifold) of radius r with the given resolution.
inline TriMesh make_uv_sphere(double r, int rings, int segments, const Vec3& c = {}) {
  TriMesh m;
  m.vertices.push_back(c + Vec3{0, 0, r});
  for (int i = 1; i < rings; ++i) {
    const double th = kPi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2 * kPi * j / segments;
      m.vertices.push_back(c + Vec3{r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph),
                                    r * std::cos(th)});
    }
  }
  m.vertices.push_back(c + Vec3{0, 0, -r});
  const int south = static_cast<int>(m.vertices.size()) - 1;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) m.triangles.push_back({0, ring(1, j), ring(1, j + 1)});
  for (int i = 1; i < rings - 1; ++i)
    for (int j = 0; j < segments; ++j) {
      m.triangles.push_back({ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)});
      m.triangles.push_back({ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)});
    }
  for (int j = 0; j < segments; ++j)
    m.triangles.push_back({south, ring(rings - 1, j + 1), ring(rings - 1, j)});
  return m;
}

// A lumpy, non-convex sphere: the UV sphere with its radius modulated by
// 1 + amplitude * sin(3 theta) cos(2 phi + phase), like a rounded sand grain with dents.
inline TriMesh make_lumpy_sphere(double r, double amplitude, double phase = 0.0, int rings = 12, int segments = 16) {
  TriMesh m = make_uv_sphere(1.0, rings, segments);
  for (Vec3& v : m.vertices) {
    const double th = std::acos(std::max(-1.0, std::min(1.0, v.z)));
    const double ph = std::atan2(v.y, v.x);
    v = v * (r * (1.0 + amplitude * std::sin(3 * th) * std::cos(2 * ph + phase)));
  }
  return m;
}

// A U-shaped prism of height `unit` (non-convex): arms x in [0, u] and [2u, 3u] for
// y in [u, 3u] on a base y in [0, u]; the slot between the arms is a dent, and the
// centroid lies in it.
inline TriMesh make_u_prism(double unit = 1.0) {
  const double xy[8][2] = {{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
  TriMesh m;
  for (int z = 0; z < 2; ++z)
    for (const auto& p : xy) m.vertices.push_back(Vec3{p[0], p[1], static_cast<double>(z)} * unit);
  const int cap[6][3] = {{0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {0, 4, 5}, {0, 5, 7}, {5, 6, 7}};
  for (const auto& t : cap) {
    m.triangles.push_back({t[0], t[2], t[1]});              // bottom, facing -z
    m.triangles.push_back({t[0] + 8, t[1] + 8, t[2] + 8});  // top, facing +z
  }
  for (int i = 0; i < 8; ++i) {
    const int j = (i + 1) % 8;
    m.triangles.push_back({i, j, j + 8});
    m.triangles.push_back({i, j + 8, i + 8});
  }
  return m;
}

// A square cup (non-convex): outer [-a, a]^2 x [0, h], a cavity [-b, b]^2 x [t, h]
// open at the top, b < a and t < h. Volume 4a^2 h - 4b^2 (h - t).
inline TriMesh make_cup(double a, double b, double h, double t) {
  TriMesh m;
  const double sq[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (const auto& s : sq) m.vertices.push_back({s[0] * a, s[1] * a, 0});  // 0-3 outer bottom
  for (const auto& s : sq) m.vertices.push_back({s[0] * a, s[1] * a, h});  // 4-7 outer top
  for (const auto& s : sq) m.vertices.push_back({s[0] * b, s[1] * b, h});  // 8-11 inner top
  for (const auto& s : sq) m.vertices.push_back({s[0] * b, s[1] * b, t});  // 12-15 cavity floor
  auto quad = [&](int p, int q, int r, int s) {  // counter-clockwise seen from outside
    m.triangles.push_back({p, q, r});
    m.triangles.push_back({p, r, s});
  };
  quad(0, 3, 2, 1);  // bottom, facing -z
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) % 4;
    quad(i, j, j + 4, i + 4);        // outer wall
    quad(i + 4, j + 4, j + 8, i + 8);  // rim, facing +z
    quad(i + 8, j + 8, j + 12, i + 12);  // inner wall, facing the cavity
  }
  quad(12, 13, 14, 15);  // cavity floor, facing +z
  return m;
}

// A box [0, a]^2 x [0, h] whose top is an n x n grid bent by
// amplitude * sin(2 pi x / a) sin(2 pi y / a): neighbouring top triangles are within
// a fraction of a degree of coplanar (a decimated CT surface has many such edges).
inline TriMesh make_bent_box(double a, double h, int n, double amplitude) {
  TriMesh m;
  const double kTwoPi = 6.283185307179586;
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = a * i / n, y = a * j / n;
      m.vertices.push_back({x, y, h + amplitude * std::sin(kTwoPi * x / a) * std::sin(kTwoPi * y / a)});
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  // The bottom corners, and the sides as fans from them down to the top's border.
  const int base = static_cast<int>(m.vertices.size());
  for (const auto& c : {Vec3{0, 0, 0}, Vec3{a, 0, 0}, Vec3{a, a, 0}, Vec3{0, a, 0}}) m.vertices.push_back(c);
  m.triangles.push_back({base, base + 2, base + 1});
  m.triangles.push_back({base, base + 3, base + 2});
  // Border of the top, counter-clockwise seen from above, one side per bottom edge.
  for (int side = 0; side < 4; ++side) {
    const int b0 = base + side, b1 = base + (side + 1) % 4;
    for (int k = 0; k < n; ++k) {
      auto border = [&](int s, int t) {
        switch (s) {
          case 0: return id(t, 0);
          case 1: return id(n, t);
          case 2: return id(n - t, n);
          default: return id(0, n - t);
        }
      };
      const int p = border(side, k), q = border(side, k + 1);
      m.triangles.push_back({p, b0, q});
      if (k == n - 1) m.triangles.push_back({q, b0, b1});
    }
  }
  return m;
}

}  // namespace vitrify::testing
