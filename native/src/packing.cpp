#include "vitrify/packing.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <unordered_map>

#include "vitrify/clip.h"
#include "vitrify/collision.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string fmt(double x, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// Uniform hash grid over bounding-sphere centres. With cells no smaller than the
// largest interaction distance (2 r_max + gap), every grain a placement can touch
// lies in the 27 cells around it, so a collision query costs O(1) on average and a
// sweep over all grains O(n).
class SpatialGrid {
 public:
  explicit SpatialGrid(double cell) : inv_(1.0 / cell) {}
  void insert(int id, const Vec3& p) { cells_[key(p)].push_back(id); }
  void move(int id, const Vec3& from, const Vec3& to) {
    const auto a = key(from), b = key(to);
    if (a == b) return;
    auto& v = cells_[a];
    v.erase(std::find(v.begin(), v.end(), id));
    cells_[b].push_back(id);
  }
  template <class Fn>
  bool all_neighbours(const Vec3& p, Fn&& fn) const {  // stops when fn returns false
    const long long cx = coord(p.x), cy = coord(p.y), cz = coord(p.z);
    for (long long dz = -1; dz <= 1; ++dz)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dx = -1; dx <= 1; ++dx) {
          auto it = cells_.find(pack(cx + dx, cy + dy, cz + dz));
          if (it == cells_.end()) continue;
          for (int id : it->second)
            if (!fn(id)) return false;
        }
    return true;
  }

 private:
  long long coord(double x) const { return static_cast<long long>(std::floor(x * inv_)); }
  static long long pack(long long x, long long y, long long z) {
    return ((x + (1 << 20)) << 42) | ((y + (1 << 20)) << 21) | (z + (1 << 20));
  }
  long long key(const Vec3& p) const { return pack(coord(p.x), coord(p.y), coord(p.z)); }
  double inv_;
  std::unordered_map<long long, std::vector<int>> cells_;
};

// Unit vector within `max_angle` of n.
Vec3 tilted(const Vec3& n, double max_angle, Rng& rng) {
  const double cos_a = 1.0 - rng.uniform() * (1.0 - std::cos(max_angle));
  const double sin_a = std::sqrt(std::max(0.0, 1.0 - cos_a * cos_a));
  const double phi = rng.uniform(0.0, 2.0 * kPi);
  const Vec3 h = std::abs(n.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  const Vec3 u = normalized(cross(n, h)), w = cross(n, u);
  return n * cos_a + (u * std::cos(phi) + w * std::sin(phi)) * sin_a;
}

// The mutable state of an arrangement: poses plus the cached world-space data the
// collision queries need.
class Arrangement {
 public:
  Arrangement(const std::vector<Grain>& grains, const PackingParams& params)
      : grains_(grains), params_(params), grid_(2.0 * max_radius(grains) + params.min_gap) {
    const std::size_t n = grains.size();
    poses_.resize(n);
    world_.resize(n);
    centre_.resize(n);
    inside_.assign(n, 0.0);
  }

  static double max_radius(const std::vector<Grain>& grains) {
    double r = 0;
    for (const Grain& g : grains) r = std::max(r, g.bounding_sphere.radius);
    return r;
  }

  void place(std::size_t i, const Pose& pose) {
    poses_[i] = pose;
    transform(i, pose, world_[i]);
    centre_[i] = pose.apply(grains_[i].bounding_sphere.center);
    grid_.insert(static_cast<int>(i), centre_[i]);
    inside_[i] = volume_in_box(i, world_[i], centre_[i]);
  }

  void transform(std::size_t i, const Pose& pose, std::vector<Vec3>& out) const {
    const auto& local = grains_[i].mesh.vertices;
    out.resize(local.size());
    for (std::size_t k = 0; k < local.size(); ++k) out[k] = pose.apply(local[k]);
  }

  // Volume of grain i (world vertices, bounding-sphere centre c) inside the box.
  double volume_in_box(std::size_t i, const std::vector<Vec3>& world, const Vec3& c) const {
    const Aabb& box = params_.box;
    const double r = grains_[i].bounding_sphere.radius;
    // Fast paths: bounding sphere wholly inside, or wholly outside, the box.
    if (c.x - r >= box.lo.x && c.y - r >= box.lo.y && c.z - r >= box.lo.z && c.x + r <= box.hi.x &&
        c.y + r <= box.hi.y && c.z + r <= box.hi.z)
      return grains_[i].volume;
    const Vec3 q = cwise_max(box.lo, cwise_min(c, box.hi));
    if (norm2(q - c) >= r * r) return 0.0;
    TriMesh m;
    m.vertices = world;
    m.triangles = grains_[i].mesh.triangles;
    return volume_inside_box(m, box);
  }

  // True if grain i at the candidate (world vertices, sphere centre) keeps at least
  // min_gap to every other grain. Exact for convex grains (GJK).
  bool placement_free(std::size_t i, const std::vector<Vec3>& world, const Vec3& c) const {
    const double ri = grains_[i].bounding_sphere.radius, gap = params_.min_gap;
    return grid_.all_neighbours(c, [&](int j) {
      if (static_cast<std::size_t>(j) == i) return true;
      const double rr = ri + grains_[static_cast<std::size_t>(j)].bounding_sphere.radius + gap;
      if (norm2(c - centre_[static_cast<std::size_t>(j)]) >= rr * rr) return true;
      const auto& wj = world_[static_cast<std::size_t>(j)];
      return separated_by(world.data(), world.size(), wj.data(), wj.size(), gap);
    });
  }

  struct Candidate {
    Pose pose;
    std::vector<Vec3> world;
    Vec3 centre;
  };

  void make_candidate(std::size_t i, const Pose& pose, Candidate& c) const {
    c.pose = pose;
    transform(i, pose, c.world);
    c.centre = pose.apply(grains_[i].bounding_sphere.center);
  }

  double candidate_volume(std::size_t i, const Candidate& c) const { return volume_in_box(i, c.world, c.centre); }

  void commit(std::size_t i, Candidate& c, double volume_inside) {
    grid_.move(static_cast<int>(i), centre_[i], c.centre);
    poses_[i] = c.pose;
    std::swap(world_[i], c.world);
    centre_[i] = c.centre;
    inside_[i] = volume_inside;
  }

  double total_inside() const { return std::accumulate(inside_.begin(), inside_.end(), 0.0); }
  double inside(std::size_t i) const { return inside_[i]; }
  const Pose& pose(std::size_t i) const { return poses_[i]; }
  const std::vector<Vec3>& world(std::size_t i) const { return world_[i]; }
  const std::vector<Pose>& poses() const { return poses_; }
  std::size_t size() const { return poses_.size(); }

 private:
  const std::vector<Grain>& grains_;
  const PackingParams& params_;
  SpatialGrid grid_;
  std::vector<Pose> poses_;
  std::vector<std::vector<Vec3>> world_;
  std::vector<Vec3> centre_;
  std::vector<double> inside_;
};

void validate(const std::vector<Grain>& grains, const PackingParams& p) {
  if (grains.empty()) throw std::invalid_argument("packing: no grains");
  const Vec3 s = p.box.size();
  if (!(s.x > 0 && s.y > 0 && s.z > 0)) throw std::invalid_argument("packing: box must have positive size");
  if (!(p.target_fraction > 0 && p.target_fraction < 1))
    throw std::invalid_argument("packing: target fraction must be in (0, 1)");
  if (!(p.min_gap > 0)) throw std::invalid_argument("packing: min_gap must be > 0");
  if (p.plane_axis < 0 || p.plane_axis > 2) throw std::invalid_argument("packing: plane_axis must be 0, 1 or 2");
  if (p.relax_sweeps < 0) throw std::invalid_argument("packing: relax_sweeps must be >= 0");
  if (p.max_compaction_sweeps < 1) throw std::invalid_argument("packing: max_compaction_sweeps must be >= 1");
}

}  // namespace

std::vector<Vec3> hcp_sites_in(const Aabb& region, double radius) {
  if (!(radius > 0)) throw std::invalid_argument("hcp: radius must be > 0");
  const double a = 2.0 * radius;
  const double dy = a * std::sqrt(3.0) / 2.0, dz = a * std::sqrt(2.0 / 3.0);
  const Vec3 o = region.lo;
  const Vec3 s = region.size();
  const long long nk = static_cast<long long>(std::ceil(s.z / dz)) + 1;
  const long long nj = static_cast<long long>(std::ceil(s.y / dy)) + 2;
  const long long ni = static_cast<long long>(std::ceil(s.x / a)) + 2;
  std::vector<Vec3> out;
  for (long long k = 0; k <= nk; ++k) {
    // ABAB stacking: B layers sit over the triangle centres of A.
    const double bx = (k % 2) ? a / 2.0 : 0.0, by = (k % 2) ? a / (2.0 * std::sqrt(3.0)) : 0.0;
    for (long long j = -1; j <= nj; ++j) {
      const double rowx = (j % 2 != 0) ? a / 2.0 : 0.0;
      for (long long i = -1; i <= ni; ++i) {
        const Vec3 p{o.x + static_cast<double>(i) * a + rowx + bx, o.y + static_cast<double>(j) * dy + by,
                     o.z + static_cast<double>(k) * dz};
        if (region.contains(p)) out.push_back(p);
      }
    }
  }
  return out;
}

std::vector<Vec3> hcp_sites(int count, double radius, const Vec3& extent) {
  if (count < 1) throw std::invalid_argument("hcp: count must be >= 1");
  if (!(extent.x > 0 && extent.y > 0 && extent.z > 0)) throw std::invalid_argument("hcp: extent must be positive");
  auto metric = [&](const Vec3& p) {
    return std::max({std::abs(p.x) / extent.x, std::abs(p.y) / extent.y, std::abs(p.z) / extent.z});
  };
  // Grow a region around the origin until it holds `count` sites, plus one shell so
  // that the `count` nearest in the metric are certainly inside.
  const double emin = std::min({extent.x, extent.y, extent.z});
  double lambda = 2.0 * radius / emin;
  std::vector<Vec3> sites;
  for (;;) {
    const Vec3 h = extent * (lambda + 4.0 * radius / emin);
    sites = hcp_sites_in({-h, h}, radius);
    std::size_t within = 0;
    for (const Vec3& p : sites) within += metric(p) <= lambda;
    if (within >= static_cast<std::size_t>(count)) break;
    lambda *= 1.5;
  }
  // hcp_sites_in puts a site at the region's corner; shift the lattice so a site is
  // at the origin, then order by the metric with deterministic tie-breaks.
  Vec3 nearest = sites.front();
  for (const Vec3& p : sites)
    if (norm2(p) < norm2(nearest)) nearest = p;
  for (Vec3& p : sites) p -= nearest;
  std::sort(sites.begin(), sites.end(), [&](const Vec3& p, const Vec3& q) {
    const double mp = metric(p), mq = metric(q);
    if (std::abs(mp - mq) > 1e-9 * std::max(mp, mq)) return mp < mq;
    const double np = norm2(p), nq = norm2(q);
    if (std::abs(np - nq) > 1e-9 * std::max(np, nq)) return np < nq;
    if (p.z != q.z) return p.z < q.z;
    if (p.y != q.y) return p.y < q.y;
    return p.x < q.x;
  });
  sites.resize(static_cast<std::size_t>(count));
  Vec3 c{};
  for (const Vec3& p : sites) c += p;
  c /= static_cast<double>(count);
  for (Vec3& p : sites) p -= c;
  return sites;
}

double box_fraction(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box) {
  double v = 0;
  for (std::size_t i = 0; i < grains.size(); ++i) v += volume_inside_box(grains[i].mesh.transformed(poses[i]), box);
  return v / box.volume();
}

std::array<double, 8> octant_fractions(const std::vector<Grain>& grains, const std::vector<Pose>& poses,
                                       const Aabb& box) {
  std::array<double, 8> f{};
  const Vec3 c = box.center();
  for (int o = 0; o < 8; ++o) {
    const Aabb oct{{o & 1 ? c.x : box.lo.x, o & 2 ? c.y : box.lo.y, o & 4 ? c.z : box.lo.z},
                   {o & 1 ? box.hi.x : c.x, o & 2 ? box.hi.y : c.y, o & 4 ? box.hi.z : c.z}};
    f[static_cast<std::size_t>(o)] = box_fraction(grains, poses, oct);
  }
  return f;
}

Packing pack_grains(const std::vector<Grain>& grains, const PackingParams& params, std::uint64_t seed,
                    const ProgressCallback& progress) {
  validate(grains, params);
  const std::size_t n = grains.size();
  const Aabb& box = params.box;
  const double vbox = box.volume();
  const double target = params.target_fraction;
  const double tol = params.fraction_tolerance;
  const double gap = params.min_gap;
  Packing result;
  PackingStats& st = result.stats;
  Progress report(progress, "packing");

  double total_volume = 0, mean_size = 0;
  for (const Grain& g : grains) { total_volume += g.volume; mean_size += g.size; }
  mean_size /= static_cast<double>(n);
  if (total_volume < target * vbox)
    throw UnreachableFraction("grain volume fraction " + fmt(target, 3) + " cannot be reached: all " +
                                  std::to_string(n) + " grains together fill only " +
                                  fmt(total_volume / vbox, 3) + " of the box",
                              total_volume / vbox);

  // --- 1. Initial arrangement: HCP of spheres of the largest bounding radius
  // (plus half the gap, so neighbouring grains start at least `gap` apart), with
  // random orientations; grain centred on its site by its bounding sphere.
  auto t0 = Clock::now();
  st.lattice_radius = Arrangement::max_radius(grains) + 0.5 * gap;
  const std::vector<Vec3> sites = hcp_sites(static_cast<int>(n), st.lattice_radius, box.size());
  const Vec3 centre = box.center();
  std::vector<Mat3> orientation(n);
  for (std::size_t i = 0; i < n; ++i) orientation[i] = Rng(seed, Stream::Packing, i).rotation();
  auto lattice_pose = [&](std::size_t i, double scale) {
    Pose p;
    p.rotation = orientation[i];
    p.translation = centre + sites[i] * scale - p.rotation * grains[i].bounding_sphere.center;
    return p;
  };
  auto lattice_fraction = [&](double scale) {
    double v = 0;
    for (std::size_t i = 0; i < n; ++i) v += volume_inside_box(grains[i].mesh.transformed(lattice_pose(i, scale)), box);
    return v / vbox;
  };
  st.initial_fraction = lattice_fraction(1.0);

  // --- 2a. Too dense: scale the lattice (equivalently, increase the sphere radius)
  // until the fraction is met; bisection on the continuous function f(scale).
  if (st.initial_fraction > target + tol) {
    double lo = 1.0, hi = 2.0;
    while (lattice_fraction(hi) > target) {
      hi *= 2.0;
      if (hi > 1e6)
        throw UnreachableFraction("grain volume fraction " + fmt(target, 3) +
                                      " cannot be reached: the grains nearest the box centre alone exceed it",
                                  lattice_fraction(hi));
    }
    for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; ++it) {
      const double mid = 0.5 * (lo + hi);
      const double f = lattice_fraction(mid);
      if (std::abs(f - target) <= 0.1 * tol) { lo = hi = mid; break; }
      (f > target ? lo : hi) = mid;
    }
    st.lattice_scale = 0.5 * (lo + hi);
  }
  Arrangement arr(grains, params);
  for (std::size_t i = 0; i < n; ++i) arr.place(i, lattice_pose(i, st.lattice_scale));
  double fraction = arr.total_inside() / vbox;
  st.lattice_seconds = seconds_since(t0);

  // --- 2b. Too sparse: compaction. Each sweep visits grains nearest the target first
  // (they make room for the ones behind) and tries a translation toward the centre
  // point or the plane, combined with a small random rotation; a blocked move is
  // retried shorter and tilted up to 60 degrees off the direct line. Step lengths
  // adapt per grain and scale with the distance to the target, so the number of
  // sweeps does not grow with the grain count. The sweep that reaches the target is
  // cut short by bisecting the last move, which meets the fraction to `tol`.
  t0 = Clock::now();
  if (fraction < target - tol) {
    const int axis = params.plane_axis;
    auto offset_to_target = [&](std::size_t i) {
      const Vec3 d = centre - arr.pose(i).translation;  // translation = centroid (local origin)
      if (params.toward == CompactionTarget::Center) return d;
      Vec3 only{};
      only[static_cast<std::size_t>(axis)] = d[static_cast<std::size_t>(axis)];
      return only;
    };
    // Step lengths: halved on a blocked move, grown by half on success. The floor
    // matters most: much below 2 % of the grain size grains creep in tiny steps and
    // the packing densifies slowly and jams early; much above, the last gaps cannot
    // be closed (measured in docs/packing.md).
    std::vector<double> step(n, 0.25 * mean_size);
    const double min_step = 0.02 * mean_size;
    Arrangement::Candidate cand;
    std::vector<double> history;  // fraction after each sweep
    const double f0 = fraction;
    bool reached = false;
    std::vector<std::size_t> order(n);
    for (int sweep = 0; sweep < params.max_compaction_sweeps && !reached; ++sweep) {
      ++st.compaction_sweeps;
      std::vector<double> dist(n);
      for (std::size_t i = 0; i < n; ++i) dist[i] = norm(offset_to_target(i));
      std::iota(order.begin(), order.end(), std::size_t{0});
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return dist[a] < dist[b]; });
      for (std::size_t i : order) {
        const Vec3 off = offset_to_target(i);
        const double d = norm(off);
        if (d < min_step) continue;
        Rng rng(seed, Stream::Compaction, static_cast<std::uint64_t>(sweep), i);
        const Vec3 u = off / d;
        const double r_bs = grains[i].bounding_sphere.radius;
        for (int attempt = 0; attempt < 4; ++attempt) {
          // Attempt 0 goes straight for the target; 1-2 slide sideways (up to 90
          // degrees off the line, never away from the target); 3 only rotates.
          const double s = attempt == 3 ? 0.0 : std::min(step[i], d);
          const Vec3 dir = attempt == 0 ? u : tilted(u, kPi / 2.0, rng);
          const Vec3 move = dir * s;
          const Vec3 axis_r = rng.unit_vector();
          const double max_angle = attempt == 3 ? 0.25 : std::min(std::max(s, 0.1 * mean_size) / r_bs, 0.25);
          const double angle = params.rotations ? rng.uniform(-1.0, 1.0) * max_angle : 0.0;
          if (attempt == 3 && angle == 0.0) break;
          auto pose_at = [&](double lambda) {
            Pose p = arr.pose(i);
            p.rotation = rotation_about_axis(axis_r, angle * lambda) * p.rotation;
            p.translation = p.translation + move * lambda;
            return p;
          };
          ++st.compaction_moves_tried;
          arr.make_candidate(i, pose_at(1.0), cand);
          if (!arr.placement_free(i, cand.world, cand.centre)) {
            step[i] = std::max(0.5 * step[i], min_step);
            continue;
          }
          double vin = arr.candidate_volume(i, cand);
          double f_new = fraction + (vin - arr.inside(i)) / vbox;
          if (f_new > target + tol) {
            // Overshoot: bisect the move so the fraction lands on the target.
            double lo = 0.0, hi = 1.0;
            for (int it = 0; it < 100; ++it) {
              const double mid = 0.5 * (lo + hi);
              arr.make_candidate(i, pose_at(mid), cand);
              vin = arr.candidate_volume(i, cand);
              f_new = fraction + (vin - arr.inside(i)) / vbox;
              if (std::abs(f_new - target) <= tol) break;
              (f_new < target ? lo : hi) = mid;
            }
            if (std::abs(f_new - target) > tol || !arr.placement_free(i, cand.world, cand.centre)) continue;
          }
          arr.commit(i, cand, vin);
          fraction = f_new;
          ++st.compaction_moves_accepted;
          step[i] = std::min(1.5 * step[i], std::max(0.5 * mean_size, 0.25 * d));
          break;
        }
        if (fraction >= target - tol) { reached = true; break; }
      }
      report.report(std::clamp((fraction - f0) / (target - f0), 0.0, 1.0) * (params.relax ? 0.7 : 1.0));
      history.push_back(fraction);
      // Jammed: at the rate of the last 50 sweeps the target would not be reached
      // within the sweeps left (or there is no progress at all).
      constexpr std::size_t kWindow = 50;
      if (!reached && history.size() > kWindow) {
        const double rate = (fraction - history[history.size() - 1 - kWindow]) / kWindow;
        const double left = params.max_compaction_sweeps - sweep - 1.0;
        if (!(rate > 0) || (target - fraction) / rate > left) break;
      }
    }
    if (!reached)
      throw UnreachableFraction("grain volume fraction " + fmt(target, 3) + " could not be reached: compaction " +
                                    "jammed at " + fmt(fraction, 4) + " after " +
                                    std::to_string(st.compaction_sweeps) + " sweeps",
                                fraction);
  }
  st.compaction_seconds = seconds_since(t0);
  st.octants_before_relax = octant_fractions(grains, arr.poses(), box);

  // --- 3. Relaxation: random translations, or a rotation followed by a translation,
  // of the grains wholly inside the box; grains cut by a box plane stay fixed. Moves
  // must keep the grain at least `gap` inside the box, so the fraction is unchanged.
  t0 = Clock::now();
  if (params.relax && params.relax_sweeps > 0) {
    const Aabb inner{box.lo + Vec3{gap, gap, gap}, box.hi - Vec3{gap, gap, gap}};
    auto inside_inner = [&](const std::vector<Vec3>& w) {
      for (const Vec3& p : w)
        if (!inner.contains(p)) return false;
      return true;
    };
    std::vector<std::size_t> movable;
    for (std::size_t i = 0; i < n; ++i)
      if (inside_inner(arr.world(i))) movable.push_back(i);
    st.relaxed_grains = static_cast<int>(movable.size());
    std::vector<double> step(n, 0.25 * mean_size);
    const double min_step = 1e-3 * mean_size, max_step = 0.5 * mean_size;
    Arrangement::Candidate cand;
    for (int sweep = 0; sweep < params.relax_sweeps; ++sweep) {
      ++st.relax_sweeps;
      for (std::size_t i : movable) {
        Rng rng(seed, Stream::Relaxation, static_cast<std::uint64_t>(sweep), i);
        Pose p = arr.pose(i);
        if (params.rotations && rng.bernoulli(0.5)) {
          const double angle = rng.uniform(-1.0, 1.0) * std::min(step[i] / grains[i].bounding_sphere.radius, 0.25);
          p.rotation = rotation_about_axis(rng.unit_vector(), angle) * p.rotation;
        }
        p.translation += rng.unit_vector() * (step[i] * rng.uniform());
        ++st.relax_moves_tried;
        arr.make_candidate(i, p, cand);
        if (inside_inner(cand.world) && arr.placement_free(i, cand.world, cand.centre)) {
          arr.commit(i, cand, grains[i].volume);
          ++st.relax_moves_accepted;
          step[i] = std::min(1.2 * step[i], max_step);
        } else {
          step[i] = std::max(0.6 * step[i], min_step);
        }
      }
      report.report(0.7 + 0.3 * (sweep + 1.0) / params.relax_sweeps);
    }
  }
  st.relaxation_seconds = seconds_since(t0);
  st.octants = octant_fractions(grains, arr.poses(), box);
  st.fraction = arr.total_inside() / vbox;
  result.poses = arr.poses();
  report.report(1.0);
  return result;
}

}  // namespace vitrify
