#include "vitrify/geometry/clip.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <unordered_map>
#include <utility>

namespace vitrify {
namespace {


// Inclusive with a tolerance: a loop vertex on (or numerically next to) an ear's
// edge blocks the ear, otherwise cutting it would leave collinear leftovers.
bool point_in_triangle2(const Vec2& p, const Vec2& a, const Vec2& b, const Vec2& c, double eps) {
  return cross2(a, b, p) >= -eps && cross2(b, c, p) >= -eps && cross2(c, a, p) >= -eps;
}

bool point_in_polygon2(const Vec2& p, const std::vector<Vec2>& poly) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    if ((poly[i].y > p.y) != (poly[j].y > p.y) &&
        p.x < (poly[j].x - poly[i].x) * (p.y - poly[i].y) / (poly[j].y - poly[i].y) + poly[i].x)
      inside = !inside;
  }
  return inside;
}

// Ear clipping of a simple counter-clockwise polygon. Among the valid ears the one
// whose smallest angle is largest is cut first, so caps get no needless slivers.
// Zero-area ears (collinear vertices, which must stay to keep the mesh watertight)
// are never cut.
void triangulate_polygon(const std::vector<Vec2>& pts, const std::vector<std::int32_t>& ids,
                         std::vector<Triangle>& out) {
  std::vector<std::size_t> r(pts.size());
  for (std::size_t i = 0; i < r.size(); ++i) r[i] = i;
  double scale2 = 0.0;
  for (const auto& p : pts) scale2 = std::max(scale2, p.x * p.x + p.y * p.y);
  const double area_eps = 1e-14 * std::max(scale2, 1e-300);
  while (r.size() > 3) {
    const std::size_t n = r.size();
    std::size_t best = n;
    double best_quality = -1.0;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2& a = pts[r[(i + n - 1) % n]];
      const Vec2& b = pts[r[i]];
      const Vec2& c = pts[r[(i + 1) % n]];
      const double area2 = cross2(a, b, c);
      if (area2 <= area_eps) continue;  // reflex or collinear
      bool contains = false;
      for (std::size_t k = 0; k < n && !contains; ++k) {
        if (k == i || k == (i + n - 1) % n || k == (i + 1) % n) continue;
        const Vec2& p = pts[r[k]];
        // Copies of the ear's own corners (a hole's bridge walks two vertices twice)
        // do not block it.
        if ((p.x == a.x && p.y == a.y) || (p.x == b.x && p.y == b.y) || (p.x == c.x && p.y == c.y)) continue;
        contains = point_in_triangle2(p, a, b, c, area_eps);
      }
      if (contains) continue;
      // Quality: twice the area over the sum of squared edge lengths (max for equilateral).
      const double e = (b.x - a.x) * (b.x - a.x) + (b.y - a.y) * (b.y - a.y) + (c.x - b.x) * (c.x - b.x) +
                       (c.y - b.y) * (c.y - b.y) + (a.x - c.x) * (a.x - c.x) + (a.y - c.y) * (a.y - c.y);
      const double q = area2 / e;
      if (q > best_quality) { best_quality = q; best = i; }
    }
    if (best == n) throw std::runtime_error("clip: cap polygon could not be triangulated (self-overlapping cut loop)");
    out.push_back({ids[r[(best + n - 1) % n]], ids[r[best]], ids[r[(best + 1) % n]]});
    r.erase(r.begin() + static_cast<std::ptrdiff_t>(best));
  }
  if (cross2(pts[r[0]], pts[r[1]], pts[r[2]]) > area_eps) out.push_back({ids[r[0]], ids[r[1]], ids[r[2]]});
  else throw std::runtime_error("clip: degenerate cap polygon");
}

// True if the polygon (coordinates relative to its vertex average) is star-shaped
// about the origin with counter-clockwise winding: every fan triangle (origin, p_k,
// p_k+1) has positive area, so the fan is a valid triangulation. Convex caps (always
// the case for convex grains) pass even when rounding makes clusters of nearly
// coincident cut points turn the wrong way locally.
bool star_shaped_ccw(const std::vector<Vec2>& p) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = p[i];
    const Vec2& b = p[(i + 1) % n];
    const double c = a.x * b.y - a.y * b.x;
    if (!(c > 1e-13 * std::hypot(a.x, a.y) * std::hypot(b.x, b.y))) return false;
  }
  return true;
}

// Twice the signed area (positive for counter-clockwise).
double polygon_area2(const std::vector<Vec2>& p) {
  double a = 0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const Vec2& x = p[k];
    const Vec2& y = p[(k + 1) % p.size()];
    a += (x.x - p[0].x) * (y.y - p[0].y) - (y.x - p[0].x) * (x.y - p[0].y);
  }
  return a;
}

// Proper crossing of segments ab and cd (touching at an end point does not count).
bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross2(a, b, c), d2 = cross2(a, b, d), d3 = cross2(c, d, a), d4 = cross2(c, d, b);
  return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

// Joins hole loop h (clockwise) into the loop o around it: from the hole's rightmost
// vertex M to the nearest vertex P of o that it sees (the segment MP crosses no
// edge of any loop and runs inside o), the polygon becomes ... P, M, (around the
// hole), M, P, ... .
void bridge_hole(std::vector<std::int32_t>& o_ids, std::vector<Vec2>& o_pts, const std::vector<std::int32_t>& h_ids,
                 const std::vector<Vec2>& h_pts, const std::vector<std::vector<Vec2>>& others) {
  std::size_t m = 0;
  for (std::size_t k = 1; k < h_pts.size(); ++k)
    if (h_pts[k].x > h_pts[m].x || (h_pts[k].x == h_pts[m].x && h_pts[k].y < h_pts[m].y)) m = k;
  const Vec2 M = h_pts[m];
  std::vector<std::size_t> order(o_pts.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  auto d2 = [&](std::size_t k) { return (o_pts[k].x - M.x) * (o_pts[k].x - M.x) + (o_pts[k].y - M.y) * (o_pts[k].y - M.y); };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return d2(a) < d2(b); });
  auto visible = [&](const Vec2& P) {
    auto crosses = [&](const std::vector<Vec2>& loop) {
      for (std::size_t k = 0; k < loop.size(); ++k)
        if (segments_cross(M, P, loop[k], loop[(k + 1) % loop.size()])) return true;
      return false;
    };
    if (crosses(o_pts) || crosses(h_pts)) return false;
    for (const auto& loop : others)
      if (crosses(loop)) return false;
    // The bridge's middle must lie inside o and outside the hole.
    const Vec2 mid{0.5 * (M.x + P.x), 0.5 * (M.y + P.y)};
    return point_in_polygon2(mid, o_pts) && !point_in_polygon2(mid, h_pts);
  };
  for (std::size_t k : order) {
    if (!visible(o_pts[k])) continue;
    std::vector<std::int32_t> ids(o_ids.begin(), o_ids.begin() + static_cast<std::ptrdiff_t>(k) + 1);
    std::vector<Vec2> pts(o_pts.begin(), o_pts.begin() + static_cast<std::ptrdiff_t>(k) + 1);
    for (std::size_t j = 0; j <= h_pts.size(); ++j) {
      const std::size_t idx = (m + j) % h_pts.size();
      ids.push_back(h_ids[idx]);
      pts.push_back(h_pts[idx]);
    }
    ids.insert(ids.end(), o_ids.begin() + static_cast<std::ptrdiff_t>(k), o_ids.end());
    pts.insert(pts.end(), o_pts.begin() + static_cast<std::ptrdiff_t>(k), o_pts.end());
    o_ids = std::move(ids);
    o_pts = std::move(pts);
    return;
  }
  throw std::runtime_error("clip: no bridge from a hole of a cap to the loop around it");
}

// Closes the cap of `out` in the plane with unit normal n: chains the cap edges in
// `next` (b -> a for each boundary edge a -> b of the kept surface) into loops,
// joins holes to the loops around them and triangulates them (fan when star-shaped,
// else ear clipping), appending to out.triangles (and vertices for fan centres).
// With fan_only the loops are closed by a fan from their first vertex without any
// checks: not a valid triangulation of a non-convex loop, but the exact flux, so the
// volume of the closed mesh is exact (what volume_inside_box needs, and all it needs).
void close_cap(TriMesh& out, std::multimap<std::int32_t, std::int32_t>& next, const Vec3& n, std::size_t max_steps,
               bool fan_only = false) {
  // Plane basis with u x v = n, so that loops counter-clockwise about n are CCW in 2D.
  Vec3 u, v;
  orthonormal_basis(n, u, v);
  auto project = [&](std::int32_t id) {
    const Vec3& p = out.vertices[static_cast<std::size_t>(id)];
    return Vec2{dot(p, u), dot(p, v)};
  };

  std::vector<std::vector<std::int32_t>> loops;
  while (!next.empty()) {
    std::vector<std::int32_t> loop;
    auto it = next.begin();
    const std::int32_t start = it->first;
    std::int32_t cur = start;
    std::int32_t prev = -1;
    for (std::size_t guard = 0; guard <= max_steps; ++guard) {
      loop.push_back(cur);
      auto range = next.equal_range(cur);
      if (range.first == range.second) throw std::runtime_error("clip: open cut loop (input mesh not closed?)");
      auto pick = range.first;
      if (std::next(range.first) != range.second && prev >= 0) {
        // Several loops touch at this vertex: take the sharpest left turn, which keeps
        // each loop simple.
        const Vec2 p0 = project(prev), p1 = project(cur);
        double best = -10.0;
        for (auto c = range.first; c != range.second; ++c) {
          const Vec2 p2 = project(c->second);
          const double ang = std::atan2(cross2(p0, p1, p2), (p1.x - p0.x) * (p2.x - p1.x) + (p1.y - p0.y) * (p2.y - p1.y));
          if (ang > best) { best = ang; pick = c; }
        }
      }
      prev = cur;
      cur = pick->second;
      next.erase(pick);
      if (cur == start) break;
    }
    if (cur != start) throw std::runtime_error("clip: cut loop does not close");
    if (loop.size() < 3) throw std::runtime_error("clip: degenerate cut loop (fewer than three vertices)");
    loops.push_back(std::move(loop));
  }

  std::vector<std::vector<Vec2>> loops2d;
  for (const auto& loop : loops) {
    std::vector<Vec2> p;
    for (auto id : loop) p.push_back(project(id));
    loops2d.push_back(std::move(p));
  }
  // A non-convex mesh can leave a cap with holes: loops winding clockwise (negative
  // area) inside a counter-clockwise one. Each hole is joined to the loop around it
  // by a bridge edge (to a vertex both can see), which makes one simple polygon
  // with the bridge walked twice; ear clipping then triangulates it.
  std::vector<double> area(loops2d.size());
  for (std::size_t i = 0; i < loops2d.size(); ++i) area[i] = polygon_area2(loops2d[i]);
  std::vector<std::vector<std::size_t>> holes_of(loops.size());
  for (std::size_t h = 0; h < loops.size(); ++h) {
    if (area[h] >= 0) continue;
    std::size_t parent = loops.size();
    for (std::size_t o = 0; o < loops.size(); ++o)
      if (area[o] > 0 && point_in_polygon2(loops2d[h][0], loops2d[o]) &&
          (parent == loops.size() || area[o] < area[parent]))
        parent = o;
    if (parent == loops.size()) {
      if (fan_only) continue;
      throw std::runtime_error("clip: cap loop winds the wrong way and lies in no other loop");
    }
    holes_of[parent].push_back(h);
  }
  for (std::size_t o = 0; o < loops.size() && !fan_only; ++o) {
    if (holes_of[o].empty()) continue;
    // Holes with the rightmost vertex first (the order of the classic bridging
    // algorithm, so that later bridges never cross earlier ones).
    auto right = [&](std::size_t h) {
      double x = -1e300;
      for (const Vec2& q : loops2d[h]) x = std::max(x, q.x);
      return x;
    };
    std::sort(holes_of[o].begin(), holes_of[o].end(), [&](std::size_t a, std::size_t b) { return right(a) > right(b); });
    for (std::size_t h : holes_of[o]) {
      std::vector<std::vector<Vec2>> others;  // every edge a bridge must not cross
      for (std::size_t k = 0; k < loops.size(); ++k)
        if (k != h) others.push_back(loops2d[k]);
      bridge_hole(loops[o], loops2d[o], loops[h], loops2d[h], others);
    }
  }
  for (std::size_t i = 0; i < loops.size(); ++i) {
    auto fan_from_first = [&] {
      for (std::size_t k = 1; k + 1 < loops[i].size(); ++k)
        out.triangles.push_back({loops[i][0], loops[i][k], loops[i][k + 1]});
    };
    if (area[i] < 0) {
      if (fan_only) fan_from_first();  // not bridged in this mode: its own (negative) flux
      continue;                        // else a hole, now part of the loop around it
    }
    // Work relative to the loop's area centroid: smaller coordinates for the
    // orientation tests, and a fan centre that stays well inside a convex cap even
    // when cut points cluster at one corner (a vertex average would be pulled there).
    std::vector<Vec2>& p2 = loops2d[i];
    Vec2 c{0, 0};
    {
      const Vec2 o = p2[0];
      double a2 = 0, cx = 0, cy = 0;
      for (std::size_t k = 0; k < p2.size(); ++k) {
        const Vec2 a{p2[k].x - o.x, p2[k].y - o.y};
        const Vec2 b{p2[(k + 1) % p2.size()].x - o.x, p2[(k + 1) % p2.size()].y - o.y};
        const double w = a.x * b.y - b.x * a.y;
        a2 += w;
        cx += (a.x + b.x) * w;
        cy += (a.y + b.y) * w;
      }
      if (a2 > 0) c = {o.x + cx / (3 * a2), o.y + cy / (3 * a2)};
      else if (fan_only) { fan_from_first(); continue; }
      else throw std::runtime_error("clip: cap loop has no positive area");
    }
    for (Vec2& q : p2) { q.x -= c.x; q.y -= c.y; }
    if (star_shaped_ccw(p2)) {
      // Fan from a new vertex at the area centroid. Unlike ear clipping this cannot
      // fail on clusters of nearly coincident cut points, which occur when a vertex
      // lies within rounding distance of the plane.
      const Vec3 o3 = out.vertices[static_cast<std::size_t>(loops[i][0])];
      const Vec2 o2 = project(loops[i][0]);
      const Vec3 centre3 = o3 + u * (c.x - o2.x) + v * (c.y - o2.y);
      const auto cid = static_cast<std::int32_t>(out.vertices.size());
      out.vertices.push_back(centre3);
      const std::size_t m = loops[i].size();
      for (std::size_t k = 0; k < m; ++k) out.triangles.push_back({cid, loops[i][k], loops[i][(k + 1) % m]});
    } else {
      if (fan_only) fan_from_first();
      else triangulate_polygon(p2, loops[i], out.triangles);
    }
  }
}

constexpr double kMinRelativeSnap = 1e-6;
constexpr std::int32_t kSurfaceTag = -1;

}  // namespace

namespace {
ClipResult clip_mesh_impl(const TriMesh& mesh, const Plane& plane, double snap, const std::vector<std::int32_t>* tags,
                          std::int32_t cap_tag, bool fan_caps);
}  // namespace

ClipResult clip_mesh(const TriMesh& mesh, const Plane& plane, double snap, const std::vector<std::int32_t>* tags,
                     std::int32_t cap_tag) {
  return clip_mesh_impl(mesh, plane, snap, tags, cap_tag, false);
}

namespace {
ClipResult clip_mesh_impl(const TriMesh& mesh, const Plane& plane, double snap, const std::vector<std::int32_t>* tags,
                          std::int32_t cap_tag, bool fan_caps) {
  ClipResult result;
  if (tags && tags->size() != mesh.triangles.size())
    throw std::invalid_argument("clip_mesh: one tag per triangle is required");
  auto tag_of = [&](std::size_t t) { return tags ? (*tags)[t] : kSurfaceTag; };
  const double nn = norm(plane.normal);
  if (!(nn > 0)) throw std::invalid_argument("clip_mesh: plane normal is zero");
  const Vec3 n = plane.normal / nn;
  const double off = plane.offset / nn;

  const std::size_t nv = mesh.vertices.size();
  // A vertex very close to the plane would give a cluster of nearly coincident cut
  // points and triangles of near-zero area. With a floor of 1e-6 of the mesh size on
  // the snap distance, every feature the cut creates is at least that large (edges,
  // and areas of 1e-12 of the size squared), while vertices move by far less than any
  // length the model resolves (0.05 nm for a 50 um grain).
  const Aabb bb = mesh.bounds();
  snap = std::max(snap, kMinRelativeSnap * norm(bb.size()));
  std::vector<double> d(nv);
  bool any_out = false, any_in = false;
  for (std::size_t i = 0; i < nv; ++i) {
    d[i] = dot(n, mesh.vertices[i]) - off;
    if (std::abs(d[i]) <= snap) d[i] = 0.0;
    if (d[i] > 0) any_out = true;
    if (d[i] < 0) any_in = true;
  }
  bool any_on = false;
  for (double di : d) any_on = any_on || di == 0.0;
  result.cut = any_out || any_on;
  if (!any_out) {
    // Nothing to remove; snapped vertices still move onto the plane so that a face
    // within `snap` of it becomes exactly coplanar (no sliver gap for the mesher).
    result.mesh = mesh;
    for (std::size_t i = 0; i < nv; ++i)
      if (d[i] == 0.0) result.mesh.vertices[i] -= n * (dot(n, mesh.vertices[i]) - off);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) result.tags.push_back(tag_of(t));
    return result;
  }
  if (!any_in) return result;  // everything on or outside the plane

  TriMesh& out = result.mesh;
  std::vector<std::int32_t> keep(nv, -1);
  for (std::size_t i = 0; i < nv; ++i) {
    if (d[i] <= 0) {
      keep[i] = static_cast<std::int32_t>(out.vertices.size());
      // Snapped vertices are projected exactly onto the plane.
      out.vertices.push_back(d[i] == 0 ? mesh.vertices[i] - n * (dot(n, mesh.vertices[i]) - off)
                                       : mesh.vertices[i]);
    }
  }
  std::vector<char> on_plane(out.vertices.size(), 0);
  for (std::size_t i = 0; i < nv; ++i)
    if (keep[i] >= 0 && d[i] == 0) on_plane[static_cast<std::size_t>(keep[i])] = 1;

  // Edge-plane intersection points are shared by the two triangles of an edge, which
  // is what makes the cut surface watertight.
  std::map<std::pair<std::int32_t, std::int32_t>, std::int32_t> cut_vertex;
  auto crossing = [&](std::int32_t a, std::int32_t b) {
    const auto key = std::minmax(a, b);
    auto it = cut_vertex.find({key.first, key.second});
    if (it != cut_vertex.end()) return it->second;
    // Interpolate from the lower index so both triangles compute the same point.
    const std::size_t p = static_cast<std::size_t>(key.first), q = static_cast<std::size_t>(key.second);
    const double t = d[p] / (d[p] - d[q]);
    Vec3 x = mesh.vertices[p] + (mesh.vertices[q] - mesh.vertices[p]) * t;
    x -= n * (dot(n, x) - off);
    const auto id = static_cast<std::int32_t>(out.vertices.size());
    out.vertices.push_back(x);
    on_plane.push_back(1);
    cut_vertex.emplace(std::make_pair(key.first, key.second), id);
    return id;
  };

  for (std::size_t ti = 0; ti < mesh.triangles.size(); ++ti) {
    const Triangle& t = mesh.triangles[ti];
    const double d0 = d[static_cast<std::size_t>(t[0])], d1 = d[static_cast<std::size_t>(t[1])],
                 d2 = d[static_cast<std::size_t>(t[2])];
    if (d0 >= 0 && d1 >= 0 && d2 >= 0) continue;  // outside, or lying in the plane (the cap replaces it)
    if (d0 <= 0 && d1 <= 0 && d2 <= 0) {
      out.triangles.push_back({keep[static_cast<std::size_t>(t[0])], keep[static_cast<std::size_t>(t[1])],
                               keep[static_cast<std::size_t>(t[2])]});
      result.tags.push_back(tag_of(ti));
      continue;
    }
    // Sutherland-Hodgman on one triangle: at most a quadrilateral, convex.
    std::int32_t poly[4];
    int m = 0;
    for (int k = 0; k < 3; ++k) {
      const std::int32_t a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
      const double da = d[static_cast<std::size_t>(a)], db = d[static_cast<std::size_t>(b)];
      if (da <= 0) poly[m++] = keep[static_cast<std::size_t>(a)];
      if ((da < 0 && db > 0) || (da > 0 && db < 0)) poly[m++] = crossing(a, b);
    }
    for (int k = 1; k + 1 < m; ++k) {
      out.triangles.push_back({poly[0], poly[k], poly[k + 1]});
      result.tags.push_back(tag_of(ti));
    }
  }

  // Boundary half-edges (those without a twin) all lie in the plane; chained into
  // loops and reversed they bound the cap.
  std::map<std::pair<std::int32_t, std::int32_t>, int> half_edges;
  for (const Triangle& t : out.triangles)
    for (int k = 0; k < 3; ++k)
      ++half_edges[{t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]}];
  std::multimap<std::int32_t, std::int32_t> next;  // cap edge b -> a for boundary edge a -> b
  for (const auto& [e, count] : half_edges) {
    if (half_edges.count({e.second, e.first})) continue;
    for (int c = 0; c < count; ++c) next.emplace(e.second, e.first);
  }
  if (next.empty()) return result;

  close_cap(out, next, n, half_edges.size(), fan_caps);
  result.tags.resize(out.triangles.size(), cap_tag);  // the caps
  return result;
}
}  // namespace

// Replaces the triangles of every cap (tag >= 0) by a triangulation of the cap's
// outline: the cap triangles' own boundary half-edges, chained as in clip_mesh.
// Vertices that only cap triangles used (fan centres) are left unreferenced and
// dropped.
void recap(ClipResult& r, const Plane* planes) {
  TriMesh& m = r.mesh;
  std::vector<Triangle> kept;
  std::vector<std::int32_t> kept_tags;
  std::vector<std::vector<Triangle>> cap(6);
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    if (r.tags[t] < 0) {
      kept.push_back(m.triangles[t]);
      kept_tags.push_back(r.tags[t]);
    } else {
      cap[static_cast<std::size_t>(r.tags[t])].push_back(m.triangles[t]);
    }
  }
  m.triangles = std::move(kept);
  r.tags = std::move(kept_tags);
  for (std::size_t k = 0; k < 6; ++k) {
    if (cap[k].empty()) continue;
    std::map<std::pair<std::int32_t, std::int32_t>, int> half_edges;
    for (const Triangle& t : cap[k])
      for (std::size_t e = 0; e < 3; ++e) ++half_edges[{t[e], t[(e + 1) % 3]}];
    std::multimap<std::int32_t, std::int32_t> next;
    for (const auto& [e, count] : half_edges) {
      if (half_edges.count({e.second, e.first})) continue;
      for (int c = 0; c < count; ++c) next.emplace(e.first, e.second);
    }
    close_cap(m, next, planes[k].normal / norm(planes[k].normal), half_edges.size());
    r.tags.resize(m.triangles.size(), static_cast<std::int32_t>(k));
  }
  // Drop vertices no triangle uses any more.
  std::vector<std::int32_t> remap(m.vertices.size(), -1);
  std::vector<Vec3> vertices;
  for (Triangle& t : m.triangles)
    for (auto& v : t) {
      auto& nv = remap[static_cast<std::size_t>(v)];
      if (nv < 0) {
        nv = static_cast<std::int32_t>(vertices.size());
        vertices.push_back(m.vertices[static_cast<std::size_t>(v)]);
      }
      v = nv;
    }
  m.vertices = std::move(vertices);
}

namespace {
ClipResult clip_to_box(const TriMesh& mesh, const Aabb& box, double snap, bool recap_caps, bool fan_caps);
}  // namespace

ClipResult clip_mesh_to_box(const TriMesh& mesh, const Aabb& box, double snap, bool recap_caps) {
  return clip_to_box(mesh, box, snap, recap_caps, false);
}

namespace {
ClipResult clip_to_box(const TriMesh& mesh, const Aabb& box, double snap, bool recap_caps, bool fan_caps) {
  ClipResult result;
  const Aabb b = mesh.bounds();
  if (b.lo.x >= box.hi.x || b.lo.y >= box.hi.y || b.lo.z >= box.hi.z || b.hi.x <= box.lo.x ||
      b.hi.y <= box.lo.y || b.hi.z <= box.lo.z) {
    result.cut = true;
    return result;
  }
  result.mesh = mesh;
  result.tags.assign(mesh.triangles.size(), kSurfaceTag);
  // The snap floor follows the input's size, not the shrinking intermediate meshes,
  // so that all six faces snap alike.
  snap = std::max(snap, kMinRelativeSnap * norm(b.size()));
  const Plane planes[6] = {{{-1, 0, 0}, -box.lo.x}, {{1, 0, 0}, box.hi.x},  {{0, -1, 0}, -box.lo.y},
                           {{0, 1, 0}, box.hi.y},   {{0, 0, -1}, -box.lo.z}, {{0, 0, 1}, box.hi.z}};
  const double beyond[6] = {box.lo.x - b.lo.x, b.hi.x - box.hi.x, box.lo.y - b.lo.y,
                            b.hi.y - box.hi.y, box.lo.z - b.lo.z, b.hi.z - box.hi.z};
  for (int k = 0; k < 6; ++k) {
    // Faces the bounds do not reach (within the snap) cannot cut or touch the mesh.
    if (beyond[k] < -snap) continue;
    ClipResult step = clip_mesh_impl(result.mesh, planes[k], snap, &result.tags, static_cast<std::int32_t>(k), fan_caps);
    if (step.cut) result.cut = true;
    result.mesh = std::move(step.mesh);
    result.tags = std::move(step.tags);
    if (result.mesh.triangles.empty()) {
      result.mesh.vertices.clear();
      result.tags.clear();
      break;
    }
  }
  // A cap made by one plane is cut again by the next: ear-clipped caps of non-convex
  // grains are full of long thin triangles, and their pieces are slivers that TetGen
  // cannot embed in the box faces (docs/ct.md). With two or more caps, each cap is
  // triangulated afresh from its final outline (on request: convex caps are fans
  // from the start and need no second pass).
  int caps = 0;
  bool has[6] = {false, false, false, false, false, false};
  for (std::int32_t t : result.tags)
    if (t >= 0 && !has[t]) { has[t] = true; ++caps; }
  if (recap_caps && caps >= 2) recap(result, planes);
  return result;
}
}  // namespace

ClipResult clip_grain_to_box(const TriMesh& posed, const Aabb& box, bool convex, double size) {
  constexpr double kNonConvexSnap = 2e-3;  // of the grain size: the surface moves by at most 0.2 %
  return clip_mesh_to_box(posed, box, convex ? 0.0 : kNonConvexSnap * size, !convex);
}

double volume_inside_box(const TriMesh& mesh, const Aabb& box) {
  const Aabb b = mesh.bounds();
  if (b.lo.x >= box.lo.x && b.lo.y >= box.lo.y && b.lo.z >= box.lo.z && b.hi.x <= box.hi.x &&
      b.hi.y <= box.hi.y && b.hi.z <= box.hi.z)
    return signed_volume(mesh);
  // Fan caps: exact volume, and no triangulation of non-convex cap loops to fail.
  return signed_volume(clip_to_box(mesh, box, 0.0, false, true).mesh);
}

}  // namespace vitrify
