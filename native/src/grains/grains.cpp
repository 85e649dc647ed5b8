#include "vitrify/grains.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <thread>
#include <cmath>
#include <map>
#include <stdexcept>

#include "vitrify/geometry/clip.h"
#include "vitrify/geometry/distance.h"
#include "vitrify/geometry/hull.h"
#include "vitrify/geometry/shape_measures.h"
#include "vitrify/parallel.h"
#include "vitrify/random.h"

namespace vitrify {
namespace {

std::vector<Vec3> platonic_vertices(GrainShape shape) {
  std::vector<Vec3> v;
  switch (shape) {
    case GrainShape::Tetrahedron:
      v = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
      break;
    case GrainShape::Octahedron:
      v = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
      break;
    case GrainShape::Hexahedron:
      for (int i = 0; i < 8; ++i) v.push_back({i & 1 ? 1.0 : -1.0, i & 2 ? 1.0 : -1.0, i & 4 ? 1.0 : -1.0});
      break;
    case GrainShape::Icosahedron: {
      const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
      for (double a : {-1.0, 1.0})
        for (double b : {-phi, phi}) {
          v.push_back({0, a, b});
          v.push_back({a, b, 0});
          v.push_back({b, 0, a});
        }
      break;
    }
    case GrainShape::Mesh:
      throw std::invalid_argument("a mesh grain has no platonic solid");
  }
  for (Vec3& p : v) p = normalized(p);
  return v;
}

// Edges of a regular solid: vertex pairs at the minimal distance.
std::vector<std::pair<std::size_t, std::size_t>> platonic_edges(const std::vector<Vec3>& v) {
  double dmin = 1e300;
  for (std::size_t i = 0; i < v.size(); ++i)
    for (std::size_t j = i + 1; j < v.size(); ++j) dmin = std::min(dmin, distance(v[i], v[j]));
  std::vector<std::pair<std::size_t, std::size_t>> e;
  for (std::size_t i = 0; i < v.size(); ++i)
    for (std::size_t j = i + 1; j < v.size(); ++j)
      if (distance(v[i], v[j]) < dmin * (1 + 1e-9)) e.emplace_back(i, j);
  return e;
}

// Inradius of a convex mesh containing the origin: the nearest face plane.
double inradius(const TriMesh& m) {
  double r = 1e300;
  for (const Triangle& t : m.triangles) {
    const Vec3& a = m.vertices[static_cast<std::size_t>(t[0])];
    const Vec3 n = normalized(cross(m.vertices[static_cast<std::size_t>(t[1])] - a,
                                    m.vertices[static_cast<std::size_t>(t[2])] - a));
    r = std::min(r, dot(n, a));
  }
  return r;
}

Vec3 uniform_in_ball(Rng& rng) { return rng.unit_vector() * std::cbrt(rng.uniform()); }

constexpr double kMinFeatureOfCircumradius = 0.02;
constexpr double kMinFacetAngle = 1.0 * kPi / 180.0;


void validate(const GrainRandomization& r) {
  auto in01 = [](double x, const char* name) {
    if (!(x >= 0.0 && x <= 1.0))
      throw std::invalid_argument(std::string("grain randomization: ") + name + " must be in [0, 1]");
  };
  if (!(r.stretch >= 0 && r.stretch <= 0.5)) throw std::invalid_argument("grain randomization: stretch must be in [0, 0.5]");
  if (!(r.vertex_jitter >= 0 && r.vertex_jitter <= 0.2))
    throw std::invalid_argument("grain randomization: vertex_jitter must be in [0, 0.2]");
  in01(r.corner_cut_probability, "corner_cut_probability");
  in01(r.edge_cut_probability, "edge_cut_probability");
  in01(r.corner_cut_depth_min, "corner_cut_depth min");
  in01(r.corner_cut_depth_max, "corner_cut_depth max");
  in01(r.edge_cut_depth_min, "edge_cut_depth min");
  in01(r.edge_cut_depth_max, "edge_cut_depth max");
  if (r.corner_cut_depth_min > r.corner_cut_depth_max || r.edge_cut_depth_min > r.edge_cut_depth_max)
    throw std::invalid_argument("grain randomization: depth ranges must have min <= max");
  if (!(r.cut_tilt_deg >= 0 && r.cut_tilt_deg <= 45))
    throw std::invalid_argument("grain randomization: cut_tilt_deg must be in [0, 45]");
}

}  // namespace

const char* shape_name(GrainShape shape) {
  switch (shape) {
    case GrainShape::Tetrahedron: return "tetrahedron";
    case GrainShape::Octahedron: return "octahedron";
    case GrainShape::Hexahedron: return "hexahedron";
    case GrainShape::Icosahedron: return "icosahedron";
    case GrainShape::Mesh: return "mesh";
  }
  return "?";
}

GrainShape parse_shape(const std::string& name) {
  for (GrainShape s : {GrainShape::Tetrahedron, GrainShape::Octahedron, GrainShape::Hexahedron, GrainShape::Icosahedron})
    if (name == shape_name(s)) return s;
  throw std::invalid_argument("unknown grain shape '" + name +
                              "' (allowed: tetrahedron, octahedron, hexahedron, icosahedron)");
}

TriMesh platonic_solid(GrainShape shape) { return convex_hull(platonic_vertices(shape)); }

double draw_grain_size(double mean, double spread, std::uint64_t seed, int id) {
  if (!(mean > 0)) throw std::invalid_argument("grain size must be > 0");
  if (!(spread >= 0)) throw std::invalid_argument("grain size spread must be >= 0");
  if (spread == 0.0) return mean;
  // Log-normal with E = mean, CV = spread: sigma^2 = ln(1 + CV^2), mu = ln(mean) - sigma^2/2.
  const double s2 = std::log1p(spread * spread);
  Rng rng(seed, Stream::Grains, static_cast<std::uint64_t>(id), 1);
  return std::exp(std::log(mean) - 0.5 * s2 + std::sqrt(s2) * rng.normal());
}

namespace {

// Geometry of a regular solid (circumradius 1) that every grain of that solid uses.
struct SolidData {
  std::vector<Vec3> vertices;
  std::vector<std::pair<std::size_t, std::size_t>> edges;
  double corner_height = 0.0;  // circumradius - inradius
  double edge_height = 0.0;    // midradius - inradius
};

const SolidData& solid_data(GrainShape shape) {
  // Built once per solid (thread-safe static initialisation).
  static const std::array<SolidData, 4> table = [] {
    std::array<SolidData, 4> t;
    for (int k = 0; k < 4; ++k) {
      SolidData& d = t[static_cast<std::size_t>(k)];
      d.vertices = platonic_vertices(static_cast<GrainShape>(k));
      d.edges = platonic_edges(d.vertices);
      const double r_in = inradius(convex_hull(d.vertices));
      double midradius = 0;
      for (const auto& e : d.edges) midradius += norm((d.vertices[e.first] + d.vertices[e.second]) * 0.5);
      midradius /= static_cast<double>(d.edges.size());
      d.corner_height = 1.0 - r_in;
      d.edge_height = midradius - r_in;
    }
    return t;
  }();
  return table[static_cast<std::size_t>(shape)];
}

// The edge of the hull with the smallest nonzero exterior dihedral angle (between
// the outward normals of its two triangles), ignoring edges inside a planar facet
// (angle below 1e-6 rad, rounding). Returns the angle, and the edge's endpoints.
double flattest_edge(const TriMesh& h, std::int32_t& a, std::int32_t& b) {
  std::map<std::pair<std::int32_t, std::int32_t>, Vec3> first_normal;
  double best = kPi;
  for (const Triangle& t : h.triangles) {
    const Vec3 n = normalized(cross(h.vertices[static_cast<std::size_t>(t[1])] - h.vertices[static_cast<std::size_t>(t[0])],
                                    h.vertices[static_cast<std::size_t>(t[2])] - h.vertices[static_cast<std::size_t>(t[0])]));
    for (int k = 0; k < 3; ++k) {
      const auto key = std::minmax(t[static_cast<std::size_t>(k)], t[static_cast<std::size_t>((k + 1) % 3)]);
      auto [it, inserted] = first_normal.try_emplace({key.first, key.second}, n);
      if (inserted) continue;
      const double psi = std::acos(std::clamp(dot(it->second, n), -1.0, 1.0));
      if (psi > 1e-6 && psi < best) { best = psi; a = key.first; b = key.second; }
    }
  }
  return best;
}

// Convex hull of `points` without small features: while the shortest edge is
// shorter than `min_feature`, its two ends are replaced by their midpoint; while a
// triangle is thinner than that (a vertex closer to the line of the opposite edge:
// a needle facet, or a vertex almost on an edge), that vertex is dropped; while two
// facets meet at less than `min_angle` from flat, the end of their edge whose
// removal changes the volume least is dropped. Each step removes a point and
// recomputes the hull, changing the solid by at most a sliver. Cut planes passing
// close to existing vertices, edges or facets otherwise leave nanometre edges,
// needle facets and nearly flat edges; TetGen merges facets within 0.1 degrees of
// flat (which would move the grain's surface), and a mesher must resolve the rest.
TriMesh hull_without_small_features(std::vector<Vec3> points, double min_feature, double min_angle) {
  for (;;) {
    TriMesh h = convex_hull(points);
    if (h.vertices.size() <= 4) return h;
    double shortest = 1e300, thinnest = 1e300;
    std::int32_t ea = -1, eb = -1, apex = -1;
    for (const Triangle& t : h.triangles)
      for (int k = 0; k < 3; ++k) {
        const auto p = static_cast<std::size_t>(t[static_cast<std::size_t>(k)]);
        const auto q = static_cast<std::size_t>(t[static_cast<std::size_t>((k + 1) % 3)]);
        const auto r = static_cast<std::size_t>(t[static_cast<std::size_t>((k + 2) % 3)]);
        const Vec3 pq = h.vertices[q] - h.vertices[p];
        const double len = norm(pq);
        if (len < shortest) { shortest = len; ea = static_cast<std::int32_t>(p); eb = static_cast<std::int32_t>(q); }
        const double height = norm(cross(pq, h.vertices[r] - h.vertices[p])) / len;  // of r above edge pq
        if (height < thinnest) { thinnest = height; apex = static_cast<std::int32_t>(r); }
      }
    std::int32_t fa = -1, fb = -1;
    const double flattest = flattest_edge(h, fa, fb);
    points = h.vertices;
    if (shortest < min_feature) {
      points[static_cast<std::size_t>(ea)] = (points[static_cast<std::size_t>(ea)] + points[static_cast<std::size_t>(eb)]) * 0.5;
      points.erase(points.begin() + eb);
    } else if (thinnest < min_feature) {
      points.erase(points.begin() + apex);
    } else if (flattest < min_angle) {
      std::vector<Vec3> without_a = points, without_b = points;
      without_a.erase(without_a.begin() + fa);
      without_b.erase(without_b.begin() + fb);
      points = signed_volume(convex_hull(without_a)) >= signed_volume(convex_hull(without_b)) ? without_a : without_b;
    } else {
      return h;
    }
  }
}

}  // namespace

Grain make_grain(GrainShape shape, double size, const GrainRandomization& rz, std::uint64_t seed, int id) {
  validate(rz);
  if (!(size > 0)) throw std::invalid_argument("grain size must be > 0");
  if (shape == GrainShape::Mesh) throw std::invalid_argument("make_grain: 'mesh' grains come from grain_from_mesh");
  Rng rng(seed, Stream::Grains, static_cast<std::uint64_t>(id), 2);
  const SolidData& solid = solid_data(shape);
  const std::vector<Vec3>& base = solid.vertices;
  const auto& edges = solid.edges;
  const double corner_height = solid.corner_height, edge_height = solid.edge_height;
  const double r_in = 1.0 - corner_height;

  // "Randomly changed edge lengths": anisotropic scaling along random axes;
  // "randomly changed angles": independent vertex displacements.
  const Mat3 q = rng.rotation();
  const Vec3 f{1 + rz.stretch * rng.uniform(-1, 1), 1 + rz.stretch * rng.uniform(-1, 1),
               1 + rz.stretch * rng.uniform(-1, 1)};
  const Mat3 m = q * Mat3::diagonal(f) * q.transposed();
  std::vector<Vec3> v;
  for (const Vec3& p : base) v.push_back(m * p + uniform_in_ball(rng) * rz.vertex_jitter);
  TriMesh mesh = convex_hull(v);
  const Vec3 c = mass_properties(mesh).centroid;
  const double min_scale = std::min({f.x, f.y, f.z});

  // "Randomly cutting off corners or edges": half-space cuts whose planes face the
  // corner (edge) and sit at a random depth; the tilt keeps the facets irregular.
  // No plane comes closer to the centroid than half the inradius, so a grain never
  // degenerates into a sliver.
  const double tilt_max = rz.cut_tilt_deg * kPi / 180.0;
  const double min_offset = 0.5 * r_in * min_scale;
  auto cut = [&](const Vec3& corner, double height, double depth_min, double depth_max) {
    const Vec3 n = rng.unit_vector_within(normalized(corner - c), tilt_max);
    const double depth = rng.uniform(depth_min, depth_max) * height * min_scale;
    const double offset = std::max(dot(n, corner - c) - depth, min_offset) + dot(n, c);
    ClipResult r = clip_mesh(mesh, {n, offset});
    if (!r.mesh.triangles.empty()) mesh = std::move(r.mesh);
  };
  for (const Vec3& p : v)
    if (rng.bernoulli(rz.corner_cut_probability)) cut(p, corner_height, rz.corner_cut_depth_min, rz.corner_cut_depth_max);
  for (const auto& e : edges)
    if (rng.bernoulli(rz.edge_cut_probability))
      cut((v[e.first] + v[e.second]) * 0.5, edge_height, rz.edge_cut_depth_min, rz.edge_cut_depth_max);

  // Quickhull over the cut solid's vertices gives the final, clean convex mesh
  // (merges the facets the cuts left coplanar, drops duplicate points), with no edge
  // or triangle height below 2 % of the circumradius (about 0.6 um for a 46 um grain)
  // and no two facets within 1 degree of flat.
  mesh = hull_without_small_features(mesh.vertices, kMinFeatureOfCircumradius, kMinFacetAngle);
  const MassProperties mp = mass_properties(mesh);
  mesh.translate(-mp.centroid);
  // Grain size is the sieve size (docs/grains.md): the grading used for abrasives.
  const double scale = size / sieve_size(mesh);
  mesh.scale(scale);

  Grain g;
  g.id = id;
  g.shape = shape;
  g.volume = mp.volume * scale * scale * scale;
  g.size = size;
  g.mean_width = mean_width(mesh);
  g.bounding_sphere = min_enclosing_sphere(mesh.vertices);
  g.mesh = std::move(mesh);
  return g;
}

std::vector<Grain> make_grains(const GrainParams& params, std::uint64_t seed, int threads,
                               const ProgressCallback& progress) {
  if (params.count < 1) throw std::invalid_argument("grain count must be >= 1");
  if (params.shapes.empty()) throw std::invalid_argument("at least one grain shape is required");
  validate(params.randomization);
  std::vector<Grain> grains(static_cast<std::size_t>(params.count));
  Progress report(progress, "grains");
  // Progress is reported, and cancellation honoured, only on the calling thread:
  // the callback may need Python's GIL.
  const std::thread::id caller = std::this_thread::get_id();
  std::atomic<std::size_t> done{0};
  parallel_for(grains.size(), threads, [&](std::size_t i) {
    const int id = static_cast<int>(i);
    Rng pick(seed, Stream::Grains, i, 0);
    const GrainShape shape = params.shapes[params.shapes.size() == 1 ? 0 : pick.below(params.shapes.size())];
    const double size = draw_grain_size(kMeanSieveOfNominalSize * params.size, params.size_spread, seed, id);
    grains[i] = make_grain(shape, size, params.randomization, seed, id);
    const std::size_t finished = ++done;
    if (std::this_thread::get_id() == caller)
      report.report(static_cast<double>(finished) / static_cast<double>(grains.size()));
  });
  report.report(1.0);
  return grains;
}

Grain grain_from_mesh(const TriMesh& mesh, double scale, int id) {
  if (!(scale > 0)) throw std::invalid_argument("grain_from_mesh: scale must be > 0");
  const MassProperties mp = mass_properties(mesh);
  if (!(mp.volume > 0))
    throw std::invalid_argument("grain_from_mesh: grain " + std::to_string(id) + " has no positive volume");
  TriMesh m = mesh;
  m.translate(-mp.centroid);
  m.scale(scale);
  Grain g;
  g.id = id;
  g.shape = GrainShape::Mesh;
  g.volume = mp.volume * scale * scale * scale;
  const TriMesh hull = convex_hull(m.vertices);
  g.size = sieve_size(hull);  // of the hull: a sieve sees only that
  g.convex = signed_volume(hull) - g.volume <= 1e-9 * g.volume;
  // The mean width (a convex measure) of the hull: what a caliper sees.
  g.mean_width = mean_width(hull);
  g.bounding_sphere = min_enclosing_sphere(m.vertices);
  g.center = g.convex ? Vec3{} : interior_point(m);
  g.mesh = std::move(m);
  return g;
}

std::vector<int> draw_from_library(int library_size, int count, std::uint64_t seed) {
  if (library_size < 1) throw std::invalid_argument("grain library is empty");
  if (count < 1) throw std::invalid_argument("grain count must be >= 1");
  std::vector<int> out;
  out.reserve(static_cast<std::size_t>(count));
  std::vector<int> perm(static_cast<std::size_t>(library_size));
  for (std::uint64_t round = 0; static_cast<int>(out.size()) < count; ++round) {
    // Fisher-Yates, one stream per round, so the first library_size draws do not
    // depend on how many are asked for.
    for (int k = 0; k < library_size; ++k) perm[static_cast<std::size_t>(k)] = k;
    Rng rng(seed, Stream::Library, round);
    for (int k = library_size - 1; k > 0; --k)
      std::swap(perm[static_cast<std::size_t>(k)], perm[rng.below(static_cast<std::uint64_t>(k) + 1)]);
    for (int k = 0; k < library_size && static_cast<int>(out.size()) < count; ++k) out.push_back(perm[static_cast<std::size_t>(k)]);
  }
  return out;
}

std::vector<Grain> grains_from_meshes(const std::vector<TriMesh>& meshes, double nominal_size, int threads,
                                      const ProgressCallback& progress) {
  if (meshes.empty()) throw std::invalid_argument("no grain meshes");
  if (!(nominal_size > 0)) throw std::invalid_argument("grain size must be > 0");
  Progress report(progress, "grains");
  const std::thread::id caller = std::this_thread::get_id();
  // Pass 1: sizes at scale 1; pass 2: the common factor. The sieve size scales
  // linearly, so the second pass only rescales.
  std::vector<Grain> grains(meshes.size());
  std::atomic<std::size_t> done{0};
  parallel_for(meshes.size(), threads, [&](std::size_t i) {
    grains[i] = grain_from_mesh(meshes[i], 1.0, static_cast<int>(i));
    const std::size_t finished = ++done;
    if (std::this_thread::get_id() == caller)
      report.report(static_cast<double>(finished) / static_cast<double>(meshes.size()));
  });
  double mean = 0;
  for (const Grain& g : grains) mean += g.size;
  mean /= static_cast<double>(grains.size());
  const double s = kMeanSieveOfNominalSize * nominal_size / mean;
  for (Grain& g : grains) {
    g.mesh.scale(s);
    g.volume *= s * s * s;
    g.size *= s;
    g.mean_width *= s;
    g.bounding_sphere.center = g.bounding_sphere.center * s;
    g.bounding_sphere.radius *= s;
    g.center = g.center * s;
  }
  report.report(1.0);
  return grains;
}

}  // namespace vitrify
