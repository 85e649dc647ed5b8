#include "vitrify/grains.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "vitrify/clip.h"
#include "vitrify/hull.h"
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

// Unit vector within `max_angle` of n (uniform over the spherical cap).
Vec3 tilt(const Vec3& n, double max_angle, Rng& rng) {
  const double cos_a = 1.0 - rng.uniform() * (1.0 - std::cos(max_angle));
  const double sin_a = std::sqrt(std::max(0.0, 1.0 - cos_a * cos_a));
  const double phi = rng.uniform(0.0, 2.0 * kPi);
  const Vec3 h = std::abs(n.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  const Vec3 u = normalized(cross(n, h)), w = cross(n, u);
  return n * cos_a + (u * std::cos(phi) + w * std::sin(phi)) * sin_a;
}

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

Grain make_grain(GrainShape shape, double size, const GrainRandomization& rz, std::uint64_t seed, int id) {
  validate(rz);
  if (!(size > 0)) throw std::invalid_argument("grain size must be > 0");
  Rng rng(seed, Stream::Grains, static_cast<std::uint64_t>(id), 2);

  const std::vector<Vec3> base = platonic_vertices(shape);
  const auto edges = platonic_edges(base);
  const TriMesh regular = convex_hull(base);
  const double r_in = inradius(regular);
  double midradius = 0;
  for (const auto& e : edges) midradius += norm((base[e.first] + base[e.second]) * 0.5);
  midradius /= static_cast<double>(edges.size());
  const double corner_height = 1.0 - r_in, edge_height = midradius - r_in;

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
    const Vec3 n = tilt(normalized(corner - c), tilt_max, rng);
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
  // (merges the facets the cuts left coplanar, drops duplicate points).
  mesh = convex_hull(mesh.vertices);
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
  parallel_for(grains.size(), threads, [&](std::size_t i) {
    const int id = static_cast<int>(i);
    Rng pick(seed, Stream::Grains, i, 0);
    const GrainShape shape = params.shapes[params.shapes.size() == 1 ? 0 : pick.below(params.shapes.size())];
    const double size = draw_grain_size(params.size, params.size_spread, seed, id);
    grains[i] = make_grain(shape, size, params.randomization, seed, id);
  });
  report.report(1.0);  // from the calling thread only: callbacks may need the GIL
  return grains;
}

}  // namespace vitrify
