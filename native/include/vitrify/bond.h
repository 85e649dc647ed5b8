// Stage 5, part 2: bond cells, growth and the bond iteration (paper, sections
// 3.6-3.8, eqs. 17-22, Algorithms 1 and 2).
//
// Tetrahedral cells inside a bridge's profile (bridges.h, eqs. 1-16) are bond cells
// (eqs. 17-19), grown at the grains by Algorithm 2; the middle radius is iterated by
// the secant method (eqs. 20-22) until the bond volume fraction meets the target.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "vitrify/bridges.h"
#include "vitrify/element.h"
#include "vitrify/errors.h"
#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"
#include "vitrify/grains.h"
#include "vitrify/progress.h"
#include "vitrify/tetmesh.h"

namespace vitrify {

// What the cell algorithms need of a tetrahedral mesh (cells around mesh points,
// pore cells' faces on grains with their normals, a grid over pore cells), built
// once per mesh.
struct BondTopology;
std::shared_ptr<const BondTopology> bond_topology(const TetMesh& mesh);

struct BondCells {
  std::vector<std::int32_t> cell_bridge;  // per tet: bridge index, or -1
  double volume = 0.0;                    // of all bond cells
  int contested = 0;                      // profile cells inside more than one bridge
};

// Algorithm 1, lines 6-12, for one middle-radius factor f (eq. 20): every bridge's
// profile (which is stored in the bridges), its cells (section 3.6) and bond growth
// (Algorithm 2). A profile cell inside several bridges goes to the bridge it lies
// deepest inside ((d(t) - d_t) / d(t), ties to the lower index); growth then runs
// bridge by bridge in index order and takes only cells no bridge owns yet.
BondCells evaluate_bond(const TetMesh& mesh, const BondTopology& topology, std::vector<Bridge>& bridges,
                        const BondParams& params, double factor, int threads = 0);

struct BondIteration {
  double factor = 0.0;    // f_n of eq. 20
  double fraction = 0.0;  // V_n
};

// Per bridge, of the solid model (BondParams::Model::Solid): what the report lists.
struct BridgeMeasures {
  double length = 0.0;          // between the axis exits x_i and x_j (eqs. 3-4)
  double neck_radius = 0.0;     // narrowest radius of the profile between x_i and x_j
  double volume = 0.0;          // of this bridge's solid, outside the grains, in the box
  double body_volume = 0.0;     // of which in the surface of revolution (eqs. 13-16)
  double contact_area_i = 0.0;  // grain surface inside this bridge's solid, grain_i
  double contact_area_j = 0.0;  // and grain_j
  double angle_i_deg = 0.0;     // between the axis and the grain's face normal at x_i
  double angle_j_deg = 0.0;     // and at x_j
};

class SolidModel;  // private to the bond stage

struct BondResult {
  std::vector<Bridge> bridges;
  std::vector<BridgeMeasures> measures;  // solid model: one per bridge
  double body_volume = 0.0;              // solid model: the union of the bodies outside the grains
  std::vector<std::int32_t> cell_bridge;  // per tet: bridge index, or -1
  std::vector<BondIteration> iterations;
  bool converged = false;
  double bond_volume = 0.0, bond_fraction = 0.0;
  int cells_in_several_bridges = 0;  // profile cells claimed by more than one bridge (resolved by depth)
  double init_seconds = 0.0, cells_seconds = 0.0;
  double queries_seconds = 0.0;  // of init_seconds: the axis and circle queries (eqs. 3-12)
  std::shared_ptr<const SolidModel> solid;  // solid model: its last evaluation, for label_bond_cells
};

// The boundary of the bond cells: every face of a bond cell whose other side is not
// bond (pore, grain or outside the box), oriented out of the bond, with the bridge
// of its cell.
struct BondSurface {
  TriMesh mesh;
  std::vector<std::int32_t> bridge;  // per triangle
  std::vector<std::int32_t> grain;   // per triangle: the grain it lies against, or -1
};
BondSurface bond_surface(const TetMesh& mesh, const std::vector<std::int32_t>& cell_bridge);

// Algorithm 1: bridges between the element's grains and the iteration of section
// 3.8. `grains`/`poses` are the whole arrangement (bridges use the uncut grains'
// centres and surfaces); `element` says which grains are in the box. Throws
// UnreachableTarget (vitrify/errors.h) if the bond fraction cannot be met.
BondResult make_bond(const TetMesh& mesh, const Element& element, const std::vector<Grain>& grains,
                     const std::vector<Pose>& poses, const BondParams& params, std::uint64_t seed, int threads = 0,
                     const ProgressCallback& progress = {});

// The solid model (params.model == Solid) needs no mesh: the same bridges, iteration
// and measures as make_bond, with cell_bridge empty. label_bond_cells then labels
// any mesh of the element (make_bond with the solid model is the two in a row).
BondResult make_solid_bond(const Element& element, const std::vector<Grain>& grains, const std::vector<Pose>& poses,
                           const BondParams& params, std::uint64_t seed, int threads = 0,
                           const ProgressCallback& progress = {});
void label_bond_cells(BondResult& result, const TetMesh& mesh);

// The solid model's bond surface, without a mesh: where the bridges' solid meets pore
// or the box (grain -1) and where it lies on a grain (that grain's id), oriented out
// of the bond (SolidModel::surface).
BondSurface solid_bond_surface(const BondResult& result, int threads = 0);

}  // namespace vitrify
