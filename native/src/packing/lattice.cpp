// Hexagonal close packing of equal spheres (paper, section 2 and Fig. 3).
#include "packing/lattice.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>


namespace vitrify {
namespace {

// Site (i, j, k) of the HCP lattice with nearest-neighbour distance a, a site at
// the origin, ABAB stacking along z: rows of a hexagonal layer are offset by a/2,
// and B layers sit over the triangle centres of the A layers.
Vec3 hcp_site(long long i, long long j, long long k, double a) {
  const bool odd_row = j % 2 != 0, odd_layer = k % 2 != 0;
  return {static_cast<double>(i) * a + (odd_row ? a / 2.0 : 0.0) + (odd_layer ? a / 2.0 : 0.0),
          static_cast<double>(j) * a * std::sqrt(3.0) / 2.0 + (odd_layer ? a / (2.0 * std::sqrt(3.0)) : 0.0),
          static_cast<double>(k) * a * std::sqrt(2.0 / 3.0)};
}

// All sites with |x| <= h.x, |y| <= h.y, |z| <= h.z.
std::vector<Vec3> sites_around_origin(const Vec3& h, double a) {
  const long long ni = static_cast<long long>(std::ceil(h.x / a)) + 2;
  const long long nj = static_cast<long long>(std::ceil(h.y / (a * std::sqrt(3.0) / 2.0))) + 2;
  const long long nk = static_cast<long long>(std::ceil(h.z / (a * std::sqrt(2.0 / 3.0)))) + 2;
  std::vector<Vec3> out;
  for (long long k = -nk; k <= nk; ++k)
    for (long long j = -nj; j <= nj; ++j)
      for (long long i = -ni; i <= ni; ++i) {
        const Vec3 p = hcp_site(i, j, k, a);
        if (std::abs(p.x) <= h.x && std::abs(p.y) <= h.y && std::abs(p.z) <= h.z) out.push_back(p);
      }
  return out;
}

// Sorting key of a site: (primary, secondary) measures quantised so that
// symmetric sites compare equal, then exact coordinates. Lexicographic comparison
// of exact values is a strict weak ordering (a tolerance comparison is not).
using SiteKey = std::tuple<long long, long long, double, double, double>;
SiteKey site_key(double primary, double secondary, const Vec3& p) {
  return {std::llround(primary * 1e9), std::llround(secondary * 1e9), p.z, p.y, p.x};
}

}  // namespace

std::vector<Vec3> hcp_sites_in(const Aabb& region, double radius) {
  if (!(radius > 0)) throw std::invalid_argument("hcp: radius must be > 0");
  const double a = 2.0 * radius;
  const Vec3 s = region.size();
  std::vector<Vec3> out;
  for (Vec3 p : sites_around_origin(s, a)) {
    p += region.lo;  // lattice anchored at the region's lower corner
    if (region.contains(p)) out.push_back(p);
  }
  return out;
}

std::vector<Vec3> hcp_sites(int count, double radius, const Vec3& extent, int plane_axis) {
  if (count < 1) throw std::invalid_argument("hcp: count must be >= 1");
  if (!(radius > 0)) throw std::invalid_argument("hcp: radius must be > 0");
  if (!(extent.x > 0 && extent.y > 0 && extent.z > 0)) throw std::invalid_argument("hcp: extent must be positive");
  if (plane_axis < -1 || plane_axis > 2) throw std::invalid_argument("hcp: plane_axis must be -1, 0, 1 or 2");
  const double a = 2.0 * radius;
  std::vector<std::pair<SiteKey, Vec3>> keyed;
  if (plane_axis < 0) {
    // A block shaped like the element: nearest the origin in max_k |x_k| / extent_k.
    auto metric = [&](const Vec3& p) {
      return std::max({std::abs(p.x) / extent.x, std::abs(p.y) / extent.y, std::abs(p.z) / extent.z});
    };
    const double emin = std::min({extent.x, extent.y, extent.z});
    for (double lambda = a / emin;; lambda *= 1.5) {
      // One extra shell so that the `count` nearest are certainly inside.
      const std::vector<Vec3> sites = sites_around_origin(extent * lambda + Vec3{a, a, a} * 2.0, a);
      std::size_t within = 0;
      for (const Vec3& p : sites) within += metric(p) <= lambda;
      if (within < static_cast<std::size_t>(count)) continue;
      for (const Vec3& p : sites) keyed.emplace_back(site_key(metric(p), norm2(p) / (a * a), p), p);
      break;
    }
  } else {
    // A column over the element's footprint: sites whose in-plane coordinates lie
    // within the element, nearest the plane first. Compaction toward the plane moves
    // only along its normal, so grains outside the footprint could never enter.
    const auto k = static_cast<std::size_t>(plane_axis);
    Vec3 half = extent * 0.5;
    for (double height = a;; height *= 2.0) {
      half[k] = height;
      const std::vector<Vec3> sites = sites_around_origin(half, a);
      if (sites.size() < static_cast<std::size_t>(count)) continue;
      for (const Vec3& p : sites) {
        Vec3 in_plane = p;
        in_plane[k] = 0.0;
        keyed.emplace_back(site_key(std::abs(p[k]) / a, norm2(in_plane) / (a * a), p), p);
      }
      break;
    }
  }
  std::sort(keyed.begin(), keyed.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<Vec3> out;
  for (int i = 0; i < count; ++i) out.push_back(keyed[static_cast<std::size_t>(i)].second);
  Vec3 c{};
  for (const Vec3& p : out) c += p;
  c /= static_cast<double>(count);
  for (Vec3& p : out) p -= c;
  return out;
}

}  // namespace vitrify
