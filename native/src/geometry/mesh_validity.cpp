// Mesh validity (closed, manifold, oriented, outward, non-degenerate, free of
// self-intersections) and vertex welding. These are the preconditions TetGen and the
// bond stage rely on, so the checks are strict and report why a mesh fails.
#include "vitrify/geometry/mesh_validity.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "vitrify/geometry/distance.h"
#include "vitrify/geometry/trimesh.h"

namespace vitrify {
namespace {

constexpr std::size_t kMaxListedPairs = 5;  // self-intersection pairs named individually

std::size_t idx(std::int32_t i) { return static_cast<std::size_t>(i); }

struct DirectedEdge {
  std::int32_t lo, hi;  // undirected key (lo < hi)
  std::int32_t from;    // first vertex in the triangle's winding
  std::uint32_t corner; // 3 * face + k: the corner whose outgoing edge this is
};

// Disjoint-set forest over triangle corners (path halving), used to count the fans
// around each vertex.
struct UnionFind {
  std::vector<std::uint32_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  std::uint32_t find(std::uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(std::uint32_t a, std::uint32_t b) { parent[find(a)] = find(b); }
};

// Corner of face `f` holding vertex `v` (the face is known to contain v).
std::uint32_t corner_of(const std::vector<Triangle>& tris, std::uint32_t f, std::int32_t v) {
  const Triangle& t = tris[f];
  const std::uint32_t k = t[0] == v ? 0u : (t[1] == v ? 1u : 2u);
  return 3u * f + k;
}

std::string count_message(std::size_t n, const char* what) {
  return std::to_string(n) + " " + what;
}

// Pair of triangles whose AABBs overlap: decide whether they meet anywhere other than
// in the vertices/edge they share by index (the parts a valid mesh lets them share).
bool improper_contact(const TriMesh& m, const Triangle& s, const Triangle& t) {
  const auto& V = m.vertices;
  int shared = 0;
  int si = -1, ti = -1;  // positions of one shared vertex in s and t
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (s[idx(i)] == t[idx(j)]) {
        ++shared;
        si = i;
        ti = j;
      }
  const Vec3 &a0 = V[idx(s[0])], &a1 = V[idx(s[1])], &a2 = V[idx(s[2])];
  const Vec3 &b0 = V[idx(t[0])], &b1 = V[idx(t[1])], &b2 = V[idx(t[2])];
  if (shared == 0) return triangles_intersect(a0, a1, a2, b0, b1, b2);
  if (shared == 1) {
    // Both contain the shared vertex; they meet elsewhere iff the edge opposite it in
    // one triangle touches the other triangle (the intersection is convex and
    // contains the shared vertex, so any further point shows up on an opposite edge).
    // The edge is passed as the degenerate triangle (p, q, q), i.e. as a segment.
    const Vec3& sp = V[idx(s[idx((si + 1) % 3)])];
    const Vec3& sq = V[idx(s[idx((si + 2) % 3)])];
    const Vec3& tp = V[idx(t[idx((ti + 1) % 3)])];
    const Vec3& tq = V[idx(t[idx((ti + 2) % 3)])];
    return triangles_intersect(sp, sq, sq, b0, b1, b2) ||
           triangles_intersect(tp, tq, tq, a0, a1, a2);
  }
  if (shared == 2) {
    // Sharing an edge (u, w): the triangles overlap only if they are coplanar and the
    // apexes lie on the same side of the edge (a fold). "Coplanar" is relative: the
    // sine of the dihedral angle below 1e-12, i.e. folded flat up to round-off.
    std::int32_t u = -1, w = -1, apex_s = -1, apex_t = -1;
    for (int i = 0; i < 3; ++i) {
      const bool in_t = s[idx(i)] == t[0] || s[idx(i)] == t[1] || s[idx(i)] == t[2];
      if (!in_t) apex_s = s[idx(i)];
      else if (u < 0) u = s[idx(i)];
      else w = s[idx(i)];
    }
    for (int j = 0; j < 3; ++j)
      if (t[idx(j)] != u && t[idx(j)] != w) apex_t = t[idx(j)];
    const Vec3 e = V[idx(w)] - V[idx(u)];
    const Vec3 ns = cross(e, V[idx(apex_s)] - V[idx(u)]);
    const Vec3 nt = cross(e, V[idx(apex_t)] - V[idx(u)]);
    const double sin_scaled = norm(cross(ns, nt)), scale = norm(ns) * norm(nt);
    return sin_scaled <= 1e-12 * scale && dot(ns, nt) > 0.0;
  }
  return true;  // same three vertices: a duplicated triangle
}

}  // namespace

MeshValidity check_mesh(const TriMesh& mesh, double area_tolerance) {
  MeshValidity r;
  const std::size_t nt = mesh.triangles.size(), nv = mesh.vertices.size();
  for (std::size_t f = 0; f < nt; ++f)
    for (std::int32_t v : mesh.triangles[f])
      if (v < 0 || idx(v) >= nv) {
        r.problems.push_back("triangle " + std::to_string(f) + " references vertex " +
                             std::to_string(v) + " out of range");
        return r;  // nothing else can be evaluated safely
      }
  if (nt == 0) {
    r.problems.push_back("mesh has no triangles");
    return r;
  }

  // Degenerate triangles: repeated index, or area small relative to the mesh size.
  const Aabb box = mesh.bounds();
  const double area_limit = area_tolerance * norm2(box.size());
  std::vector<char> degenerate(nt, 0);
  std::size_t n_degenerate = 0;
  for (std::size_t f = 0; f < nt; ++f) {
    const Triangle& t = mesh.triangles[f];
    const bool repeated = t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
    const double area = 0.5 * norm(cross(mesh.vertices[idx(t[1])] - mesh.vertices[idx(t[0])],
                                         mesh.vertices[idx(t[2])] - mesh.vertices[idx(t[0])]));
    if (repeated || !(area > area_limit)) {
      degenerate[f] = 1;
      ++n_degenerate;
    }
  }
  r.no_degenerate_triangles = n_degenerate == 0;
  if (n_degenerate > 0)
    r.problems.push_back(count_message(n_degenerate, "degenerate triangles (zero area or repeated vertex)"));

  // Edge topology from the sorted list of directed edges. Triangles with a repeated
  // index are left out: their "edges" are meaningless and they are reported above.
  std::vector<DirectedEdge> edges;
  edges.reserve(3 * nt);
  for (std::size_t f = 0; f < nt; ++f) {
    const Triangle& t = mesh.triangles[f];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
    for (std::uint32_t k = 0; k < 3; ++k) {
      const std::int32_t a = t[k], b = t[(k + 1) % 3];
      edges.push_back({std::min(a, b), std::max(a, b), a, static_cast<std::uint32_t>(3 * f) + k});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const DirectedEdge& x, const DirectedEdge& y) {
    return x.lo != y.lo ? x.lo < y.lo : (x.hi != y.hi ? x.hi < y.hi : x.from < y.from);
  });
  std::size_t n_boundary = 0, n_nonmanifold = 0, n_misoriented = 0;
  UnionFind fans(3 * nt);
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi) ++j;
    const std::size_t count = j - i;
    if (count == 1) ++n_boundary;
    if (count > 2) ++n_nonmanifold;
    // Sorted by `from` within the group: a repeated `from` is a directed edge used twice.
    for (std::size_t k = i + 1; k < j; ++k)
      if (edges[k].from == edges[k - 1].from) {
        ++n_misoriented;
        break;
      }
    // Faces across this edge are fan neighbours at both of its endpoints.
    for (std::size_t k = i + 1; k < j; ++k) {
      const std::uint32_t fi = edges[i].corner / 3, fk = edges[k].corner / 3;
      fans.unite(corner_of(mesh.triangles, fi, edges[i].lo), corner_of(mesh.triangles, fk, edges[i].lo));
      fans.unite(corner_of(mesh.triangles, fi, edges[i].hi), corner_of(mesh.triangles, fk, edges[i].hi));
    }
    i = j;
  }
  // A vertex whose corners fall into more than one fan is pinched (bowtie).
  std::vector<std::uint32_t> first_root(nv, UINT32_MAX);
  std::vector<char> pinched(nv, 0);
  for (std::size_t f = 0; f < nt; ++f) {
    const Triangle& t = mesh.triangles[f];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
    for (std::uint32_t k = 0; k < 3; ++k) {
      const std::uint32_t root = fans.find(static_cast<std::uint32_t>(3 * f) + k);
      std::uint32_t& seen = first_root[idx(t[k])];
      if (seen == UINT32_MAX) seen = root;
      else if (seen != root) pinched[idx(t[k])] = 1;
    }
  }
  const auto n_pinched = static_cast<std::size_t>(std::count(pinched.begin(), pinched.end(), 1));

  r.closed = n_boundary == 0 && n_nonmanifold == 0;
  r.manifold = n_nonmanifold == 0 && n_pinched == 0;
  // Boundary edges do not count against orientation: only neighbours that disagree.
  r.consistently_oriented = n_misoriented == 0;
  if (n_boundary > 0)
    r.problems.push_back(count_message(n_boundary, "edges with one incident triangle (mesh not closed)"));
  if (n_nonmanifold > 0)
    r.problems.push_back(count_message(n_nonmanifold, "edges with more than two incident triangles"));
  if (n_pinched > 0)
    r.problems.push_back(count_message(n_pinched, "pinched vertices (more than one triangle fan)"));
  if (n_misoriented > 0)
    r.problems.push_back(count_message(n_misoriented, "edges used twice in the same direction (inconsistent orientation)"));

  const double volume = signed_volume(mesh);
  r.outward = volume > 0.0;
  if (!r.outward)
    r.problems.push_back("enclosed volume " + std::to_string(volume) + " is not positive (inverted mesh?)");

  // Self-intersection by sort-and-sweep over triangle AABBs along the longest axis of
  // the mesh box; only box-overlapping pairs reach the exact tests. A plain sweep
  // costs O(n^1.5) on surfaces (every slab cuts ~sqrt(n) triangles), so the boxes are
  // first binned into columns of a coarse grid over the two other axes and each column
  // is swept separately; a pair is handled only in the column holding the low corner
  // of the overlap of its two boxes, which both boxes are binned into.
  const Vec3 ext = box.size();
  const std::size_t axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : (ext.y >= ext.z ? 1 : 2);
  const std::size_t ax1 = (axis + 1) % 3, ax2 = (axis + 2) % 3;
  struct SweepBox {
    double lo, hi, lo1, hi1, lo2, hi2;
    std::uint32_t face;
  };
  std::vector<SweepBox> boxes;
  boxes.reserve(nt);
  double mean1 = 0.0, mean2 = 0.0;
  for (std::size_t f = 0; f < nt; ++f) {
    // Degenerate triangles are reported above; their contact tests are round-off noise.
    if (degenerate[f]) continue;
    const Triangle& t = mesh.triangles[f];
    const Vec3 &a = mesh.vertices[idx(t[0])], &b = mesh.vertices[idx(t[1])], &c = mesh.vertices[idx(t[2])];
    const Vec3 lo = cwise_min(a, cwise_min(b, c)), hi = cwise_max(a, cwise_max(b, c));
    boxes.push_back({lo[axis], hi[axis], lo[ax1], hi[ax1], lo[ax2], hi[ax2], static_cast<std::uint32_t>(f)});
    mean1 += hi[ax1] - lo[ax1];
    mean2 += hi[ax2] - lo[ax2];
  }
  const double nb = std::max<double>(1.0, static_cast<double>(boxes.size()));
  // Columns about twice the mean triangle extent; at most 1024 per axis.
  auto grid_size = [](double extent, double mean) {
    return extent > 0.0 && mean > 0.0 ? std::clamp(extent / (2.0 * mean), 1.0, 1024.0) : 1.0;
  };
  const double g1 = std::floor(grid_size(ext[ax1], mean1 / nb)), g2 = std::floor(grid_size(ext[ax2], mean2 / nb));
  const auto n1 = static_cast<std::uint32_t>(g1), n2 = static_cast<std::uint32_t>(g2);
  auto column = [](double x, double origin, double extent, double g, std::uint32_t n) {
    const double u = extent > 0.0 ? (x - origin) / extent * g : 0.0;
    return std::min(n - 1, static_cast<std::uint32_t>(std::max(0.0, u)));
  };
  auto col1 = [&](double x) { return column(x, box.lo[ax1], ext[ax1], g1, n1); };
  auto col2 = [&](double x) { return column(x, box.lo[ax2], ext[ax2], g2, n2); };
  struct Entry {
    std::uint32_t cell, box;
  };
  std::vector<Entry> entries;
  entries.reserve(2 * boxes.size());
  for (std::uint32_t b = 0; b < boxes.size(); ++b)
    for (std::uint32_t i = col1(boxes[b].lo1); i <= col1(boxes[b].hi1); ++i)
      for (std::uint32_t j = col2(boxes[b].lo2); j <= col2(boxes[b].hi2); ++j) entries.push_back({i * n2 + j, b});
  std::sort(entries.begin(), entries.end(), [&](const Entry& x, const Entry& y) {
    if (x.cell != y.cell) return x.cell < y.cell;
    const SweepBox &bx = boxes[x.box], &by = boxes[y.box];
    return bx.lo != by.lo ? bx.lo < by.lo : bx.face < by.face;
  });
  std::size_t n_intersecting = 0;
  for (std::size_t start = 0; start < entries.size();) {
    const std::uint32_t cell = entries[start].cell;
    std::size_t end = start;
    while (end < entries.size() && entries[end].cell == cell) ++end;
    for (std::size_t i = start; i < end; ++i) {
      const SweepBox& p = boxes[entries[i].box];
      for (std::size_t j = i + 1; j < end && boxes[entries[j].box].lo <= p.hi; ++j) {
        const SweepBox& q = boxes[entries[j].box];
        if (q.lo1 > p.hi1 || p.lo1 > q.hi1 || q.lo2 > p.hi2 || p.lo2 > q.hi2) continue;
        if (col1(std::max(p.lo1, q.lo1)) * n2 + col2(std::max(p.lo2, q.lo2)) != cell) continue;
        if (!improper_contact(mesh, mesh.triangles[p.face], mesh.triangles[q.face])) continue;
        if (++n_intersecting <= kMaxListedPairs)
          r.problems.push_back("self-intersection between triangles " +
                               std::to_string(std::min(p.face, q.face)) + " and " +
                               std::to_string(std::max(p.face, q.face)));
      }
    }
    start = end;
  }
  r.self_intersection_free = n_intersecting == 0;
  if (n_intersecting > kMaxListedPairs)
    r.problems.push_back("... " + std::to_string(n_intersecting - kMaxListedPairs) +
                         " more self-intersecting triangle pairs");
  return r;
}

TriMesh weld_vertices(const TriMesh& mesh, double tolerance) {
  if (!(tolerance >= 0.0)) throw std::invalid_argument("weld_vertices: tolerance must be >= 0");
  const std::size_t nv = mesh.vertices.size();
  for (const Vec3& p : mesh.vertices)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw std::invalid_argument("weld_vertices: non-finite vertex coordinate");
  for (const Triangle& t : mesh.triangles)
    for (const std::int32_t v : t)
      if (v < 0 || idx(v) >= nv) throw std::invalid_argument("weld_vertices: vertex index out of range");
  // Uniform grid hash. Cells are 2.5x the tolerance, so the tolerance ball around a
  // point (padded by 1% against round-off in p +- tol) spans at most 2 cells per axis:
  // 8 lookups per vertex. The cell is floored at a tiny fraction of the coordinate
  // magnitude to keep cell indices far from integer overflow.
  const Aabb box = mesh.bounds();
  const double extent = std::max({std::abs(box.lo.x), std::abs(box.lo.y), std::abs(box.lo.z),
                                  std::abs(box.hi.x), std::abs(box.hi.y), std::abs(box.hi.z)});
  const double cell = std::max({2.5 * tolerance, extent * 0x1p-40, 1e-300});
  const double reach = 1.01 * tolerance;
  auto cell_of = [cell](double x) { return static_cast<std::int64_t>(std::floor(x / cell)); };
  auto key = [](std::int64_t ix, std::int64_t iy, std::int64_t iz) {
    // Cell indices wrap at 2^21 per axis: distant cells may share a bucket, which
    // costs only time since candidates are checked by their true distance.
    return static_cast<std::uint64_t>(ix & 0x1FFFFF) | (static_cast<std::uint64_t>(iy & 0x1FFFFF) << 21) |
           (static_cast<std::uint64_t>(iz & 0x1FFFFF) << 42);
  };
  // Greedy in index order: a vertex joins the lowest-indexed earlier representative
  // within tolerance, otherwise becomes a representative itself. Deterministic, and
  // representatives are pairwise farther apart than the tolerance (no chaining).
  std::unordered_map<std::uint64_t, std::vector<std::int32_t>> grid;
  grid.reserve(nv);
  std::vector<std::int32_t> rep(nv);
  // Tolerance 0 means bit-identical positions (a squared distance can underflow to 0).
  const double tol2 = tolerance * tolerance;
  auto within = [&](const Vec3& a, const Vec3& b) {
    return tolerance > 0.0 ? norm2(a - b) <= tol2 : a == b;
  };
  for (std::size_t i = 0; i < nv; ++i) {
    const Vec3& p = mesh.vertices[i];
    std::int32_t best = -1;
    for (std::int64_t ix = cell_of(p.x - reach); ix <= cell_of(p.x + reach); ++ix)
      for (std::int64_t iy = cell_of(p.y - reach); iy <= cell_of(p.y + reach); ++iy)
        for (std::int64_t iz = cell_of(p.z - reach); iz <= cell_of(p.z + reach); ++iz) {
          const auto it = grid.find(key(ix, iy, iz));
          if (it == grid.end()) continue;
          for (const std::int32_t q : it->second)
            if ((best < 0 || q < best) && within(mesh.vertices[idx(q)], p)) best = q;
        }
    if (best >= 0) {
      rep[i] = best;
    } else {
      rep[i] = static_cast<std::int32_t>(i);
      grid[key(cell_of(p.x), cell_of(p.y), cell_of(p.z))].push_back(static_cast<std::int32_t>(i));
    }
  }
  TriMesh out;
  std::vector<Triangle> tris;
  std::vector<char> used(nv, 0);
  for (const Triangle& t : mesh.triangles) {
    const Triangle w{rep[idx(t[0])], rep[idx(t[1])], rep[idx(t[2])]};
    if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) continue;  // collapsed
    tris.push_back(w);
    for (const std::int32_t v : w) used[idx(v)] = 1;
  }
  // Compact, keeping the surviving vertices in their original order.
  std::vector<std::int32_t> new_index(nv, -1);
  for (std::size_t i = 0; i < nv; ++i)
    if (used[i]) {
      new_index[i] = static_cast<std::int32_t>(out.vertices.size());
      out.vertices.push_back(mesh.vertices[i]);
    }
  out.triangles.reserve(tris.size());
  for (const Triangle& t : tris)
    out.triangles.push_back({new_index[idx(t[0])], new_index[idx(t[1])], new_index[idx(t[2])]});
  return out;
}

}  // namespace vitrify
