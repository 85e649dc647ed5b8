// Stage 5, part 1: the bond bridges' geometry (paper, sections 3.2-3.5, eqs. 1-16).
//
// Between adjacent grains (eq. 1) a bond bridge is modelled as a surface of
// revolution about the axis through the grain centers (eq. 2). Its profile is a
// control polygon through a point on each grain's approximate maximum inscribed
// circle (eqs. 3-12) and one on a middle circle (eq. 13), refined by cubic edge
// splitting (eq. 14); rotated about the axis it gives the bridge's surface (eqs.
// 15-16). The cells, growth and iteration of eqs. 17-22 are in bond.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify {

// The Embree scene of the posed grains (private to the core: src/bond/grain_scene.h).
class GrainScene;

// All parameters of the bond stage: eq. 1 and the profile here, growth (Algorithm 2)
// and the iteration (eqs. 20-22) in bond.h.
struct BondParams {
  double volume_fraction = 0.20;  // bond volume fraction in the element
  double tolerance = 0.001;       // eq. 22
  int max_iterations = 10;
  double adjacency_min = 1.5, adjacency_max = 2.5;  // R of eq. 1
  std::vector<double> alpha1_deg{30.0, 60.0, 90.0};  // Algorithm 2, one growth step each
  double alpha2_deg = 30.0;
  int circle_positions = 10;  // n_c of eq. 5
  int subdivisions = 3;       // eq. 14: 3 give 17 profile points
  int rotations = 30;         // N_r of eq. 16 (surface mesh only)
  double max_factor = 1.5;    // the middle radius may not exceed this times min(r_i, r_j)
  // Physical limits on eq. 1's pairs (docs/bond.md). Eq. 1 alone (R up to 2.5 times
  // the largest bounding radius) makes about 23 candidate pairs per grain in the
  // paper's case, across third grains and wide voids, and the bond fraction can then
  // not come down to a wheel's 10-25 %; with both limits about 4 bridges per grain
  // remain (210 for the 112 grains of the default element).
  // A bridge's initial neck, the cylinder of radius r_m (eq. 13) across the gap,
  // must not pass through a third grain:
  bool skip_occluded = true;
  // The bridge must be spannable by a minimal surface, which the paper's bridges
  // approximate: the catenoid through two coaxial circles of radius rho exists only
  // up to a separation of 1.3255 rho. Here rho is the smaller radius of the initial
  // profile where it meets the two grains, and the separation the gap between them.
  bool skip_unspannable = true;
  // How the axis and circle queries (eqs. 3-12) run: the paper's plain loops over a
  // grain's faces, Embree, or (Auto) whichever is faster for the grain: Embree from
  // kEmbreeMinTriangles faces on (measured: docs/bond.md). All give the same results.
  enum class Queries { Auto, Embree, Plain };
  Queries queries = Queries::Auto;
  // Which bond the iteration shapes (docs/bond.md). Paper: the cells inside each
  // bridge's profile and Algorithm 2's cell layers, so the bond depends on the mesh.
  // Solid: a solid defined without the mesh, each bridge's surface of revolution
  // (eqs. 13-16, N_r = rotations) joined to each grain by an attachment that follows
  // Algorithm 2's angle rules with sizes in units of the bridge's neck radius; its
  // volume is computed exactly from convex pieces (bond/solid.h).
  enum class Model { Paper, Solid };
  Model model = Model::Paper;
  double attachment_width = 0.5;      // Solid: spread on the grain per growth step, x neck radius
  double attachment_thickness = 0.5;  // Solid: film thickness per layer, x neck radius
};

// Below this many triangles per grain the plain loops beat Embree's per-query cost.
constexpr std::size_t kEmbreeMinTriangles = 256;

// Largest separation, in units of the circles' radius, at which a catenoid spans two
// equal coaxial circles: 2 x0 / cosh(x0), x0 solving x tanh(x) = 1.
constexpr double kCatenoidSpanLimit = 1.3254868;

struct Bridge {
  int grain_i = -1, grain_j = -1;  // grain ids, grain_i < grain_j
  double adjacency_factor = 0.0;   // R of eq. 1 drawn for this pair
  Vec3 ci{}, cj{};                 // grain centers, ends of the axis (eq. 2)
  Vec3 xi{}, xj{};                 // where the axis leaves each grain (eqs. 3-4)
  Vec3 ni{}, nj{};                 // the grains' outward unit face normals there
  Vec3 circle_i{}, circle_j{};     // centers of the end circles (eq. 5)
  double ri = 0.0, rj = 0.0;       // their radii (eqs. 6-12)
  Vec3 normal{};                   // a unit vector perpendicular to the axis (p_i = circle_i + ri * normal)
  double rm = 0.0;                 // middle radius of the last iteration (eqs. 13, 20)
  std::vector<Vec2> profile;       // (t, d): axial parameter between the end circles, distance to the axis
};

// Eq. 14 on a 2D polygon: cubic edge splitting, end points fixed. Each round puts
// a point at the middle of every edge (1:1) and moves every interior point to
// 1/8, 6/8, 1/8 of its old neighbours and itself (1:6:1).
std::vector<Vec2> subdivide(const std::vector<Vec2>& polygon, int rounds);

// The profile of eqs. 13/20 and 14: control polygon (0, r_i), (1/2, f min(r_i, r_j)),
// (1, r_j), subdivided.
std::vector<Vec2> bridge_profile(double ri, double rj, double factor, int rounds);

// The profile's distance to the axis at parameter t, linear between the subdivided
// control points (eq. 19).
double profile_radius(const std::vector<Vec2>& profile, double t);

// A bridge's neck: the narrowest radius of its profile between the two points where
// the axis leaves the grains (eqs. 3-4), i.e. of the part of the bridge that lies
// between the grains. The middle control point of eq. 13 can lie inside a grain, so
// this is the visible neck, not f min(r_i, r_j).
double bridge_neck_radius(const Bridge& b);

// Eqs. 17-18: the parameter t of p along the bridge (0 at circle_i, 1 at circle_j)
// and its distance d to the axis. The paper normalises t by |c_j - c_i| from
// circle_i; with the end circles at the grain centers (c = 0 in eq. 5) the two agree,
// and this way t in [0, 1] spans exactly the bridge between its end circles.
void bridge_coordinates(const Bridge& b, const Vec3& p, double& t, double& d);

// Eqs. 15-16: the profile rotated N_r times about the axis; a tube of
// 2 (points - 1) N_r triangles.
TriMesh bridge_surface(const Bridge& b, int rotations);

// Eq. 1: pairs of grains (ids from `centers`) with centre distance below R r_bs,max,
// R uniform in [adjacency_min, adjacency_max] per pair from the seed. Sorted by
// (grain_i, grain_j).
// rng_ids (optional, one per grain): the ids R is drawn for instead, lower one
// first; the two images of one pair across a periodic element's faces get one R.
std::vector<Bridge> find_bridges(const std::vector<int>& ids, const std::vector<Vec3>& centers, double r_bs_max,
                                 const BondParams& params, std::uint64_t seed, const std::vector<int>& rng_ids = {});

// Eqs. 2-12 for every bridge: axis exits, circle positions and radii. `scene`
// holds the posed grains in the order of `ids` (scene geometry k is grain ids[k]).
// Bridges failing the limits of params.skip_occluded / skip_unspannable are removed.
// Returns the seconds spent in the axis and circle queries.
double init_bridges(std::vector<Bridge>& bridges, const std::vector<int>& ids, const GrainScene& scene,
                    const std::vector<double>& bounding_radius, const BondParams& params, int threads);

}  // namespace vitrify
