// Size measures of convex grains: mean width and sieve size.
#include "vitrify/geometry/shape_measures.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>

namespace vitrify {

double mean_width(const TriMesh& mesh) {
  // b = (1 / 4pi) * sum over edges of l_e * psi_e (Santalo; the integral of mean
  // curvature of a convex polyhedron is (1/2) sum l_e psi_e and b = M / (2 pi)).
  std::map<std::pair<std::int32_t, std::int32_t>, std::pair<int, int>> edge_faces;
  std::vector<Vec3> normals;
  normals.reserve(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Triangle& t = mesh.triangles[f];
    const Vec3& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vec3& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vec3& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    normals.push_back(normalized(cross(b - a, c - a)));
    for (int k = 0; k < 3; ++k) {
      std::int32_t u = t[static_cast<std::size_t>(k)], w = t[static_cast<std::size_t>((k + 1) % 3)];
      if (u > w) std::swap(u, w);
      auto [it, inserted] = edge_faces.try_emplace({u, w}, static_cast<int>(f), -1);
      if (!inserted) {
        if (it->second.second != -1) throw std::invalid_argument("mean_width: mesh is not 2-manifold");
        it->second.second = static_cast<int>(f);
      }
    }
  }
  double sum = 0.0;
  for (const auto& [edge, faces] : edge_faces) {
    if (faces.second < 0) throw std::invalid_argument("mean_width: mesh is not closed");
    const double cos_psi = std::clamp(dot(normals[static_cast<std::size_t>(faces.first)],
                                          normals[static_cast<std::size_t>(faces.second)]), -1.0, 1.0);
    const double len = distance(mesh.vertices[static_cast<std::size_t>(edge.first)],
                                mesh.vertices[static_cast<std::size_t>(edge.second)]);
    sum += len * std::acos(cos_psi);
  }
  return sum / (4.0 * kPi);
}

double width_along(const std::vector<Vec3>& points, const Vec3& e) {
  double lo = 1e300, hi = -1e300;
  for (const Vec3& p : points) {
    const double t = dot(p, e);
    lo = std::min(lo, t);
    hi = std::max(hi, t);
  }
  return hi - lo;
}

namespace {

using P2 = Vec2;

// Convex hull of 2D points, counter-clockwise (Andrew's monotone chain).
std::vector<P2> hull2d(std::vector<P2> p) {
  std::sort(p.begin(), p.end(), [](const P2& a, const P2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  if (p.size() < 3) return p;
  auto cross = [](const P2& o, const P2& a, const P2& b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); };
  std::vector<P2> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// Width of a 2D point set along the unit vector v, and the antipodal span realising it.
double width2d(const std::vector<P2>& h, const P2& v, P2* span = nullptr) {
  std::size_t lo = 0, hi = 0;
  double tlo = h[0].x * v.x + h[0].y * v.y, thi = tlo;
  for (std::size_t i = 1; i < h.size(); ++i) {
    const double t = h[i].x * v.x + h[i].y * v.y;
    if (t < tlo) { tlo = t; lo = i; }
    if (t > thi) { thi = t; hi = i; }
  }
  if (span) *span = {h[hi].x - h[lo].x, h[hi].y - h[lo].y};
  return thi - tlo;
}

P2 perp(const P2& v) { return {-v.y, v.x}; }
double det2(const P2& a, const P2& b) { return a.x * b.y - a.y * b.x; }
double square_side(const std::vector<P2>& h, const P2& v) { return std::max(width2d(h, v), width2d(h, perp(v))); }

// Side of the smallest square enclosing a convex polygon, over all square
// orientations, exactly. With v the direction of one side, F(v) = max(W(v),
// W(perp v)) repeats every quarter turn; W changes its antipodal pair only where v is
// normal to a hull edge, and between such directions both widths are linear in
// v = (cos th, sin th), so the minimum of F is at one of those directions or where the
// two widths cross. Directions are kept as vectors (no trigonometry): each edge
// normal is turned by quarter turns into the first quadrant and sorted there.
double min_enclosing_square(const std::vector<P2>& h) {
  if (h.size() < 2) return 0.0;
  if (h.size() == 2) return std::max(std::abs(h[1].x - h[0].x), std::abs(h[1].y - h[0].y)) > 0
                                ? std::hypot(h[1].x - h[0].x, h[1].y - h[0].y) / std::sqrt(2.0)
                                : 0.0;
  std::vector<std::pair<double, P2>> breaks;
  breaks.reserve(h.size());
  for (std::size_t i = 0; i < h.size(); ++i) {
    const P2& a = h[i];
    const P2& b = h[(i + 1) % h.size()];
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    if (!(len > 0)) continue;
    P2 n{(b.y - a.y) / len, -(b.x - a.x) / len};
    while (!(n.x > 0 && n.y >= 0)) n = perp(n);  // into the quadrant [0, 90 degrees)
    breaks.emplace_back(n.y / (n.x + n.y), n);   // pseudo-angle, monotone in the angle
  }
  std::sort(breaks.begin(), breaks.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  double best = 1e300;
  for (std::size_t i = 0; i < breaks.size(); ++i) {
    const P2 u0 = breaks[i].second;
    const P2 u1 = i + 1 < breaks.size() ? breaks[i + 1].second : perp(breaks.front().second);
    best = std::min(best, square_side(h, u0));
    if (det2(u0, u1) <= 1e-15) continue;  // empty interval
    P2 mid{u0.x + u1.x, u0.y + u1.y};
    const double ml = std::hypot(mid.x, mid.y);
    mid = {mid.x / ml, mid.y / ml};
    P2 s1, s2;
    width2d(h, mid, &s1);
    width2d(h, perp(mid), &s2);
    // W(v) = s1 . v and W(perp v) = s2 . perp(v) = (s2.y, -s2.x) . v are equal where
    // (s1 - (s2.y, -s2.x)) . v = 0.
    const P2 g{s1.x - s2.y, s1.y + s2.x};
    const double gl = std::hypot(g.x, g.y);
    if (!(gl > 0)) continue;
    for (double sgn : {1.0, -1.0}) {
      const P2 v{sgn * g.y / gl, -sgn * g.x / gl};
      if (det2(u0, v) > 0 && det2(v, u1) > 0) best = std::min(best, square_side(h, v));
    }
  }
  return best;
}

// Smallest square opening for passing direction d (any length, nonzero).
double square_for_direction(const std::vector<Vec3>& pts, const Vec3& dir) {
  const Vec3 d = normalized(dir);
  Vec3 u, w;
  orthonormal_basis(d, u, w);
  std::vector<P2> p;
  p.reserve(pts.size());
  for (const Vec3& q : pts) p.push_back({dot(q, u), dot(q, w)});
  return min_enclosing_square(hull2d(std::move(p)));
}

}  // namespace

namespace {

// Minimises square_for_direction over passing directions, starting from candidate
// directions `cand` plus a Fibonacci hemisphere of `fib` points.
constexpr std::size_t kStarts = 12;

double minimise_sieve(const std::vector<Vec3>& pts, std::vector<Vec3> cand, int fib) {
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int k = 0; k < fib; ++k) {
    const double z = 1.0 - (k + 0.5) / fib;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    cand.push_back({r * std::cos(golden * k), r * std::sin(golden * k), z});
  }
  std::vector<std::pair<double, Vec3>> scored;
  for (const Vec3& d : cand) scored.emplace_back(square_for_direction(pts, d), d);
  std::sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first < b.first; });

  // Local refinement by Nelder-Mead in a tangent chart, from the best candidates
  // that are at least ~10 degrees apart (the landscape has several local minima, and
  // the best few candidates tend to sit in the same basin).
  std::vector<std::pair<double, Vec3>> starts;
  for (const auto& sc : scored) {
    bool distinct = true;
    for (const auto& st : starts) distinct = distinct && std::abs(dot(st.second, sc.second)) < std::cos(0.17);
    if (distinct) starts.push_back(sc);
    if (starts.size() == kStarts) break;
  }
  double result = scored.front().first;
  for (const auto& [start_value, d0] : starts) {
    // A start more than 15 % above the best found lies in a basin whose minimum is,
    // in practice, not the global one (local refinement gains far less than that).
    if (start_value > 1.15 * result) continue;
    Vec3 u, w;
    orthonormal_basis(d0, u, w);
    auto f = [&](double a, double b) { return square_for_direction(pts, d0 + u * a + w * b); };
    std::array<std::array<double, 3>, 3> s = {{{0, 0, 0}, {0.03, 0, 0}, {0, 0.03, 0}}};
    for (auto& v : s) v[2] = f(v[0], v[1]);
    for (int it = 0; it < 400; ++it) {
      std::sort(s.begin(), s.end(), [](const auto& a, const auto& b) { return a[2] < b[2]; });
      const double size = std::abs(s[1][0] - s[0][0]) + std::abs(s[1][1] - s[0][1]) +
                          std::abs(s[2][0] - s[0][0]) + std::abs(s[2][1] - s[0][1]);
      if (size < 1e-8) break;  // ~1e-8 rad: far below any physical meaning of a size
      const double cx = 0.5 * (s[0][0] + s[1][0]), cy = 0.5 * (s[0][1] + s[1][1]);
      auto at = [&](double t) {
        const double x = cx + t * (s[2][0] - cx), y = cy + t * (s[2][1] - cy);
        return std::array<double, 3>{x, y, f(x, y)};
      };
      const auto r = at(-1.0);
      if (r[2] < s[0][2]) {
        const auto e = at(-2.0);
        s[2] = e[2] < r[2] ? e : r;
      } else if (r[2] < s[1][2]) {
        s[2] = r;
      } else {
        const auto c2 = at(r[2] < s[2][2] ? -0.5 : 0.5);
        if (c2[2] < std::min(r[2], s[2][2])) {
          s[2] = c2;
        } else {  // shrink toward the best vertex
          for (int v = 1; v < 3; ++v) {
            s[static_cast<std::size_t>(v)][0] = 0.5 * (s[0][0] + s[static_cast<std::size_t>(v)][0]);
            s[static_cast<std::size_t>(v)][1] = 0.5 * (s[0][1] + s[static_cast<std::size_t>(v)][1]);
            s[static_cast<std::size_t>(v)][2] = f(s[static_cast<std::size_t>(v)][0], s[static_cast<std::size_t>(v)][1]);
          }
        }
      }
    }
    for (const auto& v : s) result = std::min(result, v[2]);
  }
  return result;
}

// Candidate passing directions from segments (edges or point pairs): along each,
// and perpendicular to pairs of the longest. For polytopes the optimum often passes
// along an edge (a flat box along its longest edge) or perpendicular to two (a
// tetrahedron between opposite edges); the local refinement does the rest.
std::vector<Vec3> segment_candidates(std::vector<Vec3> segs) {
  std::vector<Vec3> cand;
  for (const Vec3& e : segs)
    if (norm2(e) > 0) cand.push_back(normalized(e));
  std::sort(segs.begin(), segs.end(), [](const Vec3& x, const Vec3& y) { return norm2(x) > norm2(y); });
  const std::size_t nl = std::min<std::size_t>(segs.size(), 16);
  for (std::size_t i = 0; i < nl; ++i)
    for (std::size_t j = i + 1; j < nl; ++j) {
      const Vec3 n = cross(segs[i], segs[j]);
      if (norm2(n) > 1e-20 * norm2(segs[i]) * norm2(segs[j])) cand.push_back(normalized(n));
    }
  return cand;
}

std::vector<Vec3> centred(const std::vector<Vec3>& input) {
  Vec3 c{};
  for (const Vec3& p : input) c += p;
  c /= static_cast<double>(input.size());
  std::vector<Vec3> pts;
  for (const Vec3& p : input) pts.push_back(p - c);
  return pts;
}

}  // namespace

double sieve_size(const std::vector<Vec3>& input) {
  if (input.size() < 2) throw std::invalid_argument("sieve_size: need at least two points");
  const std::vector<Vec3> pts = centred(input);
  // All point pairs for grain-sized sets; larger sets rely on a dense Fibonacci set.
  std::vector<Vec3> segs;
  if (pts.size() <= 64)
    for (std::size_t i = 0; i < pts.size(); ++i)
      for (std::size_t j = i + 1; j < pts.size(); ++j) segs.push_back(pts[j] - pts[i]);
  return minimise_sieve(pts, segment_candidates(std::move(segs)), pts.size() <= 64 ? 400 : 3000);
}

double sieve_size(const TriMesh& convex) {
  if (convex.vertices.size() < 2) throw std::invalid_argument("sieve_size: empty mesh");
  const std::vector<Vec3> pts = centred(convex.vertices);
  std::vector<Vec3> segs;
  for (const Triangle& t : convex.triangles)
    for (int k = 0; k < 3; ++k) {
      const auto a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
      if (a < b) segs.push_back(convex.vertices[static_cast<std::size_t>(b)] - convex.vertices[static_cast<std::size_t>(a)]);
    }
  return minimise_sieve(pts, segment_candidates(std::move(segs)), 200);
}

}  // namespace vitrify
