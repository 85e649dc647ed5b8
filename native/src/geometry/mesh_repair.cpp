// Repair and validation of imported grain meshes (mesh_repair.h).
#include "vitrify/geometry/mesh_repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <queue>
#include <string>
#include <unordered_map>

#include "vitrify/geometry/mesh_validity.h"

namespace vitrify {
namespace {

std::size_t idx(std::int32_t v) { return static_cast<std::size_t>(v); }

std::uint64_t edge_key(std::int32_t a, std::int32_t b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b)), hi = static_cast<std::uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

struct Find {
  std::vector<int> parent;
  explicit Find(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int root(int x) {
    while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
    return x;
  }
  void join(int a, int b) { parent[static_cast<std::size_t>(root(a))] = root(b); }
};

// Triangles around each undirected edge.
std::unordered_map<std::uint64_t, std::vector<int>> edge_triangles(const TriMesh& m) {
  std::unordered_map<std::uint64_t, std::vector<int>> e;
  e.reserve(3 * m.triangles.size());
  for (std::size_t t = 0; t < m.triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      e[edge_key(m.triangles[t][static_cast<std::size_t>(k)], m.triangles[t][static_cast<std::size_t>((k + 1) % 3)])]
          .push_back(static_cast<int>(t));
  return e;
}

// Whether triangle t uses the directed edge a -> b.
bool has_directed(const Triangle& t, std::int32_t a, std::int32_t b) {
  for (int k = 0; k < 3; ++k)
    if (t[static_cast<std::size_t>(k)] == a && t[static_cast<std::size_t>((k + 1) % 3)] == b) return true;
  return false;
}

}  // namespace

RepairedMesh repair_grain_mesh(const TriMesh& input, const RepairOptions& options) {
  RepairedMesh out;
  RepairReport& r = out.report;
  if (input.triangles.empty()) {
    r.errors.push_back("no triangles");
    return out;
  }
  if (input.triangles.size() > options.max_triangles) {
    r.errors.push_back(std::to_string(input.triangles.size()) + " triangles, more than the " +
                       std::to_string(options.max_triangles) + " a grain may have (decimate it first)");
    return out;
  }
  for (const Vec3& p : input.vertices)
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      r.errors.push_back("non-finite vertex coordinates");
      return out;
    }
  for (const Triangle& t : input.triangles)
    for (std::int32_t v : t)
      if (v < 0 || idx(v) >= input.vertices.size()) {
        r.errors.push_back("a triangle refers to vertex " + std::to_string(v) + " of " +
                           std::to_string(input.vertices.size()));
        return out;
      }

  // 1. Weld duplicate vertices (STL repeats every corner).
  const Aabb box = input.bounds();
  const double diag = norm(box.hi - box.lo);
  if (!(diag > 0)) {
    r.errors.push_back("all vertices coincide");
    return out;
  }
  TriMesh m = weld_vertices(input, options.weld_tolerance * diag);
  // weld_vertices also drops unreferenced vertices: count only the merged ones.
  std::vector<char> referenced(input.vertices.size(), 0);
  for (const Triangle& t : input.triangles)
    for (std::int32_t v : t) referenced[idx(v)] = 1;
  const int n_referenced = static_cast<int>(std::count(referenced.begin(), referenced.end(), 1));
  r.welded_vertices = std::max(0, n_referenced - static_cast<int>(m.vertices.size()));
  r.degenerate_removed = static_cast<int>(input.triangles.size() - m.triangles.size());

  // 2. Zero-area and duplicate triangles.
  {
    const double min_area2 = 4.0 * 1e-28 * diag * diag * diag * diag;  // area < 1e-14 diag^2
    std::unordered_map<std::uint64_t, std::vector<std::array<std::int32_t, 3>>> seen;
    std::vector<Triangle> kept;
    kept.reserve(m.triangles.size());
    for (const Triangle& t : m.triangles) {
      const Vec3& a = m.vertices[idx(t[0])];
      if (norm2(cross(m.vertices[idx(t[1])] - a, m.vertices[idx(t[2])] - a)) <= min_area2) {
        ++r.degenerate_removed;
        continue;
      }
      std::array<std::int32_t, 3> s{t[0], t[1], t[2]};
      std::sort(s.begin(), s.end());
      auto& bucket = seen[edge_key(s[0], s[1]) ^ (static_cast<std::uint64_t>(s[2]) * 0x9E3779B97F4A7C15ull)];
      if (std::find(bucket.begin(), bucket.end(), s) != bucket.end()) {
        ++r.duplicates_removed;
        continue;
      }
      bucket.push_back(s);
      kept.push_back(t);
    }
    m.triangles = std::move(kept);
  }
  if (r.welded_vertices) r.actions.push_back("merged " + std::to_string(r.welded_vertices) + " duplicate vertices");
  if (r.degenerate_removed)
    r.actions.push_back("removed " + std::to_string(r.degenerate_removed) + " degenerate triangles");
  if (r.duplicates_removed)
    r.actions.push_back("removed " + std::to_string(r.duplicates_removed) + " duplicate triangles");
  if (m.triangles.empty()) {
    r.errors.push_back("no triangles with area left");
    return out;
  }

  // 3. Components and non-manifold edges.
  auto edges = edge_triangles(m);
  int non_manifold = 0;
  Find comp(m.triangles.size());
  for (const auto& [key, tris] : edges) {
    if (tris.size() > 2) ++non_manifold;
    for (std::size_t i = 1; i < tris.size(); ++i) comp.join(tris[0], tris[i]);
  }
  {
    std::vector<int> roots;
    for (std::size_t t = 0; t < m.triangles.size(); ++t) roots.push_back(comp.root(static_cast<int>(t)));
    std::sort(roots.begin(), roots.end());
    r.components = static_cast<int>(std::unique(roots.begin(), roots.end()) - roots.begin());
  }
  if (non_manifold)
    r.errors.push_back(std::to_string(non_manifold) + " edges shared by more than two triangles (non-manifold)");
  if (r.components > 1)
    r.errors.push_back(std::to_string(r.components) + " separate pieces (a grain must be one closed piece)");

  // 4. Consistent orientation: breadth-first over edges with two triangles, reversing
  // a neighbour that uses the shared edge in the same direction.
  if (non_manifold == 0) {
    std::vector<int> state(m.triangles.size(), 0);  // 0 unvisited, 1 visited
    bool orientable = true;
    for (std::size_t start = 0; start < m.triangles.size() && orientable; ++start) {
      if (state[start]) continue;
      state[start] = 1;
      std::queue<int> q;
      q.push(static_cast<int>(start));
      while (!q.empty() && orientable) {
        const int t = q.front();
        q.pop();
        const Triangle tt = m.triangles[static_cast<std::size_t>(t)];
        for (int k = 0; k < 3; ++k) {
          const std::int32_t a = tt[static_cast<std::size_t>(k)], b = tt[static_cast<std::size_t>((k + 1) % 3)];
          const auto& tris = edges[edge_key(a, b)];
          if (tris.size() != 2) continue;
          const int n = tris[0] == t ? tris[1] : tris[0];
          Triangle& nt = m.triangles[static_cast<std::size_t>(n)];
          const bool consistent = has_directed(nt, b, a);
          if (!state[static_cast<std::size_t>(n)]) {
            if (!consistent) {
              std::swap(nt[1], nt[2]);
              ++r.flipped;
            }
            state[static_cast<std::size_t>(n)] = 1;
            q.push(n);
          } else if (!consistent) {
            orientable = false;
          }
        }
      }
    }
    if (!orientable) r.errors.push_back("the surface cannot be oriented consistently (one-sided)");
    if (r.flipped) r.actions.push_back("reversed " + std::to_string(r.flipped) + " triangles to orient consistently");

    // 5. Small holes: the boundary of an oriented surface is a set of directed
    // cycles; each short, simple cycle is closed by a fan whose triangles use every
    // boundary edge in the opposite direction.
    if (orientable) {
      std::unordered_map<std::int32_t, std::vector<std::int32_t>> next;
      for (const auto& [key, tris] : edges) {
        if (tris.size() != 1) continue;
        const Triangle& t = m.triangles[static_cast<std::size_t>(tris[0])];
        for (int k = 0; k < 3; ++k) {
          const std::int32_t a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
          if (edge_key(a, b) == key) next[a].push_back(b);
        }
      }
      std::vector<std::int32_t> starts;
      for (const auto& kv : next) starts.push_back(kv.first);
      std::sort(starts.begin(), starts.end());  // deterministic
      bool complex_boundary = false;
      for (const auto& kv : next)
        if (kv.second.size() != 1) complex_boundary = true;
      int large = 0, largest = 0, slits = 0;
      const double min_area2 = 4.0 * 1e-28 * diag * diag * diag * diag;
      std::unordered_map<std::int32_t, bool> used;
      if (complex_boundary) {
        r.errors.push_back("a boundary vertex where holes touch (not a simple hole)");
      } else {
        for (std::int32_t s : starts) {
          if (used[s]) continue;
          std::vector<std::int32_t> loop;
          std::int32_t v = s;
          while (!used[v]) {
            used[v] = true;
            loop.push_back(v);
            const auto it = next.find(v);
            if (it == next.end()) break;
            v = it->second[0];
          }
          if (static_cast<int>(loop.size()) > options.max_hole_edges) {
            ++large;
            largest = std::max(largest, static_cast<int>(loop.size()));
            continue;
          }
          const std::size_t n = loop.size();
          // A slit (the loop's points on a line: a T-junction crack) cannot be closed
          // by a fan without degenerate triangles.
          {
            Vec3 c{0, 0, 0};
            for (std::int32_t u : loop) c = c + m.vertices[idx(u)];
            c = c * (1.0 / static_cast<double>(n));
            bool slit = false;
            for (std::size_t i = 0; i < n && !slit; ++i) {
              const Vec3& a = m.vertices[idx(loop[i])];
              const Vec3& b = m.vertices[idx(loop[(i + 1) % n])];
              const Vec3 apex = n == 3 ? m.vertices[idx(loop[(i + 2) % n])] : c;
              slit = norm2(cross(b - a, apex - a)) <= min_area2;
            }
            if (slit) {
              ++slits;
              continue;
            }
          }
          if (n == 3) {
            m.triangles.push_back({loop[0], loop[2], loop[1]});
          } else {
            Vec3 c{0, 0, 0};
            for (std::int32_t u : loop) c = c + m.vertices[idx(u)];
            m.vertices.push_back(c * (1.0 / static_cast<double>(n)));
            const auto centre = static_cast<std::int32_t>(m.vertices.size() - 1);
            for (std::size_t i = 0; i < n; ++i) m.triangles.push_back({loop[(i + 1) % n], loop[i], centre});
          }
          ++r.holes_filled;
        }
        if (slits)
          r.errors.push_back(std::to_string(slits) + " slit-shaped holes (T-junction cracks) that a fan cannot close");
        if (large)
          r.errors.push_back(std::to_string(large) + " holes too large to fill (up to " + std::to_string(largest) +
                             " edges, at most " + std::to_string(options.max_hole_edges) + " are filled)");
      }
      if (r.holes_filled) r.actions.push_back("filled " + std::to_string(r.holes_filled) + " small holes");
    }
  }

  // 6. Outward: a closed, consistently oriented surface encloses positive volume.
  if (signed_volume(m) < 0) {
    for (Triangle& t : m.triangles) std::swap(t[1], t[2]);
    r.inverted = true;
    r.actions.push_back("reversed all triangles to face outward");
  }

  // 7. The full check (closed, manifold, oriented, no degenerate triangles, no
  // self-intersections); its findings are the errors the repair could not fix.
  const MeshValidity v = check_mesh(m);
  for (const std::string& p : v.problems)
    if (std::find(r.errors.begin(), r.errors.end(), p) == r.errors.end()) r.errors.push_back(p);
  out.mesh = std::move(m);
  return out;
}

}  // namespace vitrify
