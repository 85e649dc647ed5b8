#include "vitrify/geometry/hull.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

namespace vitrify {
namespace {

// Owns a qhull instance and the memory stream that captures its error messages, so
// that every exit path (including exceptions) frees both.
class QhullRun {
 public:
  QhullRun() {
    err_ = open_memstream(&err_text_, &err_size_);
    qh_zero(&qh_, err_);
  }
  ~QhullRun() {
    int curlong = 0, totlong = 0;
    qh_freeqhull(&qh_, !qh_ALL);
    qh_memfreeshort(&qh_, &curlong, &totlong);
    if (err_) std::fclose(err_);
    std::free(err_text_);
  }
  QhullRun(const QhullRun&) = delete;
  QhullRun& operator=(const QhullRun&) = delete;

  qhT* qh() { return &qh_; }
  FILE* err() { return err_; }
  std::string error_text() {
    if (err_) std::fflush(err_);
    std::string s = err_text_ ? std::string(err_text_, err_size_) : std::string();
    const auto nl = s.find('\n');
    return nl == std::string::npos ? s : s.substr(0, nl);
  }

 private:
  qhT qh_{};
  FILE* err_ = nullptr;
  char* err_text_ = nullptr;
  std::size_t err_size_ = 0;
};

}  // namespace

TriMesh convex_hull(const std::vector<Vec3>& points) {
  if (points.size() < 4)
    throw std::invalid_argument("convex_hull: need at least 4 points, got " + std::to_string(points.size()));
  std::vector<coordT> coords;
  coords.reserve(points.size() * 3);
  for (const Vec3& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      throw std::invalid_argument("convex_hull: non-finite coordinate");
    coords.insert(coords.end(), {p.x, p.y, p.z});
  }

  QhullRun run;
  // Default options merge coplanar facets (Quickhull with "C-0" pre-merging), so each
  // facet is a convex polygon; we triangulate facets ourselves so that no zero-area
  // or needle triangles appear (qhull's own 'Qt' can emit them for merged facets).
  char flags[] = "qhull";
  const int exitcode = qh_new_qhull(run.qh(), 3, static_cast<int>(points.size()), coords.data(),
                                    False, flags, nullptr, run.err());
  if (exitcode != 0)
    throw std::invalid_argument("convex_hull: qhull failed (points coplanar or degenerate?): " +
                                run.error_text());

  qhT* qh = run.qh();
  TriMesh mesh;
  std::map<int, std::int32_t> remap;  // input point id -> hull vertex index (ordered: deterministic)
  facetT* facet;
  vertexT *vertex, **vertexp;
  FORALLvertices {
    remap.emplace(qh_pointid(qh, vertex->point), 0);
  }
  for (auto& [pid, idx] : remap) {
    idx = static_cast<std::int32_t>(mesh.vertices.size());
    mesh.vertices.push_back(points[static_cast<std::size_t>(pid)]);
  }

  // Facets in a deterministic order: qhull's list order depends only on the input,
  // but sorting by the smallest vertex id makes the output independent of it.
  struct Poly {
    std::vector<std::int32_t> ring;
  };
  std::vector<Poly> polys;
  FORALLfacets {
    const Vec3 n{facet->normal[0], facet->normal[1], facet->normal[2]};  // outward unit normal
    std::vector<std::int32_t> ids;
    FOREACHvertex_(facet->vertices) {
      ids.push_back(remap.at(qh_pointid(qh, vertex->point)));
    }
    // Order the facet's vertices counter-clockwise around the outward normal.
    Vec3 c{};
    for (auto id : ids) c += mesh.vertices[static_cast<std::size_t>(id)];
    c /= static_cast<double>(ids.size());
    const Vec3 u = normalized(mesh.vertices[static_cast<std::size_t>(ids[0])] - c);
    const Vec3 w = cross(n, u);
    std::vector<std::pair<double, std::int32_t>> ang;
    for (auto id : ids) {
      const Vec3 d = mesh.vertices[static_cast<std::size_t>(id)] - c;
      ang.emplace_back(std::atan2(dot(d, w), dot(d, u)), id);
    }
    std::sort(ang.begin(), ang.end());
    Poly poly;
    for (const auto& a : ang) poly.ring.push_back(a.second);
    // Rotate so the ring starts at its smallest index (canonical form).
    std::rotate(poly.ring.begin(), std::min_element(poly.ring.begin(), poly.ring.end()), poly.ring.end());
    polys.push_back(std::move(poly));
  }
  std::sort(polys.begin(), polys.end(), [](const Poly& a, const Poly& b) { return a.ring < b.ring; });

  // Triangulate each convex facet polygon by repeatedly cutting off the ear of best
  // shape (twice the area over the sum of squared edge lengths, largest for an
  // equilateral ear). A vertex where the facet boundary runs almost straight then
  // becomes connected to far vertices instead of ending in a needle triangle.
  for (Poly& poly : polys) {
    std::vector<std::int32_t> r = poly.ring;
    while (r.size() > 3) {
      std::size_t best = 0;
      double best_quality = -1.0;
      for (std::size_t i = 0; i < r.size(); ++i) {
        const Vec3& a = mesh.vertices[static_cast<std::size_t>(r[(i + r.size() - 1) % r.size()])];
        const Vec3& b = mesh.vertices[static_cast<std::size_t>(r[i])];
        const Vec3& cc = mesh.vertices[static_cast<std::size_t>(r[(i + 1) % r.size()])];
        const double quality = norm(cross(b - a, cc - a)) / (norm2(b - a) + norm2(cc - b) + norm2(a - cc));
        if (quality > best_quality) { best_quality = quality; best = i; }
      }
      mesh.triangles.push_back({r[(best + r.size() - 1) % r.size()], r[best], r[(best + 1) % r.size()]});
      r.erase(r.begin() + static_cast<std::ptrdiff_t>(best));
    }
    mesh.triangles.push_back({r[0], r[1], r[2]});
  }
  return mesh;
}

}  // namespace vitrify
