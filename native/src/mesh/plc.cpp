// The PLC of a structure element: the grains' surfaces, each box face triangulated
// exactly with the caps embedded in it, and one region seed per grain piece and for
// the pore space.
#include "mesh/plc.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include "mesh/box_face.h"
#include "mesh/face_triangulation.h"
#include "mesh/periodic_plc.h"
#include "vitrify/geometry/distance.h"
#include "vitrify/random.h"
#include "vitrify/tetmesh.h"

namespace vitrify {
namespace {

using Key = std::tuple<double, double, double>;

bool on_box_surface(const Vec3& p, const Aabb& b) {
  return p.x == b.lo.x || p.x == b.hi.x || p.y == b.lo.y || p.y == b.hi.y || p.z == b.lo.z || p.z == b.hi.z;
}

}  // namespace

Vec3 pore_seed(const Element& e) {
  Rng rng(0x9e3779b9ULL);
  const Vec3 lo = e.box.lo, s = e.box.size();
  for (int attempt = 0; attempt < 100000; ++attempt) {
    const Vec3 p{lo.x + s.x * rng.uniform(0.01, 0.99), lo.y + s.y * rng.uniform(0.01, 0.99),
                 lo.z + s.z * rng.uniform(0.01, 0.99)};
    bool outside = true;
    for (const ElementGrain& g : e.grains) {
      const Aabb b = g.mesh.bounds();
      if (!b.contains(p)) continue;
      if (winding_number(g.mesh, p) > 0.5) { outside = false; break; }
    }
    if (outside) return p;
  }
  throw MeshingError("no point of the pore space found for its region seed (is the box full of grain?)");
}

namespace {

// Facet markers for a grain's own triangles (cap triangles, tag >= 0, are skipped):
// TetGen merges adjacent facets of equal marker within 0.1 degrees of coplanar and may
// then flip their common edge. For triangles that are coplanar up to rounding (the
// triangulated polygon faces of convex grains) that is harmless, and TetGen copes
// better with the merged facets than with their slivers (the paper element's region
// volumes stay exact only so). For a nearly flat but curved surface (decimated CT
// grains) the flip moves the surface, so the two triangles at such an edge get
// different markers. Greedy colouring in triangle order: at most three neighbours, so
// colours 0-3. Deterministic.
std::vector<std::int32_t> surface_colours(const TriMesh& m, const std::vector<std::int32_t>& tags) {
  std::map<std::pair<std::int32_t, std::int32_t>, std::vector<std::size_t>> by_edge;
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (std::size_t k = 0; k < 3; ++k) {
      const std::int32_t u = m.triangles[t][k], v = m.triangles[t][(k + 1) % 3];
      by_edge[{std::min(u, v), std::max(u, v)}].push_back(t);
    }
  std::vector<Vec3> unit(m.triangles.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    const Vec3& a = m.vertices[static_cast<std::size_t>(m.triangles[t][0])];
    const Vec3 n = cross(m.vertices[static_cast<std::size_t>(m.triangles[t][1])] - a,
                         m.vertices[static_cast<std::size_t>(m.triangles[t][2])] - a);
    const double len = norm(n);
    unit[t] = len > 0 ? n / len : n;
  }
  // Angles between the normals: below kRoundingAngle is coplanar up to rounding (even
  // for slivers), above kMergeAngle TetGen keeps the edge.
  constexpr double kRoundingAngle = 1e-8, kMergeAngle = 0.1 / 180.0 * 3.14159265358979323846;
  std::vector<std::int32_t> colour(m.triangles.size(), -1);
  for (std::size_t t = 0; t < m.triangles.size(); ++t) {
    if (tags[t] >= 0) continue;
    bool used[kGrainSurfaceColours] = {};
    for (std::size_t k = 0; k < 3; ++k) {
      const std::int32_t u = m.triangles[t][k], v = m.triangles[t][(k + 1) % 3];
      for (std::size_t n : by_edge[{std::min(u, v), std::max(u, v)}]) {
        if (n == t || colour[n] < 0) continue;
        const double angle = 2.0 * std::asin(std::min(1.0, 0.5 * norm(unit[t] - unit[n])));
        if (angle > kRoundingAngle && angle < kMergeAngle) used[colour[n]] = true;
      }
    }
    std::int32_t c = 0;
    while (used[c]) ++c;  // < 4: at most three neighbours
    colour[t] = c;
  }
  return colour;
}

}  // namespace

Plc element_plc(const Element& e, double face_spacing, double grain_spacing) {
  if (e.periodic) return periodic_element_plc(e, face_spacing, grain_spacing);
  Plc plc;
  const Aabb& box = e.box;
  BoxSurfacePoints boundary;  // points on the box surface, shared by exact position
  auto boundary_point = [&](const Vec3& p) {
    auto [it, inserted] = boundary.try_emplace(Key{p.x, p.y, p.z}, static_cast<std::int32_t>(plc.points.size()));
    if (inserted) plc.points.push_back(p);
    return it->second;
  };
  std::vector<std::vector<std::array<std::int32_t, 3>>> caps(6);  // cap triangles per box face
  for (const ElementGrain& g : e.grains) {
    if (g.face_tags.size() != g.mesh.triangles.size())
      throw std::invalid_argument("element_plc: grain " + std::to_string(g.id) + " has no face tags");
    std::vector<std::int32_t> global(g.mesh.vertices.size());
    for (std::size_t v = 0; v < g.mesh.vertices.size(); ++v) {
      const Vec3& p = g.mesh.vertices[v];
      if (on_box_surface(p, box)) {
        global[v] = boundary_point(p);
      } else {
        global[v] = static_cast<std::int32_t>(plc.points.size());
        plc.points.push_back(p);
      }
    }
    const std::vector<std::int32_t> colour = surface_colours(g.mesh, g.face_tags);
    for (std::size_t t = 0; t < g.mesh.triangles.size(); ++t) {
      const Triangle& tri = g.mesh.triangles[t];
      std::array<std::int32_t, 3> ring{global[static_cast<std::size_t>(tri[0])], global[static_cast<std::size_t>(tri[1])],
                                       global[static_cast<std::size_t>(tri[2])]};
      const std::int32_t tag = g.face_tags[t];
      if (tag < 0) {
        plc.facets.push_back({{ring.begin(), ring.end()}});
        plc.facet_markers.push_back(kGrainSurface + colour[t]);
      } else {
        caps[static_cast<std::size_t>(tag)].push_back(ring);
      }
    }
    // Region seeds: a point inside each piece of the grain (a non-convex grain cut by
    // the box can leave several; a region without a seed would not get the grain's
    // attribute). Its centroid when that is inside; a bent piece needs another.
    for (const TriMesh& piece : connected_pieces(g.mesh))
      plc.regions.push_back({interior_point(piece), static_cast<double>(g.id) + 1.0});
  }
  for (int c = 0; c < 8; ++c)
    boundary_point({c & 1 ? box.hi.x : box.lo.x, c & 2 ? box.hi.y : box.lo.y, c & 4 ? box.hi.z : box.lo.z});

  for (std::size_t face = 0; face < 6; ++face) {
    const std::size_t n = face / 2, a = (n + 1) % 3, b = (n + 2) % 3;  // normal and in-plane axes
    // The face boundary through every point on its edges, so that it passes through
    // the cap vertices there (a point inside a segment would be an invalid PLC).
    const std::vector<std::int32_t> ring =
        box_face_ring(boundary, plc.points, box.lo, box.hi, n, face % 2 ? box.hi[n] : box.lo[n]);
    // The face is triangulated here (a constrained Delaunay triangulation of its
    // outline and the cap triangles' edges, exact predicates) and each triangle is a
    // facet: TetGen 1.5's own triangulation of a facet with hundreds of cap polygons
    // reports "two segments intersect" for segments that do not (CT elements, where
    // grains meet box edges and corners), then crashes.
    PlanarPoints planar(plc.points, [a, b](const Vec3& q) { return Point2{q[a], q[b]}; });
    std::set<std::pair<std::int32_t, std::int32_t>> constraints;
    auto constrain = [&](std::int32_t u, std::int32_t v) {
      const std::int32_t lu = planar.add(u), lv = planar.add(v);
      constraints.insert({std::min(lu, lv), std::max(lu, lv)});
    };
    for (std::size_t k = 0; k < ring.size(); ++k) constrain(ring[k], ring[(k + 1) % ring.size()]);
    for (const auto& tri : caps[face])
      for (std::size_t k = 0; k < 3; ++k) constrain(tri[k], tri[(k + 1) % 3]);
    static const char* const kFaceNames[6] = {"x = min", "x = max", "y = min", "y = max", "z = min", "z = max"};
    const auto triangles = triangulate_face(planar.points, planar.ids, {constraints.begin(), constraints.end()},
                                            std::string("box face ") + kFaceNames[face]);
    for (const auto& tri : triangles) {
      plc.facets.push_back({{tri.begin(), tri.end()}});
      plc.facet_markers.push_back(kBoxFace);
    }
  }
  plc.regions.push_back({pore_seed(e), 0.0});
  return plc;
}

}  // namespace vitrify
