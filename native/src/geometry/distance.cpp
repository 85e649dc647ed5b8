// Triangle/segment primitives: closest points, distances, intersection, winding number.
//
// Every decision about topology (which side of a plane, of a line, of an edge; is a
// triangle degenerate; are two triangles coplanar) is an exact orientation predicate
// (geometry/predicates.h, Shewchuk's filtered exact orient2d / orient3d), so
// triangles_intersect is exact for the given double coordinates: "touching" and
// "coplanar" mean exactly that, with no tolerance. Slivers (nearly collinear
// triangles) and nearly coplanar neighbours are classified by the sign of the true
// determinant, not by rounding noise. The coplanar case is decided in 2D after
// dropping a coordinate along which the exact normal is non-zero; that projection
// only discards a coordinate, so the 2D predicates remain exact. The distance
// functions (closest points, segment/triangle distances) are ordinary floating point.
#include "vitrify/geometry/distance.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "geometry/predicates.h"

namespace vitrify {
namespace {

int sign(double v) { return (v > 0.0) - (v < 0.0); }

// Exact sign of (b - a) x (c - a).
int orient2d_sign(const Vec2& a, const Vec2& b, const Vec2& c) {
  return sign(orient2d(a.x, a.y, b.x, b.y, c.x, c.y));
}

// Projection onto the coordinate plane that drops `axis`. The order of the kept
// coordinates makes orient2d of a projected triangle equal to the `axis` component
// of its normal (b - a) x (c - a).
Vec2 project(const Vec3& p, int axis) {
  if (axis == 0) return {p.y, p.z};
  if (axis == 1) return {p.z, p.x};
  return {p.x, p.y};
}

// Component `axis` of the normal (b - a) x (c - a), with exact sign.
double normal_component(const Vec3& a, const Vec3& b, const Vec3& c, int axis) {
  const Vec2 a2 = project(a, axis), b2 = project(b, axis), c2 = project(c, axis);
  return orient2d(a2.x, a2.y, b2.x, b2.y, c2.x, c2.y);
}

// Exactly collinear (or coincident) points: all three components of the normal
// vanish, i.e. all three coordinate projections are collinear.
bool is_degenerate(const Vec3& a, const Vec3& b, const Vec3& c) {
  return normal_component(a, b, c, 2) == 0.0 && normal_component(a, b, c, 0) == 0.0 &&
         normal_component(a, b, c, 1) == 0.0;
}

// For a non-degenerate triangle: the coordinate with the largest normal component.
// Its exact value is non-zero, so dropping it maps the triangle's plane bijectively
// (and affinely) onto a coordinate plane.
int projection_axis(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double nx = std::abs(normal_component(a, b, c, 0));
  const double ny = std::abs(normal_component(a, b, c, 1));
  const double nz = std::abs(normal_component(a, b, c, 2));
  if (nx >= ny && nx >= nz) return 0;
  return ny >= nz ? 1 : 2;
}

// p lies on the closed segment [a, b], given that the three points are collinear.
bool on_segment_2d(const Vec2& a, const Vec2& b, const Vec2& p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

// Closed segments [p1, q1] and [p2, q2] share a point (classic orientation test with
// the collinear special cases, Cormen et al. 33.1). Also correct when either segment
// is a single point.
bool segments_intersect_2d(const Vec2& p1, const Vec2& q1, const Vec2& p2, const Vec2& q2) {
  const int d1 = orient2d_sign(p2, q2, p1), d2 = orient2d_sign(p2, q2, q1);
  const int d3 = orient2d_sign(p1, q1, p2), d4 = orient2d_sign(p1, q1, q2);
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  return (d1 == 0 && on_segment_2d(p2, q2, p1)) || (d2 == 0 && on_segment_2d(p2, q2, q1)) ||
         (d3 == 0 && on_segment_2d(p1, q1, p2)) || (d4 == 0 && on_segment_2d(p1, q1, q2));
}

// p inside the closed triangle (a, b, c) of either orientation, non-degenerate.
bool point_in_triangle_2d(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c) {
  const int s0 = orient2d_sign(a, b, p), s1 = orient2d_sign(b, c, p), s2 = orient2d_sign(c, a, p);
  const bool has_neg = s0 < 0 || s1 < 0 || s2 < 0, has_pos = s0 > 0 || s1 > 0 || s2 > 0;
  return !(has_neg && has_pos);
}

// Closed 3D segments (possibly single points) share a point. They must be coplanar;
// then they meet iff their projections onto all three coordinate planes meet: the
// projections of intersecting segments intersect, and for a plane containing both,
// dropping a coordinate along which its normal is non-zero is injective on it.
bool segments_intersect_3d(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  if (orient3d(p1, q1, p2, q2) != 0.0) return false;
  for (int axis = 0; axis < 3; ++axis)
    if (!segments_intersect_2d(project(p1, axis), project(q1, axis), project(p2, axis),
                               project(q2, axis)))
      return false;
  return true;
}

// Closed segment [p, q] against the closed, non-degenerate triangle (a, b, c), given
// sp and sq, the exact signs of orient3d(a, b, c, p) and orient3d(a, b, c, q).
bool segment_intersects_triangle(const Vec3& p, const Vec3& q, int sp, int sq, const Vec3& a,
                                 const Vec3& b, const Vec3& c) {
  if (sp * sq > 0) return false;  // both strictly on one side of the plane
  if (sp == 0 && sq == 0) {
    // Coplanar: an endpoint inside the triangle, or the segment crosses an edge.
    const int axis = projection_axis(a, b, c);
    const Vec2 p2 = project(p, axis), q2 = project(q, axis);
    const Vec2 a2 = project(a, axis), b2 = project(b, axis), c2 = project(c, axis);
    return point_in_triangle_2d(p2, a2, b2, c2) || point_in_triangle_2d(q2, a2, b2, c2) ||
           segments_intersect_2d(p2, q2, a2, b2) || segments_intersect_2d(p2, q2, b2, c2) ||
           segments_intersect_2d(p2, q2, c2, a2);
  }
  // The segment meets the plane in exactly one point; it lies in the closed triangle
  // iff the line pq passes on the same side of all three edges (the scalar triple
  // product / Pluecker-coordinate test, Ericson 5.3.4), zero meaning "on the edge".
  const int s0 = sign(orient3d(p, q, a, b)), s1 = sign(orient3d(p, q, b, c));
  const int s2 = sign(orient3d(p, q, c, a));
  const bool has_neg = s0 < 0 || s1 < 0 || s2 < 0, has_pos = s0 > 0 || s1 > 0 || s2 > 0;
  return !(has_neg && has_pos);
}

// Exact signs of the vertices of (b0, b1, b2) relative to the plane of the triangle
// (a0, a1, a2) (all 0 when that triangle is degenerate).
struct Sides {
  int s[3];
  bool strictly_one_side() const {
    return (s[0] > 0 && s[1] > 0 && s[2] > 0) || (s[0] < 0 && s[1] < 0 && s[2] < 0);
  }
  bool all_zero() const { return s[0] == 0 && s[1] == 0 && s[2] == 0; }
};
Sides plane_sides(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0, const Vec3& b1,
                  const Vec3& b2) {
  return {{sign(orient3d(a0, a1, a2, b0)), sign(orient3d(a0, a1, a2, b1)),
           sign(orient3d(a0, a1, a2, b2))}};
}

Vec3 closest_point_on_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = norm2(ab);
  if (l2 <= 0.0) return a;
  const double t = std::clamp(dot(p - a, ab) / l2, 0.0, 1.0);
  return a + ab * t;
}

double point_segment_distance2(const Vec3& p, const Vec3& a, const Vec3& b) {
  return norm2(p - closest_point_on_segment(p, a, b));
}

}  // namespace

Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a;
  // Ericson's Voronoi-region walk divides by the barycentric denominator of the face
  // region, which vanishes for (near-)collinear triangles; there the triangle is the
  // union of its edges, so take the best edge point instead.
  const double n2 = norm2(cross(ab, ac));
  if (!(n2 > 1e-24 * norm2(ab) * norm2(ac))) {
    const Vec3 e0 = closest_point_on_segment(p, a, b), e1 = closest_point_on_segment(p, b, c);
    const Vec3 e2 = closest_point_on_segment(p, c, a);
    const double d0 = norm2(p - e0), d1 = norm2(p - e1), d2 = norm2(p - e2);
    if (d0 <= d1 && d0 <= d2) return e0;
    return d1 <= d2 ? e1 : e2;
  }
  // Ericson, Real-Time Collision Detection, 5.1.5 (ClosestPtPointTriangle).
  const Vec3 ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;  // vertex region A
  const Vec3 bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return b;  // vertex region B
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + ab * (d1 / (d1 - d3));  // edge AB
  const Vec3 cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return c;  // vertex region C
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + ac * (d2 / (d2 - d6));  // edge AC
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0)  // edge BC
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1.0 / (va + vb + vc);  // face region
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double segment_segment_distance2(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2) {
  // Ericson 5.1.9 (ClosestPtSegmentSegment), followed by a safety net: the minimum is
  // attained either at an interior critical point or with an endpoint of one segment,
  // so the four endpoint-to-segment distances bound the result where the 2x2 solve
  // is ill-conditioned (nearly parallel segments).
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = norm2(d1), e = norm2(d2), f = dot(d2, r);
  double best;
  if (a <= 0.0 && e <= 0.0) return norm2(r);
  if (a <= 0.0) {
    best = point_segment_distance2(p1, p2, q2);
  } else if (e <= 0.0) {
    best = point_segment_distance2(p2, p1, q1);
  } else {
    const double c = dot(d1, r), b = dot(d1, d2);
    const double denom = a * e - b * b;  // >= 0, 0 when parallel
    double s = denom > 0.0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
    double t = (b * s + f) / e;
    if (t < 0.0) {
      t = 0.0;
      s = std::clamp(-c / a, 0.0, 1.0);
    } else if (t > 1.0) {
      t = 1.0;
      s = std::clamp((b - c) / a, 0.0, 1.0);
    }
    best = norm2((p1 + d1 * s) - (p2 + d2 * t));
  }
  best = std::min(best, point_segment_distance2(p1, p2, q2));
  best = std::min(best, point_segment_distance2(q1, p2, q2));
  best = std::min(best, point_segment_distance2(p2, p1, q1));
  best = std::min(best, point_segment_distance2(q2, p1, q1));
  return best;
}

bool triangles_intersect(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0,
                         const Vec3& b1, const Vec3& b2) {
  // Bounding-box and plane-side rejections first (Moller 1997, steps 1-2): cheap, and
  // exact: they only reject strictly separated configurations.
  const Vec3 alo = cwise_min(a0, cwise_min(a1, a2)), ahi = cwise_max(a0, cwise_max(a1, a2));
  const Vec3 blo = cwise_min(b0, cwise_min(b1, b2)), bhi = cwise_max(b0, cwise_max(b1, b2));
  for (std::size_t k = 0; k < 3; ++k)
    if (ahi[k] < blo[k] || bhi[k] < alo[k]) return false;
  // Against a degenerate (collinear) triangle every orient3d is exactly 0, so the
  // side tests are valid before the degeneracy test, and a non-zero side proves the
  // reference triangle proper: is_degenerate only runs when all three sides are 0.
  const Sides b_wrt_a = plane_sides(a0, a1, a2, b0, b1, b2);
  if (b_wrt_a.strictly_one_side()) return false;
  const Sides a_wrt_b = plane_sides(b0, b1, b2, a0, a1, a2);
  if (a_wrt_b.strictly_one_side()) return false;
  const bool a_degenerate = b_wrt_a.all_zero() && is_degenerate(a0, a1, a2);
  const bool b_degenerate = a_wrt_b.all_zero() && is_degenerate(b0, b1, b2);
  if (a_degenerate && b_degenerate) {
    // Two collinear point sets: each is the union of its edges.
    const Vec3 ea[3][2] = {{a0, a1}, {a1, a2}, {a2, a0}};
    const Vec3 eb[3][2] = {{b0, b1}, {b1, b2}, {b2, b0}};
    for (const auto& u : ea)
      for (const auto& v : eb)
        if (segments_intersect_3d(u[0], u[1], v[0], v[1])) return true;
    return false;
  }
  // Two closed triangles share a point iff an edge of one meets the other: the
  // intersection (a convex set) has an extreme point on the boundary of one of them.
  // A degenerate triangle equals the union of its edges, so only its edges are tested
  // against the other, proper triangle.
  // An edge of (p0, p1, p2) meets (q0, q1, q2); s: the signs of p's corners
  // relative to q's plane.
  auto edge_meets = [](const Vec3& p0, const Vec3& p1, const Vec3& p2, const int* s, const Vec3& q0, const Vec3& q1,
                       const Vec3& q2) {
    return segment_intersects_triangle(p0, p1, s[0], s[1], q0, q1, q2) ||
           segment_intersects_triangle(p1, p2, s[1], s[2], q0, q1, q2) ||
           segment_intersects_triangle(p2, p0, s[2], s[0], q0, q1, q2);
  };
  if (!b_degenerate && edge_meets(a0, a1, a2, a_wrt_b.s, b0, b1, b2)) return true;
  if (!a_degenerate && edge_meets(b0, b1, b2, b_wrt_a.s, a0, a1, a2)) return true;
  return false;
}

double triangle_triangle_distance(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0,
                                  const Vec3& b1, const Vec3& b2) {
  if (triangles_intersect(a0, a1, a2, b0, b1, b2)) return 0.0;
  // Disjoint triangles: a closest pair involves a vertex of one triangle and the
  // other triangle, or an edge of each (Ericson 5.1.9 discussion).
  const Vec3 a[3] = {a0, a1, a2}, b[3] = {b0, b1, b2};
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    best = std::min(best, norm2(a[i] - closest_point_on_triangle(a[i], b0, b1, b2)));
    best = std::min(best, norm2(b[i] - closest_point_on_triangle(b[i], a0, a1, a2)));
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      best = std::min(best, segment_segment_distance2(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3]));
  return std::sqrt(best);
}

namespace {
// True when every vertex of the triangle (q0, q1, q2) lies at least gap beyond the
// plane of (p0, p1, p2), on one side: then so does all of it, and its distance to
// the triangle in that plane is at least gap.
bool beyond_plane(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& q0, const Vec3& q1, const Vec3& q2,
                  double gap) {
  const Vec3 n = cross(p1 - p0, p2 - p0);
  const double len = norm(n);
  if (!(len > 0.0)) return false;  // degenerate: no plane
  const double g = gap * len;      // compare unnormalised distances
  const double d0 = dot(n, q0 - p0), d1 = dot(n, q1 - p0), d2 = dot(n, q2 - p0);
  return (d0 >= g && d1 >= g && d2 >= g) || (d0 <= -g && d1 <= -g && d2 <= -g);
}
}  // namespace

bool triangles_closer_than(const Vec3& a0, const Vec3& a1, const Vec3& a2, const Vec3& b0, const Vec3& b1,
                           const Vec3& b2, double gap) {
  // Box distance is a lower bound of the triangle distance.
  double box2 = 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double g = std::max(std::min({b0[k], b1[k], b2[k]}) - std::max({a0[k], a1[k], a2[k]}),
                              std::min({a0[k], a1[k], a2[k]}) - std::max({b0[k], b1[k], b2[k]}));
    if (g > 0.0) box2 += g * g;
  }
  if (box2 >= gap * gap) return false;
  if (beyond_plane(a0, a1, a2, b0, b1, b2, gap) || beyond_plane(b0, b1, b2, a0, a1, a2, gap)) return false;
  return triangle_triangle_distance(a0, a1, a2, b0, b1, b2) < gap;
}

double mesh_surface_distance(const TriMesh& a, const TriMesh& b) {
  struct Box {
    Vec3 lo, hi;
  };
  auto boxes = [](const TriMesh& m) {
    std::vector<Box> out;
    out.reserve(m.triangles.size());
    for (const Triangle& t : m.triangles) {
      const Vec3& p = m.vertices[static_cast<std::size_t>(t[0])];
      const Vec3& q = m.vertices[static_cast<std::size_t>(t[1])];
      const Vec3& r = m.vertices[static_cast<std::size_t>(t[2])];
      out.push_back({cwise_min(p, cwise_min(q, r)), cwise_max(p, cwise_max(q, r))});
    }
    return out;
  };
  const std::vector<Box> ba = boxes(a), bb = boxes(b);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < a.triangles.size(); ++i) {
    for (std::size_t j = 0; j < b.triangles.size(); ++j) {
      // Box-to-box distance is a lower bound on the triangle distance: skip pairs
      // that cannot improve on the best found so far.
      double gap2 = 0.0;
      for (std::size_t k = 0; k < 3; ++k) {
        const double g = std::max(ba[i].lo[k] - bb[j].hi[k], bb[j].lo[k] - ba[i].hi[k]);
        if (g > 0.0) gap2 += g * g;
      }
      if (gap2 >= best * best) continue;
      const Triangle& s = a.triangles[i];
      const Triangle& t = b.triangles[j];
      const double d = triangle_triangle_distance(
          a.vertices[static_cast<std::size_t>(s[0])], a.vertices[static_cast<std::size_t>(s[1])],
          a.vertices[static_cast<std::size_t>(s[2])], b.vertices[static_cast<std::size_t>(t[0])],
          b.vertices[static_cast<std::size_t>(t[1])], b.vertices[static_cast<std::size_t>(t[2])]);
      if (d < best) {
        best = d;
        if (best == 0.0) return 0.0;
      }
    }
  }
  return best;
}

double winding_number(const TriMesh& mesh, const Vec3& p) {
  // Solid angle of each triangle seen from p (van Oosterom & Strackee 1983):
  //   tan(Omega / 2) = [a b c] / (|a||b||c| + (a.b)|c| + (b.c)|a| + (c.a)|b|),
  // with atan2 keeping the correct branch for |Omega| > pi. Sum / (4 pi).
  double total = 0.0;
  for (const Triangle& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[static_cast<std::size_t>(t[0])] - p;
    const Vec3 b = mesh.vertices[static_cast<std::size_t>(t[1])] - p;
    const Vec3 c = mesh.vertices[static_cast<std::size_t>(t[2])] - p;
    const double la = norm(a), lb = norm(b), lc = norm(c);
    const double num = dot(a, cross(b, c));
    const double den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    total += 2.0 * std::atan2(num, den);
  }
  return total / (4.0 * kPi);
}

Vec3 interior_point(const TriMesh& mesh) {
  if (mesh.triangles.empty()) throw std::invalid_argument("interior_point: empty mesh");
  const MassProperties mp = mass_properties(mesh);
  if (winding_number(mesh, mp.centroid) > 0.5) return mp.centroid;
  // Chords inward from the largest triangles: the first crossing of the ray along
  // the inward normal is where it leaves the solid again.
  std::vector<std::size_t> order(mesh.triangles.size());
  std::iota(order.begin(), order.end(), 0);
  auto area2 = [&](std::size_t t) {
    const Triangle& f = mesh.triangles[t];
    const Vec3& a = mesh.vertices[static_cast<std::size_t>(f[0])];
    return norm2(cross(mesh.vertices[static_cast<std::size_t>(f[1])] - a, mesh.vertices[static_cast<std::size_t>(f[2])] - a));
  };
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return area2(x) > area2(y); });
  double best_len = 0;
  Vec3 best{};
  for (std::size_t k = 0; k < std::min<std::size_t>(order.size(), 32); ++k) {
    const Triangle& f = mesh.triangles[order[k]];
    const Vec3& a = mesh.vertices[static_cast<std::size_t>(f[0])];
    const Vec3& b = mesh.vertices[static_cast<std::size_t>(f[1])];
    const Vec3& c = mesh.vertices[static_cast<std::size_t>(f[2])];
    const Vec3 o = (a + b + c) * (1.0 / 3.0);
    const Vec3 d = -normalized(cross(b - a, c - a));
    double t_hit = 1e300;
    for (std::size_t u = 0; u < mesh.triangles.size(); ++u) {
      if (u == order[k]) continue;
      // Moeller-Trumbore.
      const Triangle& g = mesh.triangles[u];
      const Vec3& p0 = mesh.vertices[static_cast<std::size_t>(g[0])];
      const Vec3 e1 = mesh.vertices[static_cast<std::size_t>(g[1])] - p0, e2 = mesh.vertices[static_cast<std::size_t>(g[2])] - p0;
      const Vec3 h = cross(d, e2);
      const double det = dot(e1, h);
      if (std::abs(det) < 1e-300) continue;
      const Vec3 s = o - p0;
      const double uu = dot(s, h) / det;
      if (uu < 0 || uu > 1) continue;
      const Vec3 q = cross(s, e1);
      const double vv = dot(d, q) / det;
      if (vv < 0 || uu + vv > 1) continue;
      const double t = dot(e2, q) / det;
      if (t > 0 && t < t_hit) t_hit = t;
    }
    if (t_hit < 1e300 && t_hit > best_len) {
      const Vec3 mid = o + d * (0.5 * t_hit);
      if (winding_number(mesh, mid) > 0.5) {
        best_len = t_hit;
        best = mid;
      }
    }
  }
  if (!(best_len > 0)) throw std::runtime_error("interior_point: no point inside the mesh found (is it closed and outward?)");
  return best;
}

}  // namespace vitrify
