#include "mesh/periodic_plc.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "mesh/box_face.h"
#include "mesh/face_triangulation.h"
#include "vitrify/geometry/distance.h"
#include "vitrify/tetmesh.h"

namespace vitrify {
namespace {

using Key = std::tuple<double, double, double>;
using Segment = std::pair<std::int32_t, std::int32_t>;

// Triangles whose normals differ by less than this are one planar part of a surface:
// coplanar up to rounding (the angle surface_colours in plc.cpp calls rounding).
constexpr double kCoplanarAngle = 1e-8;
// Grid points keep this share of the spacing from every constraint.
constexpr double kClearance = 0.4;

struct Frame {
  Vec3 e1, e2;
  Point2 at(const Vec3& p) const { return {dot(p, e1), dot(p, e2)}; }
};

Frame frame_of(const Vec3& normal) {
  const Vec3 n = normal / norm(normal);
  const Vec3 t = std::abs(n.x) < 0.6 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 e1 = cross(n, t);
  e1 = e1 / norm(e1);
  return {e1, cross(n, e1)};
}

double segment_distance2(const Point2& p, const Point2& u, const Point2& v) {
  const double dx = v.x - u.x, dy = v.y - u.y, len2 = dx * dx + dy * dy;
  const double t = len2 > 0 ? std::clamp(((p.x - u.x) * dx + (p.y - u.y) * dy) / len2, 0.0, 1.0) : 0.0;
  const double ex = u.x + t * dx - p.x, ey = u.y + t * dy - p.y;
  return ex * ex + ey * ey;
}

// Grid points of `spacing` inside the region the `outline` segments enclose (crossing
// parity) and at least kClearance * spacing from every segment of `segs`; segments
// are bucketed on the grid.
std::vector<Point2> grid_points(const std::vector<std::pair<Point2, Point2>>& segs,
                                const std::vector<std::pair<Point2, Point2>>& outline, double spacing) {
  std::vector<Point2> out;
  if (segs.empty() || !(spacing > 0)) return out;
  Point2 lo = segs.front().first, hi = lo;
  for (const auto& [u, v] : segs)
    for (const Point2& p : {u, v}) lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)}, hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  const int na = std::max(1, static_cast<int>(std::ceil((hi.x - lo.x) / spacing)));
  const int nb = std::max(1, static_cast<int>(std::ceil((hi.y - lo.y) / spacing)));
  if (static_cast<double>(na) * nb > 1e8) throw MeshingError("a surface to refine is too large for the mesh's spacing");
  const double ha = (hi.x - lo.x) / na, hb = (hi.y - lo.y) / nb, clearance = kClearance * spacing;
  if (!(ha > 0 && hb > 0)) return out;
  std::vector<std::vector<std::size_t>> cell(static_cast<std::size_t>(na) * static_cast<std::size_t>(nb));
  auto index = [&](double x, double y, int& i, int& j) {
    i = std::clamp(static_cast<int>(std::floor((x - lo.x) / ha)), 0, na - 1);
    j = std::clamp(static_cast<int>(std::floor((y - lo.y) / hb)), 0, nb - 1);
  };
  for (std::size_t s = 0; s < segs.size(); ++s) {
    const auto& [u, v] = segs[s];
    int i0, j0, i1, j1;
    index(std::min(u.x, v.x) - clearance, std::min(u.y, v.y) - clearance, i0, j0);
    index(std::max(u.x, v.x) + clearance, std::max(u.y, v.y) + clearance, i1, j1);
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j)
        cell[static_cast<std::size_t>(j) * static_cast<std::size_t>(na) + static_cast<std::size_t>(i)].push_back(s);
  }
  for (int j = 0; j < nb; ++j)
    for (int i = 0; i < na; ++i) {
      const Point2 p{lo.x + (i + 0.5) * ha, lo.y + (j + 0.5) * hb};
      bool clear = true;
      for (std::size_t s : cell[static_cast<std::size_t>(j) * static_cast<std::size_t>(na) + static_cast<std::size_t>(i)])
        if (segment_distance2(p, segs[s].first, segs[s].second) < clearance * clearance) { clear = false; break; }
      if (!clear) continue;
      bool inside = false;  // crossings of the ray to +x
      for (const auto& [u, v] : outline)
        if ((u.y > p.y) != (v.y > p.y) && p.x < u.x + (p.y - u.y) / (v.y - u.y) * (v.x - u.x)) inside = !inside;
      if (inside) out.push_back(p);
    }
  return out;
}

class Builder {
 public:
  Builder(const Element& e, double spacing, double grain_spacing)
      : e_(e), box_(e.box), spacing_(spacing), grain_spacing_(grain_spacing), outlines_(6) {}

  Plc build() {
    for (const ElementGrain& g : e_.grains) add_grain(g);
    for (int c = 0; c < 8; ++c)
      point({c & 1 ? box_.hi.x : box_.lo.x, c & 2 ? box_.hi.y : box_.lo.y, c & 4 ? box_.hi.z : box_.lo.z});
    unite_edges();
    unite_faces();
    for (std::size_t n = 0; n < 3; ++n) face_pair(n);
    plc_.regions.push_back({pore_seed(e_), 0.0});
    plc_.keep_surfaces = true;
    return std::move(plc_);
  }

 private:
  bool is_face(const Vec3& p, std::size_t k) const { return p[k] == box_.lo[k] || p[k] == box_.hi[k]; }
  bool on_box(const Vec3& p) const { return is_face(p, 0) || is_face(p, 1) || is_face(p, 2); }

  // A point on the box surface, shared by exact position; others are new points.
  std::int32_t point(const Vec3& p) {
    if (!on_box(p)) {
      plc_.points.push_back(p);
      return static_cast<std::int32_t>(plc_.points.size() - 1);
    }
    auto [it, inserted] = boundary_.try_emplace(Key{p.x, p.y, p.z}, static_cast<std::int32_t>(plc_.points.size()));
    if (inserted) plc_.points.push_back(p);
    return it->second;
  }

  // The periodic key of a point: its face coordinates moved to the low faces.
  Vec3 canonical(const Vec3& p) const {
    Vec3 c = p;
    for (std::size_t k = 0; k < 3; ++k)
      if (p[k] == box_.hi[k]) c[k] = box_.lo[k];
    return c;
  }

  void add_grain(const ElementGrain& g) {
    const TriMesh& m = g.mesh;
    const std::size_t nt = m.triangles.size();
    // Only the vertices of the grain's own surface: the caps' other vertices (the
    // points where one cap's diagonals meet a box edge, fan centres) are not the same
    // for a grain and its image, and the faces are triangulated from the outlines.
    std::vector<std::int32_t> global(m.vertices.size(), -1);
    for (std::size_t t = 0; t < nt; ++t)
      if (g.face_tags[t] < 0)
        for (std::int32_t v : m.triangles[t])
          if (global[static_cast<std::size_t>(v)] < 0) global[static_cast<std::size_t>(v)] = point(m.vertices[static_cast<std::size_t>(v)]);
    // Triangles by undirected edge, and unit normals.
    std::map<Segment, std::vector<std::size_t>> by_edge;
    for (std::size_t t = 0; t < nt; ++t)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::int32_t u = m.triangles[t][k], v = m.triangles[t][(k + 1) % 3];
        by_edge[{std::min(u, v), std::max(u, v)}].push_back(t);
      }
    std::vector<Vec3> normal(nt);
    for (std::size_t t = 0; t < nt; ++t) {
      const Vec3& a = m.vertices[static_cast<std::size_t>(m.triangles[t][0])];
      normal[t] = cross(m.vertices[static_cast<std::size_t>(m.triangles[t][1])] - a,
                        m.vertices[static_cast<std::size_t>(m.triangles[t][2])] - a);
    }
    auto unit = [&](std::size_t t) { return normal[t] / norm(normal[t]); };
    // Planar parts of the grain's own surface: union-find over coplanar neighbours.
    std::vector<std::size_t> parent(nt);
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](std::size_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (const auto& [edge, ts] : by_edge) {
      if (ts.size() != 2 || g.face_tags[ts[0]] >= 0 || g.face_tags[ts[1]] >= 0) continue;
      const double angle = 2.0 * std::asin(std::min(1.0, 0.5 * norm(unit(ts[0]) - unit(ts[1]))));
      if (angle < kCoplanarAngle) parent[find(ts[0])] = find(ts[1]);
    }
    auto part = [&](std::size_t t) { return g.face_tags[t] >= 0 ? -1 - static_cast<long long>(g.face_tags[t])
                                                                 : static_cast<long long>(find(t)); };
    // Feature edges (between two parts, or a part and a cap),
    // each split into pieces of at most the spacing, from its first end by periodic key
    // so that a cap outline and its copy on the opposite face split alike (their ends
    // differ only in the face coordinate, which the split keeps exactly).
    std::map<Segment, std::vector<std::int32_t>> chain;  // from the lower local index
    for (const auto& [edge, ts] : by_edge) {
      if (ts.size() != 2) throw MeshingError("grain " + std::to_string(g.id) + ": its clipped surface is not closed");
      if (part(ts[0]) == part(ts[1]) || (g.face_tags[ts[0]] >= 0 && g.face_tags[ts[1]] >= 0)) continue;
      const Vec3& pu = m.vertices[static_cast<std::size_t>(edge.first)];
      const Vec3& pv = m.vertices[static_cast<std::size_t>(edge.second)];
      const Vec3 cu = canonical(pu), cv = canonical(pv);
      const bool forward = std::make_tuple(cu.x, cu.y, cu.z) < std::make_tuple(cv.x, cv.y, cv.z);
      const Vec3& a = forward ? pu : pv;
      const Vec3& b = forward ? pv : pu;
      const int pieces = std::max(1, static_cast<int>(std::ceil(norm(b - a) / grain_spacing_)));
      std::vector<std::int32_t> ids{global[static_cast<std::size_t>(forward ? edge.first : edge.second)]};
      for (int k = 1; k < pieces; ++k) {
        Vec3 q = a + (b - a) * (static_cast<double>(k) / pieces);
        // Coordinates on a face plane stay on it exactly.
        for (std::size_t c = 0; c < 3; ++c)
          if (a[c] == b[c]) q[c] = a[c];
        ids.push_back(point(q));
      }
      ids.push_back(global[static_cast<std::size_t>(forward ? edge.second : edge.first)]);
      if (!forward) std::reverse(ids.begin(), ids.end());
      chain[edge] = std::move(ids);
      // A cap's outline on its face.
      const std::int32_t tag0 = g.face_tags[ts[0]], tag1 = g.face_tags[ts[1]];
      if ((tag0 >= 0) != (tag1 >= 0)) {
        const auto face = static_cast<std::size_t>(std::max(tag0, tag1));
        const auto& c = chain[edge];
        for (std::size_t k = 0; k + 1 < c.size(); ++k) outlines_[face].push_back({c[k], c[k + 1]});
      }
    }
    // Each planar part, triangulated afresh.
    std::map<std::size_t, std::vector<std::size_t>> parts;
    for (std::size_t t = 0; t < nt; ++t)
      if (g.face_tags[t] < 0) parts[find(t)].push_back(t);
    for (const auto& [root, ts] : parts) triangulate_part(g, global, ts, by_edge, chain, normal, part);
    for (const TriMesh& piece : connected_pieces(m))
      plc_.regions.push_back({interior_point(piece), static_cast<double>(g.id) + 1.0});
  }

  template <class PartFn>
  void triangulate_part(const ElementGrain& g, const std::vector<std::int32_t>& global, const std::vector<std::size_t>& ts,
                        const std::map<Segment, std::vector<std::size_t>>& by_edge,
                        const std::map<Segment, std::vector<std::int32_t>>& chain, const std::vector<Vec3>& normal,
                        PartFn&& part) {
    const TriMesh& m = g.mesh;
    Vec3 n{};
    for (std::size_t t : ts) n += normal[t];
    const Frame f = frame_of(n);
    PlanarPoints planar(plc_.points, [&f](const Vec3& q) { return f.at(q); });
    auto add = [&planar](std::int32_t id) { return planar.add(id); };
    const std::vector<Point2>& pts2 = planar.points;
    for (std::size_t t : ts)
      for (std::int32_t v : m.triangles[t]) add(global[static_cast<std::size_t>(v)]);
    std::set<Segment> constraints;
    std::vector<std::pair<Point2, Point2>> segs;
    const long long me = part(ts.front());
    for (std::size_t t : ts)
      for (std::size_t k = 0; k < 3; ++k) {
        const std::int32_t u = m.triangles[t][k], v = m.triangles[t][(k + 1) % 3];
        const Segment key{std::min(u, v), std::max(u, v)};
        const auto& pair = by_edge.at(key);
        if (part(pair[0]) == me && part(pair[1]) == me) continue;
        const auto& c = chain.at(key);
        for (std::size_t s = 0; s + 1 < c.size(); ++s) {
          const std::int32_t a = add(c[s]), b = add(c[s + 1]);
          constraints.insert({std::min(a, b), std::max(a, b)});
          segs.push_back({pts2[static_cast<std::size_t>(a)], pts2[static_cast<std::size_t>(b)]});
        }
      }
    // Grid points on the part's own triangles (so the surface does not move).
    std::vector<std::array<Point2, 3>> tri2;
    for (std::size_t t : ts)
      tri2.push_back({f.at(m.vertices[static_cast<std::size_t>(m.triangles[t][0])]),
                      f.at(m.vertices[static_cast<std::size_t>(m.triangles[t][1])]),
                      f.at(m.vertices[static_cast<std::size_t>(m.triangles[t][2])])});
    for (const Point2& p : grid_points(segs, segs, grain_spacing_)) {
      for (std::size_t k = 0; k < ts.size(); ++k) {
        const auto& [a, b, c] = tri2[k];
        const double d = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        if (d == 0) continue;
        const double l1 = ((p.x - a.x) * (c.y - a.y) - (p.y - a.y) * (c.x - a.x)) / d;
        const double l2 = ((b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)) / d;
        if (l1 < 0 || l2 < 0 || l1 + l2 > 1) continue;
        const auto& tri = m.triangles[ts[k]];
        const Vec3& A = m.vertices[static_cast<std::size_t>(tri[0])];
        add(point(A + (m.vertices[static_cast<std::size_t>(tri[1])] - A) * l1 +
                  (m.vertices[static_cast<std::size_t>(tri[2])] - A) * l2));
        break;  // a point in no triangle (rounding at an edge) is left out
      }
    }
    const auto triangles = triangulate_region(pts2, planar.ids, {constraints.begin(), constraints.end()},
                                              "the surface of grain " + std::to_string(g.id));
    for (const auto& tri : triangles) {
      plc_.facets.push_back({{tri.begin(), tri.end()}});
      plc_.facet_markers.push_back(kGrainSurface);
    }
  }

  // The points on each class of four parallel box edges: the union of the four.
  void unite_edges() {
    for (std::size_t along = 0; along < 3; ++along) {
      const std::size_t a1 = (along + 1) % 3, a2 = (along + 2) % 3;
      std::set<double> at;
      for (const auto& entry : boundary_) {
        const Vec3& p = plc_.points[static_cast<std::size_t>(entry.second)];
        if (is_face(p, a1) && is_face(p, a2)) at.insert(p[along]);
      }
      // Each interval split to at most the spacing (alike on the four edges).
      std::vector<double> split;
      for (auto it = at.begin(); std::next(it) != at.end(); ++it) {
        const double x0 = *it, x1 = *std::next(it);
        const int pieces = static_cast<int>(std::ceil((x1 - x0) / spacing_));
        for (int k = 1; k < pieces; ++k) split.push_back(x0 + (x1 - x0) * (static_cast<double>(k) / pieces));
      }
      at.insert(split.begin(), split.end());
      for (int c = 0; c < 4; ++c)
        for (double x : at) {
          Vec3 p;
          p[along] = x;
          p[a1] = c & 1 ? box_.hi[a1] : box_.lo[a1];
          p[a2] = c & 2 ? box_.hi[a2] : box_.lo[a2];
          point(p);
        }
    }
  }

  // The points inside each pair of opposite faces: the union of the two.
  void unite_faces() {
    for (std::size_t n = 0; n < 3; ++n) {
      const std::size_t a = (n + 1) % 3, b = (n + 2) % 3;
      std::set<std::pair<double, double>> at;
      for (const auto& entry : boundary_) {
        const Vec3& p = plc_.points[static_cast<std::size_t>(entry.second)];
        if (is_face(p, n) && !is_face(p, a) && !is_face(p, b)) at.insert({p[a], p[b]});
      }
      for (int side = 0; side < 2; ++side)
        for (const auto& [x, y] : at) {
          Vec3 p;
          p[n] = side ? box_.hi[n] : box_.lo[n];
          p[a] = x;
          p[b] = y;
          point(p);
        }
    }
  }

  // Faces 2n and 2n + 1: one triangulation, used on both.
  void face_pair(std::size_t n) {
    static const char* const kNames[3] = {"box faces x = min and x = max", "box faces y = min and y = max",
                                          "box faces z = min and z = max"};
    const std::size_t a = (n + 1) % 3, b = (n + 2) % 3;
    std::map<std::pair<double, double>, std::int32_t> low, high;
    for (const auto& entry : boundary_) {
      const Vec3& p = plc_.points[static_cast<std::size_t>(entry.second)];
      if (p[n] == box_.lo[n]) low[{p[a], p[b]}] = entry.second;
      else if (p[n] == box_.hi[n]) high[{p[a], p[b]}] = entry.second;
    }
    std::map<std::int32_t, std::int32_t> to_low;
    for (const auto& [xy, id] : high) {
      auto it = low.find(xy);
      if (it == low.end() || low.size() != high.size())
        throw MeshingError(std::string(kNames[n]) + ": the faces of the periodic element do not match");
      to_low[id] = it->second;
    }
    PlanarPoints planar(plc_.points, [a, b](const Vec3& q) { return Point2{q[a], q[b]}; });
    auto add = [&planar](std::int32_t id) { return planar.add(id); };
    const std::vector<Point2>& pts2 = planar.points;
    for (const auto& entry : low) add(entry.second);
    std::set<Segment> constraints;
    std::vector<std::pair<Point2, Point2>> segs;
    auto constrain = [&](std::int32_t u, std::int32_t v) {
      const std::int32_t lu = add(u), lv = add(v);
      constraints.insert({std::min(lu, lv), std::max(lu, lv)});
      segs.push_back({pts2[static_cast<std::size_t>(lu)], pts2[static_cast<std::size_t>(lv)]});
    };
    const std::vector<std::int32_t> ring = box_face_ring(boundary_, plc_.points, box_.lo, box_.hi, n, box_.lo[n]);
    for (std::size_t k = 0; k < ring.size(); ++k) constrain(ring[k], ring[(k + 1) % ring.size()]);
    auto along_box_edge = [&](std::int32_t u, std::int32_t v) {
      const Vec3& pu = plc_.points[static_cast<std::size_t>(u)];
      const Vec3& pv = plc_.points[static_cast<std::size_t>(v)];
      return (pu[a] == pv[a] && is_face(pu, a)) || (pu[b] == pv[b] && is_face(pu, b));
    };
    std::set<Segment> outline;
    for (int side = 0; side < 2; ++side)
      for (auto [u, v] : outlines_[2 * n + static_cast<std::size_t>(side)]) {
        if (side) u = to_low.at(u), v = to_low.at(v);
        if (!along_box_edge(u, v)) outline.insert({std::min(u, v), std::max(u, v)});
      }
    for (const auto& [u, v] : outline) constrain(u, v);
    // Inside the face (its ring), caps included: they are box face as much as the pore.
    const std::vector<std::pair<Point2, Point2>> ring_segs(segs.begin(), segs.begin() + static_cast<std::ptrdiff_t>(ring.size()));
    for (const Point2& q : grid_points(segs, ring_segs, spacing_)) {
      Vec3 x;
      x[n] = box_.lo[n];
      x[a] = q.x;
      x[b] = q.y;
      const std::int32_t lo_id = point(x);
      x[n] = box_.hi[n];
      to_low[point(x)] = lo_id;
      add(lo_id);
    }
    const auto triangles = triangulate_face(pts2, planar.ids, {constraints.begin(), constraints.end()}, kNames[n]);
    std::map<std::int32_t, std::int32_t> to_high;
    for (const auto& [hi_id, lo_id] : to_low) to_high[lo_id] = hi_id;
    for (const auto& tri : triangles) {
      plc_.facets.push_back({{tri.begin(), tri.end()}});
      plc_.facet_markers.push_back(kBoxFace);
      plc_.facets.push_back({{to_high.at(tri[0]), to_high.at(tri[1]), to_high.at(tri[2])}});
      plc_.facet_markers.push_back(kBoxFace);
    }
  }

  const Element& e_;
  const Aabb box_;
  double spacing_, grain_spacing_;  // of the box faces, of the grains' surfaces
  Plc plc_;
  BoxSurfacePoints boundary_;
  std::vector<std::vector<Segment>> outlines_;  // per box face: cap outline segments
};

}  // namespace

Plc periodic_element_plc(const Element& element, double spacing, double grain_spacing) {
  if (!(spacing > 0)) throw std::invalid_argument("periodic_element_plc: the spacing must be > 0");
  return Builder(element, spacing, grain_spacing > 0 ? std::min(spacing, grain_spacing) : spacing).build();
}

}  // namespace vitrify
