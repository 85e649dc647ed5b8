// Smallest enclosing sphere: Welzl's randomized incremental algorithm (E. Welzl,
// "Smallest enclosing disks (balls and ellipsoids)", 1991) in the move-to-front form
// with pivoting of B. Gaertner ("Fast and robust smallest enclosing balls", ESA 1999).
//
// Determinism: no shuffling. Points are processed in input order and reordered only
// by the move-to-front rule, so the result is a pure function of the input sequence.
// (Welzl's expected-linear bound needs a random order; move-to-front plus pivoting is
// fast in practice and the inputs here are small, 4-200 grain vertices.)
//
// Numerics:
//  * All work is done relative to the centre of the bounding box, so coordinates of
//    ~1e4 with grains of size ~1 do not cost precision in the circumcentre formulas.
//  * "Is p outside the current ball?" uses a tolerance relative to the squared extent
//    of the point set, so round-off never makes a point that lies on the sphere
//    (cospherical inputs, duplicates) re-enter the support set.
//  * circumsphere() rejects affinely dependent support sets with a relative test; a
//    rejected push is skipped, as in Gaertner's implementation. In exact arithmetic a
//    point outside the ball of a support set S is never in aff(S) (Welzl's invariant),
//    so a rejection only happens for points outside by round-off.
//  * The reported radius is not the circumradius of the final support set but
//    max_i distance(points[i], center), evaluated with the same `distance()` on the
//    original (untranslated) input and the returned centre. Hence
//    `distance(p, s.center) <= s.radius` holds exactly, bit for bit, for every input
//    point, whatever tolerance decisions were made above; the extra over the true
//    minimum is at round-off level.
#include "vitrify/geometry/bounding_sphere.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

namespace vitrify {
namespace {

// Affine dependence threshold for circumsphere(), relative to the longest edge: a
// set whose last point is within 1e-12 L of the affine hull of the others (collinear
// triangle, flat tetrahedron) is rejected. Such sets have circumradii ~1e12 times
// their size, so they are never the support of a minimal ball that matters.
constexpr double kDegenerateTol = 1e-12;

// Containment threshold for the incremental algorithm, relative to the squared
// extent of the point set (squared distances). Round-off in a squared distance in
// local coordinates is a few ulps of the extent^2 (~1e-15), so 1e-13 keeps points on
// the sphere from being pushed again while changing the radius by at most ~1e-13.
constexpr double kContainTol = 1e-13;

double max_abs_coord(const Vec3& p) {
  return std::max(std::abs(p.x), std::max(std::abs(p.y), std::abs(p.z)));
}

// Move-to-front state of Gaertner's miniball: the list L (here a vector whose
// prefix order is changed only by move_to_front), the current support set B, and
// the current ball, which is the ball of the support set at the deepest successful
// push and therefore (Welzl's lemma) the ball of the processed prefix.
class MoveToFront {
 public:
  MoveToFront(std::vector<Vec3> points, double threshold)
      : pts_(std::move(points)), threshold_(threshold) {}

  // Gaertner's pivot_mb: repeatedly pick the point of maximum excess as a pivot and
  // rebuild the ball with it forced onto the boundary; the radius grows strictly in
  // each round, which is what guarantees termination.
  void solve() {
    const std::size_t n = pts_.size();
    std::size_t t = 1;
    mtf(t);  // ball of the first point
    // Strict radius growth bounds the loop in exact arithmetic; the cap only guards
    // against round-off stalls (a handful of rounds is typical).
    for (int round = 0; round < 10000; ++round) {
      std::size_t pivot = n;
      double max_e = threshold_;
      for (std::size_t k = t; k < n; ++k) {
        const double e = excess(pts_[k]);
        if (e > max_e) {
          max_e = e;
          pivot = k;
        }
      }
      if (pivot == n) break;  // every point contained
      t = support_end_;
      if (t == pivot) ++t;
      const double old_r2 = r2_;
      push(pts_[pivot]);  // support is empty here, so this cannot fail
      mtf(support_end_);
      pop();
      move_to_front(pivot);
      // t is a list position in Gaertner's code; keep it on the same element.
      if (t < pivot) ++t;
      if (!(r2_ > old_r2)) break;
    }
  }

  const Vec3& center() const { return center_; }

 private:
  // Gaertner's mtf_mb: smallest ball of pts_[0, end) with the current support set on
  // its boundary (Welzl 1991, with move-to-front instead of random choice).
  void mtf(std::size_t end) {
    support_end_ = 0;
    if (m_ == 4) return;  // four affinely independent points fix the ball in 3-D
    for (std::size_t k = 0; k < end; ++k) {
      if (excess(pts_[k]) > threshold_ && push(pts_[k])) {
        mtf(k);
        pop();
        move_to_front(k);
      }
    }
  }

  double excess(const Vec3& p) const { return norm2(p - center_) - r2_; }

  bool push(const Vec3& p) {
    support_[m_] = p;
    Sphere s;
    if (!circumsphere(support_, m_ + 1, s)) return false;
    center_ = s.center;
    r2_ = s.radius * s.radius;
    ++m_;
    return true;
  }

  // Only the support shrinks; the current ball stays the one just computed, which is
  // the correct ball for the caller's remaining loop (Welzl's lemma).
  void pop() { --m_; }

  void move_to_front(std::size_t j) {
    if (support_end_ <= j) ++support_end_;
    std::rotate(pts_.begin(), pts_.begin() + static_cast<std::ptrdiff_t>(j),
                pts_.begin() + static_cast<std::ptrdiff_t>(j) + 1);
  }

  std::vector<Vec3> pts_;
  double threshold_;
  Vec3 support_[4];
  int m_ = 0;
  Vec3 center_{};
  // -inf: the empty ball; every point is outside it, whatever the threshold.
  double r2_ = -std::numeric_limits<double>::infinity();
  std::size_t support_end_ = 0;
};

}  // namespace

bool circumsphere(const Vec3* points, int count, Sphere& out) {
  if (points == nullptr || count < 1 || count > 4) return false;
  const Vec3 p0 = points[0];
  if (count == 1) {
    out = Sphere{p0, 0.0};
    return true;
  }

  double max_edge2 = 0.0, mag = 0.0;
  for (int i = 0; i < count; ++i) {
    mag = std::max(mag, max_abs_coord(points[i]));
    for (int j = i + 1; j < count; ++j) max_edge2 = std::max(max_edge2, norm2(points[i] - points[j]));
  }
  // Absolute length below which the geometry is round-off of the coordinates
  // themselves (a few ulps of the largest coordinate): far from the origin, points
  // that are coplanar up to rounding must still count as coplanar.
  const double noise = 16.0 * DBL_EPSILON * mag;
  if (max_edge2 <= noise * noise) return false;  // all points coincide
  const double max_edge = std::sqrt(max_edge2);
  // Dependence test on the thickness h of the set (height of the triangle over its
  // longest edge, ~height of the tetrahedron over a face), measured via |a x b| = L h
  // and |det| ~ L^2 h (L = longest edge): dependent if h <= kDegenerateTol L + noise.
  const double min_height = kDegenerateTol * max_edge + noise;

  // Circumcentre relative to p0, x = c - p0, from 2 a_i . x = |a_i|^2 with x in the
  // span of the a_i = p_i - p0.
  Vec3 x;
  if (count == 2) {
    x = (points[1] - p0) * 0.5;
  } else if (count == 3) {
    const Vec3 a = points[1] - p0, b = points[2] - p0;
    const Vec3 n = cross(a, b);
    const double n2 = norm2(n);
    const double min_n = min_height * max_edge;
    if (!(n2 > min_n * min_n)) return false;  // collinear
    // Standard closed form of the circumcentre in the plane of the triangle.
    x = cross(b * norm2(a) - a * norm2(b), n) / (2.0 * n2);
  } else {
    const Vec3 a = points[1] - p0, b = points[2] - p0, c = points[3] - p0;
    const Vec3 bc = cross(b, c), ca = cross(c, a), ab = cross(a, b);
    const double det = dot(a, bc);
    if (!(std::abs(det) > min_height * max_edge2)) return false;  // coplanar
    // Cramer's rule for the 3x3 system with rows a, b, c.
    x = (bc * norm2(a) + ca * norm2(b) + ab * norm2(c)) / (2.0 * det);
  }
  out.center = p0 + x;
  // Max over the defining points rather than |x|, so that each of them is inside the
  // returned sphere despite round-off (they are equidistant in exact arithmetic).
  double r = 0.0;
  for (int i = 0; i < count; ++i) r = std::max(r, distance(points[i], out.center));
  out.radius = r;
  return true;
}

Sphere min_enclosing_sphere(const std::vector<Vec3>& points) {
  if (points.empty()) throw std::invalid_argument("min_enclosing_sphere: empty point set");
  Vec3 lo = points.front(), hi = points.front();
  for (const Vec3& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw std::invalid_argument("min_enclosing_sphere: non-finite coordinate");
    lo = cwise_min(lo, p);
    hi = cwise_max(hi, p);
  }
  // Local frame at the bounding-box centre (order independent: min/max are exact).
  const Vec3 origin = (lo + hi) * 0.5;
  std::vector<Vec3> local;
  local.reserve(points.size());
  double scale2 = 0.0;
  for (const Vec3& p : points) {
    local.push_back(p - origin);
    scale2 = std::max(scale2, norm2(local.back()));
  }

  MoveToFront solver(std::move(local), kContainTol * scale2);
  solver.solve();

  Sphere result;
  result.center = origin + solver.center();
  // Exact containment: the radius is the largest distance from the returned centre to
  // an input point, computed exactly as a caller would (see the file comment).
  double r = 0.0;
  for (const Vec3& p : points) r = std::max(r, distance(p, result.center));
  result.radius = r;
  return result;
}

}  // namespace vitrify
