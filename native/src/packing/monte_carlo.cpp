// Monte Carlo compression in a periodic cell and the box cut (monte_carlo.h).
#include "packing/monte_carlo.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "geometry/collision.h"
#include "geometry/mesh_collision.h"
#include "packing/arrangement.h"
#include "vitrify/geometry/distance.h"
#include "util.h"
#include "vitrify/geometry/clip.h"
#include "vitrify/geometry/hull.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

// Fraction of the random start: random sequential addition places grains there in a
// few tries each, far below its jamming limit (about 0.38 for spheres).
constexpr double kStartFraction = 0.10;
// Share of accepted moves the step sizes are adapted to.
constexpr double kTargetAcceptance = 0.35;
// Largest relative volume change of one shrink step.
constexpr double kMaxShrink = 0.05;
// Jammed: the fraction gained less than this over kJamWindow sweeps (the isobaric
// sweeps: over kPressureJamSteps pressure steps; the shrinking for contacts by removal:
// a tenth of it). Near jamming the shrinking creeps (the paper's tetrahedra, 1 um gap: 0.516 when 200
// sweeps are allowed to gain 1e-4, 0.548 with 1000, 0.572 with 3000 at three times the
// sweeps), so the window is long.
constexpr double kJamGain = 1e-4;
constexpr int kJamWindow = 1000;
// The shrinking compression hands over to the isobaric sweeps below when it gains
// less than this over kJamWindow sweeps: its creep is slower than the isobaric
// compression there (mixed grains to 0.60: 36 500 sweeps with 1e-4, 23 900 with 1e-3)
// and the densest fractions stay within 0.007 of those with 1e-4; with 5e-3 the
// quench is faster and icosahedra jam at 0.606.
constexpr double kStallGain = 1e-3;
// The isobaric sweeps after the shrinking compression stalls: the reduced pressure
// beta P <v> starts at kStartPressure and grows by kPressureRate every kPressureSweeps
// sweeps up to kMaxPressure.
constexpr double kStartPressure = 50.0, kPressureRate = 1.1, kMaxPressure = 1e5;
constexpr int kPressureSweeps = 1000;
// At the largest pressure the grains have jammed when the densest fraction gained less
// than kJamGain over this many pressure steps (2000 sweeps).
constexpr std::size_t kPressureJamSteps = 2;
// Sweeps at the target cell for the last pairs closer than min_gap to move apart.
constexpr int kSettleSweeps = 2000;
// Sweeps between two shrinks (a shrink re-tests every pair, about two sweeps' work).
constexpr int kSweepsPerShrink = 3;
// Sweeps with pairs still closer than min_gap after which the cell grows back a step.
constexpr int kStuckSweeps = 30;
// A pair closer than min_gap after a shrink must stay at least this share of it apart.
constexpr double kTouching = 1e-3;
// Sweeps after the box cut that move grains clear of the box faces (at most; they stop
// when none is left: 1000 grains at 50 % needed more than 200 at every offset tried).
constexpr int kCutSweeps = 1000;
// Offsets tried for the box cut (near jamming a grain on a face may have no room to
// move clear of it, and another offset is cheap next to the compression).
constexpr int kCutAttempts = 16;
// Offsets compared for each attempt after the first (the fewest grains ending near a
// face plane wins).
constexpr int kOffsetChoices = 8;

// Sub-stream indices of Stream::MonteCarlo beyond the sweeps.
constexpr std::uint64_t kStartStream = 1ULL << 40, kCutStream = (1ULL << 40) + 1, kRemoveStream = (1ULL << 40) - 1;

// The grains in a periodic cell [origin, origin + cell): poses with their bounding
// sphere centres wrapped into the cell, world vertices, and a bin grid of the centres.
class PeriodicCell {
 public:
  PeriodicCell(const std::vector<Grain>& grains, double gap, const Vec3& origin, const Vec3& cell)
      : grains_(grains), gap_(gap), origin_(origin) {
    const std::size_t n = grains.size();
    poses_.resize(n);
    world_.resize(n);
    center_.resize(n);
    placed_.assign(n, false);
    too_close_.assign(n, 0);
    for (const Grain& g : grains) r_max_ = std::max(r_max_, g.bounding_sphere.radius);
    if (std::any_of(grains.begin(), grains.end(), [](const Grain& g) { return !g.convex; })) {
      for (const Grain& g : grains) trees_.emplace_back(g.mesh);
      for (const Grain& g : grains) hulls_.emplace_back(g.mesh.vertices);
    }
    set_cell(cell);
  }

  struct Candidate {
    Pose pose;
    std::vector<Vec3> world;
    Vec3 center{};
  };

  const Vec3& cell() const { return cell_; }
  const Pose& pose(std::size_t i) const { return poses_[i]; }
  const Vec3& center(std::size_t i) const { return center_[i]; }
  double reach() const { return 2.0 * r_max_ + gap_; }

  void make(std::size_t i, const Pose& pose, Candidate& c) const {
    c.pose = pose;
    const auto& local = grains_[i].mesh.vertices;
    c.world.resize(local.size());
    for (std::size_t k = 0; k < local.size(); ++k) c.world[k] = pose.apply(local[k]);
    c.center = pose.apply(grains_[i].bounding_sphere.center);
  }

  // The candidate moved by whole cells so that its centre lies in the cell.
  void wrap(Candidate& c) const {
    Vec3 shift{};
    for (std::size_t k = 0; k < 3; ++k) shift[k] = std::floor((c.center[k] - origin_[k]) / cell_[k]) * cell_[k];
    if (shift.x == 0 && shift.y == 0 && shift.z == 0) return;
    c.pose.translation -= shift;
    c.center -= shift;
    for (Vec3& p : c.world) p -= shift;
  }

  void commit(std::size_t i, Candidate& c) {
    wrap(c);
    if (placed_[i]) unbin(i);
    poses_[i] = c.pose;
    std::swap(world_[i], c.world);
    center_[i] = c.center;
    placed_[i] = true;
    bin(i);
  }

  // At least min_gap from the nearest periodic image of every other placed grain.
  bool separated(std::size_t i, const Candidate& c) const {
    return neighbours(c.center, [&](std::size_t j) {
      return j == i || pair_separated(i, c.pose, c.world, c.center, j, center_[j], poses_[j], world_[j], cell_, gap_);
    });
  }

  // The placed grains other than i closer than min_gap to the grain at (pose, world).
  std::vector<std::size_t> close_to(std::size_t i, const Pose& pose, const std::vector<Vec3>& world,
                                    const Vec3& center) const {
    std::vector<std::size_t> out;
    neighbours(center, [&](std::size_t j) {
      if (j != i && !pair_separated(i, pose, world, center, j, center_[j], poses_[j], world_[j], cell_, gap_))
        out.push_back(j);
      return true;
    });
    return out;
  }

  // The cell scaled by s, centres with it (shapes not), without checks; then every
  // grain's count of neighbours closer than min_gap. Returns the number of such pairs.
  std::size_t scale(double s) {
    scale_unchecked(s);
    return recount();
  }
  std::size_t violations() const { return violations_; }
  // Every grain's count of neighbours closer than min_gap, the grains where they are.
  std::size_t recount() {
    violations_ = 0;
    for (std::size_t i = 0; i < grains_.size(); ++i) {
      too_close_[i] = static_cast<int>(close_to(i, poses_[i], world_[i], center_[i]).size());
      violations_ += static_cast<std::size_t>(too_close_[i]);
    }
    violations_ /= 2;
    return violations_;
  }

  // The smallest scale of the cell that keeps every pair now closer than min_gap at
  // least `keep` apart: a centre distance D shrinks by (1 - s) D, and the surfaces by
  // no more. Exact distances by GJK; a pair with a non-convex grain allows no shrink.
  double shrink_limit(double keep) const {
    double s = 0.0;
    for (std::size_t i = 0; i < grains_.size(); ++i) {
      if (too_close_[i] == 0) continue;
      for (std::size_t j : close_to(i, poses_[i], world_[i], center_[i])) {
        if (j < i) continue;
        if (!grains_[i].convex || !grains_[j].convex) return 1.0;
        const double rr = grains_[i].bounding_sphere.radius + grains_[j].bounding_sphere.radius + gap_;
        const bool room = for_each_image(center_[i], center_[j], rr, cell_, [&](const Vec3& shift) {
          std::vector<Vec3> image = world_[j];
          for (Vec3& p : image) p += shift;
          const double dist = convex_distance(world_[i], image).distance;
          if (dist <= keep) return false;
          s = std::max(s, 1.0 - (dist - keep) / norm(center_[j] + shift - center_[i]));
          return true;
        });
        if (!room) return 1.0;
      }
    }
    return s;
  }
  bool too_close(std::size_t i) const { return too_close_[i] > 0; }
  bool placed(std::size_t i) const { return placed_[i]; }

  // The grains' places and the cell, to undo a rejected volume move exactly (scaling
  // back would not restore the same bits).
  struct Snapshot {
    std::vector<Pose> poses;
    std::vector<std::vector<Vec3>> world;
    std::vector<Vec3> center;
    Vec3 cell{};
  };
  void save(Snapshot& s) const {
    s.poses = poses_;
    s.world = world_;
    s.center = center_;
    s.cell = cell_;
  }
  void restore(const Snapshot& s) {
    poses_ = s.poses;
    world_ = s.world;
    center_ = s.center;
    set_cell(s.cell);
  }
  // No pair of placed grains closer than min_gap; stops at the first (a volume move
  // is mostly rejected by one pair).
  // The pair that stopped the last test goes first: a rejected volume move is then
  // mostly one pair test instead of half a sweep's (the answer is the same).
  bool all_separated() const {
    auto apart = [&](std::size_t i, std::size_t j) {
      return pair_separated(i, poses_[i], world_[i], center_[i], j, center_[j], poses_[j], world_[j], cell_, gap_);
    };
    const auto [fi, fj] = last_unseparated_;
    if (fi != fj && placed_[fi] && placed_[fj] && !apart(fi, fj)) return false;
    for (std::size_t i = 0; i < grains_.size(); ++i) {
      if (!placed_[i]) continue;
      std::size_t failed = i;
      const bool ok = neighbours(center_[i], [&](std::size_t j) {
        if (j <= i || apart(i, j)) return true;
        failed = j;
        return false;
      });
      if (!ok) {
        last_unseparated_ = {i, failed};
        return false;
      }
    }
    return true;
  }
  // The cell set to `cell` without moving a grain (to undo the rounding of repeated
  // scalings; `cell` must be within rounding of the present one).
  void set_cell_size(const Vec3& cell) { set_cell(cell); }
  // The cell scaled by s, centres with it, without any test (a volume move, tested
  // by all_separated; the counts of close neighbours are not kept).
  void scale_unchecked(double s) {
    const Vec3 cell = cell_ * s;
    for (std::size_t i = 0; i < grains_.size(); ++i) {
      const Vec3 d = origin_ + (center_[i] - origin_) * s - center_[i];
      poses_[i].translation += d;
      center_[i] += d;
      for (Vec3& p : world_[i]) p += d;
    }
    set_cell(cell);
  }
  // Takes grain i out of the cell (PackingParams::contacts_by_removal).
  void remove(std::size_t i) {
    if (!placed_[i]) return;
    unbin(i);
    placed_[i] = false;
  }

  // The placed grains other than i within `range` of the grain at (pose, world), each
  // counted once (whichever of its images is within range).
  int contacts(std::size_t i, const Pose& pose, const std::vector<Vec3>& world, const Vec3& center, double range) const {
    int c = 0;
    neighbours(center, [&](std::size_t j) {
      if (j != i && !pair_separated(i, pose, world, center, j, center_[j], poses_[j], world_[j], cell_, range)) ++c;
      return true;
    });
    return c;
  }
  int contacts(std::size_t i, double range) const { return contacts(i, poses_[i], world_[i], center_[i], range); }

  // The candidate is kept if it has no more neighbours closer than min_gap than the
  // grain has now (none, in a valid packing): a grain caught too close after a shrink
  // may wander but never gets worse, and a valid packing stays valid.
  bool try_move(std::size_t i, Candidate& c) {
    if (too_close_[i] == 0) {
      if (!separated(i, c)) return false;
      commit(i, c);
      return true;
    }
    const std::vector<std::size_t> after = close_to(i, c.pose, c.world, c.center);
    if (static_cast<int>(after.size()) > too_close_[i]) return false;
    // Within the gap of a neighbour it may be, through it never: the gap of such a pair
    // then does a random walk that ends when it reaches min_gap (and not before the
    // grains meet), instead of a walk into each other.
    for (std::size_t j : after)
      if (!pair_separated(i, c.pose, c.world, c.center, j, center_[j], poses_[j], world_[j], cell_, kTouching * gap_))
        return false;
    const std::vector<std::size_t> before = close_to(i, poses_[i], world_[i], center_[i]);
    for (std::size_t j : before)
      if (std::find(after.begin(), after.end(), j) == after.end() && too_close_[j] > 0) --too_close_[j], --violations_;
    for (std::size_t j : after)
      if (std::find(before.begin(), before.end(), j) == before.end()) ++too_close_[j], ++violations_;
    too_close_[i] = static_cast<int>(after.size());
    commit(i, c);
    return true;
  }


 private:
  bool pair_separated(std::size_t i, const Pose& pi, const std::vector<Vec3>& wi, const Vec3& ci, std::size_t j,
                      const Vec3& cj, const Pose& pj, const std::vector<Vec3>& wj, const Vec3& cell,
                      double gap) const {
    // Always from the lower index, so that a pair within rounding of the gap gets one
    // answer from either side (the counts of PeriodicCell stay symmetric).
    if (j < i) return pair_separated(j, pj, wj, cj, i, ci, pi, wi, cell, gap);
    const double rr = grains_[i].bounding_sphere.radius + grains_[j].bounding_sphere.radius + gap;
    return for_each_image(ci, cj, rr, cell, [&](const Vec3& shift) {
      return image_separated(i, pi, wi, j, pj, wj, shift, gap);
    });
  }

  // Calls fn(shift) for every periodic image cj + shift of a centre within rr of ci
  // (more than the nearest when the cell is under two interaction lengths wide); false
  // as soon as fn returns false.
  template <class Fn>
  static bool for_each_image(const Vec3& ci, const Vec3& cj, double rr, const Vec3& cell, Fn&& fn) {
    Vec3 d = cj - ci;
    Vec3 base{};
    for (std::size_t k = 0; k < 3; ++k) base[k] = -cell[k] * std::round(d[k] / cell[k]);  // nearest image
    if (cell.x >= 2.0 * rr && cell.y >= 2.0 * rr && cell.z >= 2.0 * rr)  // no other image can be within rr
      return norm2(d + base) >= rr * rr || fn(base);
    for (int sz = -1; sz <= 1; ++sz)
      for (int sy = -1; sy <= 1; ++sy)
        for (int sx = -1; sx <= 1; ++sx) {
          const Vec3 shift = base + Vec3{sx * cell.x, sy * cell.y, sz * cell.z};
          if (norm2(d + shift) >= rr * rr) continue;
          if (!fn(shift)) return false;
        }
    return true;
  }

  bool image_separated(std::size_t i, const Pose& pi, const std::vector<Vec3>& wi, std::size_t j, const Pose& pj,
                       const std::vector<Vec3>& wj, const Vec3& shift, double gap) const {
    thread_local std::vector<Vec3> image;
    if (grains_[i].convex && grains_[j].convex) {
      image.resize(wj.size());
      for (std::size_t k = 0; k < wj.size(); ++k) image[k] = wj[k] + shift;
      return separated_by(wi.data(), wi.size(), image.data(), image.size(), gap);
    }
    // The hulls first, on the hull vertices only (a CT grain's 500 vertices have about
    // a third on its hull; the same hulls, so the same answer but for rounding at a tie
    // with the gap).
    thread_local std::vector<Vec3> hull_i, hull_j;
    hulls_[i].gather(wi, Vec3{}, hull_i);
    hulls_[j].gather(wj, shift, hull_j);
    if (separated_by(hull_i.data(), hull_i.size(), hull_j.data(), hull_j.size(), gap)) return true;
    const bool shifted = shift.x != 0.0 || shift.y != 0.0 || shift.z != 0.0;
    if (shifted) {
      image.resize(wj.size());
      for (std::size_t k = 0; k < wj.size(); ++k) image[k] = wj[k] + shift;
    }
    Pose pj_image = pj;
    pj_image.translation += shift;
    const PosedMesh a{&trees_[i], &grains_[i].mesh.triangles, wi.data(), pi};
    const PosedMesh b{&trees_[j], &grains_[j].mesh.triangles, shifted ? image.data() : wj.data(), pj_image};
    if (!surfaces_separated_by(a, b, gap)) return false;
    // Surfaces apart but hulls not: one grain may lie wholly inside the other (a jump
    // of any length, unlike the paper method's short steps, can put it there). A vertex
    // of each, in the other's frame, must be outside it: outside its hull (a plane test)
    // or else by the winding number.
    auto inside = [&](const Vec3& p, std::size_t g, const Pose& pose) {
      const Vec3 local = pose.rotation.transposed() * (p - pose.translation);
      return hulls_[g].contains(local) && winding_number(grains_[g].mesh, local) > 0.5;
    };
    return !inside(wi.front(), j, pj_image) && !inside(wj.front() + shift, i, pi);
  }

  // Bins of at least `reach` per axis; with fewer than three along an axis every
  // grain is a neighbour candidate (the cell is then at most a few grains wide).
  void set_cell(const Vec3& cell) {
    cell_ = cell;
    for (std::size_t k = 0; k < 3; ++k) nb_[k] = std::max(1, static_cast<int>(std::floor(cell[k] / reach())));
    brute_ = nb_[0] < 3 || nb_[1] < 3 || nb_[2] < 3;
    rebin();
  }
  std::size_t bin_of(const Vec3& c) const {
    std::size_t b = 0;
    for (int k = 2; k >= 0; --k) {
      const auto kk = static_cast<std::size_t>(k);
      int q = static_cast<int>(std::floor((c[kk] - origin_[kk]) / cell_[kk] * nb_[kk]));
      q = ((q % nb_[kk]) + nb_[kk]) % nb_[kk];
      b = b * static_cast<std::size_t>(nb_[kk]) + static_cast<std::size_t>(q);
    }
    return b;
  }
  void bin(std::size_t i) { bins_[bin_of(center_[i])].push_back(static_cast<std::int32_t>(i)); }
  void unbin(std::size_t i) {
    auto& v = bins_[bin_of(center_[i])];
    v.erase(std::find(v.begin(), v.end(), static_cast<std::int32_t>(i)));
  }
  void rebin() {
    bins_.assign(static_cast<std::size_t>(nb_[0]) * static_cast<std::size_t>(nb_[1]) * static_cast<std::size_t>(nb_[2]),
                 {});
    for (std::size_t i = 0; i < grains_.size(); ++i)
      if (placed_[i]) bin(i);
  }
  // Calls fn(j) for every placed grain whose centre may lie within reach of c (with
  // wrap-around); false as soon as fn returns false.
  template <class Fn>
  bool neighbours(const Vec3& c, Fn&& fn) const {
    if (brute_) {
      for (std::size_t j = 0; j < grains_.size(); ++j)
        if (placed_[j] && !fn(j)) return false;
      return true;
    }
    int q[3];
    for (std::size_t k = 0; k < 3; ++k)
      q[k] = static_cast<int>(std::floor((c[k] - origin_[k]) / cell_[k] * nb_[k]));
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = ((q[0] + dx) % nb_[0] + nb_[0]) % nb_[0], y = ((q[1] + dy) % nb_[1] + nb_[1]) % nb_[1],
                    z = ((q[2] + dz) % nb_[2] + nb_[2]) % nb_[2];
          const std::size_t b = (static_cast<std::size_t>(z) * static_cast<std::size_t>(nb_[1]) +
                                 static_cast<std::size_t>(y)) * static_cast<std::size_t>(nb_[0]) +
                                static_cast<std::size_t>(x);
          for (std::int32_t j : bins_[b])
            if (!fn(static_cast<std::size_t>(j))) return false;
        }
    return true;
  }

  const std::vector<Grain>& grains_;
  double gap_;
  Vec3 origin_, cell_{};
  double r_max_ = 0.0;
  int nb_[3] = {1, 1, 1};
  bool brute_ = true;
  std::vector<std::vector<std::int32_t>> bins_;
  std::vector<SphereTree> trees_;
  // A non-convex grain's convex hull, in its local frame: the indices of the mesh
  // vertices on it and its face planes.
  struct Hull {
    std::vector<std::size_t> index;
    std::vector<Vec3> normal;
    std::vector<double> offset;
    Hull() = default;
    explicit Hull(const std::vector<Vec3>& vertices) {
      const TriMesh h = convex_hull(vertices);
      // convex_hull keeps the hull's vertices in the order of the input points, as
      // copies of them: one walk finds their indices.
      for (std::size_t k = 0, v = 0; k < h.vertices.size() && v < vertices.size(); ++v)
        if (vertices[v] == h.vertices[k]) index.push_back(v), ++k;
      if (index.size() != h.vertices.size()) throw std::logic_error("grain hull vertices not found in the grain");
      double scale = 0.0;
      for (const Vec3& p : h.vertices) scale = std::max(scale, norm(p));
      for (const Triangle& t : h.triangles) {
        const Vec3& a = h.vertices[static_cast<std::size_t>(t[0])];
        const Vec3 n = normalized(cross(h.vertices[static_cast<std::size_t>(t[1])] - a,
                                        h.vertices[static_cast<std::size_t>(t[2])] - a));
        normal.push_back(n);
        offset.push_back(dot(n, a) + 1e-9 * scale);  // a point within rounding of a face counts as inside
      }
    }
    void gather(const std::vector<Vec3>& world, const Vec3& shift, std::vector<Vec3>& out) const {
      out.resize(index.size());
      for (std::size_t k = 0; k < index.size(); ++k) out[k] = world[index[k]] + shift;
    }
    // False only where p (local frame) is certainly outside the hull.
    bool contains(const Vec3& p) const {
      for (std::size_t k = 0; k < normal.size(); ++k)
        if (dot(normal[k], p) > offset[k]) return false;
      return true;
    }
  };
  std::vector<Hull> hulls_;
  mutable std::pair<std::size_t, std::size_t> last_unseparated_{0, 0};  // see all_separated
  std::vector<Pose> poses_;
  std::vector<std::vector<Vec3>> world_;
  std::vector<Vec3> center_;
  std::vector<bool> placed_;
  std::vector<int> too_close_;  // per grain: neighbours closer than min_gap (after a shrink)
  std::size_t violations_ = 0;  // pairs closer than min_gap
};

// Grains crossing the box whose cut the element cannot cap (clip_grain_to_box throws:
// a degenerate cut loop of a non-convex grain). The packing's in-box volumes use fan
// caps, which always close, so they do not see these.
int uncapped_cuts(const std::vector<Grain>& grains, const std::vector<Pose>& poses, const Aabb& box) {
  int uncapped = 0;
  for (std::size_t i = 0; i < grains.size(); ++i) {
    const TriMesh posed = grains[i].mesh.transformed(poses[i]);
    const Aabb b = posed.bounds();
    const bool crosses = b.lo.x < box.hi.x && b.lo.y < box.hi.y && b.lo.z < box.hi.z && b.hi.x > box.lo.x &&
                         b.hi.y > box.lo.y && b.hi.z > box.lo.z &&
                         !(b.lo.x >= box.lo.x && b.lo.y >= box.lo.y && b.lo.z >= box.lo.z && b.hi.x <= box.hi.x &&
                           b.hi.y <= box.hi.y && b.hi.z <= box.hi.z);
    if (!crosses) continue;
    try {
      clip_grain_to_box(posed, box, grains[i].convex, grains[i].size);
    } catch (const std::runtime_error&) {
      ++uncapped;
    }
  }
  return uncapped;
}

// Every image of every grain that reaches into the box when the periodic packing is
// moved by -offset: (grain, pose).
std::vector<std::pair<std::size_t, Pose>> instances(const std::vector<Grain>& grains, const PeriodicCell& pc,
                                                    const Aabb& box, const Vec3& offset) {
  std::vector<std::pair<std::size_t, Pose>> out;
  const Vec3 L = pc.cell();
  for (std::size_t i = 0; i < grains.size(); ++i) {
    if (!pc.placed(i)) continue;  // taken out (contacts by removal)
    const double r = grains[i].bounding_sphere.radius;
    for (int sz = -2; sz <= 2; ++sz)
      for (int sy = -2; sy <= 2; ++sy)
        for (int sx = -2; sx <= 2; ++sx) {
          const Vec3 shift{sx * L.x - offset.x, sy * L.y - offset.y, sz * L.z - offset.z};
          const Vec3 c = pc.center(i) + shift;
          if (c.x + r <= box.lo.x || c.y + r <= box.lo.y || c.z + r <= box.lo.z || c.x - r >= box.hi.x ||
              c.y - r >= box.hi.y || c.z - r >= box.hi.z)
            continue;
          Pose p = pc.pose(i);
          p.translation += shift;
          out.emplace_back(i, p);
        }
  }
  return out;
}

// The grains (images counted apart) whose extent along an axis ends within `gap` of a
// face plane of the box when the packing is moved by -offset: those the box cut must
// move clear (Arrangement::clear_of_faces; grazing cuts not counted).
int ends_near_faces(const std::vector<Grain>& grains, const PeriodicCell& pc, const Aabb& box, const Vec3& offset,
                    double gap) {
  int count = 0;
  for (const auto& [i, pose] : instances(grains, pc, box, offset)) {
    const auto& local = grains[i].mesh.vertices;
    Vec3 lo = pose.apply(local.front()), hi = lo;
    for (const Vec3& v : local) {
      const Vec3 w = pose.apply(v);
      lo = cwise_min(lo, w), hi = cwise_max(hi, w);
    }
    bool near = false;
    for (std::size_t k = 0; k < 3 && !near; ++k)
      for (const double face : {box.lo[k], box.hi[k]})
        near = near || std::abs(lo[k] - face) < gap || std::abs(hi[k] - face) < gap;
    count += near;
  }
  return count;
}

// The box's grain fraction for an offset; NaN where the clipper cannot cap a grain
// (a non-convex grain's vertex on a face plane leaves a degenerate cut loop).
double fraction_at(const std::vector<Grain>& grains, const PeriodicCell& pc, const Aabb& box, const Vec3& offset) {
  double v = 0.0;
  try {
    for (const auto& [i, pose] : instances(grains, pc, box, offset))
      v += volume_inside_box(grains[i].mesh.transformed(pose), box);
  } catch (const std::runtime_error&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return v / box.volume();
}

// Arrangement::volume_in_box, NaN where the clipper cannot cap the grain.
double safe_volume_in_box(const Arrangement& arr, std::size_t i, const Arrangement::Candidate& c) {
  try {
    return arr.volume_in_box(i, c);
  } catch (const std::runtime_error&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}

// Contacts by removal (PackingParams::contacts_by_removal): the compression has gone
// as far as the grains go (jammed, every grain held within reach of the gap by its
// neighbours); grains are taken out in the order below while the cell keeps at least
// the target fraction. The box cut then meets it exactly.
void remove_to_target(const std::vector<Grain>& grains, const PackingParams& params, std::uint64_t seed,
                      PeriodicCell& pc, double total, double jammed_at, PackingStats& st) {
  const std::size_t n = grains.size();
  const Vec3 c = pc.cell();
  const double vcell = c.x * c.y * c.z, target = params.volume_fraction;
  st.jammed_fraction = total / vcell;
  if (st.jammed_fraction < target)
    throw UnreachableTarget("grain volume fraction " + fmt(target, 3) + " could not be reached: the Monte Carlo "
                                "compression jammed at " + fmt(jammed_at, 4) + ", below it, before grains are taken out",
                            jammed_at);
  const Vec3 b = params.box.size();
  if (c.x < b.x || c.y < b.y || c.z < b.z) {
    const auto needed = static_cast<long long>(
        std::ceil(static_cast<double>(n) * (b.x * b.y * b.z) / vcell * 1.05));
    throw UnreachableTarget("the jammed periodic cell (" + fmt(c.x, 1) + " um) is smaller than the box: more grains "
                                "(grains.count: at least " + std::to_string(needed) + ")",
                            jammed_at);
  }
  // The grains with the fewest contacts (within min_gap + contact_range) for their
  // surface (contacts / sieve size^2; a grain's expected number of neighbours within a
  // range grows with its surface) go first, ties in a random order: the skeleton keeps
  // the contacts it has, and removal does not favour small grains (ranked by contacts
  // alone, the convex twin lost mostly small grains: mean section diameter 266 um
  // against 237 um for a random removal).
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  Rng rng(seed, Stream::MonteCarlo, kRemoveStream);
  for (std::size_t k = n; k > 1; --k) std::swap(order[k - 1], order[static_cast<std::size_t>(rng.uniform() * k) % k]);
  std::vector<double> key(n);
  for (std::size_t i = 0; i < n; ++i)
    key[i] = pc.contacts(i, params.min_gap + params.contact_range) / (grains[i].size * grains[i].size);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t u, std::size_t v) { return key[u] < key[v]; });
  double left = total;
  for (std::size_t i : order) {
    if ((left - grains[i].volume) / vcell < target) continue;  // a smaller grain may still go
    left -= grains[i].volume;
    pc.remove(i);
    ++st.removed_grains;
  }
}

// The periodic element (PackingParams::periodic): the cell is the box. The box faces
// are cleared as after a box cut (Arrangement::clear_of_faces: no grain within min_gap
// of a face plane, no grazing cut), but periodically: a grain moves with its images
// and may move anywhere, since no move changes the fraction in the cell, and its
// wrapped pose (bounding-sphere centre in the cell) stands for all of them, as every
// image crosses the opposite face just as the grain crosses its own. Then the poses:
// every grain at its wrapped pose, and one image per further shift by whole cells
// that reaches into the box.
void finish_periodic(const std::vector<Grain>& grains, const PackingParams& params, std::uint64_t seed,
                     PeriodicCell& pc, Packing& result) {
  const std::size_t n = grains.size();
  const Aabb& box = params.box;
  const double gap = params.min_gap;
  PackingStats& st = result.stats;
  const Arrangement faces(grains, params);
  Arrangement::Candidate ac;
  PeriodicCell::Candidate cand;
  // Also no vertex of a convex grain within half the gap of a face plane: the mesher
  // may not split a periodic element's faces (mesh/periodic_plc.h), so the cut may
  // leave no feature much smaller than the gap there (a vertex just beyond a face
  // leaves a cap corner of that size).
  // Likewise no grain edge within a tenth of the gap of a box edge, where two faces
  // would cut it at nearly one point.
  auto clear = [&](std::size_t i, const Pose& pose) {
    faces.make_candidate(i, pose, ac);
    const double h = 0.5 * gap;
    // A non-convex (CT) grain has vertices everywhere along a face it crosses; its
    // vertices keep Arrangement::clear_of_faces' distance (a twentieth of the gap).
    if (grains[i].convex)
      for (const Vec3& q : ac.world)
        for (std::size_t k = 0; k < 3; ++k)
          if (std::abs(q[k] - box.lo[k]) < h || std::abs(q[k] - box.hi[k]) < h) return false;
    for (const Triangle& t : grains[i].mesh.triangles)
      for (std::size_t e = 0; e < 3; ++e) {
        const Vec3& u = ac.world[static_cast<std::size_t>(t[e])];
        const Vec3& v = ac.world[static_cast<std::size_t>(t[(e + 1) % 3])];
        for (std::size_t along = 0; along < 3; ++along) {
          const std::size_t a = (along + 1) % 3, b = (along + 2) % 3;
          for (const double ca : {box.lo[a], box.hi[a]})
            for (const double cb : {box.lo[b], box.hi[b]}) {
              // The segment and the line in the plane normal to the line.
              const double dx = v[a] - u[a], dy = v[b] - u[b], len2 = dx * dx + dy * dy;
              const double s = len2 > 0 ? std::clamp(((ca - u[a]) * dx + (cb - u[b]) * dy) / len2, 0.0, 1.0) : 0.0;
              const double ex = u[a] + s * dx - ca, ey = u[b] + s * dy - cb;
              if (ex * ex + ey * ey < 0.04 * h * h) return false;
            }
        }
      }
    return faces.clear_of_faces(i, ac);
  };
  std::vector<bool> stuck(n, false);
  auto count_stuck = [&] {
    int c = 0;
    for (std::size_t i = 0; i < n; ++i) c += (stuck[i] = !clear(i, pc.pose(i)));
    return c;
  };
  const Vec3 L = box.size();
  auto near = [&](std::size_t i, std::size_t j) {
    Vec3 d = pc.center(j) - pc.center(i);
    for (std::size_t k = 0; k < 3; ++k) d[k] -= L[k] * std::round(d[k] / L[k]);
    const double rr = grains[i].bounding_sphere.radius + grains[j].bounding_sphere.radius + 2.0 * gap;
    return norm2(d) < rr * rr;
  };
  // Sweeps of small random moves of the grains off the faces and of their neighbours
  // (which make room, staying clear), until none is left on a face.
  auto clear_faces = [&](int attempt) {
    for (int sweep_cut = 0; sweep_cut < kCutSweeps && count_stuck() > 0; ++sweep_cut)
      for (std::size_t i = 0; i < n; ++i) {
        bool move = stuck[i];
        for (std::size_t j = 0; j < n && !move; ++j) move = stuck[j] && near(i, j);
        if (!move) continue;
        const auto stream = static_cast<std::uint64_t>(attempt) * kCutSweeps + static_cast<std::uint64_t>(sweep_cut);
        Rng rng(seed, Stream::MonteCarlo, kCutStream + 1 + stream, i);
        Pose p = pc.pose(i);
        const double angle = rng.uniform(-1.0, 1.0) * std::min(0.1, 2.0 * gap / grains[i].bounding_sphere.radius);
        p.rotation = rotation_about_axis(rng.unit_vector(), angle) * p.rotation;
        p.translation += rng.unit_vector() * (rng.uniform() * 2.0 * gap);
        ++st.cut_moves_tried;
        pc.make(i, p, cand);
        pc.wrap(cand);
        const bool now_clear = clear(i, cand.pose);
        if ((stuck[i] || now_clear) && pc.try_move(i, cand)) {
          ++st.cut_moves_accepted;
          stuck[i] = !now_clear;
        }
      }
  };
  // Near jamming a grain on a face may find no room to move clear; the whole packing
  // then moves through the cell by a random offset (the same periodic packing, cut
  // elsewhere) and the clearing starts again, up to kCutAttempts times.
  Rng offsets(seed, Stream::MonteCarlo, kCutStream);
  for (int attempt = 0; attempt < kCutAttempts && count_stuck() > 0; ++attempt) {
    if (attempt > 0) {
      const Vec3 offset{offsets.uniform() * L.x, offsets.uniform() * L.y, offsets.uniform() * L.z};
      for (std::size_t k = 0; k < 3; ++k) st.box_offset[k] = std::fmod(st.box_offset[k] + offset[k], L[k]);
      for (std::size_t i = 0; i < n; ++i) {
        Pose p = pc.pose(i);
        p.translation += offset;
        pc.make(i, p, cand);
        pc.commit(i, cand);  // every grain moves alike: the gaps stay
      }
      if (count_stuck() == 0) break;
    }
    clear_faces(attempt);
  }
  st.face_clearance_violations = count_stuck();
  if (st.face_clearance_violations > 0)
    throw UnreachableTarget("the Monte Carlo packing could not move " + std::to_string(st.face_clearance_violations) +
                                " grains clear of the periodic cell's faces (min_gap from every face plane, no grazing "
                                "cut, no vertex within half the gap of one) at " + std::to_string(kCutAttempts) +
                                " places of the cell; another seed, or a lower grain fraction, may",
                            params.volume_fraction);
  std::vector<Pose> poses(n);
  for (std::size_t i = 0; i < n; ++i) poses[i] = pc.pose(i);
  const Packing imaged = periodic_images(grains, poses, box);
  result.poses = imaged.poses;
  result.image_of = imaged.image_of;
  st.images = static_cast<int>(result.image_of.size());
  const std::vector<Grain> all = with_images(grains, result);
  if (const int uncapped = uncapped_cuts(all, result.poses, box); uncapped > 0)
    throw UnreachableTarget("the Monte Carlo packing left " + std::to_string(uncapped) + " grains whose cut at the "
                                "periodic cell's faces cannot be capped (a degenerate cut of a non-convex grain); "
                                "another seed may",
                            params.volume_fraction);
  st.fraction = box_fraction(all, result.poses, box);
  const Vec3 centre = box.center(), quarter = box.size() * 0.25;
  const Aabb core{centre - quarter, centre + quarter};
  st.octant_grain_fractions = st.octant_grain_fractions_before_relaxation = octant_fractions(all, result.poses, box);
  st.core_grain_fraction = st.core_grain_fraction_before_relaxation = box_fraction(all, result.poses, core);
}

}  // namespace

Packing pack_monte_carlo(const std::vector<Grain>& grains, const PackingParams& params, std::uint64_t seed,
                         const ProgressCallback& progress) {
  const std::size_t n = grains.size();
  const Aabb& box = params.box;
  const double vbox = box.volume(), target = params.volume_fraction, tol = params.fraction_tolerance;
  const double gap = params.min_gap;
  Packing result;
  PackingStats& st = result.stats;
  Progress report(progress, "packing");

  double total = 0.0, mean_size = 0.0;
  for (const Grain& g : grains) { total += g.volume; mean_size += g.size; }
  mean_size /= static_cast<double>(n);
  // The cell holds every grain at the target fraction; it has the box's shape and
  // must hold the box, and be at least an interaction length wide so that no grain
  // meets its own image.
  const double scale_target = params.periodic ? 1.0 : std::cbrt(total / target / vbox);
  // Periodic: the cell is the box, so the grains must be what it holds at the target
  // (grains_filling); a box cut would not change the fraction.
  if (params.periodic && !(std::abs(total / (target * vbox) - 1.0) <= 1e-9))
    throw std::invalid_argument("packing: a periodic cell needs grains of total volume volume_fraction x box volume "
                                "(grains_filling); these hold " + fmt(total / vbox, 6) + " of it");
  // Contacts by removal: compressed as far as the grains go (toward an unreachable
  // 0.95), then grains are taken out down to the target.
  const bool jam_mode = params.contacts_by_removal;
  const Vec3 cell_target = jam_mode ? box.size() * std::cbrt(total / 0.95 / vbox)
                           : params.periodic ? box.size() : box.size() * scale_target;
  if (scale_target < 1.0) {
    const double per_grain = total / static_cast<double>(n);
    const auto needed = static_cast<long long>(std::ceil(target * vbox / per_grain));
    throw UnreachableTarget("grain volume fraction " + fmt(target, 3) + " cannot be reached: the " +
                                std::to_string(n) + " grains fill only " + fmt(total / vbox, 3) +
                                " of the box, and the Monte Carlo packing cuts the box from a periodic cell "
                                "holding all of them (grains.count: at least " + std::to_string(needed) + ")",
                            total / vbox);
  }
  const double start = std::min(kStartFraction, target);
  PeriodicCell pc(grains, gap, box.lo, box.size() * std::cbrt(total / start / vbox));
  const double min_edge = std::min({cell_target.x, cell_target.y, cell_target.z});
  if (min_edge < pc.reach())
    throw UnreachableTarget("the Monte Carlo packing's periodic cell (" + fmt(min_edge, 1) +
                                " um at its narrowest) must be at least the largest grain diameter plus the gap (" +
                                fmt(pc.reach(), 1) + " um): more grains (grains.count)",
                            total / vbox);

  // --- 1. Random start.
  auto t0 = Clock::now();
  PeriodicCell::Candidate cand;
  for (std::size_t i = 0; i < n; ++i) {
    Rng rng(seed, Stream::MonteCarlo, kStartStream, i);
    bool placed = false;
    for (int attempt = 0; attempt < 10000 && !placed; ++attempt) {
      Pose p;
      p.rotation = rng.rotation();
      const Vec3 at{box.lo.x + rng.uniform() * pc.cell().x, box.lo.y + rng.uniform() * pc.cell().y,
                    box.lo.z + rng.uniform() * pc.cell().z};
      p.translation = at - p.rotation * grains[i].bounding_sphere.center;
      pc.make(i, p, cand);
      if (pc.separated(i, cand)) {
        pc.commit(i, cand);
        placed = true;
      }
    }
    if (!placed)
      throw UnreachableTarget("the Monte Carlo packing's random start found no free place for grain " +
                                  std::to_string(i) + " in 10000 tries",
                              0.0);
  }
  auto fraction_now = [&] {
    const Vec3 c = pc.cell();
    return total / (c.x * c.y * c.z);
  };
  st.start_fraction = fraction_now();
  st.lattice_seconds = seconds_since(t0);

  // --- 2. Compression, 3. sweeps at the final fraction.
  t0 = Clock::now();
  double dt = 0.25 * mean_size, dr = 0.25, shrink = 0.02;
  std::uint64_t sweep = 0;
  std::vector<double> history;
  // One sweep of moves of every grain (or only of those closer than min_gap to a
  // neighbour, after a shrink; their steps do not adapt the sizes).
  // sticky: the sweeps at the final fraction with the contact attraction
  // (PackingParams::stickiness): a valid move that changes the grain's contacts by dN
  // is kept with probability min(1, exp(stickiness dN)), Metropolis's rule for an
  // energy of -stickiness kT per contact (a square well of width contact_range
  // beyond the gap: sticky hard particles).
  const double contact_range = gap + params.contact_range;
  auto mc_sweep = [&](long long& tried, long long& accepted, bool only_too_close, bool sticky = false) {
    long long ok = 0, moved = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if ((only_too_close && !pc.too_close(i)) || !pc.placed(i)) continue;
      ++moved;
      Rng rng(seed, Stream::MonteCarlo, sweep, i);
      Pose p = pc.pose(i);
      const Vec3 c = pc.center(i);
      const Vec3 move{rng.uniform(-1.0, 1.0) * dt, rng.uniform(-1.0, 1.0) * dt, rng.uniform(-1.0, 1.0) * dt};
      const Mat3 turn = rotation_about_axis(rng.unit_vector(), rng.uniform(-1.0, 1.0) * dr);
      // Rotate about the bounding-sphere centre, then translate.
      p.rotation = turn * p.rotation;
      p.translation = c + move - p.rotation * grains[i].bounding_sphere.center;
      pc.make(i, p, cand);
      if (sticky) {
        const double u = rng.uniform();
        if (!pc.separated(i, cand)) continue;
        const int dn = pc.contacts(i, cand.pose, cand.world, cand.center, contact_range) - pc.contacts(i, contact_range);
        if (dn < 0 && !(u < std::exp(params.stickiness * dn))) continue;
        pc.commit(i, cand);
        ++ok;
        continue;
      }
      if (pc.try_move(i, cand)) ++ok;
    }
    ++sweep;
    tried += moved;
    accepted += ok;
    if (only_too_close) return;
    const double acc = moved > 0 ? static_cast<double>(ok) / static_cast<double>(moved) : 0.0;
    const double f = acc > kTargetAcceptance ? 1.1 : 0.9;
    dt = std::clamp(dt * f, 1e-4 * mean_size, 0.5 * mean_size);
    dr = std::clamp(dr * f, 1e-4, 0.5);
  };
  const double f_start = fraction_now();
  // The compression's part of the stage's progress: its way from the start to the target.
  auto compression_progress = [&] {
    return 0.7 * std::clamp((fraction_now() - f_start) / (target - f_start), 0.0, 1.0);
  };
  // The compression, one sweep and one shrink per pass. The cell shrinks by a relative
  // volume step, clamped at the target cell and so that no two centres come closer by
  // more than min_gap / 2, nor a pair already closer than min_gap by more than its
  // distance allows (exact, PeriodicCell::shrink_limit): surfaces come within the gap,
  // never through each other. The grains caught too close move apart in the following
  // sweeps (their moves never bring a grain closer to more neighbours than it is, nor
  // through one, PeriodicCell::try_move) while the compression goes on; the step
  // shrinks when many pairs are caught and grows when few are. At the target cell the
  // sweeps go on until no pair is left closer than min_gap.
  double best_valid = f_start;  // the densest fraction with no pair closer than min_gap
  // Isobaric (NPT) Monte Carlo of hard particles, as in the compressions of Haji-Akbari
  // et al. 2009 (volume moves of Eppenga & Frenkel, Mol. Phys. 52, 1303, 1984): after
  // each sweep a random change of ln V, kept with probability
  // min(1, exp(-P* dV / <v> + N ln(V'/V))) if no pair comes closer than min_gap
  // (a walk in ln V has N + 1 there, Frenkel & Smit 2002, 5.4; a 1/N part of the
  // pressure, which does not matter to a compression),
  // where P* = beta P <v> is the reduced pressure. Unlike the shrinking compression
  // (an infinite pressure) the cell may also grow, so caged grains get room to
  // rearrange; the pressure rises step by step, a slow compression, until the
  // fraction reaches the target. Every state is valid (no pair closer than min_gap).
  // to_jam (contacts by removal): the sweeps end where the grains jam at the largest
  // pressure, with no error.
  // packing.max_sweeps spent below the target: the refusal names the densest fraction.
  auto sweeps_spent = [&] {
    return UnreachableTarget("grain volume fraction " + fmt(target, 3) + " could not be reached: the Monte Carlo "
                                 "compression reached " + fmt(best_valid, 4) + " after " +
                                 std::to_string(st.compaction_sweeps) + " sweeps (packing.max_sweeps)",
                             best_valid);
  };
  double shown = 0.0;  // the progress reported so far (never reported lower)
  auto compress_under_pressure = [&](bool to_jam) {
    const double v_mean = total / static_cast<double>(n);
    double pstar = kStartPressure;
    const double shown_at_start = shown;
    double dlnv = 1e-3;
    PeriodicCell::Snapshot snap;
    std::vector<double> best_at;  // best_valid at each pressure step at the largest pressure
    for (int k = 1;; ++k) {
      const Vec3 c = pc.cell();
      if (!(c.x > cell_target.x * (1.0 + 1e-12))) {
        // Denser than the target: the cell grows to it if no pair comes closer than
        // min_gap (growing moves centres apart, which nearly always holds).
        pc.save(snap);
        pc.scale_unchecked(cell_target.x / c.x);
        pc.set_cell_size(cell_target);  // exactly (each axis rounded alike on the way)
        if (pc.all_separated()) {
          pc.recount();  // no pair closer than min_gap: every count 0
          return;
        }
        pc.restore(snap);
      }
      if (st.compaction_sweeps >= params.max_sweeps) {
        if (to_jam) return;  // the sweeps allowed are spent: jammed here, as the shrinking would be
        throw sweeps_spent();
      }
      ++st.compaction_sweeps;
      mc_sweep(st.compaction_moves_tried, st.compaction_moves_accepted, false);
      // The volume move's stream: sub-index n of the next sweep's index (its grains use
      // 0..n-1), so no other draw shares it.
      Rng rng(seed, Stream::MonteCarlo, sweep, n);
      const double lnv = rng.uniform(-1.0, 1.0) * dlnv, u = rng.uniform();
      const double v = c.x * c.y * c.z, dv = v * std::expm1(lnv);
      const double arg = -pstar * dv / v_mean + static_cast<double>(n) * lnv;
      ++st.pressure_sweeps;
      st.final_pressure = pstar;
      bool kept = false;
      if (arg >= 0.0 || u < std::exp(arg)) {
        pc.save(snap);
        pc.scale_unchecked(std::exp(lnv / 3.0));
        kept = pc.all_separated();
        if (!kept) pc.restore(snap);
      }
      if (kept) ++st.volume_moves_accepted;
      dlnv = std::clamp(dlnv * (kept ? 1.05 : 0.98), 1e-8, 0.05);  // about 30 % kept
      best_valid = std::max(best_valid, fraction_now());
      if (k % kPressureSweeps == 0) {
        if (pstar < kMaxPressure) {
          pstar = std::min(pstar * kPressureRate, kMaxPressure);
        } else {
          best_at.push_back(best_valid);
          const std::size_t w = kPressureJamSteps;
          if (best_at.size() > w && best_at.back() - best_at[best_at.size() - 1 - w] < kJamGain) {
            if (to_jam) return;
            throw UnreachableTarget("grain volume fraction " + fmt(target, 3) + " could not be reached: the Monte "
                                        "Carlo compression jammed at " + fmt(best_valid, 4) + " after " +
                                        std::to_string(st.compaction_sweeps) + " sweeps",
                                    best_valid);
          }
        }
      }
      // Progress: the fraction's way to the target or the pressure's way up, whichever
      // is further, never back; forced every 100 sweeps so that a caller can cancel
      // while neither moves (at the largest pressure, or jamming for the contacts).
      const double ramp = std::log(pstar / kStartPressure) / std::log(kMaxPressure / kStartPressure);
      shown = std::max({shown, compression_progress(),
                        shown_at_start + (0.7 - shown_at_start) * ramp});
      report.report(shown, k % 100 == 0);
    }
  };
  const std::size_t many_caught = std::max<std::size_t>(1, n / 50);
  int at_target_for = 0, caught_for = 0;
  double last_scale = 1.0;  // of the last shrink
  auto at_target = [&] { return !(pc.cell().x > cell_target.x * (1.0 + 1e-12)); };
  bool jammed = false, stalled = false;
  int jammed_for = 0;
  while (!(at_target() && pc.violations() == 0)) {
    if (jammed && pc.violations() == 0) break;
    if (jammed && ++jammed_for > kSettleSweeps)
      throw UnreachableTarget("the Monte Carlo compression jammed with " + std::to_string(pc.violations()) +
                                  " pairs closer than min_gap left after " + std::to_string(kSettleSweeps) + " sweeps",
                              best_valid);
    if (jam_mode && st.compaction_sweeps >= params.max_sweeps) jammed = true;
    if (st.compaction_sweeps >= params.max_sweeps && !jam_mode)
      throw sweeps_spent();
    ++st.compaction_sweeps;
    mc_sweep(st.compaction_moves_tried, st.compaction_moves_accepted, false);
    if (pc.violations() == 0) {
      best_valid = std::max(best_valid, fraction_now());
      caught_for = 0;
    } else if (++caught_for > kStuckSweeps) {
      // Caught pairs that do not come apart: the cell grows back by a step (which only
      // moves surfaces apart; no more than the last shrink, which the gap may have held
      // far below the step: grains large against the gap), and the steps get smaller.
      // Jammed, the steps are too small to free a pair: the cell grows by 1e-3.
      pc.scale(jammed ? 1.001 : 1.0 / std::max(last_scale, std::cbrt(1.0 - shrink)));
      shrink = std::max(0.5 * shrink, 1e-9);
      caught_for = 0;
    }
    if (!at_target() && !jammed && st.compaction_sweeps % kSweepsPerShrink == 0) {
      const double s_step = std::max({std::cbrt(1.0 - shrink), cell_target.x / pc.cell().x,
                                      1.0 - 0.5 * gap / pc.reach(), pc.shrink_limit(kTouching * gap)});
      ++st.shrinks_tried;
      if (s_step < 1.0) {
        pc.scale(s_step);
        last_scale = s_step;
        ++st.shrinks_accepted;
      }
      shrink = pc.violations() > many_caught ? std::max(0.7 * shrink, 1e-9) : std::min(1.1 * shrink, kMaxShrink);
    } else if (at_target() && ++at_target_for > kSettleSweeps) {
      throw UnreachableTarget("grain volume fraction " + fmt(target, 3) + " could not be reached: at the target the "
                                  "Monte Carlo compression left " + std::to_string(pc.violations()) +
                                  " pairs closer than min_gap after " + std::to_string(kSettleSweeps) + " sweeps",
                              best_valid);
    }
    history.push_back(fraction_now());
    if (history.size() > static_cast<std::size_t>(kJamWindow) &&
        history.back() - history[history.size() - 1 - kJamWindow] < 0.1 * kJamGain && !at_target() && jam_mode)
      jammed = true;  // jammed for the contacts: a tenth of kJamGain (a plain compression hands over at kStallGain)
    if (history.size() > static_cast<std::size_t>(kJamWindow) &&
        history.back() - history[history.size() - 1 - kJamWindow] < kStallGain && !at_target() && !jam_mode) {
      stalled = true;
      break;
    }
    shown = std::max(shown, compression_progress());
    report.report(shown);
  }
  if (stalled) {
    // The shrinking compression creeps here; isobaric sweeps go on from where it
    // stalled. First no pair closer than min_gap: the cell grows back in small steps.
    for (int k = 1; pc.violations() > 0; ++k) {
      if (st.compaction_sweeps >= params.max_sweeps)
        throw sweeps_spent();
      ++st.compaction_sweeps;
      mc_sweep(st.compaction_moves_tried, st.compaction_moves_accepted, false);
      if (k % kStuckSweeps == 0) pc.scale(1.001);
      if (k % 100 == 0) report.report(shown, true);
    }
    compress_under_pressure(false);
  }
  if (jam_mode) compress_under_pressure(true);
  st.compaction_seconds = seconds_since(t0);
  if (jam_mode) remove_to_target(grains, params, seed, pc, total, best_valid, st);
  t0 = Clock::now();
  // Sweeps at the final fraction of hard grains would let a removal's contacts drift
  // apart; sticky ones may follow it.
  const int final_sweeps = jam_mode && !(params.stickiness > 0) ? 0 : params.relax_sweeps;
  for (int k = 0; k < final_sweeps; ++k) {
    ++st.relax_sweeps;
    mc_sweep(st.relax_moves_tried, st.relax_moves_accepted, false, params.stickiness > 0);
    report.report(0.7 + 0.2 * (k + 1.0) / final_sweeps);
  }
  {
    double sum = 0;
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (pc.placed(i)) sum += pc.contacts(i, contact_range), ++kept;
    st.mean_contacts = sum / static_cast<double>(kept);
  }
  st.relaxed_grains = static_cast<int>(n);
  st.cell_size = pc.cell();
  if (params.periodic) {
    finish_periodic(grains, params, seed, pc, result);
    st.relaxation_seconds = seconds_since(t0);
    report.report(1.0);
    return result;
  }

  // --- 4. The box cut: an offset whose box holds the target fraction, by bisection
  // between two sampled offsets on either side of it (the fraction is continuous in
  // the offset, and its mean over all offsets is the cell's, the target).
  Rng cut_rng(seed, Stream::MonteCarlo, kCutStream);
  const Vec3 L = pc.cell();
  auto random_offset = [&] { return Vec3{cut_rng.uniform() * L.x, cut_rng.uniform() * L.y, cut_rng.uniform() * L.z}; };
  // A cut whose grains cannot all be moved clear of the faces, or whose fraction cannot
  // be met, is tried again at other offsets (the offsets' stream goes on).
  for (int attempt = 0;; ++attempt) {
    try {
      auto find_offset = [&] {
        Vec3 below{}, above{};
        double f_below = -1.0, f_above = 2.0;
        bool have_below = false, have_above = false;
        Vec3 closest{};
        double closest_gap = 1e300;
        for (int k = 0; k < 256 && !(have_below && have_above); ++k) {
          const Vec3 o = random_offset();
          const double f = fraction_at(grains, pc, box, o);
          if (std::isnan(f)) continue;
          if (std::abs(f - target) < closest_gap) closest_gap = std::abs(f - target), closest = o;
          if (f <= target && (!have_below || f > f_below)) below = o, f_below = f, have_below = true;
          if (f >= target && (!have_above || f < f_above)) above = o, f_above = f, have_above = true;
        }
        Vec3 offset = closest;
        if (have_below && have_above) {
          double lo = 0.0, hi = 1.0;  // along below -> above
          offset = below;
          for (int it = 0; it < 60; ++it) {
            double mid = 0.5 * (lo + hi);
            Vec3 o = below + (above - below) * mid;
            double f = fraction_at(grains, pc, box, o);
            for (int nudge = 1; std::isnan(f) && nudge <= 10; ++nudge) {  // off a degenerate cut
              mid = 0.5 * (lo + hi) + (hi - lo) * 1e-3 * nudge;
              o = below + (above - below) * mid;
              f = fraction_at(grains, pc, box, o);
            }
            if (std::isnan(f)) break;
            offset = o;
            if (std::abs(f - target) <= tol) break;
            (f < target ? lo : hi) = mid;
          }
        }
        return offset;
      };
      // After a failed offset, the offset is the one of eight (each found as above) with
      // the fewest grains ending within min_gap of a face plane: near jamming such a
      // grain may have no room to move clear.
      Vec3 offset = find_offset();
      if (attempt > 0) {
        int fewest = ends_near_faces(grains, pc, box, offset, gap);
        for (int k = 1; k < kOffsetChoices && fewest > 0; ++k) {
          const Vec3 o = find_offset();
          const int e = ends_near_faces(grains, pc, box, o, gap);
          if (e < fewest) fewest = e, offset = o;
        }
      }
      st.box_offset = offset;

      // The element's grains: each grain at its first image in the box, further images as
      // copies; grains with none stay where they are (outside the box, dropped by the cut).
      const auto inst = instances(grains, pc, box, offset);
      result.poses.resize(n);
      std::vector<bool> used(n, false);
      std::vector<Pose> extra;
      for (std::size_t i = 0; i < n; ++i) {
        result.poses[i] = pc.pose(i);
        result.poses[i].translation -= offset + Vec3{L.x, L.y, L.z} * 2.0;  // far outside unless an image is in
      }
      for (const auto& [i, pose] : inst) {
        if (!used[i]) {
          used[i] = true;
          result.poses[i] = pose;
        } else {
          extra.push_back(pose);
          result.image_of.push_back(static_cast<std::int32_t>(i));
        }
      }
      result.poses.insert(result.poses.end(), extra.begin(), extra.end());
      st.images = static_cast<int>(extra.size());

      // Clear the box faces and meet the fraction exactly, with the paper method's
      // arrangement (its face-clearance rule and exact in-box volumes) over the grains in
      // the box and their images.
      const std::vector<Grain> all = with_images(grains, result);
      Arrangement arr(all, params);
      std::vector<std::size_t> nudged;
      for (std::size_t i = 0; i < all.size(); ++i) {
        // A non-convex grain whose cut the clipper cannot cap moves by a hair (checked
        // against its neighbours below).
        for (int nudge = 1; nudge <= 20; ++nudge) {
          Arrangement::Candidate probe;
          arr.make_candidate(i, result.poses[i], probe);
          if (std::isfinite(safe_volume_in_box(arr, i, probe))) break;
          if (nudge == 20)
            throw UnreachableTarget("the Monte Carlo packing could not cut grain " + std::to_string(all[i].id) +
                                        " at the box faces (a degenerate cut of a non-convex grain); another seed may",
                                    target);
          result.poses[i].translation += Vec3{1.0, 0.618, 0.382} * (1e-3 * gap);
          if (nudged.empty() || nudged.back() != i) nudged.push_back(i);
        }
        arr.place(i, result.poses[i]);
      }
      for (std::size_t i : nudged) {
        Arrangement::Candidate probe;
        arr.make_candidate(i, arr.pose(i), probe);
        if (!arr.separated(i, probe))
          throw UnreachableTarget("the Monte Carlo packing could not cut grain " + std::to_string(all[i].id) +
                                      " at the box faces without bringing it within min_gap of a neighbour; another "
                                      "seed may",
                                  target);
      }
      // Sweeps of small random moves, each keeping the gap, until no grain is left that
      // ends within min_gap of a face plane or cuts one at a grazing angle
      // (Arrangement::clear_of_faces): such a grain may move anywhere, and the grains
      // wholly inside the box near it make room, staying wholly inside. Grains cut by a
      // face and clear of it stay: with no neighbours beyond the face they would drift out.
      Arrangement::Candidate ac, scratch;
      std::vector<bool> stuck(all.size(), false);
      // A grain in the box or within min_gap of it, whose cut (or touch) the mesher sees.
      const Aabb grown{box.lo - Vec3{gap, gap, gap}, box.hi + Vec3{gap, gap, gap}};
      auto near_box = [&](const Arrangement::Candidate& c) {
        Vec3 lo = c.world.front(), hi = lo;
        for (const Vec3& q : c.world) lo = cwise_min(lo, q), hi = cwise_max(hi, q);
        return lo.x <= grown.hi.x && lo.y <= grown.hi.y && lo.z <= grown.hi.z && hi.x >= grown.lo.x &&
               hi.y >= grown.lo.y && hi.z >= grown.lo.z;
      };
      std::vector<Vec3> sphere_centre(all.size());  // kept current below
      auto whole = [&](std::size_t i, double inside) { return inside >= all[i].volume * (1.0 - 1e-12); };
      auto count_stuck = [&] {
        int c = 0;
        for (std::size_t i = 0; i < all.size(); ++i) {
          arr.make_candidate(i, arr.pose(i), ac);
          sphere_centre[i] = ac.center;
          stuck[i] = near_box(ac) && !arr.clear_of_faces(i, ac);
          c += stuck[i];
        }
        return c;
      };
      // After a failed offset, a stuck grain first tries the shortest move along a face
      // normal that puts its end min_gap off that face plane, out of the box or into it
      // (near jamming the random moves rarely find room; outward is mostly free).
      auto clear_along_normal = [&](std::size_t i) {
        arr.make_candidate(i, arr.pose(i), ac);
        Vec3 lo_w = ac.world.front(), hi_w = lo_w;
        for (const Vec3& q : ac.world) lo_w = cwise_min(lo_w, q), hi_w = cwise_max(hi_w, q);
        std::vector<std::pair<double, std::size_t>> moves;  // (shift along axis, axis)
        for (std::size_t k = 0; k < 3; ++k)
          for (const double face : {box.lo[k], box.hi[k]})
            for (const double end : {lo_w[k], hi_w[k]})
              if (std::abs(end - face) < gap)
                for (const double side : {-1.0, 1.0}) moves.emplace_back(face + side * 1.01 * gap - end, k);
        std::sort(moves.begin(), moves.end(), [](const auto& a, const auto& b) {
          return std::abs(a.first) < std::abs(b.first) || (std::abs(a.first) == std::abs(b.first) && a < b);
        });
        const Pose from = arr.pose(i);
        for (const auto& [shift, k] : moves) {
          Pose p = from;
          Vec3 d{};
          d[k] = shift;
          p.translation += d;
          ++st.cut_moves_tried;
          arr.make_candidate(i, p, ac);
          const double vin = safe_volume_in_box(arr, i, ac);
          const Vec3 dir = shift > 0 ? d / shift : d / -shift;
          if (std::isfinite(vin) && arr.clear_of_faces(i, ac) && arr.separated(i, ac) &&
              arr.path_separated(i, ac, dir, 0.0, scratch)) {
            sphere_centre[i] = ac.center;
            arr.commit(i, ac, vin);
            ++st.cut_moves_accepted;
            stuck[i] = false;
            return true;
          }
        }
        return false;
      };
      for (int sweep_cut = 0; sweep_cut < kCutSweeps && count_stuck() > 0; ++sweep_cut)
        for (std::size_t i = 0; i < all.size(); ++i) {
          if (!stuck[i] && !whole(i, arr.inside(i))) continue;
          if (!stuck[i]) {
            const double ri = all[i].bounding_sphere.radius;
            bool near = false;
            for (std::size_t j = 0; j < all.size() && !near; ++j) {
              if (!stuck[j]) continue;
              const double rr = ri + all[j].bounding_sphere.radius + 2.0 * gap;
              near = norm2(sphere_centre[j] - sphere_centre[i]) < rr * rr;
            }
            if (!near) continue;
          }
          if (stuck[i] && attempt > 0 && clear_along_normal(i)) continue;
          Rng rng(seed, Stream::MonteCarlo, kCutStream + 1 + static_cast<std::uint64_t>(sweep_cut), i);
          Pose p = arr.pose(i);
          const Vec3 axis = rng.unit_vector();
          const double angle = rng.uniform(-1.0, 1.0) * std::min(0.1, 2.0 * gap / all[i].bounding_sphere.radius);
          p.rotation = rotation_about_axis(axis, angle) * p.rotation;
          p.translation += rng.unit_vector() * (rng.uniform() * 2.0 * gap);
          ++st.cut_moves_tried;
          arr.make_candidate(i, p, ac);
          const bool clear = arr.clear_of_faces(i, ac);
          const double vin = safe_volume_in_box(arr, i, ac);
          if (std::isfinite(vin) && (stuck[i] || (clear && whole(i, vin))) && arr.separated(i, ac) &&
              arr.path_separated(i, ac, axis, angle, scratch)) {
            sphere_centre[i] = ac.center;
            arr.commit(i, ac, vin);
            ++st.cut_moves_accepted;
            stuck[i] = !clear;
          }
        }
      // The exact fraction: a grain crossing a box face moves along the face normal
      // (its volume in the box changes monotonically), bisected onto the target; grains in
      // turn until it is met.
      double fraction = arr.total_inside() / vbox;
      for (std::size_t visit = 0; visit < 3 * all.size() && std::abs(fraction - target) > tol; ++visit) {
        const std::size_t i = visit % all.size();
        if (!(arr.inside(i) > 0.0 && arr.inside(i) < all[i].volume)) continue;
        arr.make_candidate(i, arr.pose(i), ac);
        Vec3 lo_w = ac.world.front(), hi_w = lo_w;
        for (const Vec3& q : ac.world) lo_w = cwise_min(lo_w, q), hi_w = cwise_max(hi_w, q);
        std::size_t axis = 0;
        double sign = 0.0;
        for (std::size_t k = 0; k < 3 && sign == 0.0; ++k) {
          if (lo_w[k] < box.lo[k] && hi_w[k] > box.lo[k]) axis = k, sign = 1.0;       // crosses the low face: +k is inward
          else if (lo_w[k] < box.hi[k] && hi_w[k] > box.hi[k]) axis = k, sign = -1.0;
        }
        if (sign == 0.0) continue;
        if (fraction > target) sign = -sign;  // outward
        Vec3 dir{};
        dir[axis] = sign;
        const double reach = hi_w[axis] - lo_w[axis];
        const Pose from = arr.pose(i);
        auto at = [&](double lambda, Arrangement::Candidate& c) {
          Pose p = from;
          p.translation += dir * (lambda * reach);
          arr.make_candidate(i, p, c);
          return fraction + (safe_volume_in_box(arr, i, c) - arr.inside(i)) / vbox;
        };
        // Same side of the target as now: this grain alone cannot close the gap, it goes
        // all the way (and the next grain does the rest); else bisection.
        auto same_side = [&](double f) { return (f - target) * (fraction - target) > 0; };
        double lambda = 1.0, f = at(1.0, ac);
        if (!same_side(f)) {
          double lo = 0.0, hi = 1.0;
          for (int it = 0; it < 100 && std::abs(f - target) > tol; ++it) {
            lambda = 0.5 * (lo + hi);
            f = at(lambda, ac);
            (same_side(f) ? lo : hi) = lambda;
          }
        }
        // Blocked there (a neighbour, or the face rule): the longest valid part of the
        // move, bisected, so that the grain still brings the fraction closer.
        auto valid = [&](double l) {
          return std::isfinite(at(l, ac)) && arr.separated(i, ac) && arr.clear_of_faces(i, ac) &&
                 arr.path_separated(i, ac, Vec3{1, 0, 0}, 0.0, scratch);
        };
        ++st.cut_moves_tried;
        if (!valid(lambda)) {
          double ok = 0.0, bad = lambda;
          for (int it = 0; it < 30; ++it) {
            const double mid = 0.5 * (ok + bad);
            (valid(mid) ? ok : bad) = mid;
          }
          lambda = ok;
          if (lambda == 0.0 || !valid(lambda)) continue;
        }
        arr.commit(i, ac, arr.volume_in_box(i, ac));
        ++st.cut_moves_accepted;
        fraction = arr.total_inside() / vbox;
      }
      st.relaxation_seconds = seconds_since(t0);
      if (std::abs(fraction - target) > tol)
        throw UnreachableTarget("grain volume fraction " + fmt(target, 3) + " could not be met in the box cut from the "
                                    "Monte Carlo packing: the closest was " + fmt(fraction, 6),
                                fraction);
      result.poses = arr.poses();
      st.fraction = fraction;
      const Vec3 centre = box.center(), quarter = box.size() * 0.25;
      const Aabb core{centre - quarter, centre + quarter};
      st.octant_grain_fractions = st.octant_grain_fractions_before_relaxation = octant_fractions(all, result.poses, box);
      st.core_grain_fraction = st.core_grain_fraction_before_relaxation = box_fraction(all, result.poses, core);
      for (std::size_t i = 0; i < all.size(); ++i) {
        arr.make_candidate(i, arr.pose(i), ac);
        st.face_clearance_violations += near_box(ac) && !arr.clear_of_faces(i, ac);
      }
      if (st.face_clearance_violations > 0)
        throw UnreachableTarget("the Monte Carlo packing could not move " + std::to_string(st.face_clearance_violations) +
                                    " grains clear of the box faces (min_gap from every face plane, no grazing cut) "
                                    "after the box cut; another seed, or a lower grain fraction, may",
                                fraction);
      // Every cut as the element will make it: an offset that leaves one the element
      // cannot cap fails, and the next attempt takes another.
      const int uncapped = uncapped_cuts(all, result.poses, box);
      if (uncapped > 0)
        throw UnreachableTarget("the Monte Carlo packing left " + std::to_string(uncapped) + " grains whose cut at the "
                                    "box faces cannot be capped (a degenerate cut of a non-convex grain); another "
                                    "seed may",
                                fraction);
      report.report(1.0);
      return result;
    } catch (const UnreachableTarget&) {
      if (attempt + 1 >= kCutAttempts) throw;
      result.poses.clear();
      result.image_of.clear();
      st.face_clearance_violations = 0;
    }
  }
}

}  // namespace vitrify
