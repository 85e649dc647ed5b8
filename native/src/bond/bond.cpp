// Bond cells and the bond iteration (paper, sections 3.6-3.8, Algorithms 1 and 2).
#include "vitrify/bond.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <tuple>
#include <memory>
#include <numeric>
#include <string>
#include <unordered_map>

#include "bond/grain_scene.h"
#include "bond/solid.h"
#include "geometry/spatial_grid.h"
#include "util.h"
#include "vitrify/parallel.h"

namespace vitrify {
namespace {

constexpr double kMinFactor = 0.01;

// A grain as the bond sees it: element grain `id`, grains[grain] moved by `shift`.
struct Instance {
  int id = 0;
  int source_id = 0;
  std::size_t grain = 0;
  Vec3 shift{};
};

// The grains bridges are sought among: the element's; for a periodic element also
// every further image of a grain (a shift by whole boxes) whose centre lies within
// (adjacency_max + 1.5) r_bs,max of the box, since a bridge from a grain in the box
// to its neighbour's image beyond the face reaches into the box, and so does the
// other image of the same pair at the opposite face. Images not in the element get
// ids after every id there; every image names the grain it is an image of.
std::vector<Instance> bond_grains(const Element& element, const std::vector<Grain>& grains,
                                  const std::vector<Pose>& poses, const BondParams& params, double r_bs_max,
                                  const std::unordered_map<int, std::size_t>& index_of_id) {
  std::vector<Instance> out;
  for (const ElementGrain& eg : element.grains) out.push_back({eg.id, eg.source_id, index_of_id.at(eg.id), {}});
  if (!element.periodic) return out;
  const Vec3 L = element.box.size();
  const double margin = (params.adjacency_max + 1.5) * r_bs_max;
  int next = 0;
  for (const Grain& g : grains) next = std::max(next, g.id + 1);
  // The element's images by (grain, shift in whole boxes).
  std::map<std::tuple<int, long long, long long, long long>, bool> present;
  auto shift_of = [&](std::size_t image, std::size_t source) {
    const Vec3 d = poses[image].translation - poses[source].translation;
    return std::make_tuple(std::llround(d.x / L.x), std::llround(d.y / L.y), std::llround(d.z / L.z));
  };
  for (const ElementGrain& eg : element.grains) {
    const std::size_t i = index_of_id.at(eg.id), s = index_of_id.at(eg.source_id);
    const auto [x, y, z] = shift_of(i, s);
    present[{eg.source_id, x, y, z}] = true;
  }
  // Every grain with a piece in the element, by the grain it is an image of (that
  // grain itself may have no piece there: a bent grain's centre can lie in the box
  // with its mesh outside).
  std::vector<int> sources;
  for (const ElementGrain& eg : element.grains) sources.push_back(eg.source_id);
  std::sort(sources.begin(), sources.end());
  sources.erase(std::unique(sources.begin(), sources.end()), sources.end());
  for (const int source : sources) {
    const std::size_t i = index_of_id.at(source);
    const Vec3 c = poses[i].apply(grains[i].center);
    for (long long sz = -1; sz <= 1; ++sz)
      for (long long sy = -1; sy <= 1; ++sy)
        for (long long sx = -1; sx <= 1; ++sx) {
          if (present.count({source, sx, sy, sz})) continue;
          const Vec3 shift{static_cast<double>(sx) * L.x, static_cast<double>(sy) * L.y, static_cast<double>(sz) * L.z};
          const Vec3 p = c + shift;
          const Vec3 q = cwise_min(cwise_max(p, element.box.lo), element.box.hi);
          if (norm(p - q) > margin) continue;
          out.push_back({next++, source, i, shift});
        }
  }
  return out;
}

}  // namespace

struct BondTopology {
  std::vector<Vec3> centroid;
  std::vector<double> volume;
  // Cells around each mesh point (compressed rows).
  std::vector<std::int32_t> vertex_cells_start, vertex_cells;
  // Pore cells' faces on a grain: (cell, local face, grain id, outward grain normal).
  struct GrainFace {
    std::int32_t face;
    std::int32_t grain;
    Vec3 normal;  // unit, pointing out of the grain into the cell
  };
  std::vector<std::int32_t> grain_faces_start;
  std::vector<GrainFace> grain_faces;
  // Per mesh point: the grain on whose surface it lies (-1: none), and the number of
  // grain faces around it (n_f of FillGapsOnGrains).
  std::vector<std::int32_t> point_grain, point_faces;
  std::unique_ptr<SpatialGrid> pore_grid;  // pore-cell centroids
  double grid_cell = 0.0;

  std::pair<const std::int32_t*, const std::int32_t*> cells_at(std::int32_t v) const {
    const auto s = static_cast<std::size_t>(vertex_cells_start[static_cast<std::size_t>(v)]);
    const auto e = static_cast<std::size_t>(vertex_cells_start[static_cast<std::size_t>(v) + 1]);
    return {vertex_cells.data() + s, vertex_cells.data() + e};
  }
  std::pair<const GrainFace*, const GrainFace*> faces_of(std::size_t t) const {
    return {grain_faces.data() + grain_faces_start[t], grain_faces.data() + grain_faces_start[t + 1]};
  }
};

std::shared_ptr<const BondTopology> bond_topology(const TetMesh& m) {
  auto ptr = std::make_shared<BondTopology>();
  BondTopology& T = *ptr;
  const std::size_t nt = m.tets.size(), np = m.points.size();
  T.centroid.resize(nt);
  T.volume.resize(nt);
  std::vector<std::int32_t> count(np + 1, 0);
  double mean_volume = 0;
  for (std::size_t t = 0; t < nt; ++t) {
    T.centroid[t] = m.centroid(t);
    T.volume[t] = m.volume(t);
    mean_volume += T.volume[t];
    for (std::int32_t v : m.tets[t]) ++count[static_cast<std::size_t>(v) + 1];
  }
  mean_volume /= static_cast<double>(std::max<std::size_t>(nt, 1));
  std::partial_sum(count.begin(), count.end(), count.begin());
  T.vertex_cells_start = count;
  T.vertex_cells.resize(static_cast<std::size_t>(count.back()));
  std::vector<std::int32_t> fill(count.begin(), count.end() - 1);
  for (std::size_t t = 0; t < nt; ++t)
    for (std::int32_t v : m.tets[t]) T.vertex_cells[static_cast<std::size_t>(fill[static_cast<std::size_t>(v)]++)] = static_cast<std::int32_t>(t);

  T.grain_faces_start.assign(nt + 1, 0);
  T.point_grain.assign(np, -1);
  T.point_faces.assign(np, 0);
  for (std::size_t t = 0; t < nt; ++t) {
    T.grain_faces_start[t] = static_cast<std::int32_t>(T.grain_faces.size());
    if (m.grain[t] >= 0) continue;
    for (std::size_t k = 0; k < 4; ++k) {
      const std::int32_t nb = m.neighbours[t][k];
      if (nb < 0 || m.grain[static_cast<std::size_t>(nb)] < 0) continue;
      // The face opposite corner k, oriented toward that corner: out of the grain.
      const Vec3& a = m.points[static_cast<std::size_t>(m.tets[t][(k + 1) % 4])];
      const Vec3& b = m.points[static_cast<std::size_t>(m.tets[t][(k + 2) % 4])];
      const Vec3& c = m.points[static_cast<std::size_t>(m.tets[t][(k + 3) % 4])];
      Vec3 n = normalized(cross(b - a, c - a));
      if (dot(n, m.points[static_cast<std::size_t>(m.tets[t][k])] - a) < 0) n = -n;
      const std::int32_t g = m.grain[static_cast<std::size_t>(nb)];
      T.grain_faces.push_back({static_cast<std::int32_t>(k), g, n});
      for (std::size_t c2 = 1; c2 < 4; ++c2) {
        const auto v = static_cast<std::size_t>(m.tets[t][(k + c2) % 4]);
        T.point_grain[v] = g;
        ++T.point_faces[v];
      }
    }
  }
  T.grain_faces_start[nt] = static_cast<std::int32_t>(T.grain_faces.size());
  // A grid over pore cells with about 8 cells per bucket.
  T.grid_cell = 2.0 * std::cbrt(6 * mean_volume);
  T.pore_grid = std::make_unique<SpatialGrid>(T.grid_cell);
  for (std::size_t t = 0; t < nt; ++t)
    if (m.grain[t] < 0) T.pore_grid->insert(static_cast<int>(t), T.centroid[t]);
  return ptr;
}

namespace {

struct ProfileCells {
  std::vector<std::int32_t> cells;
  std::vector<double> depth;  // (d(t) - d_t) / d(t): how far inside the profile
};

// The paper's Fig. 12: seeding from the cylinder and growing by neighbours keeps
// bond out of grain dents only as long as the cylinder's pore cells are one piece.
// A deep dent the cylinder passes through (the axis leaves a non-convex grain into
// the dent and re-enters it before its last exit) would be an isle of seeds. Keep
// only the face-connected piece of the seeds at the gap between the grains, the one
// with the seed nearest the middle of [x_i, x_j]; the flood fill then reaches
// only what is connected to the bridge. For convex grains the seeds are one piece
// (or pieces the flood fill joins again).
void keep_gap_component(const TetMesh& m, const BondTopology& T, const Bridge& b, std::vector<std::int32_t>& seeds,
                        std::unordered_map<std::int32_t, double>& seen) {
  if (seeds.size() < 2) return;
  const Vec3 middle = (b.xi + b.xj) * 0.5;
  std::size_t start = 0;
  double best = 1e300;
  for (std::size_t k = 0; k < seeds.size(); ++k) {
    const double d2 = norm2(T.centroid[static_cast<std::size_t>(seeds[k])] - middle);
    if (d2 < best) { best = d2; start = k; }  // seeds are sorted: ties go to the lowest cell
  }
  std::unordered_map<std::int32_t, bool> reached;  // seed -> reached from start
  for (std::int32_t c : seeds) reached.emplace(c, false);
  std::vector<std::int32_t> stack{seeds[start]};
  reached[seeds[start]] = true;
  while (!stack.empty()) {
    const std::int32_t c = stack.back();
    stack.pop_back();
    for (std::int32_t nb : m.neighbours[static_cast<std::size_t>(c)]) {
      auto it = reached.find(nb);
      if (it == reached.end() || it->second) continue;
      it->second = true;
      stack.push_back(nb);
    }
  }
  std::vector<std::int32_t> kept;
  for (std::int32_t c : seeds) {
    if (reached.at(c)) kept.push_back(c);
    else seen.erase(c);
  }
  seeds = std::move(kept);
}

// Section 3.6: cells of bridge b. Seeds are pore cells inside the cylinder of radius
// r_cyl = min d(t) with t in [0, 1]; from them a flood fill over face neighbours
// adds pore cells whose centre lies inside the profile (eq. 19).
ProfileCells profile_cells(const TetMesh& m, const BondTopology& T, const Bridge& b) {
  ProfileCells out;
  double r_cyl = 1e300;
  for (const Vec2& q : b.profile) r_cyl = std::min(r_cyl, q.y);
  std::unordered_map<std::int32_t, double> seen;  // cell -> depth, for cells in the bridge
  std::vector<std::int32_t> frontier;
  // Seeds: pore cells in the cylinder, found among the cells of the grid buckets
  // overlapping the cylinder's bounding box.
  const Vec3 pad{r_cyl, r_cyl, r_cyl};
  T.pore_grid->for_each_in_box(cwise_min(b.circle_i, b.circle_j) - pad, cwise_max(b.circle_i, b.circle_j) + pad, [&](int cell) {
    double t, d;
    bridge_coordinates(b, T.centroid[static_cast<std::size_t>(cell)], t, d);
    if (t < 0 || t > 1 || d >= r_cyl) return;
    const double dp = profile_radius(b.profile, t);
    seen.emplace(cell, (dp - d) / dp);
    frontier.push_back(cell);
  });
  std::sort(frontier.begin(), frontier.end());  // deterministic order
  keep_gap_component(m, T, b, frontier, seen);
  // Flood fill: each round, the neighbours of the current outer cells.
  while (!frontier.empty()) {
    std::vector<std::int32_t> next;
    for (std::int32_t c : frontier)
      for (std::int32_t nb : m.neighbours[static_cast<std::size_t>(c)]) {
        if (nb < 0 || m.grain[static_cast<std::size_t>(nb)] >= 0 || seen.count(nb)) continue;
        double t, d;
        bridge_coordinates(b, T.centroid[static_cast<std::size_t>(nb)], t, d);
        if (t < 0 || t > 1) continue;
        const double dp = profile_radius(b.profile, t);
        if (d < dp) {
          seen.emplace(nb, (dp - d) / dp);
          next.push_back(nb);
        }
      }
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end()), next.end());
    frontier = std::move(next);
  }
  out.cells.reserve(seen.size());
  for (const auto& kv : seen) out.cells.push_back(kv.first);
  std::sort(out.cells.begin(), out.cells.end());
  for (std::int32_t c : out.cells) out.depth.push_back(seen.at(c));
  return out;
}

// Algorithm 2 for one bridge, one growth step (threshold alpha1): GrowBondAtGrains,
// FillGapsOnGrains, IntroduceAdditionalLayer. `owner` holds the bridge of every
// cell (-1 for none); only unowned pore cells are taken.
void grow_bridge(const TetMesh& m, const BondTopology& T, const Bridge& b, std::int32_t id, double alpha1, double alpha2,
                 std::vector<std::int32_t>& cells, std::vector<std::int32_t>& owner) {
  const Vec3 axis = normalized(b.cj - b.ci);
  const double cos_a1 = std::cos(alpha1 * kPi / 180.0);
  auto free_pore = [&](std::int32_t c) { return owner[static_cast<std::size_t>(c)] < 0 && m.grain[static_cast<std::size_t>(c)] < 0; };
  auto on_bridge_grain = [&](std::int32_t c) {
    auto [f, e] = T.faces_of(static_cast<std::size_t>(c));
    for (; f != e; ++f)
      if (f->grain == b.grain_i || f->grain == b.grain_j) return true;
    return false;
  };
  auto claim = [&](std::int32_t c, std::vector<std::int32_t>& added) {
    owner[static_cast<std::size_t>(c)] = id;
    cells.push_back(c);
    added.push_back(c);
  };
  const std::vector<std::int32_t> old = cells;  // the bridge before this step
  std::vector<std::int32_t> added;

  // GrowBondAtGrains (lines 2-18). Cells added in line 11 count as bond cells for
  // lines 5-6 at once, but are not themselves expanded in this step: each step (each
  // alpha1 of the schedule) adds one layer. Expanding them too would flood every
  // grain facet within alpha1 of the axis and make the schedule's first steps
  // redundant (docs/bond.md).
  const std::size_t layer_start = cells.size();
  for (std::size_t idx = 0; idx < layer_start; ++idx) {
    const std::int32_t i = cells[idx];
    if (!on_bridge_grain(i)) continue;                                   // line 3
    for (std::int32_t j : m.tets[static_cast<std::size_t>(i)]) {        // line 4
      int nb = 0, nn = 0;
      auto [s, e] = T.cells_at(j);
      for (auto p = s; p != e; ++p) {
        if (*p == i) continue;
        if (owner[static_cast<std::size_t>(*p)] == id) ++nb;              // line 5
        else if (free_pore(*p)) ++nn;                                     // line 6
      }
      if (nb == 0 || nn == 0) continue;                                   // line 7
      for (auto p = s; p != e; ++p) {                                     // line 8
        const std::int32_t k = *p;
        if (!free_pore(k)) continue;
        auto [f, fe] = T.faces_of(static_cast<std::size_t>(k));
        for (; f != fe; ++f) {                                            // line 9
          if (f->grain != b.grain_i && f->grain != b.grain_j) continue;
          // Line 10: the angle between the grain face's normal and the axis direction
          // (pointing away from that grain, toward the other one) is below alpha1.
          const Vec3 dir = f->grain == b.grain_i ? axis : -axis;
          if (dot(f->normal, dir) > cos_a1) {
            claim(k, added);                                              // line 11
            break;
          }
        }
      }
    }
  }

  // FillGapsOnGrains: a grain mesh point whose grain faces are all covered by bond
  // cells of this bridge (n_f == n_b) gets all its surrounding cells.
  std::vector<std::int32_t> points;
  for (std::int32_t c : cells)
    for (std::int32_t v : m.tets[static_cast<std::size_t>(c)]) {
      const std::int32_t g = T.point_grain[static_cast<std::size_t>(v)];
      if (g == b.grain_i || g == b.grain_j) points.push_back(v);
    }
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  std::vector<std::int32_t> full;
  for (std::int32_t v : points) {
    const std::int32_t g = T.point_grain[static_cast<std::size_t>(v)];
    int n_b = 0;  // bond cells of this bridge at v with a face on grain g
    auto [s, e] = T.cells_at(v);
    for (auto p = s; p != e; ++p) {
      if (owner[static_cast<std::size_t>(*p)] != id) continue;
      auto [f, fe] = T.faces_of(static_cast<std::size_t>(*p));
      for (; f != fe; ++f) {
        if (f->grain != g) continue;
        // The face must contain v.
        const auto& tet = m.tets[static_cast<std::size_t>(*p)];
        if (tet[static_cast<std::size_t>(f->face)] != v) ++n_b;  // v is on the face opposite corner f->face
      }
    }
    if (n_b == T.point_faces[static_cast<std::size_t>(v)]) full.push_back(v);  // n_f == n_b
  }
  for (std::int32_t v : full) {
    auto [s, e] = T.cells_at(v);
    for (auto p = s; p != e; ++p)
      if (free_pore(*p)) claim(*p, added);
  }

  // IntroduceAdditionalLayer: for alpha1 <= alpha2, every cell sharing a mesh point
  // with a new cell, and itself sharing a mesh point with an old cell, joins.
  if (alpha1 <= alpha2 && !added.empty()) {
    std::vector<std::int32_t> old_sorted = old;
    std::sort(old_sorted.begin(), old_sorted.end());
    auto is_old = [&](std::int32_t c) { return std::binary_search(old_sorted.begin(), old_sorted.end(), c); };
    std::vector<std::int32_t> layer;
    for (std::int32_t i : added)
      for (std::int32_t vi : m.tets[static_cast<std::size_t>(i)]) {
        auto [s, e] = T.cells_at(vi);
        for (auto pj = s; pj != e; ++pj) {
          const std::int32_t j = *pj;
          if (!free_pore(j)) continue;
          bool touches_old = false;
          for (std::int32_t vj : m.tets[static_cast<std::size_t>(j)]) {
            auto [s2, e2] = T.cells_at(vj);
            for (auto pk = s2; pk != e2 && !touches_old; ++pk) touches_old = is_old(*pk);
            if (touches_old) break;
          }
          if (touches_old) layer.push_back(j);
        }
      }
    std::sort(layer.begin(), layer.end());
    layer.erase(std::unique(layer.begin(), layer.end()), layer.end());
    std::vector<std::int32_t> unused;
    for (std::int32_t j : layer)
      if (free_pore(j)) claim(j, unused);
  }
}

}  // namespace

BondCells evaluate_bond(const TetMesh& m, const BondTopology& T, std::vector<Bridge>& bridges, const BondParams& params,
                        double factor, int threads) {
  BondCells out;
  std::vector<std::int32_t>& owner = out.cell_bridge;
  int& contested = out.contested;
  parallel_for(bridges.size(), threads, [&](std::size_t n) {
    Bridge& b = bridges[n];
    b.rm = factor * std::min(b.ri, b.rj);
    b.profile = bridge_profile(b.ri, b.rj, factor, params.subdivisions);
  });
  std::vector<ProfileCells> found(bridges.size());
  parallel_for(bridges.size(), threads, [&](std::size_t n) { found[n] = profile_cells(m, T, bridges[n]); });
  owner.assign(m.tets.size(), -1);
  std::vector<double> best(m.tets.size(), -1.0);
  contested = 0;
  for (std::size_t n = 0; n < bridges.size(); ++n)
    for (std::size_t k = 0; k < found[n].cells.size(); ++k) {
      const auto c = static_cast<std::size_t>(found[n].cells[k]);
      if (owner[c] >= 0) ++contested;
      if (found[n].depth[k] > best[c]) {
        best[c] = found[n].depth[k];
        owner[c] = static_cast<std::int32_t>(n);
      }
    }
  std::vector<std::vector<std::int32_t>> cells(bridges.size());
  for (std::size_t c = 0; c < owner.size(); ++c)
    if (owner[c] >= 0) cells[static_cast<std::size_t>(owner[c])].push_back(static_cast<std::int32_t>(c));
  for (std::size_t n = 0; n < bridges.size(); ++n)
    for (double a1 : params.alpha1_deg)
      grow_bridge(m, T, bridges[n], static_cast<std::int32_t>(n), a1, params.alpha2_deg, cells[n], owner);
  for (std::size_t c = 0; c < owner.size(); ++c)
    if (owner[c] >= 0) out.volume += T.volume[c];
  return out;
}

namespace {

void validate(const BondParams& p) {
  if (!(p.volume_fraction > 0 && p.volume_fraction < 1)) throw std::invalid_argument("bond: target fraction must be in (0, 1)");
  if (!(p.tolerance > 0)) throw std::invalid_argument("bond: tolerance must be > 0");
  if (p.max_iterations < 2) throw std::invalid_argument("bond: max_iterations must be >= 2");
  if (!(p.adjacency_min > 0 && p.adjacency_min <= p.adjacency_max)) throw std::invalid_argument("bond: adjacency range invalid");
  for (double a : p.alpha1_deg)
    if (!(a > 0 && a <= 180)) throw std::invalid_argument("bond: alpha1 angles must be in (0, 180]");
  if (!(p.alpha2_deg >= 0 && p.alpha2_deg <= 180)) throw std::invalid_argument("bond: alpha2 must be in [0, 180]");
  if (p.circle_positions < 1) throw std::invalid_argument("bond: circle_positions must be >= 1");
  if (p.subdivisions < 0 || p.subdivisions > 8) throw std::invalid_argument("bond: subdivisions must be in [0, 8]");
  if (!(p.max_factor > 0.75)) throw std::invalid_argument("bond: max_factor must exceed 0.75");
}

}  // namespace

namespace {

// Both models; `mesh` is null for the solid model without a mesh (make_solid_bond).
BondResult bond_iteration(const TetMesh* mesh, const Element& element, const std::vector<Grain>& grains,
                          const std::vector<Pose>& poses, const BondParams& params, std::uint64_t seed, int threads,
                          const ProgressCallback& progress) {
  validate(params);
  if (grains.size() != poses.size()) throw std::invalid_argument("bond: one pose per grain is required");
  Progress report(progress, "bond");
  BondResult result;
  const double vbox = element.box.volume();
  // The pore space as the bond will see it: the mesh's for the paper's cells, the
  // clipped grains' exact volume for the solid.
  double grain_volume = 0;
  if (mesh) {
    for (std::size_t t = 0; t < mesh->tets.size(); ++t)
      if (mesh->grain[t] >= 0) grain_volume += mesh->volume(t);
  } else {
    grain_volume = element.grain_fraction * vbox;
  }
  const double pore_fraction = 1.0 - grain_volume / vbox;
  if (params.volume_fraction >= pore_fraction)
    throw UnreachableTarget("bond volume fraction " + fmt(params.volume_fraction, 3) +
                              " cannot be reached: the pore space is only " + fmt(pore_fraction, 3) + " of the element",
                          0.0);

  // Bridges between the grains in the box, on the uncut grains (section 3.2-3.3).
  auto t0 = Clock::now();
  std::vector<int> ids;
  std::vector<Vec3> centers;
  std::vector<TriMesh> world;
  std::vector<bool> convex;
  std::vector<double> radius;
  std::unordered_map<int, std::size_t> index_of_id;
  for (std::size_t i = 0; i < grains.size(); ++i) index_of_id[grains[i].id] = i;
  double r_bs_max = 0;
  for (const Grain& g : grains) r_bs_max = std::max(r_bs_max, g.bounding_sphere.radius);
  std::vector<int> rng_ids;  // periodic: the grain each one is an image of
  std::unordered_map<int, int> source_of;
  for (const Instance& in : bond_grains(element, grains, poses, params, r_bs_max, index_of_id)) {
    const std::size_t i = in.grain;
    ids.push_back(in.id);
    rng_ids.push_back(in.source_id);
    source_of[in.id] = in.source_id;
    Pose pose = poses[i];
    pose.translation += in.shift;
    // c_i of eq. 1: the centroid, or a point inside a bent grain (Grain::centre).
    centers.push_back(pose.apply(grains[i].center));
    world.push_back(grains[i].mesh.transformed(pose));
    convex.push_back(grains[i].convex);
    radius.push_back(grains[i].bounding_sphere.radius);
  }
  result.bridges = find_bridges(ids, centers, r_bs_max, params, seed, element.periodic ? rng_ids : std::vector<int>{});
  if (element.periodic) {
    // Only the bridges that can reach into the box (within r_bs,max of their axis,
    // plus the attachments' reach): the others only cost queries.
    const Aabb& box = element.box;
    auto reaches = [&](const Bridge& b) {
      for (int k = 0; k <= 32; ++k) {
        const Vec3 p = b.ci + (b.cj - b.ci) * (k / 32.0);
        const Vec3 q = cwise_min(cwise_max(p, box.lo), box.hi);
        if (norm(p - q) <= 1.5 * r_bs_max) return true;
      }
      return false;
    };
    result.bridges.erase(std::remove_if(result.bridges.begin(), result.bridges.end(), [&](const Bridge& b) { return !reaches(b); }),
                         result.bridges.end());
  }
  const GrainScene scene(world);
  result.queries_seconds = init_bridges(result.bridges, ids, scene, radius, params, threads);
  result.init_seconds = seconds_since(t0);

  // Section 3.8: f_1 = 0.5; f_2 = 0.75 or 0.25; then the secant method (eq. 21),
  // stopping when |V_n - V_target| < epsilon (eq. 22) or after max_iterations.
  t0 = Clock::now();
  const double target = params.volume_fraction;
  std::function<double(double)> evaluate;
  std::shared_ptr<const BondTopology> topology;
  std::shared_ptr<SolidModel> solid;
  if (params.model == BondParams::Model::Paper) {
    if (element.periodic)
      throw std::invalid_argument("bond: the paper model grows the bond through the mesh's cells, which end at the "
                                  "box; a periodic element needs the solid model");
    if (!mesh) throw std::invalid_argument("bond: the paper model grows the bond in the mesh's cells and needs the mesh");
    topology = bond_topology(*mesh);
    evaluate = [&](double f) {
      BondCells cells = evaluate_bond(*mesh, *topology, result.bridges, params, f, threads);
      result.cell_bridge = std::move(cells.cell_bridge);
      result.cells_in_several_bridges = cells.contested;
      return cells.volume / vbox;
    };
  } else {
    solid = std::make_shared<SolidModel>(element.box, ids, world, convex, centers);
    evaluate = [&](double f) { return solid->evaluate(result.bridges, params, f, threads) / vbox; };
  }
  auto step = [&](double f) {
    const double v = evaluate(f);
    result.iterations.push_back({f, v});
    report.report(std::min(1.0, static_cast<double>(result.iterations.size()) / params.max_iterations));
    return v;
  };
  auto done = [&](double v) { return std::abs(v - target) < params.tolerance; };  // eq. 22
  auto out_of_iterations = [&] { return static_cast<int>(result.iterations.size()) >= params.max_iterations; };
  const std::string lower_it = params.model == BondParams::Model::Paper
                                   ? "; fewer bridges (bond.adjacency_factor), a finer mesh or less bond growth lower it"
                                   : "; fewer bridges (bond.adjacency_factor) or smaller attachments (bond.attachment) lower it";
  double f_prev = 0.5, v_prev = step(f_prev);
  double f = v_prev < target ? 0.75 : 0.25;
  while (!done(result.iterations.back().fraction) && !out_of_iterations()) {
    const double v = step(f);
    if (done(v) || out_of_iterations()) break;
    if (v == v_prev)
      throw UnreachableTarget("bond volume fraction " + fmt(target, 3) +
                                " could not be reached: the fraction does not change with the middle radius (" + fmt(v, 4) + ")",
                            v);
    // Eq. 21, kept to middle radii between 1 % and max_factor of the end circles.
    const double f_next = std::clamp(f - (f - f_prev) / (v - v_prev) * (v - target), kMinFactor, params.max_factor);
    if (f_next == f)  // pinned at a bound: the target lies beyond what the bridges can give
      throw UnreachableTarget("bond volume fraction " + fmt(target, 3) + " could not be reached: with the middle radius at " +
                                fmt(f, 2) + " of the end circles the bond fraction is " + fmt(v, 4) +
                                (f <= kMinFactor ? lower_it : "; more bridges (bond.adjacency_factor) raise it"),
                            v);
    f_prev = f;
    v_prev = v;
    f = f_next;
  }
  if (solid) {
    solid->measure(result, threads);
    if (element.periodic) {
      // The bridges of images outside the box that add nothing in it are dropped (the
      // volume and the fraction stay those of the last evaluation).
      std::vector<std::int32_t> new_index(result.bridges.size(), -1);
      std::size_t kept = 0;
      for (std::size_t k = 0; k < result.bridges.size(); ++k) {
        if (!(result.measures[k].volume > 0)) continue;
        new_index[k] = static_cast<std::int32_t>(kept);
        result.bridges[kept] = result.bridges[k];
        result.measures[kept] = result.measures[k];
        ++kept;
      }
      result.bridges.resize(kept);
      result.measures.resize(kept);
      solid->renumber(new_index);
    }
    result.solid = solid;
  }
  // A bridge to an image outside the element names the grain it is an image of.
  for (Bridge& b : result.bridges) {
    if (index_of_id.count(b.grain_i) == 0) b.grain_i = source_of.at(b.grain_i);
    if (index_of_id.count(b.grain_j) == 0) b.grain_j = source_of.at(b.grain_j);
  }
  const BondIteration& last = result.iterations.back();
  result.converged = std::abs(last.fraction - target) < params.tolerance;
  // The cells must be those of the last factor evaluated (they are: evaluate() sets them).
  result.bond_fraction = last.fraction;
  result.bond_volume = last.fraction * vbox;
  result.cells_seconds = seconds_since(t0);
  report.report(1.0);
  return result;
}

}  // namespace

BondResult make_bond(const TetMesh& mesh, const Element& element, const std::vector<Grain>& grains,
                     const std::vector<Pose>& poses, const BondParams& params, std::uint64_t seed, int threads,
                     const ProgressCallback& progress) {
  BondResult result = bond_iteration(&mesh, element, grains, poses, params, seed, threads, progress);
  if (result.solid) label_bond_cells(result, mesh);
  return result;
}

BondResult make_solid_bond(const Element& element, const std::vector<Grain>& grains, const std::vector<Pose>& poses,
                           const BondParams& params, std::uint64_t seed, int threads, const ProgressCallback& progress) {
  if (params.model != BondParams::Model::Solid)
    throw std::invalid_argument("make_solid_bond: the bond model must be the solid model");
  return bond_iteration(nullptr, element, grains, poses, params, seed, threads, progress);
}

BondSurface solid_bond_surface(const BondResult& result, int threads) {
  if (!result.solid) throw std::invalid_argument("solid_bond_surface: the result is not of the solid model");
  return result.solid->surface(threads);
}

void label_bond_cells(BondResult& result, const TetMesh& mesh) {
  if (!result.solid) throw std::invalid_argument("label_bond_cells: the result is not of the solid model");
  result.solid->label(result, mesh);
}

BondSurface bond_surface(const TetMesh& mesh, const std::vector<std::int32_t>& cell_bridge) {
  if (cell_bridge.size() != mesh.tets.size()) throw std::invalid_argument("bond_surface: one bridge per tet is required");
  BondSurface out;
  std::unordered_map<std::int32_t, std::int32_t> remap;  // mesh point -> surface vertex
  auto vertex = [&](std::int32_t v) {
    auto [it, inserted] = remap.try_emplace(v, static_cast<std::int32_t>(out.mesh.vertices.size()));
    if (inserted) out.mesh.vertices.push_back(mesh.points[static_cast<std::size_t>(v)]);
    return it->second;
  };
  for (std::size_t t = 0; t < mesh.tets.size(); ++t) {
    if (cell_bridge[t] < 0) continue;
    for (std::size_t k = 0; k < 4; ++k) {
      const std::int32_t nb = mesh.neighbours[t][k];
      if (nb >= 0 && cell_bridge[static_cast<std::size_t>(nb)] >= 0) continue;
      std::int32_t a = mesh.tets[t][(k + 1) % 4], b = mesh.tets[t][(k + 2) % 4], c = mesh.tets[t][(k + 3) % 4];
      // Outward: the opposite corner k must lie behind the face.
      const Vec3& pa = mesh.points[static_cast<std::size_t>(a)];
      const Vec3 n = cross(mesh.points[static_cast<std::size_t>(b)] - pa, mesh.points[static_cast<std::size_t>(c)] - pa);
      if (dot(n, mesh.points[static_cast<std::size_t>(mesh.tets[t][k])] - pa) > 0) std::swap(b, c);
      out.mesh.triangles.push_back({vertex(a), vertex(b), vertex(c)});
      out.bridge.push_back(cell_bridge[t]);
      out.grain.push_back(nb >= 0 ? mesh.grain[static_cast<std::size_t>(nb)] : -1);
    }
  }
  return out;
}

}  // namespace vitrify
