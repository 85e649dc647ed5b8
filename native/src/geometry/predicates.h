// Exact orientation predicates for double-precision coordinates (Shewchuk 1997,
// "Adaptive precision floating-point arithmetic and fast robust geometric
// predicates"). Each predicate evaluates the determinant in plain double arithmetic,
// accepts the result when it exceeds Shewchuk's forward error bound (ccwerrboundA /
// o3derrboundA times the permanent), and otherwise evaluates the determinant exactly
// with floating-point expansion arithmetic.
//
// Contract: the SIGN of the returned value is the sign of the exact determinant of
// the given doubles (positive, negative, or exactly 0.0); the magnitude is only an
// approximation of the determinant: from the fast path it is the plain double value
// (usually accurate to a few ulps, guaranteed only to within a relative error < 1),
// from the exact stage the leading component of the exact expansion (relative error
// ~2^-52). Use the sign, not the value, for topology.
//
// Validity range: exact for all inputs whose coordinates are each 0 or of magnitude
// in [2^-280, 2^280] (no intermediate product can underflow or overflow there; far
// wider than any mesh coordinate). Outside it, underflow or overflow may break
// exactness, as in Shewchuk's code. The implementation assumes IEEE 754 binary64
// arithmetic with round-to-nearest and no extended-precision intermediates (e.g.
// x86-64 SSE2, AArch64); it refuses to compile under -ffast-math or with
// FLT_EVAL_METHOD != 0 (x87).
//
// All functions are pure (no global state) and safe to call from any thread.
#pragma once

#include "vitrify/geometry/vec.h"

namespace vitrify {

// Twice the signed area of the planar triangle (a, b, c), i.e. (b - a) x (c - a):
// > 0 when a, b, c are counter-clockwise, < 0 clockwise, 0 exactly when collinear.
// (Same convention as Shewchuk's orient2d.)
double orient2d(double ax, double ay, double bx, double by, double cx, double cy);
// Same, with points given as pointers to two consecutive doubles (x, y).
double orient2d(const double* a, const double* b, const double* c);

// Six times the signed volume of the tetrahedron (a, b, c, d), i.e.
// ((b - a) x (c - a)) . (d - a): > 0 when d lies on the side of the plane through
// a, b, c towards which the normal of the counter-clockwise triangle (a, b, c)
// points (right-hand rule), < 0 on the other side, 0 exactly when the four points are
// coplanar. NOTE: this is the negative of Shewchuk's orient3d convention.
double orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

namespace predicates_detail {
// The exact stage alone (no floating-point filter); same conventions and sign
// contract as above. Exposed so that tests can exercise the exact arithmetic on
// inputs the filter would have decided; not needed by callers.
double orient2d_exact(double ax, double ay, double bx, double by, double cx, double cy);
double orient3d_exact(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);
}  // namespace predicates_detail

}  // namespace vitrify
