// Uniform hash grid over points (private to the packer).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "vitrify/geometry/vec.h"

namespace vitrify {

// With cells no smaller than the largest interaction distance (2 r_max + gap), every
// grain a placement can touch lies in the 27 cells around it, so a collision query
// costs O(1) on average and a sweep over all grains O(n).
class SpatialGrid {
 public:
  explicit SpatialGrid(double cell) : inv_(1.0 / cell) {}

  void insert(int id, const Vec3& p) { cells_[key(p)].push_back(id); }
  void move(int id, const Vec3& from, const Vec3& to) {
    const Key a = key(from), b = key(to);
    if (a == b) return;
    auto& v = cells_[a];
    v.erase(std::find(v.begin(), v.end(), id));
    cells_[b].push_back(id);
  }
  // Calls fn(id) for the ids in the 27 cells around p; stops early (returning false)
  // when fn returns false. Visiting order does not affect the answer.
  template <class Fn>
  bool all_neighbours(const Vec3& p, Fn&& fn) const {
    const Key c = key(p);
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          auto it = cells_.find({c.x + dx, c.y + dy, c.z + dz});
          if (it == cells_.end()) continue;
          for (int id : it->second)
            if (!fn(id)) return false;
        }
    return true;
  }

 private:
  struct Key {
    std::int64_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      // Unsigned arithmetic: wraps, never overflows.
      const auto h = static_cast<std::uint64_t>(k.x) * 0x9E3779B97F4A7C15ULL ^
                     static_cast<std::uint64_t>(k.y) * 0xC2B2AE3D27D4EB4FULL ^
                     static_cast<std::uint64_t>(k.z) * 0x165667B19E3779F9ULL;
      return static_cast<std::size_t>(h ^ (h >> 29));
    }
  };

 public:
  // Calls fn(id) for the ids in every bucket overlapping the box [lo, hi].
  template <class Fn>
  void for_each_in_box(const Vec3& lo, const Vec3& hi, Fn&& fn) const {
    const Key a = key(lo), b = key(hi);
    for (std::int64_t z = a.z; z <= b.z; ++z)
      for (std::int64_t y = a.y; y <= b.y; ++y)
        for (std::int64_t x = a.x; x <= b.x; ++x) {
          auto it = cells_.find({x, y, z});
          if (it == cells_.end()) continue;
          for (int id : it->second) fn(id);
        }
  }

 private:
  Key key(const Vec3& p) const {
    return {static_cast<std::int64_t>(std::floor(p.x * inv_)), static_cast<std::int64_t>(std::floor(p.y * inv_)),
            static_cast<std::int64_t>(std::floor(p.z * inv_))};
  }
  double inv_;
  std::unordered_map<Key, std::vector<int>, KeyHash> cells_;
};

}  // namespace vitrify
