// Convex polytope clipping and volumes for the bond solid (see convex_polytope.h).
#include "geometry/convex_polytope.h"

#include <algorithm>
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

void drop_repeats(std::vector<Vec3>& f, double tol2) {
  std::vector<Vec3> out;
  for (const Vec3& p : f)
    if (out.empty() || norm2(p - out.back()) > tol2) out.push_back(p);
  while (out.size() > 1 && norm2(out.front() - out.back()) <= tol2) out.pop_back();
  f = std::move(out);
}

double plane_value(const Plane& pl, const Vec3& p, double inv_norm) { return (dot(pl.normal, p) - pl.offset) * inv_norm; }

}  // namespace

double ConvexPolytope::volume() const {
  if (empty()) return 0.0;
  // About the vertex mean: the divergence theorem's reference point near the
  // polytope keeps rounding small.
  Vec3 o{};
  std::size_t count = 0;
  for (const auto& f : faces)
    for (const Vec3& p : f) {
      o = o + p;
      ++count;
    }
  o = o * (1.0 / static_cast<double>(count));
  double v = 0.0;
  for (const auto& f : faces)
    for (std::size_t k = 1; k + 1 < f.size(); ++k) v += dot(f[0] - o, cross(f[k] - o, f[k + 1] - o));
  return v / 6.0;
}

Aabb ConvexPolytope::bounds() const {
  Aabb b{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
  for (const auto& f : faces)
    for (const Vec3& p : f) {
      b.lo = cwise_min(b.lo, p);
      b.hi = cwise_max(b.hi, p);
    }
  return b;
}

std::vector<Plane> ConvexPolytope::planes() const {
  std::vector<Plane> out;
  out.reserve(faces.size());
  for (const auto& f : faces) {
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
  p.faces.push_back(upper);
  p.faces.emplace_back(lower.rbegin(), lower.rend());
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t m = (k + 1) % n;
    std::vector<Vec3> q{lower[k], lower[m], upper[m], upper[k]};
    drop_repeats(q, 0.0);
    if (q.size() >= 3) p.faces.push_back(std::move(q));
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
  for (const auto& f : p.faces)
    for (const Vec3& v : f) {
      const double d = plane_value(plane, v, inv);
      any_out |= d > snap;
      any_in |= d < -snap;
      if (any_out && any_in) return 0;
    }
  return any_out ? 1 : -1;
}

}  // namespace

ConvexPolytope clip(const ConvexPolytope& p, const Plane& plane, double snap) {
  if (p.empty()) return p;
  const int s = side(p, plane, snap);
  if (s < 0) return p;
  if (s > 0) return {};
  const double inv = 1.0 / norm(plane.normal);
  ConvexPolytope out;
  std::vector<Vec3> cut;  // points of the new cap
  const Vec3 n = plane.normal * inv;
  for (const auto& f : p.faces) {
    std::vector<Vec3> g = clip_polygon(f, plane, snap);
    for (const Vec3& v : g)
      if (std::abs(plane_value(plane, v, inv)) <= std::max(snap, 1e-12)) cut.push_back(v);
    drop_repeats(g, snap * snap);
    if (g.size() >= 3) out.faces.push_back(std::move(g));
  }
  // The cap: the convex hull of the cut points in the plane, counter-clockwise about
  // the outward normal n (monotone chain in a basis of the plane).
  Vec3 u, w;
  orthonormal_basis(n, u, w);
  std::vector<std::pair<Vec2, Vec3>> pts;
  for (const Vec3& c : cut) pts.push_back({{dot(c, u), dot(c, w)}, c});
  std::sort(pts.begin(), pts.end(), [](const auto& a, const auto& b) {
    return a.first.x != b.first.x ? a.first.x < b.first.x : a.first.y < b.first.y;
  });
  if (pts.size() >= 3) {
    std::vector<std::pair<Vec2, Vec3>> hull(2 * pts.size());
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
    if (hull.size() >= 3) {
      // (u, w, n) is right-handed, so counter-clockwise in (u, w) is counter-clockwise about n.
      std::vector<Vec3> cap;
      for (const auto& h : hull) cap.push_back(h.second);
      out.faces.push_back(std::move(cap));
    }
  }
  if (out.faces.size() < 4) return {};
  return out;
}

ConvexPolytope clip(const ConvexPolytope& p, const std::vector<Plane>& planes, double snap) {
  // Copies only when a plane cuts: most planes of a neighbouring piece do not.
  ConvexPolytope q;
  const ConvexPolytope* cur = &p;
  for (const Plane& pl : planes) {
    if (cur->empty()) break;
    const int s = side(*cur, pl, snap);
    if (s < 0) continue;
    if (s > 0) return {};
    q = clip(*cur, pl, snap);
    cur = &q;
  }
  if (cur == &p) return p;
  return q;
}

double signed_tet_overlap(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const std::vector<Plane>& planes) {
  const double orient = dot(b - a, cross(c - a, d - a));
  if (orient == 0.0) return 0.0;
  ConvexPolytope t;
  // Outward faces of a right-handed tet (a, b, c, d): (a, c, b), (a, b, d), (a, d, c), (b, c, d).
  if (orient > 0) t.faces = {{a, c, b}, {a, b, d}, {a, d, c}, {b, c, d}};
  else t.faces = {{a, b, c}, {a, d, b}, {a, c, d}, {b, d, c}};
  const double v = clip(t, planes).volume();
  return orient > 0 ? v : -v;
}

}  // namespace vitrify
