// Bond bridge geometry (paper, sections 3.2-3.5): adjacency, initialisation,
// profile and surface mesh.
#include "vitrify/bridges.h"

#include <algorithm>
#include <numeric>
#include <cmath>
#include <stdexcept>
#include <string>

#include "bond/grain_scene.h"
#include "geometry/spatial_grid.h"
#include "util.h"
#include "vitrify/parallel.h"
#include "vitrify/random.h"

namespace vitrify {

std::vector<Vec2> subdivide(const std::vector<Vec2>& polygon, int rounds) {
  std::vector<Vec2> p = polygon;
  for (int r = 0; r < rounds; ++r) {
    const std::size_t n = p.size();
    std::vector<Vec2> q;
    q.reserve(2 * n - 1);
    for (std::size_t k = 0; k < n; ++k) {
      if (k == 0 || k + 1 == n) {
        q.push_back(p[k]);  // end points stay on their circles
      } else {
        // Eq. 14, existing points: 1/8, 3/4, 1/8 of (previous, self, next).
        q.push_back({p[k - 1].x / 8 + 0.75 * p[k].x + p[k + 1].x / 8, p[k - 1].y / 8 + 0.75 * p[k].y + p[k + 1].y / 8});
      }
      // Eq. 14, new points: the middle of each edge (1:1).
      if (k + 1 < n) q.push_back({0.5 * (p[k].x + p[k + 1].x), 0.5 * (p[k].y + p[k + 1].y)});
    }
    p = std::move(q);
  }
  return p;
}

std::vector<Vec2> bridge_profile(double ri, double rj, double factor, int rounds) {
  // Eq. 20 (eq. 13 for f = 1/2): r_m = f min(r_i, r_j), at the middle of the bridge.
  return subdivide({{0.0, ri}, {0.5, factor * std::min(ri, rj)}, {1.0, rj}}, rounds);
}

double profile_radius(const std::vector<Vec2>& p, double t) {
  auto it = std::upper_bound(p.begin(), p.end(), t, [](double x, const Vec2& q) { return x < q.x; });
  if (it == p.begin()) return p.front().y;
  if (it == p.end()) return p.back().y;
  const Vec2& r = *it;
  const Vec2& l = *(it - 1);
  return l.y + (r.y - l.y) / (r.x - l.x) * (t - l.x);  // eq. 19
}

double bridge_neck_radius(const Bridge& b) {
  double t0, t1, d;
  bridge_coordinates(b, b.xi, t0, d);
  bridge_coordinates(b, b.xj, t1, d);
  double r = std::min(profile_radius(b.profile, t0), profile_radius(b.profile, t1));
  for (const Vec2& q : b.profile)
    if (q.x > t0 && q.x < t1) r = std::min(r, q.y);
  return r;
}

void bridge_coordinates(const Bridge& b, const Vec3& p, double& t, double& d) {
  const Vec3 axis = b.circle_j - b.circle_i;
  const double len2 = norm2(axis);
  const Vec3 r = p - b.circle_i;
  t = dot(r, axis) / len2;                                  // eq. 17
  d = std::sqrt(std::max(0.0, norm2(r) - t * t * len2));    // eq. 18
}

TriMesh bridge_surface(const Bridge& b, int rotations) {
  if (rotations < 3) throw std::invalid_argument("bridge_surface: need at least 3 rotations");
  TriMesh m;
  const Vec3 a = normalized(b.circle_j - b.circle_i);
  const Vec3 w = cross(a, b.normal);
  const std::size_t np = b.profile.size();
  for (int r = 0; r < rotations; ++r) {
    // Eqs. 15-16: rotation by phi_r = 2 pi r / N_r about the axis.
    const double phi = 2.0 * kPi * r / rotations;
    const Vec3 radial = b.normal * std::cos(phi) + w * std::sin(phi);
    for (const Vec2& p : b.profile) m.vertices.push_back(b.circle_i + (b.circle_j - b.circle_i) * p.x + radial * p.y);
  }
  for (int r = 0; r < rotations; ++r) {
    const auto r0 = static_cast<std::int32_t>(r * np), r1 = static_cast<std::int32_t>(((r + 1) % rotations) * np);
    for (std::int32_t k = 0; k + 1 < static_cast<std::int32_t>(np); ++k) {
      m.triangles.push_back({r0 + k, r1 + k, r1 + k + 1});
      m.triangles.push_back({r0 + k, r1 + k + 1, r0 + k + 1});
    }
  }
  return m;
}

std::vector<Bridge> find_bridges(const std::vector<int>& ids, const std::vector<Vec3>& centers, double r_bs_max,
                                 const BondParams& params, std::uint64_t seed, const std::vector<int>& rng_ids) {
  if (ids.size() != centers.size()) throw std::invalid_argument("find_bridges: one centre per grain");
  if (!rng_ids.empty() && rng_ids.size() != ids.size()) throw std::invalid_argument("find_bridges: one rng id per grain");
  const double reach = params.adjacency_max * r_bs_max;
  SpatialGrid grid(reach);
  for (std::size_t k = 0; k < centers.size(); ++k) grid.insert(static_cast<int>(k), centers[k]);
  std::vector<Bridge> out;
  for (std::size_t a = 0; a < centers.size(); ++a) {
    grid.all_neighbours(centers[a], [&](int bb) {
      const auto b = static_cast<std::size_t>(bb);
      if (ids[b] <= ids[a]) return true;  // each pair once, from its lower id
      // Eq. 1: adjacent if d_ij < R r_bs,max, with R drawn per pair from the seed.
      const int ra = rng_ids.empty() ? ids[a] : rng_ids[a], rb = rng_ids.empty() ? ids[b] : rng_ids[b];
      Rng rng(seed, Stream::Bond, static_cast<std::uint64_t>(std::min(ra, rb)), static_cast<std::uint64_t>(std::max(ra, rb)));
      const double R = rng.uniform(params.adjacency_min, params.adjacency_max);
      if (distance(centers[a], centers[b]) < R * r_bs_max) {
        Bridge br;
        br.grain_i = ids[a];
        br.grain_j = ids[b];
        br.adjacency_factor = R;
        br.ci = centers[a];
        br.cj = centers[b];
        out.push_back(br);
      }
      return true;
    });
  }
  std::sort(out.begin(), out.end(), [](const Bridge& x, const Bridge& y) {
    return x.grain_i != y.grain_i ? x.grain_i < y.grain_i : x.grain_j < y.grain_j;
  });
  return out;
}

namespace {

// Whether the point at parameter s of the axis lies inside the grain whose crossings
// (along the same axis, from its own centre, which is inside it) are given: inside
// until the first leaving crossing, then per the last crossing before s. Robust to
// crossings listed twice at an edge, unlike a parity count.
bool inside_at(const std::vector<AxisCrossing>& crossings, double s) {
  bool inside = true;
  for (const AxisCrossing& c : crossings) {
    if (c.s > s) break;
    inside = !c.leaving;
  }
  return inside;
}

// Eqs. 3-4 for grains that may be non-convex: along the axis from c_i to c_j, the
// point x_i where it leaves grain i for the last time before it enters grain j at
// x_j, i.e. the first leaving crossing of i directly followed by an entering one
// of j. For convex grains that is the only exit of each grain; for a grain the axis
// leaves into a dent and re-enters, it skips the dent (paper, Fig. 12). `cross_i`
// and `cross_j` are both along c_i -> c_j. False if there is no such pair.
bool axis_gap(const std::vector<AxisCrossing>& cross_i, const std::vector<AxisCrossing>& cross_j, AxisCrossing& xi,
              AxisCrossing& xj) {
  std::size_t a = 0, b = 0;
  const AxisCrossing* last_i_leaving = nullptr;  // the latest event so far, if it is an exit of grain i
  while (a < cross_i.size() || b < cross_j.size()) {
    const bool take_i = b == cross_j.size() || (a < cross_i.size() && cross_i[a].s <= cross_j[b].s);
    if (take_i) {
      const AxisCrossing& c = cross_i[a++];
      last_i_leaving = c.leaving ? &c : nullptr;
    } else {
      const AxisCrossing& c = cross_j[b++];
      if (!c.leaving && last_i_leaving) {
        xi = *last_i_leaving;
        xj = c;
        return true;
      }
      last_i_leaving = nullptr;
    }
  }
  return false;
}

// Eq. 5 and the radius search: circle centers c_c = c + (c / n_c)(x - c) for
// c = 0 .. n_c - 1 between the grain centre and the axis exit; the position whose
// largest admissible circle (eqs. 6-12) is largest gives the end circle. Positions
// in a dent of a non-convex grain, outside it, are skipped: a circle there would
// measure the pore. `s_exit` is the exit's parameter along the grain's own
// crossings (from its centre).
void end_circle(const GrainScene& scene, std::size_t k, const Vec3& centre, const Vec3& exit, double s_exit,
                const std::vector<AxisCrossing>& own, const Vec3& normal, double r_max, int positions, bool plain,
                Vec3& circle, double& radius) {
  radius = -1.0;
  for (int c = 0; c < positions; ++c) {
    const double frac = static_cast<double>(c) / positions;
    if (!inside_at(own, frac * s_exit)) continue;
    const Vec3 p = centre + (exit - centre) * frac;
    const double r = plain ? circle_clearance_plain(scene.grain(k), p, normal, r_max)
                               : scene.circle_clearance(k, p, normal, r_max);
    if (r > radius) {
      radius = r;
      circle = p;
    }
  }
}

}  // namespace

double init_bridges(std::vector<Bridge>& bridges, const std::vector<int>& ids, const GrainScene& scene,
                    const std::vector<double>& bounding_radius, const BondParams& params, int threads) {
  std::vector<std::size_t> index_of;  // grain id -> scene geometry
  for (std::size_t k = 0; k < ids.size(); ++k) {
    if (static_cast<std::size_t>(ids[k]) >= index_of.size()) index_of.resize(static_cast<std::size_t>(ids[k]) + 1, SIZE_MAX);
    index_of[static_cast<std::size_t>(ids[k])] = k;
  }
  auto plain_for = [&](std::size_t k) {
    return params.queries == BondParams::Queries::Plain ||
           (params.queries == BondParams::Queries::Auto && scene.grain(k).num_triangles() < kEmbreeMinTriangles);
  };
  std::vector<double> query_time(bridges.size(), 0.0);
  parallel_for(bridges.size(), threads, [&](std::size_t n) {
    Bridge& b = bridges[n];
    const std::size_t ki = index_of.at(static_cast<std::size_t>(b.grain_i));
    const std::size_t kj = index_of.at(static_cast<std::size_t>(b.grain_j));
    const auto q0 = Clock::now();
    // Eq. 2: the axis from c_i to c_j; eqs. 3-4: where it leaves each grain, the
    // crossings of both grains along the axis (axis_gap).
    auto crossings = [&](std::size_t k, const Vec3& p, const Vec3& q) {
      return plain_for(k) ? axis_crossings_plain(scene.grain(k), p, q) : scene.axis_crossings(k, p, q);
    };
    const std::vector<AxisCrossing> from_i = crossings(ki, b.ci, b.cj), from_j = crossings(kj, b.cj, b.ci);
    std::vector<AxisCrossing> j_along_i = from_j;  // grain j's crossings seen from c_i
    for (AxisCrossing& c : j_along_i) {
      c.s = 1.0 - c.s;
      c.leaving = !c.leaving;  // leaving j toward c_i is entering it from c_i
    }
    std::reverse(j_along_i.begin(), j_along_i.end());
    AxisCrossing hi, hj;
    if (!axis_gap(from_i, j_along_i, hi, hj))
      throw std::runtime_error("bond: the axis between grains " + std::to_string(b.grain_i) + " and " +
                               std::to_string(b.grain_j) + " does not pass from one grain into the other");
    b.xi = hi.point;
    b.xj = hj.point;
    auto face_normal = [&](std::size_t k, std::int32_t tri) {
      const TriMesh& g = scene.grain(k);
      const Triangle& t = g.triangles[static_cast<std::size_t>(tri)];
      const Vec3& a = g.vertices[static_cast<std::size_t>(t[0])];
      return normalized(cross(g.vertices[static_cast<std::size_t>(t[1])] - a, g.vertices[static_cast<std::size_t>(t[2])] - a));
    };
    b.ni = face_normal(ki, hi.triangle);
    b.nj = face_normal(kj, hj.triangle);
    const Vec3 axis = normalized(b.cj - b.ci);  // the circles' plane normal (eq. 6)
    Vec3 u, w;
    orthonormal_basis(axis, u, w);
    b.normal = u;
    end_circle(scene, ki, b.ci, b.xi, hi.s, from_i, axis, bounding_radius[ki], params.circle_positions, plain_for(ki),
               b.circle_i, b.ri);
    end_circle(scene, kj, b.cj, b.xj, 1.0 - hj.s, from_j, axis, bounding_radius[kj], params.circle_positions,
               plain_for(kj), b.circle_j, b.rj);
    query_time[n] = seconds_since(q0);
    if (params.skip_occluded) {
      // The axis and eight lines on the neck cylinder (radius r_m of eq. 13) from
      // x_i to x_j must not cross a third grain.
      const double rm = 0.5 * std::min(b.ri, b.rj);
      bool blocked = scene.segment_blocked(ki, kj, b.xi, b.xj);
      for (int k = 0; k < 8 && !blocked; ++k) {
        const double phi = 2.0 * kPi * k / 8;
        const Vec3 off = (u * std::cos(phi) + w * std::sin(phi)) * rm;
        blocked = scene.segment_blocked(ki, kj, b.xi + off, b.xj + off);
      }
      if (blocked) b.grain_j = -1;  // removed below
    }
    if (params.skip_unspannable && b.grain_j >= 0) {
      b.profile = bridge_profile(b.ri, b.rj, 0.5, params.subdivisions);
      double t, d, rho_i, rho_j;
      bridge_coordinates(b, b.xi, t, d);
      rho_i = profile_radius(b.profile, t);
      bridge_coordinates(b, b.xj, t, d);
      rho_j = profile_radius(b.profile, t);
      if (distance(b.xi, b.xj) >= kCatenoidSpanLimit * std::min(rho_i, rho_j)) b.grain_j = -1;
    }
  });
  bridges.erase(std::remove_if(bridges.begin(), bridges.end(), [](const Bridge& b) { return b.grain_j < 0; }),
                bridges.end());
  return std::accumulate(query_time.begin(), query_time.end(), 0.0);
}

}  // namespace vitrify
