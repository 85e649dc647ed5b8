// Convex polytope clipping and volumes for the bond solid (see convex_polytope.h).
#include "geometry/convex_polytope.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace vitrify {

namespace {

Vec3 face_normal(const std::vector<Vec3>& f) {
  // Newell's method: robust for slightly non-planar or nearly degenerate polygons.
  Vec3 n{};
  for (std::size_t k = 0; k < f.size(); ++k) {
    const Vec3& a = f[k];
    const Vec3& b = f[(k + 1) % f.size()];
    n.x += (a.y - b.y) * (a.z + b.z);
    n.y += (a.z - b.z) * (a.x + b.x);
    n.z += (a.x - b.x) * (a.y + b.y);
  }
  return n;
}

double plane_value(const Plane& pl, const Vec3& p, double inv_norm) { return (dot(pl.normal, p) - pl.offset) * inv_norm; }

}  // namespace

double ConvexPolytope::volume() const {
  if (empty()) return 0.0;
  // About the vertex mean: the divergence theorem's reference point near the
  // polytope keeps rounding small.
  Vec3 o{};
  for (const Vec3& p : vertices) o = o + p;
  o = o * (1.0 / static_cast<double>(vertices.size()));
  double v = 0.0;
  for (const auto& f : faces) {
    const Vec3 a = vertices[static_cast<std::size_t>(f[0])] - o;
    for (std::size_t k = 1; k + 1 < f.size(); ++k)
      v += dot(a, cross(vertices[static_cast<std::size_t>(f[k])] - o, vertices[static_cast<std::size_t>(f[k + 1])] - o));
  }
  return v / 6.0;
}

Aabb ConvexPolytope::bounds() const {
  Aabb b{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
  for (const Vec3& p : vertices) {
    b.lo = cwise_min(b.lo, p);
    b.hi = cwise_max(b.hi, p);
  }
  return b;
}

std::vector<Vec3> ConvexPolytope::face_points(std::size_t k) const {
  std::vector<Vec3> out;
  out.reserve(faces[k].size());
  for (std::int32_t i : faces[k]) out.push_back(vertices[static_cast<std::size_t>(i)]);
  return out;
}

std::vector<Plane> ConvexPolytope::planes() const {
  std::vector<Plane> out;
  out.reserve(faces.size());
  for (std::size_t k = 0; k < faces.size(); ++k) {
    const std::vector<Vec3> f = face_points(k);
    const Vec3 n = normalized(face_normal(f));
    Vec3 c{};
    for (const Vec3& p : f) c = c + p;
    c = c * (1.0 / static_cast<double>(f.size()));
    out.push_back({n, dot(n, c)});
  }
  return out;
}

bool ConvexPolytope::contains(const Vec3& p, double tol) const {
  for (const Plane& pl : planes())
    if (dot(pl.normal, p) - pl.offset > tol) return false;
  return !empty();
}

ConvexPolytope prismatoid(const std::vector<Vec3>& lower, const std::vector<Vec3>& upper) {
  ConvexPolytope p;
  const std::size_t n = lower.size();
  // Equal points are one vertex (a ring of radius 0 is a cone's apex), so that
  // degenerate faces lose their repeated corners.
  auto vertex = [&](const Vec3& q) {
    for (std::size_t k = 0; k < p.vertices.size(); ++k)
      if (p.vertices[k] == q) return static_cast<std::int32_t>(k);
    p.vertices.push_back(q);
    return static_cast<std::int32_t>(p.vertices.size() - 1);
  };
  std::vector<std::int32_t> lo(n), up(n);
  for (std::size_t k = 0; k < n; ++k) lo[k] = vertex(lower[k]);
  for (std::size_t k = 0; k < n; ++k) up[k] = vertex(upper[k]);
  auto add = [&](std::vector<std::int32_t> f) {
    std::vector<std::int32_t> g;
    for (std::int32_t i : f)
      if (g.empty() || g.back() != i) g.push_back(i);
    while (g.size() > 1 && g.front() == g.back()) g.pop_back();
    if (g.size() >= 3) p.faces.push_back(std::move(g));
  };
  add(up);
  add({lo.rbegin(), lo.rend()});
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t m = (k + 1) % n;
    add({lo[k], lo[m], up[m], up[k]});
  }
  return p;
}

std::vector<Vec3> clip_polygon(const std::vector<Vec3>& poly, const Plane& plane, double snap) {
  const double inv = 1.0 / norm(plane.normal);
  std::vector<double> d(poly.size());
  bool any_out = false, any_in = false;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    d[k] = plane_value(plane, poly[k], inv);
    if (std::abs(d[k]) <= snap) d[k] = 0.0;
    any_out |= d[k] > 0;
    any_in |= d[k] < 0;
  }
  if (!any_out) return poly;
  if (!any_in) return {};
  std::vector<Vec3> out;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const std::size_t m = (k + 1) % poly.size();
    if (d[k] <= 0) out.push_back(poly[k]);
    if ((d[k] < 0 && d[m] > 0) || (d[k] > 0 && d[m] < 0)) {
      const double s = d[k] / (d[k] - d[m]);
      out.push_back(poly[k] + (poly[m] - poly[k]) * s);
    }
  }
  return out;
}

double polygon_area(const std::vector<Vec3>& poly) {
  if (poly.size() < 3) return 0.0;
  return 0.5 * norm(face_normal(poly));
}

namespace {

// -1: wholly inside the half-space, 1: wholly outside, 0: cut.
int side(const ConvexPolytope& p, const Plane& plane, double snap) {
  const double inv = 1.0 / norm(plane.normal);
  bool any_out = false, any_in = false;
  for (const Vec3& v : p.vertices) {
    const double d = plane_value(plane, v, inv);
    any_out |= d > snap;
    any_in |= d < -snap;
    if (any_out && any_in) return 0;
  }
  return any_out ? 1 : -1;
}

// The cap as the convex hull of the on-plane points, counter-clockwise about the
// plane's outward normal (monotone chain in a basis of the plane).
std::vector<std::int32_t> cap_hull(const ConvexPolytope& out, const std::vector<std::pair<std::int32_t, std::int32_t>>& edges,
                                   const Plane& plane) {
  std::vector<std::int32_t> ids;
  for (const auto& e : edges) {
    ids.push_back(e.first);
    ids.push_back(e.second);
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  Vec3 u, w;
  orthonormal_basis(normalized(plane.normal), u, w);
  std::vector<std::pair<Vec2, std::int32_t>> pts;
  for (std::int32_t i : ids) {
    const Vec3& c = out.vertices[static_cast<std::size_t>(i)];
    pts.push_back({{dot(c, u), dot(c, w)}, i});
  }
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) {
    return a.first.x != b.first.x ? a.first.x < b.first.x : a.first.y < b.first.y;
  });
  if (pts.size() < 3) return {};
  std::vector<std::pair<Vec2, std::int32_t>> hull(2 * pts.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 2].first, hull[k - 1].first, pts[i].first) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (std::size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(hull[k - 2].first, hull[k - 1].first, pts[i - 1].first) <= 0) --k;
    hull[k++] = pts[i - 1];
  }
  hull.resize(k - 1);
  std::vector<std::int32_t> loop;  // (u, w, n) is right-handed: counter-clockwise about n
  for (const auto& h : hull) loop.push_back(h.second);
  return loop;
}

}  // namespace

ConvexPolytope clip(const ConvexPolytope& p, const Plane& plane, double snap) {
  if (p.empty()) return p;
  const int s = side(p, plane, snap);
  if (s < 0) return p;
  if (s > 0) return {};
  const double inv = 1.0 / norm(plane.normal);
  const std::size_t nv = p.vertices.size();
  // Scratch per thread: clip runs millions of times in the solid's volume.
  thread_local std::vector<double> d;
  thread_local std::vector<std::int32_t> keep, edge_head, cap_next;
  thread_local std::vector<std::array<std::int32_t, 3>> edge_list;  // (other end, point, next)
  thread_local std::vector<char> on;
  d.assign(nv, 0.0);
  for (std::size_t k = 0; k < nv; ++k) {
    d[k] = plane_value(plane, p.vertices[k], inv);
    if (std::abs(d[k]) <= snap) d[k] = 0.0;
  }
  ConvexPolytope out;
  out.vertices.reserve(nv + 8);
  out.faces.reserve(p.faces.size() + 1);
  on.clear();
  // Kept vertices first (in their order), then each cut edge's point once.
  keep.assign(nv, -1);
  for (std::size_t k = 0; k < nv; ++k)
    if (d[k] <= 0) {
      keep[k] = static_cast<std::int32_t>(out.vertices.size());
      out.vertices.push_back(p.vertices[k]);
      on.push_back(d[k] == 0);
    }
  edge_head.assign(nv, -1);
  edge_list.clear();
  auto edge_point = [&](std::int32_t a, std::int32_t b) {
    const std::int32_t lo = std::min(a, b), hi = std::max(a, b);
    for (std::int32_t e = edge_head[static_cast<std::size_t>(lo)]; e >= 0; e = edge_list[static_cast<std::size_t>(e)][2])
      if (edge_list[static_cast<std::size_t>(e)][0] == hi) return edge_list[static_cast<std::size_t>(e)][1];
    // From the lower index, so the point does not depend on which face asks.
    const auto u = static_cast<std::size_t>(lo), w = static_cast<std::size_t>(hi);
    const double t = d[u] / (d[u] - d[w]);
    out.vertices.push_back(p.vertices[u] + (p.vertices[w] - p.vertices[u]) * t);
    on.push_back(1);
    const auto id = static_cast<std::int32_t>(out.vertices.size() - 1);
    edge_list.push_back({hi, id, edge_head[u]});
    edge_head[u] = static_cast<std::int32_t>(edge_list.size() - 1);
    return id;
  };
  // The cap: each clipped face contributes its edge on the plane, reversed.
  std::vector<std::pair<std::int32_t, std::int32_t>> cap_edges;
  for (const auto& f : p.faces) {
    // A face with no corner strictly inside lies outside or on the plane: the cap
    // covers what is left of it (keeping it would count that area twice).
    if (std::none_of(f.begin(), f.end(), [&](std::int32_t i) { return d[static_cast<std::size_t>(i)] < 0; })) continue;
    std::vector<std::int32_t> g;
    g.reserve(f.size() + 1);
    const std::size_t n = f.size();
    for (std::size_t k = 0; k < n; ++k) {
      const auto a = static_cast<std::size_t>(f[k]), b = static_cast<std::size_t>(f[(k + 1) % n]);
      if (d[a] <= 0) g.push_back(keep[a]);
      if ((d[a] < 0 && d[b] > 0) || (d[a] > 0 && d[b] < 0)) g.push_back(edge_point(f[k], f[(k + 1) % n]));
    }
    if (g.size() < 3) continue;
    for (std::size_t k = 0; k < g.size(); ++k) {
      const std::size_t m = (k + 1) % g.size();
      if (on[static_cast<std::size_t>(g[k])] && on[static_cast<std::size_t>(g[m])]) cap_edges.push_back({g[m], g[k]});
    }
    out.faces.push_back(std::move(g));
  }
  // Chain the cap edges into one loop: the on-plane edges of a convex cut form a
  // single cycle. Should rounding break the chain, the cap is the convex hull of the
  // points on the plane instead.
  std::vector<std::int32_t> loop;
  if (cap_edges.size() >= 3) {
    cap_next.assign(out.vertices.size(), -1);
    bool simple = true;
    for (const auto& e : cap_edges) {
      if (cap_next[static_cast<std::size_t>(e.first)] >= 0) simple = false;
      cap_next[static_cast<std::size_t>(e.first)] = e.second;
    }
    if (simple) {
      std::int32_t cur = cap_edges[0].first;
      do {
        loop.push_back(cur);
        cur = cap_next[static_cast<std::size_t>(cur)];
      } while (cur >= 0 && cur != cap_edges[0].first && loop.size() <= cap_edges.size());
      if (cur != cap_edges[0].first || loop.size() != cap_edges.size()) loop.clear();
    }
  }
  if (loop.empty()) loop = cap_hull(out, cap_edges, plane);
  if (loop.size() >= 3) out.faces.push_back(std::move(loop));
  if (out.faces.size() < 4) return {};
  // A kept vertex whose faces all vanished (a degenerate cut) stays in the list: it
  // can only widen bounds() and costs a side() test, never changes the volume.
  return out;
}

ConvexPolytope clip(const ConvexPolytope& p, const std::vector<Plane>& planes, double snap) {
  // Copies only when a plane cuts: most planes of a neighbouring piece do not.
  ConvexPolytope q;
  const ConvexPolytope* cur = &p;
  // A sphere around the current polytope settles most planes without visiting its
  // vertices: wholly inside the half-space, or wholly outside.
  auto sphere = [](const ConvexPolytope& c, Vec3& o, double& r) {
    const Aabb b = c.bounds();
    o = (b.lo + b.hi) * 0.5;
    r = 0.5 * norm(b.hi - b.lo);
  };
  Vec3 o;
  double r;
  sphere(p, o, r);
  for (const Plane& pl : planes) {
    if (cur->empty()) break;
    const double nn = norm(pl.normal);
    const double dc = (dot(pl.normal, o) - pl.offset) / nn;
    if (dc + r < -snap) continue;
    if (dc - r > snap) return {};
    const int s = side(*cur, pl, snap);
    if (s < 0) continue;
    if (s > 0) return {};
    q = clip(*cur, pl, snap);
    cur = &q;
    sphere(q, o, r);
  }
  if (cur == &p) return p;
  return q;
}

double signed_tet_overlap(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const std::vector<Plane>& planes) {
  const double orient = dot(b - a, cross(c - a, d - a));
  if (orient == 0.0) return 0.0;
  ConvexPolytope t;
  // Outward faces of a right-handed tet (a, b, c, d): (a, c, b), (a, b, d), (a, d, c), (b, c, d).
  t.vertices = {a, b, c, d};
  if (orient > 0) t.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  else t.faces = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  const double v = clip(t, planes).volume();
  return orient > 0 ? v : -v;
}

}  // namespace vitrify
