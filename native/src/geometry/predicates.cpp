// Exact orientation predicates: a floating-point filter with Shewchuk's static error
// bounds, backed by an exact (non-adaptive) evaluation in floating-point expansion
// arithmetic. See predicates.h for the contract.
//
// Expansion arithmetic (Shewchuk 1997, sections 2.4-2.8): a number is held exactly as
// a sum of doubles ("components") ordered by increasing magnitude and mutually
// nonoverlapping. Two-Sum / Two-Diff give a + b exactly as x + y with x = fl(a + b);
// Two-Product gives a * b exactly as x + y with y = fma(a, b, -x). Expansions are
// added by merging (Fast-Expansion-Sum) and multiplied by a double by
// Scale-Expansion; both drop zero components, so the length adapts to the actual
// information content and the largest component carries the sign.
//
// Floating-point assumptions: IEEE binary64, round-to-nearest-even, no extended
// precision intermediates (the filters' error bounds and the error-free
// transformations assume exactly this, as on x86-64 SSE2 or AArch64). Reassociation
// (-ffast-math) would destroy the error-free transformations, and x87 double
// rounding would invalidate them and the bounds, so both are refused at compile
// time below. FMA contraction: the project builds with -std=c++17 (no GNU
// extensions), under which GCC does not contract; Clang's default contracts only
// within one expression, and no expression here offers an a*b + c that matters
// (fusing inside the filter's determinant only removes product roundings, keeping
// its error within the bound; every Two-Product is written as x = a*b and
// y = fma(a, b, -x) in separate statements). Do not build this file with
// -ffast-math or -ffp-contract=fast.
#include "geometry/predicates.h"

#include <cfloat>
#include <cmath>

#if defined(__FAST_MATH__)
#error "predicates.cpp requires IEEE semantics: do not compile with -ffast-math"
#endif
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD != 0
#error "predicates.cpp requires double evaluation without extended precision (FLT_EVAL_METHOD == 0)"
#endif

namespace vitrify {
namespace {

// Shewchuk's epsilon: the largest power of two with fl(1 + eps) == 1, so that
// |fl(a op b) - (a op b)| <= eps |a op b| for every basic operation.
constexpr double kEpsilon = 0x1p-53;
// Forward error bounds of the plain-double determinants (Shewchuk 1997, sec. 4.3),
// to be multiplied by the permanent (the determinant with all terms made positive).
constexpr double kCcwErrBoundA = (3.0 + 16.0 * kEpsilon) * kEpsilon;
constexpr double kO3dErrBoundA = (7.0 + 56.0 * kEpsilon) * kEpsilon;

// ---- Error-free transformations -------------------------------------------------

inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a;
  const double av = x - bv;
  const double br = b - bv;
  const double ar = a - av;
  y = ar + br;
}

// Requires |a| >= |b| (or a == 0).
inline void fast_two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double bv = x - a;
  y = b - bv;
}

inline void two_diff(double a, double b, double& x, double& y) {
  x = a - b;
  const double bv = a - x;
  const double av = x + bv;
  const double br = bv - b;
  const double ar = a - av;
  y = ar + br;
}

inline void two_product(double a, double b, double& x, double& y) {
  x = a * b;
  y = std::fma(a, b, -x);
}

// ---- Expansions ------------------------------------------------------------------

// Expansion with room for N components; v[0 .. n) in increasing magnitude. The
// zero-eliminating operations below always produce n >= 1 (a lone 0 for zero).
template <int N>
struct Expansion {
  double v[N];
  int n = 0;

  // Most significant component: has the sign of the represented value.
  double top() const { return v[n - 1]; }
};

// a - b exactly (one or two components).
Expansion<2> difference(double a, double b) {
  Expansion<2> h;
  double x, y;
  two_diff(a, b, x, y);
  if (y != 0.0) h.v[h.n++] = y;
  h.v[h.n++] = x;
  return h;
}

// h = e * b (Shewchuk's Scale-Expansion-Zeroelim). Preserves the (strongly)
// nonoverlapping property under round-to-even.
template <int N>
Expansion<2 * N> scale(const Expansion<N>& e, double b) {
  Expansion<2 * N> h;
  double q, hh;
  two_product(e.v[0], b, q, hh);
  if (hh != 0.0) h.v[h.n++] = hh;
  for (int i = 1; i < e.n; ++i) {
    double p1, p0, sum;
    two_product(e.v[i], b, p1, p0);
    two_sum(q, p0, sum, hh);
    if (hh != 0.0) h.v[h.n++] = hh;
    fast_two_sum(p1, sum, q, hh);
    if (hh != 0.0) h.v[h.n++] = hh;
  }
  if (q != 0.0 || h.n == 0) h.v[h.n++] = q;
  return h;
}

// h = e + f (Shewchuk's Fast-Expansion-Sum-Zeroelim): merge the components by
// magnitude and accumulate them with Two-Sum. Requires strongly nonoverlapping
// inputs and round-to-even; produces a strongly nonoverlapping result. The output
// capacity C must be at least e.n + f.n.
template <int C, int A, int B>
void sum_to(const Expansion<A>& e, const Expansion<B>& f, Expansion<C>& h) {
  h.n = 0;
  int i = 0, j = 0;
  double enow = e.v[0], fnow = f.v[0];
  // True when the next component to merge is e's (the smaller magnitude).
  auto take_e = [&]() { return (fnow > enow) == (fnow > -enow); };
  double q, qnew, hh;
  if (take_e()) {
    q = enow;
    if (++i < e.n) enow = e.v[i];
  } else {
    q = fnow;
    if (++j < f.n) fnow = f.v[j];
  }
  if (i < e.n && j < f.n) {
    if (take_e()) {
      fast_two_sum(enow, q, qnew, hh);
      if (++i < e.n) enow = e.v[i];
    } else {
      fast_two_sum(fnow, q, qnew, hh);
      if (++j < f.n) fnow = f.v[j];
    }
    q = qnew;
    if (hh != 0.0) h.v[h.n++] = hh;
    while (i < e.n && j < f.n) {
      if (take_e()) {
        two_sum(q, enow, qnew, hh);
        if (++i < e.n) enow = e.v[i];
      } else {
        two_sum(q, fnow, qnew, hh);
        if (++j < f.n) fnow = f.v[j];
      }
      q = qnew;
      if (hh != 0.0) h.v[h.n++] = hh;
    }
  }
  while (i < e.n) {
    two_sum(q, enow, qnew, hh);
    if (++i < e.n) enow = e.v[i];
    q = qnew;
    if (hh != 0.0) h.v[h.n++] = hh;
  }
  while (j < f.n) {
    two_sum(q, fnow, qnew, hh);
    if (++j < f.n) fnow = f.v[j];
    q = qnew;
    if (hh != 0.0) h.v[h.n++] = hh;
  }
  if (q != 0.0 || h.n == 0) h.v[h.n++] = q;
}

template <int A, int B>
Expansion<A + B> sum(const Expansion<A>& e, const Expansion<B>& f) {
  Expansion<A + B> h;
  sum_to(e, f, h);
  return h;
}

template <int N>
Expansion<N> negated(Expansion<N> e) {
  for (int i = 0; i < e.n; ++i) e.v[i] = -e.v[i];
  return e;
}

// e * f as the sum over f's components of e scaled by each (f should be the shorter).
template <int A, int B>
Expansion<2 * A * B> product(const Expansion<A>& e, const Expansion<B>& f) {
  Expansion<2 * A * B> acc, next;
  const Expansion<2 * A> first = scale(e, f.v[0]);
  for (int k = 0; k < first.n; ++k) acc.v[k] = first.v[k];
  acc.n = first.n;
  for (int i = 1; i < f.n; ++i) {
    // acc has at most 2 * A * i components, so acc + term fits in 2 * A * B.
    sum_to(acc, scale(e, f.v[i]), next);
    acc = next;
  }
  return acc;
}

// ---- Exact determinants ------------------------------------------------------------

// (b - a) x (c - a), exactly, from Two-Diff-expanded coordinate differences.
Expansion<16> orient2d_expansion(double ax, double ay, double bx, double by, double cx,
                                 double cy) {
  const Expansion<2> ux = difference(bx, ax), uy = difference(by, ay);
  const Expansion<2> vx = difference(cx, ax), vy = difference(cy, ay);
  return sum(product(ux, vy), negated(product(uy, vx)));
}

// ((b - a) x (c - a)) . (d - a), exactly: the cofactor expansion along u = b - a of
// det[u; v; w] with v = c - a, w = d - a, every difference held as an expansion.
Expansion<192> orient3d_expansion(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  const Expansion<2> ux = difference(b.x, a.x), uy = difference(b.y, a.y), uz = difference(b.z, a.z);
  const Expansion<2> vx = difference(c.x, a.x), vy = difference(c.y, a.y), vz = difference(c.z, a.z);
  const Expansion<2> wx = difference(d.x, a.x), wy = difference(d.y, a.y), wz = difference(d.z, a.z);
  const Expansion<16> mx = sum(product(vy, wz), negated(product(vz, wy)));  // (v x w).x
  const Expansion<16> my = sum(product(vz, wx), negated(product(vx, wz)));  // (v x w).y
  const Expansion<16> mz = sum(product(vx, wy), negated(product(vy, wx)));  // (v x w).z
  return sum(sum(product(mx, ux), product(my, uy)), product(mz, uz));
}

}  // namespace

namespace predicates_detail {

double orient2d_exact(double ax, double ay, double bx, double by, double cx, double cy) {
  return orient2d_expansion(ax, ay, bx, by, cx, cy).top();
}

double orient3d_exact(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return orient3d_expansion(a, b, c, d).top();
}

}  // namespace predicates_detail

double orient2d(double ax, double ay, double bx, double by, double cx, double cy) {
  // Shewchuk's orient2d filter (relative to c; same determinant as (b - a) x (c - a)).
  const double detleft = (ax - cx) * (by - cy);
  const double detright = (ay - cy) * (bx - cx);
  const double det = detleft - detright;
  double detsum;
  // The signs of the two rounded products are exact; when they differ (or one is
  // zero) so is the sign of their difference.
  if (detleft > 0.0) {
    if (detright <= 0.0) return det;
    detsum = detleft + detright;
  } else if (detleft < 0.0) {
    if (detright >= 0.0) return det;
    detsum = -detleft - detright;
  } else {
    return det;
  }
  const double errbound = kCcwErrBoundA * detsum;
  if (det >= errbound || -det >= errbound) return det;
  if ((ax == bx && ay == by) || (bx == cx && by == cy) || (cx == ax && cy == ay)) return 0.0;
  return predicates_detail::orient2d_exact(ax, ay, bx, by, cx, cy);
}

double orient2d(const double* a, const double* b, const double* c) {
  return orient2d(a[0], a[1], b[0], b[1], c[0], c[1]);
}

double orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  // Shewchuk's orient3d filter, relative to d. His determinant det[a-d; b-d; c-d]
  // is the negative of ours, hence the sign flip on return.
  const double adx = a.x - d.x, bdx = b.x - d.x, cdx = c.x - d.x;
  const double ady = a.y - d.y, bdy = b.y - d.y, cdy = c.y - d.y;
  const double adz = a.z - d.z, bdz = b.z - d.z, cdz = c.z - d.z;
  const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
  const double cdxady = cdx * ady, adxcdy = adx * cdy;
  const double adxbdy = adx * bdy, bdxady = bdx * ady;
  const double det =
      adz * (bdxcdy - cdxbdy) + bdz * (cdxady - adxcdy) + cdz * (adxbdy - bdxady);
  const double permanent = (std::abs(bdxcdy) + std::abs(cdxbdy)) * std::abs(adz) +
                           (std::abs(cdxady) + std::abs(adxcdy)) * std::abs(bdz) +
                           (std::abs(adxbdy) + std::abs(bdxady)) * std::abs(cdz);
  const double errbound = kO3dErrBoundA * permanent;
  if (det > errbound || -det > errbound) return -det;
  // Repeated points (common: segments passed as triangles (p, q, q), shared mesh
  // vertices) make the determinant exactly zero; skip the exact stage for them.
  if (a == b || a == c || a == d || b == c || b == d || c == d) return 0.0;
  return predicates_detail::orient3d_exact(a, b, c, d);
}

}  // namespace vitrify
