#include "bond/grain_scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace vitrify {
namespace {

// Eqs. 3-4 for one triangle (p1, p2, p3) and the axis from c_i with direction
// dir = c_j - c_i: u, v, w >= 0 when the axis passes left of the three edges seen
// from c_i; then x = (u p1 + v p2 + w p3) / (u + v + w).
bool axis_crosses(const Vec3& ci, const Vec3& dir, const Vec3& p1, const Vec3& p2, const Vec3& p3, Vec3& x) {
  const double u = dot(dir, cross(p3 - ci, p2 - ci));
  const double v = dot(dir, cross(p1 - ci, p3 - ci));
  const double w = dot(dir, cross(p2 - ci, p1 - ci));
  // The meshes are counter-clockwise seen from outside, clockwise from c_i inside:
  // with that orientation the scalars of eq. 3 are all nonpositive; flip the sign
  // convention rather than the data.
  if (!((u <= 0 && v <= 0 && w <= 0) && (u + v + w) < 0)) return false;
  x = (p1 * u + p2 * v + p3 * w) / (u + v + w);
  return true;
}

// Distance from c to the part of triangle (a, b, d) in the plane through c with
// unit normal n; infinity if the plane misses the triangle. The triangle cuts the
// plane in a segment: its ends are where edges cross the plane (eqs. 7-8), its
// points nearest c lie on the line of eqs. 9-12.
double plane_section_distance(const Vec3& c, const Vec3& n, const Vec3& a, const Vec3& b, const Vec3& d) {
  const double sa = dot(a - c, n), sb = dot(b - c, n), sd = dot(d - c, n);
  Vec3 ends[3];
  int m = 0;
  auto edge = [&](const Vec3& e1, const Vec3& e2, double s1, double s2) {
    // Eq. 8: s = ((c - e1) . n) / ((e2 - e1) . n) in [0, 1].
    if ((s1 < 0 && s2 < 0) || (s1 > 0 && s2 > 0) || s1 == s2) return;
    const double s = -s1 / (s2 - s1);
    ends[m++] = e1 + (e2 - e1) * s;
  };
  edge(a, b, sa, sb);
  edge(b, d, sb, sd);
  edge(d, a, sd, sa);
  if (m < 2) return std::numeric_limits<double>::infinity();
  // The segment between the crossings (eq. 9-12's line restricted to the face).
  const Vec3 p = ends[0], q = ends[1];
  const Vec3 pq = q - p;
  const double l2 = norm2(pq);
  const double t = l2 > 0 ? std::clamp(dot(c - p, pq) / l2, 0.0, 1.0) : 0.0;
  return distance(c, p + pq * t);
}

}  // namespace

AxisHit axis_exit_plain(const TriMesh& grain, const Vec3& ci, const Vec3& cj) {
  AxisHit best;
  const Vec3 dir = cj - ci;
  double best_t = std::numeric_limits<double>::infinity();
  for (std::size_t f = 0; f < grain.triangles.size(); ++f) {
    const Triangle& t = grain.triangles[f];
    const Vec3& p1 = grain.vertices[static_cast<std::size_t>(t[0])];
    const Vec3& p2 = grain.vertices[static_cast<std::size_t>(t[1])];
    const Vec3& p3 = grain.vertices[static_cast<std::size_t>(t[2])];
    // Only faces whose normal makes an angle below 90 degrees with the axis.
    if (dot(cross(p2 - p1, p3 - p1), dir) <= 0) continue;
    Vec3 x;
    if (!axis_crosses(ci, dir, p1, p2, p3, x)) continue;
    const double along = dot(x - ci, dir);
    if (along >= 0 && along < best_t) {
      best_t = along;
      best.hit = true;
      best.point = x;
      best.triangle = static_cast<std::int32_t>(f);
    }
  }
  return best;
}

namespace {

// A crossing of the segment p -> p + dir with triangle (p1, p2, p3), by eq. 3's
// scalars for either orientation: all nonpositive (leaving, as in axis_crosses) or
// all nonnegative (entering).
bool segment_crossing(const Vec3& p, const Vec3& dir, const Vec3& p1, const Vec3& p2, const Vec3& p3, AxisCrossing& c) {
  const double u = dot(dir, cross(p3 - p, p2 - p));
  const double v = dot(dir, cross(p1 - p, p3 - p));
  const double w = dot(dir, cross(p2 - p, p1 - p));
  const double sum = u + v + w;
  const bool leaving = u <= 0 && v <= 0 && w <= 0 && sum < 0;
  const bool entering = u >= 0 && v >= 0 && w >= 0 && sum > 0;
  if (!leaving && !entering) return false;
  const Vec3 x = (p1 * u + p2 * v + p3 * w) / sum;
  const double s = dot(x - p, dir) / norm2(dir);
  if (s < 0 || s > 1) return false;
  c.s = s;
  c.leaving = leaving;
  c.point = x;
  return true;
}

void sort_crossings(std::vector<AxisCrossing>& v) {
  std::sort(v.begin(), v.end(), [](const AxisCrossing& a, const AxisCrossing& b) {
    return a.s != b.s ? a.s < b.s : a.triangle < b.triangle;
  });
}

}  // namespace

std::vector<AxisCrossing> axis_crossings_plain(const TriMesh& grain, const Vec3& p, const Vec3& q) {
  std::vector<AxisCrossing> out;
  const Vec3 dir = q - p;
  if (!(norm2(dir) > 0)) return out;
  for (std::size_t f = 0; f < grain.triangles.size(); ++f) {
    const Triangle& t = grain.triangles[f];
    AxisCrossing c;
    if (!segment_crossing(p, dir, grain.vertices[static_cast<std::size_t>(t[0])],
                          grain.vertices[static_cast<std::size_t>(t[1])], grain.vertices[static_cast<std::size_t>(t[2])], c))
      continue;
    c.triangle = static_cast<std::int32_t>(f);
    out.push_back(c);
  }
  sort_crossings(out);
  return out;
}

double circle_clearance_plain(const TriMesh& grain, const Vec3& c, const Vec3& n, double r_max) {
  double r = r_max;
  for (const Triangle& t : grain.triangles)
    r = std::min(r, plane_section_distance(c, n, grain.vertices[static_cast<std::size_t>(t[0])],
                                           grain.vertices[static_cast<std::size_t>(t[1])],
                                           grain.vertices[static_cast<std::size_t>(t[2])]));
  return r;
}

struct GrainScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

// Ray context that accepts hits on one geometry only (first member: Embree passes
// the RTCIntersectContext pointer back to the filter).
struct OneGrainContext {
  RTCIntersectContext base;
  unsigned int geometry;
};

void only_this_grain(const RTCFilterFunctionNArguments* args) {
  const auto* ctx = reinterpret_cast<const OneGrainContext*>(args->context);
  for (unsigned int i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    if (RTCHitN_geomID(args->hit, args->N, i) != ctx->geometry) args->valid[i] = 0;
  }
}

// Ray context that records every hit on one geometry and rejects it, so that the
// traversal goes on to the next.
struct AllHitsContext {
  RTCIntersectContext base;
  unsigned int geometry;
  std::vector<unsigned>* prims;
};

void record_hits(const RTCFilterFunctionNArguments* args) {
  const auto* ctx = reinterpret_cast<const AllHitsContext*>(args->context);
  for (unsigned int i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    if (RTCHitN_geomID(args->hit, args->N, i) == ctx->geometry) ctx->prims->push_back(RTCHitN_primID(args->hit, args->N, i));
    args->valid[i] = 0;
  }
}

// Occlusion context that ignores two geometries.
struct ExceptTwoContext {
  RTCIntersectContext base;
  unsigned int a, b;
};

void except_two(const RTCFilterFunctionNArguments* args) {
  const auto* ctx = reinterpret_cast<const ExceptTwoContext*>(args->context);
  for (unsigned int i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const unsigned g = RTCHitN_geomID(args->hit, args->N, i);
    if (g == ctx->a || g == ctx->b) args->valid[i] = 0;
  }
}

struct CircleQuery {
  const TriMesh* grain;
  unsigned int geometry;
  Vec3 c, n;
  double r;
};

bool circle_query(RTCPointQueryFunctionArguments* args) {
  auto* q = static_cast<CircleQuery*>(args->userPtr);
  if (args->geomID != q->geometry) return false;
  const Triangle& t = q->grain->triangles[args->primID];
  const double d = plane_section_distance(q->c, q->n, q->grain->vertices[static_cast<std::size_t>(t[0])],
                                          q->grain->vertices[static_cast<std::size_t>(t[1])],
                                          q->grain->vertices[static_cast<std::size_t>(t[2])]);
  if (d < q->r) {
    q->r = d;
    // Shrink the search sphere (slightly above r: the BVH works in float).
    args->query->radius = static_cast<float>(d * (1 + 1e-6) + 1e-6);
    return true;
  }
  return false;
}

// The first hit of a ray on grain k only (Embree filters the other grains out).
RTCRayHit first_hit(RTCScene scene, std::size_t k, const Vec3& origin, const Vec3& unit_dir, float tfar) {
  OneGrainContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.base.filter = only_this_grain;
  ctx.geometry = static_cast<unsigned>(k);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(origin.x);
  rh.ray.org_y = static_cast<float>(origin.y);
  rh.ray.org_z = static_cast<float>(origin.z);
  rh.ray.dir_x = static_cast<float>(unit_dir.x);
  rh.ray.dir_y = static_cast<float>(unit_dir.y);
  rh.ray.dir_z = static_cast<float>(unit_dir.z);
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = tfar;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, &ctx.base, &rh);
  return rh;
}

}  // namespace

GrainScene::GrainScene(const std::vector<TriMesh>& grains) : impl_(std::make_unique<Impl>()), grains_(grains) {
  impl_->device = rtcNewDevice(nullptr);
  if (!impl_->device) throw std::runtime_error("Embree: cannot create a device");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION | RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  for (std::size_t k = 0; k < grains.size(); ++k) {
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    const TriMesh& m = grains[k];
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), m.vertices.size()));
    for (std::size_t i = 0; i < m.vertices.size(); ++i) {
      v[3 * i] = static_cast<float>(m.vertices[i].x);
      v[3 * i + 1] = static_cast<float>(m.vertices[i].y);
      v[3 * i + 2] = static_cast<float>(m.vertices[i].z);
    }
    auto* f = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                             3 * sizeof(unsigned), m.triangles.size()));
    for (std::size_t i = 0; i < m.triangles.size(); ++i)
      for (std::size_t c = 0; c < 3; ++c) f[3 * i + c] = static_cast<unsigned>(m.triangles[i][c]);
    rtcCommitGeometry(geom);
    const unsigned id = rtcAttachGeometry(impl_->scene, geom);
    rtcReleaseGeometry(geom);
    if (id != k) throw std::runtime_error("Embree: unexpected geometry id");
  }
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(impl_->device) != RTC_ERROR_NONE) throw std::runtime_error("Embree: building the scene failed");
}

GrainScene::~GrainScene() = default;


AxisHit GrainScene::axis_exit(std::size_t k, const Vec3& ci, const Vec3& cj) const {
  const Vec3 dir = cj - ci;
  const RTCRayHit rh = first_hit(impl_->scene, k, ci, dir * (1.0 / norm(dir)), std::numeric_limits<float>::infinity());
  AxisHit out;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return out;
  // Refine in double on the triangle Embree found (eq. 4); fall back to the ray
  // parameter when the float hit lies on an edge and the double test disagrees.
  const TriMesh& m = grains_[k];
  const Triangle& t = m.triangles[rh.hit.primID];
  const Vec3& p1 = m.vertices[static_cast<std::size_t>(t[0])];
  const Vec3& p2 = m.vertices[static_cast<std::size_t>(t[1])];
  const Vec3& p3 = m.vertices[static_cast<std::size_t>(t[2])];
  Vec3 x;
  if (!axis_crosses(ci, dir, p1, p2, p3, x)) {
    const Vec3 n = cross(p2 - p1, p3 - p1);
    const double s = dot(p1 - ci, n) / dot(dir, n);  // the axis meets the triangle's plane
    x = ci + dir * s;
  }
  out.hit = true;
  out.point = x;
  out.triangle = static_cast<std::int32_t>(rh.hit.primID);
  return out;
}

std::vector<AxisCrossing> GrainScene::axis_crossings(std::size_t k, const Vec3& p, const Vec3& q) const {
  std::vector<AxisCrossing> out;
  const Vec3 dir = q - p;
  const double len = norm(dir);
  if (!(len > 0)) return out;
  std::vector<unsigned> prims;
  AllHitsContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.base.filter = record_hits;
  ctx.geometry = static_cast<unsigned>(k);
  ctx.prims = &prims;
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(p.x);
  rh.ray.org_y = static_cast<float>(p.y);
  rh.ray.org_z = static_cast<float>(p.z);
  rh.ray.dir_x = static_cast<float>(dir.x / len);
  rh.ray.dir_y = static_cast<float>(dir.y / len);
  rh.ray.dir_z = static_cast<float>(dir.z / len);
  // A little beyond both ends (float rounding); the double test below trims to [0, 1].
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = static_cast<float>(len * (1 + 1e-5));
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0.0f;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx.base, &rh);
  std::sort(prims.begin(), prims.end());
  prims.erase(std::unique(prims.begin(), prims.end()), prims.end());
  // Each triangle Embree hit (in float, watertight) is decided again in double by
  // eq. 3, as the plain loop does; near an edge the neighbour's test takes it.
  const TriMesh& m = grains_[k];
  for (unsigned f : prims) {
    const Triangle& t = m.triangles[f];
    AxisCrossing c;
    if (!segment_crossing(p, dir, m.vertices[static_cast<std::size_t>(t[0])], m.vertices[static_cast<std::size_t>(t[1])],
                          m.vertices[static_cast<std::size_t>(t[2])], c))
      continue;
    c.triangle = static_cast<std::int32_t>(f);
    out.push_back(c);
  }
  sort_crossings(out);
  return out;
}

bool GrainScene::segment_blocked(std::size_t a, std::size_t b, const Vec3& p, const Vec3& q) const {
  const Vec3 d = q - p;
  const double len = norm(d);
  if (!(len > 0)) return false;
  ExceptTwoContext ctx;
  rtcInitIntersectContext(&ctx.base);
  ctx.base.filter = except_two;
  ctx.a = static_cast<unsigned>(a);
  ctx.b = static_cast<unsigned>(b);
  RTCRay ray;
  ray.org_x = static_cast<float>(p.x);
  ray.org_y = static_cast<float>(p.y);
  ray.org_z = static_cast<float>(p.z);
  ray.dir_x = static_cast<float>(d.x / len);
  ray.dir_y = static_cast<float>(d.y / len);
  ray.dir_z = static_cast<float>(d.z / len);
  ray.tnear = 0.0f;
  ray.tfar = static_cast<float>(len);
  ray.mask = 0xFFFFFFFFu;
  ray.flags = 0;
  ray.time = 0.0f;
  rtcOccluded1(impl_->scene, &ctx.base, &ray);
  return ray.tfar < 0.0f;  // Embree sets tfar to -inf on a hit
}

double GrainScene::circle_clearance(std::size_t k, const Vec3& c, const Vec3& n, double r_max) const {
  // An upper bound first: a ray in the circle's plane from c meets the grain's section
  // at a point of its boundary, so the clearance is at most that distance. Starting
  // the point query there keeps it to the few triangles near c, instead of every
  // triangle (of every grain) within r_max.
  double bound = r_max;
  {
    Vec3 u, w;
    orthonormal_basis(n, u, w);
    const RTCRayHit rh = first_hit(impl_->scene, k, c, u, static_cast<float>(r_max));
    // The float hit distance, padded for rounding; the exact minimum follows.
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID)
      bound = std::min(r_max, static_cast<double>(rh.ray.tfar) * (1.0 + 1e-5) + 1e-5);
  }
  CircleQuery q{&grains_[k], static_cast<unsigned>(k), c, n, r_max};
  RTCPointQuery pq;
  pq.x = static_cast<float>(c.x);
  pq.y = static_cast<float>(c.y);
  pq.z = static_cast<float>(c.z);
  pq.time = 0.0f;
  pq.radius = static_cast<float>(bound * (1 + 1e-6) + 1e-6);
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(impl_->scene, &pq, &ctx, circle_query, &q);
  return q.r;
}

}  // namespace vitrify
