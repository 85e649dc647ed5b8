// The bond solid and its exact volume (see bond/solid.h).
#include "bond/solid.h"

#include <algorithm>
#include <cstring>
#include <unordered_map>
#include <cmath>
#include <functional>
#include <numeric>

#include "vitrify/parallel.h"

namespace vitrify {

namespace {

bool overlaps(const Aabb& a, const Aabb& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y && a.lo.z <= b.hi.z &&
         b.lo.z <= a.hi.z;
}

std::vector<Plane> box_planes(const Aabb& box) {
  return {{{-1, 0, 0}, -box.lo.x}, {{1, 0, 0}, box.hi.x}, {{0, -1, 0}, -box.lo.y},
          {{0, 1, 0}, box.hi.y},   {{0, 0, -1}, -box.lo.z}, {{0, 0, 1}, box.hi.z}};
}

// A regular N-gon of circumradius r about `center` in the plane spanned by the unit
// vectors u, v; vertex k at angle 2 pi k / N from u (eq. 16), counter-clockwise about u x v.
std::vector<Vec3> ring(const Vec3& center, const Vec3& u, const Vec3& v, double r, int n) {
  std::vector<Vec3> out(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double phi = 2.0 * kPi * k / n;
    out[static_cast<std::size_t>(k)] = center + (u * std::cos(phi) + v * std::sin(phi)) * r;
  }
  return out;
}

// The profile's t of a point (eq. 17 with the end circles as ends).
double axial(const Bridge& b, const Vec3& p) {
  double t, d;
  bridge_coordinates(b, p, t, d);
  return t;
}

bool inside_convex(const SolidGrain& g, const ConvexPolytope& p) {
  if (!g.convex) return false;
  for (const Vec3& q : p.vertices)
    for (const Plane& pl : g.planes)
      if (dot(pl.normal, q) > pl.offset) return false;
  return true;
}

void add_piece(std::vector<SolidPiece>& out, ConvexPolytope shape, const std::vector<Plane>& box, std::int32_t bridge,
               std::int32_t group, const SolidGrain& gi, const SolidGrain& gj) {
  if (inside_convex(gi, shape) || inside_convex(gj, shape)) return;  // inside a grain: adds nothing
  shape = clip(shape, box);
  if (shape.empty() || shape.volume() <= 0.0) return;
  out.push_back(solid_piece(std::move(shape), bridge, group));
}

// Every pair of pieces whose boxes overlap, found by a sweep along x: pair(lo, hi)
// with lo < hi, each pair once.
template <class Pair>
void overlapping_pairs(const std::vector<SolidPiece>& pieces, Pair&& pair) {
  std::vector<std::int32_t> order(pieces.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
    const double xa = pieces[static_cast<std::size_t>(a)].bounds.lo.x, xb = pieces[static_cast<std::size_t>(b)].bounds.lo.x;
    return xa != xb ? xa < xb : a < b;
  });
  for (std::size_t k = 0; k < order.size(); ++k) {
    const SolidPiece& a = pieces[static_cast<std::size_t>(order[k])];
    for (std::size_t m = k + 1; m < order.size(); ++m) {
      const SolidPiece& b = pieces[static_cast<std::size_t>(order[m])];
      if (b.bounds.lo.x > a.bounds.hi.x) break;
      if (overlaps(a.bounds, b.bounds)) pair(std::min(order[k], order[m]), std::max(order[k], order[m]));
    }
  }
}

// The overlap graph: for each piece the later pieces whose boxes overlap it, not of
// its own group (those are disjoint by construction).
std::vector<std::vector<std::int32_t>> overlap_graph(const std::vector<SolidPiece>& pieces) {
  std::vector<std::vector<std::int32_t>> adj(pieces.size());
  overlapping_pairs(pieces, [&](std::int32_t lo, std::int32_t hi) {
    const SolidPiece& a = pieces[static_cast<std::size_t>(lo)];
    const SolidPiece& b = pieces[static_cast<std::size_t>(hi)];
    if (a.bridge != b.bridge || a.group != b.group) adj[static_cast<std::size_t>(lo)].push_back(hi);
  });
  for (auto& a : adj) std::sort(a.begin(), a.end());
  return adj;
}

// Inclusion-exclusion over the union of the pieces: calls visit(intersection, sign)
// for every set of pieces with a common interior, sign (-1)^(size + 1), grouped by
// the set's first piece `root` so that roots can run in parallel.
using Visit = std::function<void(const ConvexPolytope&, double volume, int sign)>;
bool visit_groups(const std::vector<SolidPiece>& pieces, const std::vector<std::vector<std::int32_t>>& adj,
                  std::size_t root, double empty_volume, const Visit& visit, long budget = -1) {
  long sets = 0;
  std::function<void(const ConvexPolytope&, double, const std::vector<std::int32_t>&, int)> rec =
      [&](const ConvexPolytope& poly, double volume, const std::vector<std::int32_t>& cand, int sign) {
        if (budget >= 0 && ++sets > budget) return;  // the caller takes another way
        visit(poly, volume, sign);
        const Aabb box = poly.bounds();
        for (std::size_t k = 0; k < cand.size(); ++k) {
          const SolidPiece& c = pieces[static_cast<std::size_t>(cand[k])];
          if (!overlaps(box, c.bounds)) continue;
          ConvexPolytope next = clip(poly, c.planes);
          const double v = next.volume();
          if (next.empty() || v <= empty_volume) continue;
          // Later candidates that also overlap c.
          std::vector<std::int32_t> rest;
          const auto& ac = adj[static_cast<std::size_t>(cand[k])];
          std::set_intersection(cand.begin() + static_cast<std::ptrdiff_t>(k) + 1, cand.end(), ac.begin(), ac.end(),
                                std::back_inserter(rest));
          rec(next, v, rest, -sign);
        }
      };
  rec(pieces[root].shape, pieces[root].shape.volume(), adj[root], 1);
  return budget < 0 || sets <= budget;
}

double empty_threshold(const std::vector<SolidPiece>& pieces) {
  double v = 0.0;
  for (const SolidPiece& p : pieces) v = std::max(v, p.shape.volume());
  return 1e-13 * v;
}

}  // namespace

std::vector<Vec2> solid_profile(double ri, double rj, double factor, int rounds) {
  if (factor >= kThinningFactor) return bridge_profile(ri, rj, factor, rounds);
  std::vector<Vec2> p = bridge_profile(ri, rj, kThinningFactor, rounds);
  for (Vec2& q : p) q.y *= factor / kThinningFactor;
  return p;
}

SolidPiece solid_piece(ConvexPolytope shape, std::int32_t bridge, std::int32_t group) {
  SolidPiece p;
  p.planes = shape.planes();
  p.bounds = shape.bounds();
  p.shape = std::move(shape);
  p.bridge = bridge;
  p.group = group;
  return p;
}

SolidGrain solid_grain(int id, TriMesh mesh, bool convex, const Vec3& center) {
  SolidGrain g;
  g.id = id;
  g.convex = convex;
  g.center = center;
  g.bounds = mesh.bounds();
  if (convex)
    for (const Triangle& t : mesh.triangles) {
      const Vec3& a = mesh.vertices[static_cast<std::size_t>(t[0])];
      const Vec3 n = cross(mesh.vertices[static_cast<std::size_t>(t[1])] - a, mesh.vertices[static_cast<std::size_t>(t[2])] - a);
      if (norm2(n) == 0.0) continue;
      const Vec3 u = normalized(n);
      g.planes.push_back({u, dot(u, a)});
    }
  g.mesh = std::move(mesh);
  return g;
}

void attachment_steps(const BondParams& params, double angle_deg, int& steps, int& layers) {
  steps = layers = 0;
  for (double a1 : params.alpha1_deg)
    if (angle_deg < a1) {
      ++steps;
      if (a1 <= params.alpha2_deg) ++layers;
    }
}

std::vector<SolidPiece> bridge_pieces(const Bridge& b, std::int32_t index, const BondParams& params, const Aabb& box,
                                      const SolidGrain& gi, const SolidGrain& gj) {
  std::vector<SolidPiece> out;
  const std::vector<Plane> bp = box_planes(box);
  const int n = params.rotations;
  const Vec3 axis = b.circle_j - b.circle_i;
  const Vec3 a = normalized(axis);
  const Vec3 u = b.normal, v = cross(a, b.normal);
  // The body: one frustum per profile edge (eqs. 14-16).
  for (std::size_t k = 0; k + 1 < b.profile.size(); ++k) {
    const Vec2 p = b.profile[k], q = b.profile[k + 1];
    add_piece(out, prismatoid(ring(b.circle_i + axis * p.x, u, v, p.y, n), ring(b.circle_i + axis * q.x, u, v, q.y, n)),
              bp, index, 0, gi, gj);
  }
  // The attachments (Algorithm 2 with lengths, solid.h).
  const double rn = bridge_neck_radius(b);
  for (int end = 0; end < 2; ++end) {
    const Vec3 x = end == 0 ? b.xi : b.xj;
    const Vec3 nrm = end == 0 ? b.ni : b.nj;
    const Vec3 dir = end == 0 ? a : a * -1.0;  // toward the partner grain
    const double c = dot(nrm, dir);
    const double angle = std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / kPi;
    int steps, layers;
    attachment_steps(params, angle, steps, layers);
    // A grazing axis (cos below 0.05, 87 degrees) has no face to spread on.
    if (steps == 0 || c < 0.05 || rn <= 0.0) continue;
    const double rc = profile_radius(b.profile, axial(b, x));
    const double R = rc + steps * params.attachment_width * rn;
    const double H = (1 + layers) * params.attachment_thickness * rn;
    // Rings in planes parallel to the face, centred on the axis; the azimuths start
    // at the body's `normal` projected into the face, so that for a face normal to
    // the axis the rings line up with the body's.
    Vec3 fu = b.normal - nrm * dot(b.normal, nrm);
    if (norm2(fu) < 1e-12) {
      Vec3 t1, t2;
      orthonormal_basis(nrm, t1, t2);
      fu = t1;
    }
    fu = normalized(fu);
    const Vec3 fv = cross(nrm, fu);
    auto centre = [&](double s) { return x + dir * (s / c); };  // the axis at height s above the face
    const double rt = std::min(R, profile_radius(b.profile, axial(b, centre(H))));
    const std::vector<Vec3> low = ring(centre(-H), fu, fv, R, n), mid = ring(x, fu, fv, R, n),
                            top = ring(centre(H), fu, fv, rt, n);
    add_piece(out, prismatoid(low, mid), bp, index, 1 + end, gi, gj);
    add_piece(out, prismatoid(mid, top), bp, index, 1 + end, gi, gj);
  }
  return out;
}

double grain_overlap(const ConvexPolytope& p, const SolidGrain& g) {
  const Aabb pb = p.bounds();
  if (!overlaps(pb, g.bounds)) return 0.0;
  if (g.convex) return clip(p, g.planes).volume();
  // The indicator of a closed, outward mesh is the signed sum of the tetrahedra from
  // an interior point to its triangles, so the overlap is the signed sum of each
  // tetrahedron's overlap with the convex piece.
  const std::vector<Plane> planes = p.planes();
  double v = 0.0;
  for (const Triangle& t : g.mesh.triangles) {
    const Vec3& a = g.mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vec3& b = g.mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vec3& c = g.mesh.vertices[static_cast<std::size_t>(t[2])];
    const Aabb tb{cwise_min(cwise_min(a, b), cwise_min(c, g.center)), cwise_max(cwise_max(a, b), cwise_max(c, g.center))};
    if (!overlaps(tb, pb)) continue;
    v += signed_tet_overlap(g.center, a, b, c, planes);
  }
  return v;
}

double solid_volume(const std::vector<SolidPiece>& pieces, const std::vector<SolidGrain>& grains, int threads) {
  // V = sum_k vol(P_k - (P_k+1 u ...)) minus the grains, each piece's share in piece
  // order (the same sum for any thread count). A share is the inclusion-exclusion sum
  // over the sets of overlapping pieces whose first piece is P_k: fast while few
  // pieces overlap at a point, but the number of sets doubles with each (wide
  // attachments of many bridges at one grain took minutes). Past a budget of sets the
  // share is computed instead as disjoint convex parts: P_k minus each later piece it
  // overlaps, subtracted by splitting with that piece's planes in turn (the part
  // outside a plane stays, the rest goes on, what is inside them all goes), which grows
  // with the number of overlaps only. Both give the same share (to 1e-13 on the
  // paper's element); inclusion-exclusion is about twice as fast where it stays small.
  const auto adj = overlap_graph(pieces);
  const double eps = empty_threshold(pieces);
  constexpr long kSetBudget = 512;
  std::vector<double> part(pieces.size(), 0.0);
  parallel_for(pieces.size(), threads, [&](std::size_t root) {
    std::vector<const SolidGrain*> near;
    for (const SolidGrain& g : grains)
      if (overlaps(pieces[root].bounds, g.bounds)) near.push_back(&g);
    // Few overlapping sets (most pieces): their inclusion-exclusion sum is the same
    // share and about twice as fast; past the budget the disjoint parts take over.
    {
      double sum = 0.0;
      if (visit_groups(pieces, adj, root, eps, [&](const ConvexPolytope& poly, double v, int sign) {
            for (const SolidGrain* g : near) v -= grain_overlap(poly, *g);  // grains are disjoint
            sum += sign * v;
          }, kSetBudget)) {
        part[root] = sum;
        return;
      }
    }
    std::vector<ConvexPolytope> parts{pieces[root].shape};
    for (std::int32_t j : adj[root]) {
      const SolidPiece& q = pieces[static_cast<std::size_t>(j)];
      std::vector<ConvexPolytope> next;
      for (ConvexPolytope& p : parts) {
        if (!overlaps(p.bounds(), q.bounds)) {
          next.push_back(std::move(p));
          continue;
        }
        const ConvexPolytope common = clip(p, q.planes);
        if (common.empty() || common.volume() <= eps) {
          next.push_back(std::move(p));
          continue;
        }
        ConvexPolytope rest = std::move(p);
        for (const Plane& pl : q.planes) {
          ConvexPolytope out = clip(rest, Plane{pl.normal * -1.0, -pl.offset});
          if (!out.empty() && out.volume() > eps) next.push_back(std::move(out));
          rest = clip(rest, pl);
          if (rest.empty() || rest.volume() <= eps) break;
        }
      }
      parts = std::move(next);
      if (parts.empty()) break;
    }
    double sum = 0.0;
    for (const ConvexPolytope& p : parts) {
      double v = p.volume();
      for (const SolidGrain* g : near) v -= grain_overlap(p, *g);  // grains are disjoint
      sum += v;
    }
    part[root] = sum;
  });
  return std::accumulate(part.begin(), part.end(), 0.0);  // in piece order: the same for any thread count
}

double solid_contact_area(const std::vector<SolidPiece>& pieces, const SolidGrain& grain) {
  const auto adj = overlap_graph(pieces);
  const double eps = empty_threshold(pieces);
  double area = 0.0;
  for (std::size_t root = 0; root < pieces.size(); ++root)
    visit_groups(pieces, adj, root, eps, [&](const ConvexPolytope& poly, double, int sign) {
      const Aabb pb = poly.bounds();
      if (!overlaps(pb, grain.bounds)) return;
      const std::vector<Plane> planes = poly.planes();
      for (const Triangle& t : grain.mesh.triangles) {
        std::vector<Vec3> tri{grain.mesh.vertices[static_cast<std::size_t>(t[0])],
                              grain.mesh.vertices[static_cast<std::size_t>(t[1])],
                              grain.mesh.vertices[static_cast<std::size_t>(t[2])]};
        const Aabb tb{cwise_min(cwise_min(tri[0], tri[1]), tri[2]), cwise_max(cwise_max(tri[0], tri[1]), tri[2])};
        if (!overlaps(tb, pb)) continue;
        for (const Plane& pl : planes) {
          tri = clip_polygon(tri, pl);
          if (tri.size() < 3) break;
        }
        area += sign * polygon_area(tri);
      }
    });
  return area;
}

SolidModel::SolidModel(const Aabb& box, const std::vector<int>& ids, const std::vector<TriMesh>& world,
                       const std::vector<bool>& convex, const std::vector<Vec3>& centers)
    : box_(box) {
  for (std::size_t k = 0; k < ids.size(); ++k) {
    grains_.push_back(solid_grain(ids[k], world[k], convex[k], centers[k]));
    const auto id = static_cast<std::size_t>(ids[k]);
    if (id >= index_of_id_.size()) index_of_id_.resize(id + 1, SIZE_MAX);
    index_of_id_[id] = k;
  }
}

double SolidModel::evaluate(std::vector<Bridge>& bridges, const BondParams& params, double factor, int threads) {
  std::vector<std::vector<SolidPiece>> per(bridges.size());
  parallel_for(bridges.size(), threads, [&](std::size_t n) {
    Bridge& b = bridges[n];
    b.rm = factor * std::min(b.ri, b.rj);
    b.profile = solid_profile(b.ri, b.rj, factor, params.subdivisions);
    per[n] = bridge_pieces(b, static_cast<std::int32_t>(n), params, box_,
                           grains_[index_of_id_[static_cast<std::size_t>(b.grain_i)]],
                           grains_[index_of_id_[static_cast<std::size_t>(b.grain_j)]]);
  });
  pieces_.clear();
  for (auto& p : per)
    for (auto& q : p) pieces_.push_back(std::move(q));
  return solid_volume(pieces_, grains_, threads);
}

void SolidModel::measure(BondResult& result, int threads) const {
  const std::size_t nb = result.bridges.size();
  std::vector<std::vector<SolidPiece>> own(nb);
  std::vector<SolidPiece> bodies;
  for (const SolidPiece& p : pieces_) {
    own[static_cast<std::size_t>(p.bridge)].push_back(p);
    if (p.group == 0) bodies.push_back(p);
  }
  result.body_volume = solid_volume(bodies, grains_, threads);
  result.measures.assign(nb, {});
  parallel_for(nb, threads, [&](std::size_t n) {
    const Bridge& b = result.bridges[n];
    BridgeMeasures& m = result.measures[n];
    const SolidGrain& gi = grains_[index_of_id_[static_cast<std::size_t>(b.grain_i)]];
    const SolidGrain& gj = grains_[index_of_id_[static_cast<std::size_t>(b.grain_j)]];
    m.length = distance(b.xi, b.xj);
    m.neck_radius = bridge_neck_radius(b);
    m.volume = solid_volume(own[n], grains_, 1);
    std::vector<SolidPiece> body;
    for (const SolidPiece& p : own[n])
      if (p.group == 0) body.push_back(p);
    m.body_volume = solid_volume(body, grains_, 1);
    m.contact_area_i = solid_contact_area(own[n], gi);
    m.contact_area_j = solid_contact_area(own[n], gj);
    const Vec3 a = normalized(b.circle_j - b.circle_i);
    m.angle_i_deg = std::acos(std::clamp(dot(b.ni, a), -1.0, 1.0)) * 180.0 / kPi;
    m.angle_j_deg = std::acos(std::clamp(-dot(b.nj, a), -1.0, 1.0)) * 180.0 / kPi;
  });
}

void SolidModel::label(BondResult& result, const TetMesh& mesh) const {
  // Pore cells by their centres: a uniform grid over the centres, visited per piece
  // in piece (so bridge) order, the first bridge taking a cell.
  result.cell_bridge.assign(mesh.tets.size(), -1);
  const double h = 8.0;
  const Vec3 lo = box_.lo;
  const int nx = std::max(1, static_cast<int>(std::ceil((box_.hi.x - lo.x) / h)));
  const int ny = std::max(1, static_cast<int>(std::ceil((box_.hi.y - lo.y) / h)));
  const int nz = std::max(1, static_cast<int>(std::ceil((box_.hi.z - lo.z) / h)));
  auto cell_of = [&](double v, double o, int n) { return std::clamp(static_cast<int>((v - o) / h), 0, n - 1); };
  std::vector<std::vector<std::int32_t>> grid(static_cast<std::size_t>(nx) * ny * nz);
  std::vector<Vec3> centre(mesh.tets.size());
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (mesh.grain[t] >= 0) continue;
    centre[t] = mesh.centroid(t);
    const std::size_t c = (static_cast<std::size_t>(cell_of(centre[t].z, lo.z, nz)) * ny +
                           static_cast<std::size_t>(cell_of(centre[t].y, lo.y, ny))) * nx +
                          static_cast<std::size_t>(cell_of(centre[t].x, lo.x, nx));
    grid[c].push_back(static_cast<std::int32_t>(t));
  }
  for (const SolidPiece& p : pieces_) {
    const int x0 = cell_of(p.bounds.lo.x, lo.x, nx), x1 = cell_of(p.bounds.hi.x, lo.x, nx);
    const int y0 = cell_of(p.bounds.lo.y, lo.y, ny), y1 = cell_of(p.bounds.hi.y, lo.y, ny);
    const int z0 = cell_of(p.bounds.lo.z, lo.z, nz), z1 = cell_of(p.bounds.hi.z, lo.z, nz);
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          for (std::int32_t t : grid[(static_cast<std::size_t>(z) * ny + static_cast<std::size_t>(y)) * nx + static_cast<std::size_t>(x)]) {
            std::int32_t& owner = result.cell_bridge[static_cast<std::size_t>(t)];
            if (owner >= 0 && owner <= p.bridge) continue;
            bool in = true;
            for (const Plane& pl : p.planes)
              if (dot(pl.normal, centre[static_cast<std::size_t>(t)]) > pl.offset) {
                in = false;
                break;
              }
            if (in) owner = p.bridge;
          }
  }
}

}  // namespace vitrify

namespace vitrify {

namespace {

using Polygon = std::vector<Vec3>;

// Exact positions as keys (FNV-1a over the bits; -0 hashed as +0, which == equals).
struct Vec3BitsHash {
  std::size_t operator()(const Vec3& v) const {
    std::uint64_t h = 1469598103934665603ull;
    for (double c : {v.x, v.y, v.z}) {
      if (c == 0.0) c = 0.0;
      std::uint64_t b;
      std::memcpy(&b, &c, sizeof b);
      h = (h ^ b) * 1099511628211ull;
    }
    return static_cast<std::size_t>(h);
  }
};

Plane flipped(const Plane& p) { return {p.normal * -1.0, -p.offset}; }

// Whether the polytope meets the plane (within the clip snap): a piece wholly on one
// side of a face's plane can neither cover nor touch that face.
bool reaches_plane(const ConvexPolytope& p, const Plane& pl) {
  bool below = false, above = false;
  for (const Vec3& v : p.vertices) {
    const double d = dot(pl.normal, v) - pl.offset;  // planes of pieces are unit
    below |= d <= kClipSnap;
    above |= d >= -kClipSnap;
    if (below && above) return true;
  }
  return false;
}

// Every corner of the polygon within the clip snap of the plane.
bool in_plane(const Polygon& poly, const Plane& pl) {
  const double inv = 1.0 / norm(pl.normal);
  for (const Vec3& v : poly)
    if (std::abs((dot(pl.normal, v) - pl.offset) * inv) > kClipSnap) return false;
  return true;
}

// Split the convex polygon by the convex region {x : planes}: the parts outside go to
// `outside` (disjoint convex polygons), the part inside is returned. Planes the
// polygon lies in are skipped (the caller decides what their coincidence means).
Polygon split_by(const Polygon& poly, const std::vector<Plane>& planes, double min_area, std::vector<Polygon>& outside) {
  Polygon inside = poly;
  for (const Plane& pl : planes) {
    if (in_plane(inside, pl)) continue;
    Polygon out = clip_polygon(inside, flipped(pl));
    inside = clip_polygon(inside, pl);
    if (out.size() >= 3 && polygon_area(out) > min_area) outside.push_back(std::move(out));
    if (inside.size() < 3 || polygon_area(inside) <= min_area) return {};
  }
  return inside;
}

// The part of the polygon inside the region, if any (no splitting).
bool overlaps_region(const Polygon& poly, const std::vector<Plane>& planes, double min_area) {
  // First the planes the polygon lies wholly outside of: most regions near a face
  // miss it, and that needs no clipping.
  for (const Plane& pl : planes) {
    bool all_out = true;
    for (const Vec3& v : poly)
      if (dot(pl.normal, v) - pl.offset <= kClipSnap) {
        all_out = false;
        break;
      }
    if (all_out) return false;
  }
  Polygon p = poly;
  for (const Plane& pl : planes) {
    if (in_plane(p, pl)) continue;
    p = clip_polygon(p, pl);
    if (p.size() < 3) return false;
  }
  return polygon_area(p) > min_area;
}

// Removes from `frags` what lies inside the region. `coplanar` tells, for a region
// having a plane the fragments lie in, whether that contact removes them (true) or
// leaves them (false); without such a plane the region's interior is removed.
void remove_region(std::vector<Polygon>& frags, const Polygon& face, const std::vector<Plane>& planes, const Vec3& n,
                   bool remove_on_same, bool remove_on_opposite, double min_area) {
  if (frags.empty()) return;
  // +1: a plane of the region is the face's plane, same orientation; -1 opposite. The
  // whole face decides (a thin fragment near a crossing plane would pass as in it).
  int contact = 0;
  for (const Plane& pl : planes)
    if (in_plane(face, pl)) contact = dot(pl.normal, n) > 0 ? 1 : -1;
  if ((contact > 0 && !remove_on_same) || (contact < 0 && !remove_on_opposite)) return;
  std::vector<Polygon> next;
  for (const Polygon& f : frags) {
    if (!overlaps_region(f, planes, min_area)) {
      next.push_back(f);
      continue;
    }
    split_by(f, planes, min_area, next);  // the inside part is dropped
  }
  frags = std::move(next);
}

void emit(const std::vector<Polygon>& frags, bool reverse, std::int32_t bridge, std::int32_t grain, BondSurface& out) {
  for (const Polygon& f : frags) {
    const auto base = static_cast<std::int32_t>(out.mesh.vertices.size());
    out.mesh.vertices.insert(out.mesh.vertices.end(), f.begin(), f.end());
    for (std::size_t k = 1; k + 1 < f.size(); ++k) {
      const std::int32_t a = base, b = base + static_cast<std::int32_t>(k), c = base + static_cast<std::int32_t>(k + 1);
      out.mesh.triangles.push_back(reverse ? Triangle{a, c, b} : Triangle{a, b, c});
      out.bridge.push_back(bridge);
      out.grain.push_back(grain);
    }
  }
}

// A non-convex grain as signed tetrahedra from its interior point: the fragments
// with winding number 0 are outside it (the others are removed).
void remove_nonconvex(std::vector<Polygon>& frags, const SolidGrain& g, const Aabb& fb, double min_area) {
  std::vector<std::pair<Polygon, int>> wound;
  for (Polygon& f : frags) wound.push_back({std::move(f), 0});
  for (const Triangle& t : g.mesh.triangles) {
    const Vec3& a = g.mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vec3& b = g.mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vec3& c = g.mesh.vertices[static_cast<std::size_t>(t[2])];
    const Vec3& o = g.center;
    const Aabb tb{cwise_min(cwise_min(a, b), cwise_min(c, o)), cwise_max(cwise_max(a, b), cwise_max(c, o))};
    if (!overlaps(tb, fb)) continue;
    // As signed_tet_overlap: (o, a, b, c) right-handed for a triangle facing away from o.
    const double orient = dot(a - o, cross(b - o, c - o));
    if (orient == 0.0) continue;
    const int sign = orient > 0 ? 1 : -1;
    ConvexPolytope tet;
    tet.vertices = {o, a, b, c};
    if (orient > 0) tet.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    else tet.faces = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
    const std::vector<Plane> planes = tet.planes();
    std::vector<std::pair<Polygon, int>> next;
    for (auto& [f, w] : wound) {
      if (!overlaps_region(f, planes, min_area)) {
        next.push_back({std::move(f), w});
        continue;
      }
      std::vector<Polygon> out;
      Polygon in = split_by(f, planes, min_area, out);
      for (Polygon& p : out) next.push_back({std::move(p), w});
      if (!in.empty()) next.push_back({std::move(in), w + sign});
    }
    wound = std::move(next);
  }
  frags.clear();
  for (auto& [f, w] : wound)
    if (w == 0) frags.push_back(std::move(f));
}

}  // namespace

BondSurface solid_surface(const std::vector<SolidPiece>& pieces, const std::vector<SolidGrain>& grains, int threads) {
  const std::size_t np = pieces.size();
  double max_area = 0.0;
  for (const SolidPiece& p : pieces)
    for (std::size_t k = 0; k < p.shape.faces.size(); ++k) max_area = std::max(max_area, polygon_area(p.shape.face_points(k)));
  const double min_area = 1e-14 * max_area;  // below it a fragment is rounding, not surface
  // Free surface: each piece face, minus the other pieces' interiors (a face shared
  // with a piece on its other side is inside the union; of two coincident faces of
  // pieces on the same side the lower piece keeps it), minus the grains.
  // Every other piece whose box overlaps, of any bridge or group (pieces of one body
  // share their ring faces).
  std::vector<std::vector<std::int32_t>> near(np);
  overlapping_pairs(pieces, [&](std::int32_t lo, std::int32_t hi) {
    near[static_cast<std::size_t>(lo)].push_back(hi);
    near[static_cast<std::size_t>(hi)].push_back(lo);
  });
  for (auto& v : near) std::sort(v.begin(), v.end());
  std::vector<BondSurface> per(np);
  parallel_for(np, threads, [&](std::size_t k) {
    const SolidPiece& P = pieces[k];
    for (std::size_t fi = 0; fi < P.shape.faces.size(); ++fi) {
      const Polygon face = P.shape.face_points(fi);
      std::vector<Polygon> frags{face};
      const Vec3 n = P.planes[fi].normal;
      Aabb fb{frags[0][0], frags[0][0]};
      for (const Vec3& v : frags[0]) fb.lo = cwise_min(fb.lo, v), fb.hi = cwise_max(fb.hi, v);
      for (std::int32_t q : near[k]) {
        if (frags.empty()) break;
        const SolidPiece& Q = pieces[static_cast<std::size_t>(q)];
        if (!overlaps(Q.bounds, fb) || !reaches_plane(Q.shape, P.planes[fi])) continue;
        remove_region(frags, face, Q.planes, n, static_cast<std::size_t>(q) < k, true, min_area);
      }
      for (const SolidGrain& g : grains) {
        if (frags.empty()) break;
        if (!overlaps(g.bounds, fb)) continue;
        if (g.convex) remove_region(frags, face, g.planes, n, true, true, min_area);
        else remove_nonconvex(frags, g, fb, min_area);
      }
      emit(frags, false, P.bridge, -1, per[k]);
    }
  });
  // Contact surface: each grain triangle's part inside the union, facing into the
  // grain (out of the bond), with the lowest piece that covers it.
  std::vector<BondSurface> contact(grains.size());
  parallel_for(grains.size(), threads, [&](std::size_t gi) {
    const SolidGrain& g = grains[gi];
    std::vector<std::size_t> close;
    for (std::size_t q = 0; q < np; ++q)
      if (overlaps(pieces[q].bounds, g.bounds)) close.push_back(q);
    if (close.empty()) return;
    for (const Triangle& t : g.mesh.triangles) {
      Polygon tri{g.mesh.vertices[static_cast<std::size_t>(t[0])], g.mesh.vertices[static_cast<std::size_t>(t[1])],
                  g.mesh.vertices[static_cast<std::size_t>(t[2])]};
      Aabb tb{tri[0], tri[0]};
      for (const Vec3& v : tri) tb.lo = cwise_min(tb.lo, v), tb.hi = cwise_max(tb.hi, v);
      const Vec3 tn = cross(tri[1] - tri[0], tri[2] - tri[0]);
      if (norm2(tn) == 0.0) continue;
      const Vec3 un = normalized(tn);
      const Plane plane{un, dot(un, tri[0])};
      std::vector<Polygon> rest{tri};
      for (std::size_t q : close) {
        if (rest.empty()) break;
        if (!overlaps(pieces[q].bounds, tb) || !reaches_plane(pieces[q].shape, plane)) continue;
        std::vector<Polygon> next, inside;
        for (const Polygon& f : rest) {
          if (!overlaps_region(f, pieces[q].planes, min_area)) {
            next.push_back(f);
            continue;
          }
          Polygon in = split_by(f, pieces[q].planes, min_area, next);
          if (!in.empty()) inside.push_back(std::move(in));
        }
        emit(inside, true, pieces[q].bridge, g.id, contact[gi]);
        rest = std::move(next);
      }
    }
  });
  // One vertex per position (the fragments of a face split by a plane share their cut
  // points exactly), in order of first use: the same surface for any thread count.
  BondSurface out;
  std::unordered_map<Vec3, std::int32_t, Vec3BitsHash> index;
  for (auto* parts : {&per, &contact})
    for (const BondSurface& s : *parts) {
      std::vector<std::int32_t> id(s.mesh.vertices.size());
      for (std::size_t v = 0; v < id.size(); ++v) {
        auto [it, inserted] = index.try_emplace(s.mesh.vertices[v], static_cast<std::int32_t>(out.mesh.vertices.size()));
        if (inserted) out.mesh.vertices.push_back(s.mesh.vertices[v]);
        id[v] = it->second;
      }
      for (const Triangle& t : s.mesh.triangles)
        out.mesh.triangles.push_back({id[static_cast<std::size_t>(t[0])], id[static_cast<std::size_t>(t[1])],
                                      id[static_cast<std::size_t>(t[2])]});
      out.bridge.insert(out.bridge.end(), s.bridge.begin(), s.bridge.end());
      out.grain.insert(out.grain.end(), s.grain.begin(), s.grain.end());
    }
  return out;
}

BondSurface SolidModel::surface(int threads) const { return solid_surface(pieces_, grains_, threads); }

void SolidModel::renumber(const std::vector<std::int32_t>& new_index) {
  std::vector<SolidPiece> kept;
  for (SolidPiece& p : pieces_) {
    const std::int32_t to = new_index.at(static_cast<std::size_t>(p.bridge));
    if (to < 0) continue;
    p.bridge = to;
    kept.push_back(std::move(p));
  }
  pieces_ = std::move(kept);
}

}  // namespace vitrify
