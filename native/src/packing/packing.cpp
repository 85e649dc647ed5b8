// Stage 2: scaling or compaction to the prescribed grain fraction, then relaxation
// (paper, section 2). The lattice is in lattice.cpp, the arrangement's state and
// constraint checks in arrangement.cpp.
#include "vitrify/packing.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "packing/arrangement.h"
#include "packing/lattice.h"
#include "packing/monte_carlo.h"
#include "util.h"
#include "vitrify/geometry/clip.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

void validate(const std::vector<Grain>& grains, const PackingParams& p) {
  if (grains.empty()) throw std::invalid_argument("packing: no grains");
  const Vec3 s = p.box.size();
  if (!(s.x > 0 && s.y > 0 && s.z > 0)) throw std::invalid_argument("packing: box must have positive size");
  if (!(p.volume_fraction > 0 && p.volume_fraction < 1))
    throw std::invalid_argument("packing: target fraction must be in (0, 1)");
  if (!(p.min_gap > 0)) throw std::invalid_argument("packing: min_gap must be > 0");
  if (p.plane_axis < 0 || p.plane_axis > 2) throw std::invalid_argument("packing: plane_axis must be 0, 1 or 2");
  if (p.relax_sweeps < 0) throw std::invalid_argument("packing: relax_sweeps must be >= 0");
  if (p.max_sweeps < 1) throw std::invalid_argument("packing: max_sweeps must be >= 1");
  if (!(p.stickiness >= 0) || !(p.contact_range >= 0))
    throw std::invalid_argument("packing: stickiness and contact_range must be >= 0");
  if ((p.stickiness > 0 || p.contacts_by_removal) && p.method != PackingMethod::MonteCarlo)
    throw std::invalid_argument("packing: stickiness and contacts by removal need the Monte Carlo method");
  if (p.contacts_by_removal && p.periodic)
    throw std::invalid_argument("packing: contacts by removal need a cell larger than the box, not a periodic one");
}

std::vector<TriMesh> posed_meshes(const std::vector<Grain>& grains, const std::vector<Pose>& poses) {
  std::vector<TriMesh> out;
  out.reserve(grains.size());
  for (std::size_t i = 0; i < grains.size(); ++i) out.push_back(grains[i].mesh.transformed(poses[i]));
  return out;
}

double fraction_in(const std::vector<TriMesh>& world, const Aabb& box) {
  double v = 0;
  for (const TriMesh& m : world) v += volume_inside_box(m, box);
  return v / box.volume();
}

}  // namespace

double box_fraction(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box) {
  return fraction_in(posed_meshes(grains, poses), box);
}

std::array<double, 8> octant_fractions(const std::vector<Grain>& grains, const std::vector<Pose>& poses,
                                       const Aabb& box) {
  const std::vector<TriMesh> world = posed_meshes(grains, poses);
  std::array<double, 8> f{};
  const Vec3 c = box.center();
  for (int o = 0; o < 8; ++o) {
    const Aabb oct{{o & 1 ? c.x : box.lo.x, o & 2 ? c.y : box.lo.y, o & 4 ? c.z : box.lo.z},
                   {o & 1 ? box.hi.x : c.x, o & 2 ? box.hi.y : c.y, o & 4 ? box.hi.z : c.z}};
    f[static_cast<std::size_t>(o)] = fraction_in(world, oct);
  }
  return f;
}

std::size_t grains_filling_count(const std::vector<Grain>& grains, double volume) {
  // The prefix whose sum is nearest `volume`: the first that reaches it, or the one
  // before when that is nearer.
  double sum = 0.0;
  for (std::size_t k = 0; k < grains.size(); ++k) {
    const double next = sum + grains[k].volume;
    if (next >= volume) return (k > 0 && volume - sum < next - volume) ? k : k + 1;
    sum = next;
  }
  const bool near_enough = !grains.empty() && volume - sum < 0.5 * grains.back().volume;
  return near_enough ? grains.size() : 0;
}

std::vector<Grain> grains_filling(const std::vector<Grain>& grains, double volume) {
  if (!(volume > 0)) throw std::invalid_argument("grains_filling: the volume must be > 0");
  const std::size_t k = grains_filling_count(grains, volume);
  if (k == 0) throw std::invalid_argument("grains_filling: the grains hold less than the volume");
  std::vector<Grain> out(grains.begin(), grains.begin() + static_cast<std::ptrdiff_t>(k));
  double sum = 0.0;
  for (const Grain& g : out) sum += g.volume;
  const double s = std::cbrt(volume / sum);
  for (Grain& g : out) {
    for (Vec3& v : g.mesh.vertices) v = v * s;
    g.volume = signed_volume(g.mesh);
    g.size *= s;
    g.mean_width *= s;
    g.bounding_sphere.center = g.bounding_sphere.center * s;
    g.bounding_sphere.radius *= s;
    g.center = g.center * s;
  }
  return out;
}

Packing periodic_images(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box) {
  if (grains.size() != poses.size()) throw std::invalid_argument("periodic_images: one pose per grain is required");
  const Vec3 L = box.size();
  Packing out;
  out.poses = poses;
  std::vector<Pose> extra;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    Pose& p = out.poses[i];
    const Vec3 c = p.apply(grains[i].bounding_sphere.center);
    for (std::size_t k = 0; k < 3; ++k) p.translation[k] -= std::floor((c[k] - box.lo[k]) / L[k]) * L[k];
    const TriMesh world = grains[i].mesh.transformed(p);
    const Aabb b = world.bounds();
    for (int sz = -1; sz <= 1; ++sz)
      for (int sy = -1; sy <= 1; ++sy)
        for (int sx = -1; sx <= 1; ++sx) {
          if (sx == 0 && sy == 0 && sz == 0) continue;
          const Vec3 shift{sx * L.x, sy * L.y, sz * L.z};
          const Vec3 lo = b.lo + shift, hi = b.hi + shift;
          if (!(lo.x < box.hi.x && lo.y < box.hi.y && lo.z < box.hi.z && hi.x > box.lo.x && hi.y > box.lo.y &&
                hi.z > box.lo.z))
            continue;
          Pose q = p;
          q.translation += shift;
          extra.push_back(q);
          out.image_of.push_back(static_cast<std::int32_t>(i));
        }
  }
  out.poses.insert(out.poses.end(), extra.begin(), extra.end());
  out.stats.images = static_cast<int>(extra.size());
  out.stats.cell_size = L;
  return out;
}

std::vector<Grain> with_images(const std::vector<Grain>& grains, const Packing& packing) {
  std::vector<Grain> out = grains;
  int next = 0;
  for (const Grain& g : grains) next = std::max(next, g.id + 1);
  for (const std::int32_t source : packing.image_of) {
    out.push_back(grains.at(static_cast<std::size_t>(source)));
    out.back().id = next++;
  }
  return out;
}

Packing pack_grains(const std::vector<Grain>& grains, const PackingParams& params, std::uint64_t seed,
                    const ProgressCallback& progress) {
  validate(grains, params);
  if (params.method == PackingMethod::MonteCarlo) return pack_monte_carlo(grains, params, seed, progress);
  const std::size_t n = grains.size();
  const Aabb& box = params.box;
  const double vbox = box.volume();
  const double target = params.volume_fraction;
  const double tol = params.fraction_tolerance;
  const double gap = params.min_gap;
  const bool plane = params.compact_toward == CompactionTarget::Plane;
  Packing result;
  PackingStats& st = result.stats;
  Progress report(progress, "packing");

  double total_volume = 0, mean_size = 0;
  for (const Grain& g : grains) { total_volume += g.volume; mean_size += g.size; }
  mean_size /= static_cast<double>(n);
  if (total_volume < target * vbox)
    throw UnreachableTarget("grain volume fraction " + fmt(target, 3) + " cannot be reached: all " +
                                  std::to_string(n) + " grains together fill only " +
                                  fmt(total_volume / vbox, 3) + " of the box",
                              total_volume / vbox);

  // --- 1. Initial arrangement: HCP of spheres of the largest bounding radius plus
  // half the gap (so that neighbours start at least `gap` apart), each grain centred
  // on its site by its bounding sphere, in a random orientation.
  auto t0 = Clock::now();
  st.lattice_radius = Arrangement::max_radius(grains) + 0.5 * gap;
  const std::vector<Vec3> sites =
      hcp_sites(static_cast<int>(n), st.lattice_radius, box.size(), plane ? params.plane_axis : -1);
  const Vec3 centre = box.center();
  std::vector<Mat3> orientation(n);
  for (std::size_t i = 0; i < n; ++i) orientation[i] = Rng(seed, Stream::Packing, i).rotation();
  auto lattice_poses = [&](double scale) {
    std::vector<Pose> poses(n);
    for (std::size_t i = 0; i < n; ++i) {
      poses[i].rotation = orientation[i];
      poses[i].translation = centre + sites[i] * scale - orientation[i] * grains[i].bounding_sphere.center;
    }
    return poses;
  };
  auto lattice_fraction = [&](double scale) { return box_fraction(grains, lattice_poses(scale), box); };

  // --- 2a. Too dense: scale the lattice (equivalently, increase the sphere radius)
  // until the fraction is met; bisection on the continuous function f(scale).
  const double initial = lattice_fraction(1.0);
  if (initial > target + tol) {
    double lo = 1.0, hi = 2.0;
    while (lattice_fraction(hi) > target) {
      hi *= 2.0;
      if (hi > 1e6)
        throw UnreachableTarget("grain volume fraction " + fmt(target, 3) +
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
  {
    const std::vector<Pose> poses = lattice_poses(st.lattice_scale);
    for (std::size_t i = 0; i < n; ++i) arr.place(i, poses[i]);
  }
  double fraction = arr.total_inside() / vbox;
  st.initial_fraction = initial;
  st.lattice_seconds = seconds_since(t0);

  Arrangement::Candidate cand, scratch;

  // --- 2b. Too sparse: compaction. Each sweep visits grains nearest the target first
  // (they make room for the ones behind). A move is a translation toward the centre
  // point (or along the normal toward the plane), combined with a small random
  // rotation; blocked moves are retried sideways and as a pure rotation. A move is
  // kept if its whole path keeps the gap to every grain and the grain ends clear of
  // the box faces (Arrangement::clear_of_faces). Step lengths adapt per grain and
  // grow with the distance to the target, so the number of sweeps barely grows with
  // the grain count. The move that reaches the target is bisected so that the
  // fraction meets it to `tol`.
  t0 = Clock::now();
  if (fraction < target - tol) {
    const auto axis = static_cast<std::size_t>(params.plane_axis);
    auto offset_to_target = [&](std::size_t i) {
      const Vec3 d = centre - arr.pose(i).translation;  // translation = centroid (local origin)
      if (!plane) return d;
      Vec3 only{};
      only[axis] = d[axis];
      return only;
    };
    // Step lengths: halved on a blocked move, grown by half on success. The floor
    // matters most: much below 3 % of the grain size grains creep in tiny steps and
    // the packing densifies slowly and jams early; much above, the last gaps cannot
    // be closed (measured in docs/packing.md).
    std::vector<double> step(n, 0.25 * mean_size);
    const double min_step = 0.03 * mean_size;
    std::vector<double> history;  // fraction after each sweep
    const double f0 = fraction;
    double best = fraction;
    bool reached = false;
    std::vector<std::size_t> order(n);
    std::vector<double> dist(n);
    for (int sweep = 0; sweep < params.max_sweeps && !reached; ++sweep) {
      ++st.compaction_sweeps;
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
          // The rotation's largest surface displacement matches the translation.
          const double s = attempt == 3 ? 0.0 : std::min(step[i], d);
          const Vec3 dir = attempt == 0 ? u : rng.unit_vector_within(u, kPi / 2.0);
          const Vec3 move = dir * s;
          const Vec3 rot_axis = rng.unit_vector();
          const double max_angle = attempt == 3 ? 0.25 : std::min(std::max(s, 0.1 * mean_size) / r_bs, 0.25);
          const double angle = params.rotations ? rng.uniform(-1.0, 1.0) * max_angle : 0.0;
          if (attempt == 3 && angle == 0.0) break;
          auto pose_at = [&](double lambda) {
            Pose p = arr.pose(i);
            p.rotation = rotation_about_axis(rot_axis, angle * lambda) * p.rotation;
            p.translation = p.translation + move * lambda;
            return p;
          };
          ++st.compaction_moves_tried;
          arr.make_candidate(i, pose_at(1.0), cand);
          if (!arr.separated(i, cand)) {
            step[i] = std::max(0.5 * step[i], min_step);
            continue;
          }
          double vin = arr.volume_in_box(i, cand);
          double f_new = fraction + (vin - arr.inside(i)) / vbox;
          if (f_new > target + tol) {
            // Overshoot: bisect the move so the fraction lands on the target.
            double lo = 0.0, hi = 1.0;
            for (int it = 0; it < 100; ++it) {
              const double mid = 0.5 * (lo + hi);
              arr.make_candidate(i, pose_at(mid), cand);
              vin = arr.volume_in_box(i, cand);
              f_new = fraction + (vin - arr.inside(i)) / vbox;
              if (std::abs(f_new - target) <= tol) break;
              (f_new < target ? lo : hi) = mid;
            }
            if (std::abs(f_new - target) > tol || !arr.separated(i, cand)) continue;
          }
          if (!arr.clear_of_faces(i, cand) || !arr.path_separated(i, cand, rot_axis, angle, scratch)) continue;
          arr.commit(i, cand, vin);
          fraction = f_new;
          best = std::max(best, fraction);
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
        const double left = params.max_sweeps - sweep - 1.0;
        if (!(rate > 0) || (target - fraction) / rate > left) break;
      }
    }
    if (!reached)
      throw UnreachableTarget("grain volume fraction " + fmt(target, 3) + " could not be reached: compaction " +
                                    "jammed at " + fmt(best, 4) + " after " +
                                    std::to_string(st.compaction_sweeps) + " sweeps",
                                best);
  }
  st.compaction_seconds = seconds_since(t0);
  const Vec3 quarter = box.size() * 0.25;
  const Aabb core{centre - quarter, centre + quarter};
  st.octant_grain_fractions_before_relaxation = octant_fractions(grains, arr.poses(), box);
  st.core_grain_fraction_before_relaxation = box_fraction(grains, arr.poses(), core);

  // --- 3. Relaxation: random translations, or a rotation followed by a translation,
  // of the grains wholly inside the box (with the gap to its faces); grains cut by a
  // box plane stay fixed. Moves keep the grain that far inside, so the fraction is
  // unchanged exactly.
  t0 = Clock::now();
  if (params.relax && params.relax_sweeps > 0) {
    const Aabb inner{box.lo + Vec3{gap, gap, gap}, box.hi - Vec3{gap, gap, gap}};
    auto inside_inner = [&](const std::vector<Vec3>& w) {
      return std::all_of(w.begin(), w.end(), [&](const Vec3& p) { return inner.contains(p); });
    };
    std::vector<std::size_t> movable;
    for (std::size_t i = 0; i < n; ++i)
      if (inside_inner(arr.world(i))) movable.push_back(i);
    st.relaxed_grains = static_cast<int>(movable.size());
    std::vector<double> step(n, 0.25 * mean_size);
    const double min_step = 0.02 * mean_size, max_step = 0.5 * mean_size;
    for (int sweep = 0; sweep < params.relax_sweeps; ++sweep) {
      ++st.relax_sweeps;
      for (std::size_t i : movable) {
        Rng rng(seed, Stream::Relaxation, static_cast<std::uint64_t>(sweep), i);
        Pose p = arr.pose(i);
        Vec3 rot_axis{1, 0, 0};
        double angle = 0.0;
        if (params.rotations && rng.bernoulli(0.5)) {
          rot_axis = rng.unit_vector();
          angle = rng.uniform(-1.0, 1.0) * std::min(step[i] / grains[i].bounding_sphere.radius, 0.25);
          p.rotation = rotation_about_axis(rot_axis, angle) * p.rotation;
        }
        p.translation += rng.unit_vector() * (step[i] * rng.uniform());
        ++st.relax_moves_tried;
        arr.make_candidate(i, p, cand);
        if (inside_inner(cand.world) && arr.separated(i, cand) && arr.path_separated(i, cand, rot_axis, angle, scratch)) {
          arr.commit(i, cand, grains[i].volume);
          ++st.relax_moves_accepted;
          step[i] = std::min(1.5 * step[i], max_step);
        } else {
          step[i] = std::max(0.5 * step[i], min_step);
        }
      }
      report.report((params.relax ? 0.7 : 1.0) + 0.3 * (sweep + 1.0) / params.relax_sweeps);
    }
  }
  st.relaxation_seconds = seconds_since(t0);
  st.octant_grain_fractions = octant_fractions(grains, arr.poses(), box);
  st.core_grain_fraction = box_fraction(grains, arr.poses(), core);
  st.fraction = arr.total_inside() / vbox;
  for (std::size_t i = 0; i < n; ++i) {
    arr.make_candidate(i, arr.pose(i), cand);
    st.face_clearance_violations += !arr.clear_of_faces(i, cand);
  }
  result.poses = arr.poses();
  report.report(1.0);
  return result;
}

}  // namespace vitrify
