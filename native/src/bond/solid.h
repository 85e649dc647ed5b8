// The bond as a solid defined without the mesh (BondParams::Model::Solid, docs/bond.md).
//
// Each bridge is the paper's surface of revolution (eqs. 13-16): the profile of eq. 14
// rotated N_r times about the axis of eq. 2, i.e. a stack of frusta of regular
// N_r-gons between the end circles. At each grain it gets an attachment that keeps
// the three ideas of Algorithm 2 with lengths instead of cell layers: it spreads on
// the grain face where the axis meets it by one width per growth step whose angle
// alpha1 exceeds the angle between the axis and the face normal (GrowBondAtGrains),
// reaches below the face plane so that it closes on faces that fall away
// (FillGapsOnGrains), and is one thickness thick plus one per such step with
// alpha1 <= alpha2 (IntroduceAdditionalLayer). Width and thickness are fractions of
// the bridge's neck radius, so the neck factor f of eq. 20 stays the one iterated
// parameter and the whole bond shrinks with it. The bond solid is the union of all
// pieces, minus the grains, inside the box.
//
// Every piece is a convex polytope, so the volume is exact: inclusion-exclusion over
// the groups of pieces that overlap, each term the volume of an intersection of
// convex pieces minus its overlap with the (disjoint) grains, convex grains by
// clipping, non-convex ones as a signed sum of tetrahedra from an interior point.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/convex_polytope.h"
#include "vitrify/bond.h"
#include "vitrify/bridges.h"
#include "vitrify/geometry/trimesh.h"
#include "vitrify/tetmesh.h"

namespace vitrify {

// A grain as the volume computation needs it, in world coordinates (uncut).
struct SolidGrain {
  int id = -1;
  TriMesh mesh;
  bool convex = true;
  std::vector<Plane> planes;  // convex grains: one per triangle
  Vec3 center{};              // an interior point (c_i of eq. 1)
  Aabb bounds{};
};
SolidGrain solid_grain(int id, TriMesh mesh, bool convex, const Vec3& center);

struct SolidPiece {
  ConvexPolytope shape;  // clipped to the box
  std::vector<Plane> planes;
  Aabb bounds{};
  std::int32_t bridge = -1;
  std::int32_t group = 0;  // 0: body; 1, 2: attachment at grain_i, grain_j. Pieces of one group are disjoint.
};

// A piece of bridge `bridge`'s group `group` with its planes and bounds.
SolidPiece solid_piece(ConvexPolytope shape, std::int32_t bridge, std::int32_t group = 0);

// The body's profile for neck factor f. From f = 1/2, the paper's first iterate, up it
// is eq. 14's profile of eq. 13's polygon; below it, that profile of f = 1/2 scaled
// toward the axis by f / (1/2), end circles included. The paper's ends keep the end
// circles' radii for every f, so the cones between the exits and the neck hold a
// fraction of the element no small f can remove (0.20 for octahedra at 40 % grain);
// here a bridge with less glass thins as a whole and keeps its shape, f stays the one
// iterated parameter, and every fraction down to the attachments' is reachable.
constexpr double kThinningFactor = 0.5;
std::vector<Vec2> solid_profile(double ri, double rj, double factor, int rounds);

// The attachment's number of growth steps and of extra layers at a grain whose face
// normal makes `angle_deg` with the axis (Algorithm 2's alpha1 and alpha2 tests).
void attachment_steps(const BondParams& params, double angle_deg, int& steps, int& layers);

// The pieces of bridge `index` (its profile set for the factor), in the box; pieces
// wholly inside a convex grain of the bridge are left out (they add nothing).
std::vector<SolidPiece> bridge_pieces(const Bridge& b, std::int32_t index, const BondParams& params, const Aabb& box,
                                      const SolidGrain& gi, const SolidGrain& gj);

// Volume of the union of the pieces minus the grains (exact up to rounding).
// Deterministic for any thread count.
double solid_volume(const std::vector<SolidPiece>& pieces, const std::vector<SolidGrain>& grains, int threads = 0);

// The part of the grain's surface inside the union of the pieces.
double solid_contact_area(const std::vector<SolidPiece>& pieces, const SolidGrain& grain);

// Volume of the part of the polytope inside the grain.
double grain_overlap(const ConvexPolytope& p, const SolidGrain& g);

// The surface of the union of the pieces minus the grains, oriented out of it: the
// pieces' faces where they bound it (grain -1) and the grains' triangles inside it
// (grain id), as convex polygons fanned into triangles. Its divergence volume is
// solid_volume's.
BondSurface solid_surface(const std::vector<SolidPiece>& pieces, const std::vector<SolidGrain>& grains, int threads = 0);

// The solid model's side of make_bond: the element's grains once, the bond solid's
// volume for each factor of the iteration, and the per-bridge measures at the end.
class SolidModel {
 public:
  // The element's grains as make_bond holds them: ids, posed meshes, whether each is
  // convex, and their centres c_i.
  SolidModel(const Aabb& box, const std::vector<int>& ids, const std::vector<TriMesh>& world,
             const std::vector<bool>& convex, const std::vector<Vec3>& centers);
  // Sets every bridge's profile for factor f (eq. 20) and returns the solid's volume.
  double evaluate(std::vector<Bridge>& bridges, const BondParams& params, double factor, int threads);
  // Measures of the last evaluation (BondResult::measures, body_volume).
  void measure(BondResult& result, int threads) const;
  // The mesh's pore cells whose centres lie in a bridge's solid of the last
  // evaluation are labelled with it (the lowest such bridge); the others -1.
  void label(BondResult& result, const TetMesh& mesh) const;
  // The bond solid's surface of the last evaluation (solid_surface).
  BondSurface surface(int threads) const;
  // Keeps the pieces of the bridges with new_index >= 0, renumbered to it (bridges
  // dropped after the last evaluation, which then adds nothing).
  void renumber(const std::vector<std::int32_t>& new_index);
  // The last evaluation's pieces and the grains.
  const std::vector<SolidPiece>& pieces() const { return pieces_; }
  const std::vector<SolidGrain>& grains() const { return grains_; }

 private:
  Aabb box_{};
  std::vector<SolidGrain> grains_;
  std::vector<std::size_t> index_of_id_;
  std::vector<SolidPiece> pieces_;
};

}  // namespace vitrify
