// Stage 1 of the pipeline: convex grains from randomized platonic solids (paper,
// section 2 and Fig. 2): random cut-off corners and edges, randomly changed angles
// and edge lengths, meshed by Quickhull. Sizes follow a log-normal distribution.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vitrify/geometry/bounding_sphere.h"
#include "vitrify/geometry/trimesh.h"
#include "vitrify/progress.h"

namespace vitrify {

// Mesh: a grain from a mesh (a CT scan or a file), not from a platonic solid.
enum class GrainShape { Tetrahedron = 0, Octahedron = 1, Hexahedron = 2, Icosahedron = 3, Mesh = 4 };

const char* shape_name(GrainShape shape);
// Parses "tetrahedron" | "octahedron" | "hexahedron" | "icosahedron"; throws
// std::invalid_argument naming the allowed values otherwise ("mesh" is not a shape
// one can ask make_grains for).
GrainShape parse_shape(const std::string& name);

// The regular solid with circumradius 1, centred at the origin.
TriMesh platonic_solid(GrainShape shape);

// How a platonic solid is randomized. Depths are fractions of geometric heights so
// that one setting means the same thing for every solid:
//  - corner height: circumradius minus inradius (vertex to insphere),
//  - edge height: midradius minus inradius (edge midpoint to insphere).
// The defaults give blocky, angular grains like CBN's truncated-tetrahedral and
// octahedral habits (docs/grains.md shows them).
struct GrainRandomization {
  double stretch = 0.15;        // "changed edge lengths": axis scales in [1-s, 1+s] along random axes
  double vertex_jitter = 0.05;  // "changed angles": vertex moves up to this x circumradius
  double corner_cut_probability = 0.7;
  double corner_cut_depth_min = 0.15, corner_cut_depth_max = 0.45;
  double edge_cut_probability = 0.3;
  double edge_cut_depth_min = 0.1, edge_cut_depth_max = 0.5;
  double cut_tilt_deg = 15.0;   // cut planes tilt randomly by up to this angle
};

// Grain size is given as the nominal size of a grit class in the FEPA / ISO 6106
// designation (B46, B91, ...): the upper sieve aperture of the class. The grains of a
// class lie between that sieve and the next finer one of the standard series
// (aperture ratio 2^(-1/4)), so their mean sieve size is the class midpoint,
// (1 + 2^(-1/4)) / 2 = 0.920 of the nominal size (docs/grains.md).
constexpr double kMeanSieveOfNominalSize = 0.9204482076268573;

struct GrainParams {
  std::vector<GrainShape> shapes{GrainShape::Tetrahedron};  // drawn uniformly per grain ("mixed": all four)
  int count = 125;
  double size = 46.0;         // nominal grain size (FEPA / ISO 6106), micrometres
  double size_spread = 0.1;   // relative standard deviation of the grains' sieve sizes
  GrainRandomization randomization{};
};

struct Grain {
  int id = 0;
  GrainShape shape = GrainShape::Tetrahedron;
  TriMesh mesh;            // local frame: centroid at the origin
  double volume = 0.0;
  double size = 0.0;       // sieve size: side of the smallest square opening it passes
  double mean_width = 0.0; // mean caliper diameter, for reference
  Sphere bounding_sphere;  // smallest enclosing sphere, local frame
  // False for a grain whose mesh is not its own convex hull: the packer then tests
  // gaps triangle by triangle (mesh_collision.h) instead of by GJK alone.
  bool convex = true;
  // The centre point c_i of eqs. 1-2, local frame: the centroid (the origin), or for
  // a bent grain whose centroid lies outside it, interior_point() of its mesh.
  Vec3 center{};
};

// One randomized grain of the given sieve size.
Grain make_grain(GrainShape shape, double size, const GrainRandomization& randomization,
                 std::uint64_t seed, int id);

// Grain sizes: log-normal with the given mean and relative standard deviation
// (exactly `mean` for spread 0). Log-normal keeps sizes positive and right-skewed,
// as sieve fractions are.
double draw_grain_size(double mean, double spread, std::uint64_t seed, int id);

// All grains of the spec: sieve sizes log-normal around
// kMeanSieveOfNominalSize * params.size. Grain i depends only on (seed, i), so the
// result is the same for any thread count.
std::vector<Grain> make_grains(const GrainParams& params, std::uint64_t seed, int threads = 0,
                               const ProgressCallback& progress = {});

// A grain from a closed, outward, valid mesh in any frame (a CT grain or an imported
// file): moved so that its centroid is the origin and scaled by `scale`; convexity
// is decided by comparing its volume with its hull's (1e-9 relative).
Grain grain_from_mesh(const TriMesh& mesh, double scale, int id);

// Which library grains an element uses: `count` indices into a library of
// `library_size` grains, from the seed. Without replacement while the library lasts
// (a random permutation; with count > library_size, further permutations follow).
std::vector<int> draw_from_library(int library_size, int count, std::uint64_t seed);

// Grains from meshes (the drawn library grains, in order; grain i gets id i), all
// scaled by one factor so that their mean sieve size is
// kMeanSieveOfNominalSize * nominal_size: the library's own spread of sizes and shapes
// is kept. Deterministic for any thread count.
std::vector<Grain> grains_from_meshes(const std::vector<TriMesh>& meshes, double nominal_size, int threads = 0,
                                      const ProgressCallback& progress = {});

}  // namespace vitrify
