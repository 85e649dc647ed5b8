// GJK distance between convex hulls of vertex arrays.
//
// References:
//  * E. G. Gilbert, D. W. Johnson, S. S. Keerthi, "A fast procedure for computing the
//    distance between complex objects in three-dimensional space", IEEE J. Robotics
//    and Automation 4(2), 1988 (the iteration, support mapping of the Minkowski
//    difference A - B, the bounds v.w/|v| <= d <= |v|).
//  * G. van den Bergen, "A fast and robust GJK implementation for collision detection
//    of convex objects", J. Graphics Tools 4(2), 1999 (termination tests: relative
//    |v|^2 - v.w, duplicate support point, no progress, |v| ~ 0).
//  * M. Montanari, N. Petrinic, E. Barbieri, "Improving the GJK algorithm for faster
//    and more reliable distance queries between convex objects", ACM TOG 36(3), 2017
//    (the "signed volumes" sub-algorithm used below in place of Johnson's cofactor
//    recursion: barycentric coordinates of the origin's projection from signed
//    volumes/areas; when a coordinate is non-positive, recurse only into the facets
//    that face the origin and keep the closest result).
//
// Everything lives on the stack (fixed arrays of at most 4 simplex vertices), so a
// call performs no allocation and touches no shared state: deterministic and
// thread-safe. Inputs with na == 0 or nb == 0 have an empty hull; we report an
// infinite distance (and `separated_by` true) rather than reading out of bounds.
#include "geometry/collision.h"

#include <cmath>
#include <limits>

namespace vitrify {
namespace {

constexpr int kMaxIterations = 100;
// Stop when |v|^2 - v.w <= kRelTol |v|^2, i.e. |v| exceeds the true distance by at
// most a relative kRelTol (GJK's duality gap: d >= v.w / |v|).
constexpr double kRelTol = 1e-12;
// |v|^2 <= kContactTol2 * max|w_i|^2: the origin is within ~1e-14 of the simplex
// size from the Minkowski difference -- below what doubles can resolve; call it contact.
constexpr double kContactTol2 = 1e-28;
// Triangle treated as degenerate when |n|^2 <= kFlatTri |e1|^2 |e2|^2 (sin^2 of angle),
// tetrahedron when |det| <= kFlatTet |e1||e2||e3|. Degenerate simplices are resolved by
// their lower-dimensional faces, which is exact for the closest point anyway.
constexpr double kFlatTri = 1e-24;
constexpr double kFlatTet = 1e-12;

// Closest point of a sub-simplex to the origin: which input vertices support it
// (indices into the caller's point array) and their barycentric weights.
struct SubResult {
  int n = 0;
  int idx[4] = {0, 0, 0, 0};
  double lam[4] = {0.0, 0.0, 0.0, 0.0};
  Vec3 v{};
  double vv = std::numeric_limits<double>::infinity();
};

inline void keep_closer(const SubResult& cand, SubResult& best) {
  if (cand.vv < best.vv) best = cand;
}

inline void closest_vertex(const Vec3* s, int i, SubResult& r) {
  r.n = 1;
  r.idx[0] = i;
  r.lam[0] = 1.0;
  r.v = s[i];
  r.vv = norm2(s[i]);
}

// Segment s[i]s[j]: project the origin onto the line and clamp (the 1-simplex case;
// the two Voronoi regions beyond the end points reduce to a vertex).
void closest_segment(const Vec3* s, int i, int j, SubResult& r) {
  const Vec3 t = s[j] - s[i];
  const double tt = norm2(t);
  const double u = -dot(s[i], t);  // tt * (parameter of the projection)
  if (!(tt > 0.0) || u <= 0.0) return closest_vertex(s, i, r);
  if (u >= tt) return closest_vertex(s, j, r);
  const double mu = u / tt;
  r.n = 2;
  r.idx[0] = i;
  r.idx[1] = j;
  r.lam[0] = 1.0 - mu;
  r.lam[1] = mu;
  r.v = s[i] + t * mu;
  r.vv = norm2(r.v);
}

// Triangle s[i]s[j]s[k]. Barycentric coordinates of the origin's projection are
// signed areas against the normal n (so the out-of-plane part of the origin drops
// out). Coordinates are formed relative to s[i] so that their rounding error grows
// only linearly with the distance of the triangle from the origin.
void closest_triangle(const Vec3* s, int i, int j, int k, SubResult& r) {
  const Vec3 a = s[i];
  const Vec3 e1 = s[j] - a, e2 = s[k] - a;
  const Vec3 n = cross(e1, e2);
  const double nn = norm2(n);
  SubResult best, cand;
  if (!(nn > kFlatTri * norm2(e1) * norm2(e2))) {
    // Collinear or repeated points: the hull is the union of the edges.
    closest_segment(s, i, j, cand); keep_closer(cand, best);
    closest_segment(s, j, k, cand); keep_closer(cand, best);
    closest_segment(s, k, i, cand); keep_closer(cand, best);
    r = best;
    return;
  }
  const Vec3 q = -a;
  const double cj = dot(cross(q, e2), n);
  const double ck = dot(cross(e1, q), n);
  const double ci = nn - cj - ck;
  if (ci > 0.0 && cj > 0.0 && ck > 0.0) {
    const double lj = cj / nn, lk = ck / nn;
    r.n = 3;
    r.idx[0] = i; r.idx[1] = j; r.idx[2] = k;
    r.lam[0] = 1.0 - lj - lk; r.lam[1] = lj; r.lam[2] = lk;
    r.v = a + e1 * lj + e2 * lk;
    r.vv = norm2(r.v);
    return;
  }
  // The projection is outside: the closest point lies on an edge whose line has the
  // projection on its outer side, i.e. the edge opposite a non-positive coordinate.
  if (ci <= 0.0) { closest_segment(s, j, k, cand); keep_closer(cand, best); }
  if (cj <= 0.0) { closest_segment(s, k, i, cand); keep_closer(cand, best); }
  if (ck <= 0.0) { closest_segment(s, i, j, cand); keep_closer(cand, best); }
  r = best;
}

// Tetrahedron s[0..3]: Cramer's rule on (e1 e2 e3) lambda = -s[0] gives the signed
// sub-volumes. All of the same sign as the volume -> origin inside (n == 4).
// Otherwise only faces seen from the origin (coordinate of the opposite vertex has
// the wrong sign) can hold the closest point.
void closest_tetrahedron(const Vec3* s, SubResult& r) {
  const Vec3 a = s[0];
  const Vec3 e1 = s[1] - a, e2 = s[2] - a, e3 = s[3] - a;
  const Vec3 q = -a;
  const Vec3 c23 = cross(e2, e3);
  const double det = dot(e1, c23);
  const double c1 = dot(q, c23);
  const double c2 = dot(e1, cross(q, e3));
  const double c3 = dot(e1, cross(e2, q));
  const double c0 = det - c1 - c2 - c3;
  const double c[4] = {c0, c1, c2, c3};
  const double scale = std::sqrt(norm2(e1) * norm2(e2) * norm2(e3));
  const bool flat = !(std::abs(det) > kFlatTet * scale);
  auto agrees = [det](double x) { return det > 0.0 ? x > 0.0 : x < 0.0; };
  if (!flat && agrees(c0) && agrees(c1) && agrees(c2) && agrees(c3)) {
    r.n = 4;
    for (int m = 0; m < 4; ++m) {
      r.idx[m] = m;
      r.lam[m] = c[m] / det;
    }
    r.v = Vec3{};
    r.vv = 0.0;
    return;
  }
  static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  SubResult best, cand;
  for (int m = 0; m < 4; ++m) {
    if (!flat && agrees(c[m])) continue;
    closest_triangle(s, kFace[m][0], kFace[m][1], kFace[m][2], cand);
    keep_closer(cand, best);
  }
  r = best;
}

inline void closest_on_simplex(const Vec3* s, int n, SubResult& r) {
  switch (n) {
    case 1: closest_vertex(s, 0, r); break;
    case 2: closest_segment(s, 0, 1, r); break;
    case 3: closest_triangle(s, 0, 1, 2, r); break;
    default: closest_tetrahedron(s, r); break;
  }
}

// Index of the vertex maximising p.d (first one on ties: deterministic).
inline std::size_t support(const Vec3* p, std::size_t n, const Vec3& d) {
  std::size_t best = 0;
  double best_dot = dot(p[0], d);
  for (std::size_t i = 1; i < n; ++i) {
    const double x = dot(p[i], d);
    if (x > best_dot) {
      best_dot = x;
      best = i;
    }
  }
  return best;
}

struct Vertex {
  Vec3 w;              // a[ia] - b[ib], a point of the Minkowski difference
  std::size_t ia, ib;  // kept to recover the closest points and detect repeats
};

struct Simplex {
  Vertex p[4];
  double lam[4];
  int n = 0;
};

enum class Exit {
  Converged,       // |v| is the distance (to tolerance)
  Contact,         // origin inside or on the Minkowski difference: distance 0
  ProvedSeparated, // query: lower bound v.w/|v| >= gap
  ProvedTooClose,  // query: upper bound |v| < gap
};

struct Outcome {
  Exit exit = Exit::Converged;
  Simplex simplex;  // final support set with barycentric weights of v
  double vv = 0.0;
  int iterations = 0;
};

// One GJK run. With kQuery the loop also stops as soon as either bound decides
// "distance >= gap" (gap2 = gap^2); the distance-only variant compiles those out.
template <bool kQuery>
Outcome gjk(const Vec3* a, std::size_t na, const Vec3* b, std::size_t nb, double gap2) {
  Simplex buf[2];  // current and candidate simplex; swapped instead of copied
  int cur = 0;
  buf[0].n = 0;
  // Initial direction: difference of the vertex means. For compact grains it is close
  // to the final normal, which saves most of an iteration and often lets the first
  // lower bound decide `separated_by`. (If it is zero, support() returns vertex 0 of
  // each set and the first simplex is a[0] - b[0].)
  Vec3 ca{}, cb{};
  for (std::size_t i = 0; i < na; ++i) ca += a[i];
  for (std::size_t i = 0; i < nb; ++i) cb += b[i];
  Vec3 v = ca / static_cast<double>(na) - cb / static_cast<double>(nb);
  double vv = norm2(v);
  Outcome out;
  auto finish = [&](Exit e) {
    out.exit = e;
    out.simplex = buf[cur];
    out.vv = vv;
    return out;
  };
  while (out.iterations < kMaxIterations) {
    ++out.iterations;
    // Support of A - B in direction -v.
    const std::size_t ia = support(a, na, -v), ib = support(b, nb, v);
    const Vec3 w = a[ia] - b[ib];
    const double vw = dot(v, w);
    // Every point x of A - B has v.x >= v.w, so d >= v.w / |v| whenever v.w >= 0.
    if (kQuery && vv > 0.0 && vw >= 0.0 && vw * vw >= gap2 * vv) return finish(Exit::ProvedSeparated);
    const Simplex& s = buf[cur];
    // Until the first support point is in, v is only a search direction (no bound).
    if (s.n > 0 && vv - vw <= kRelTol * vv) return finish(Exit::Converged);
    for (int m = 0; m < s.n; ++m)
      if (s.p[m].ia == ia && s.p[m].ib == ib) return finish(Exit::Converged);
    Vec3 pts[4];
    for (int m = 0; m < s.n; ++m) pts[m] = s.p[m].w;
    pts[s.n] = w;
    SubResult r;
    closest_on_simplex(pts, s.n + 1, r);
    // In exact arithmetic |v| strictly decreases; if rounding says otherwise, the
    // previous simplex is the better answer and further iterations cannot help.
    if (s.n > 0 && r.n < 4 && !(r.vv < vv)) return finish(Exit::Converged);
    Simplex& nx = buf[1 - cur];
    double max_w2 = 0.0;
    nx.n = r.n;
    for (int m = 0; m < r.n; ++m) {
      nx.p[m] = r.idx[m] < s.n ? s.p[r.idx[m]] : Vertex{w, ia, ib};
      nx.lam[m] = r.lam[m];
      const double w2 = norm2(nx.p[m].w);
      if (w2 > max_w2) max_w2 = w2;
    }
    cur = 1 - cur;
    v = r.v;
    vv = r.vv;
    if (r.n == 4 || vv <= kContactTol2 * max_w2) return finish(Exit::Contact);
    if (kQuery && vv < gap2) return finish(Exit::ProvedTooClose);
  }
  return finish(Exit::Converged);  // iteration cap: |v| is still a valid upper bound
}

}  // namespace

ConvexDistance convex_distance(const Vec3* a, std::size_t na, const Vec3* b, std::size_t nb) {
  ConvexDistance res;
  if (na == 0 || nb == 0) {
    res.distance = std::numeric_limits<double>::infinity();
    return res;
  }
  const Outcome o = gjk<false>(a, na, b, nb, 0.0);
  res.iterations = o.iterations;
  res.distance = o.exit == Exit::Contact ? 0.0 : std::sqrt(o.vv);
  // v = sum lam_i (a_i - b_i), so the same weights give points of A and B whose
  // difference is v (a common point when the origin is inside the simplex).
  for (int m = 0; m < o.simplex.n; ++m) {
    res.point_a += a[o.simplex.p[m].ia] * o.simplex.lam[m];
    res.point_b += b[o.simplex.p[m].ib] * o.simplex.lam[m];
  }
  return res;
}

bool separated_by(const Vec3* a, std::size_t na, const Vec3* b, std::size_t nb, double gap) {
  if (na == 0 || nb == 0) return true;
  const double g = gap > 0.0 ? gap : 0.0;
  const Outcome o = gjk<true>(a, na, b, nb, g * g);
  switch (o.exit) {
    case Exit::ProvedSeparated: return true;
    case Exit::ProvedTooClose: return false;
    case Exit::Contact: return false;
    case Exit::Converged: break;
  }
  return o.vv >= g * g;
}

}  // namespace vitrify
