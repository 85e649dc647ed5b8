// Import of grain meshes from files (STL, OBJ, PLY): documented repair of simple
// defects, then the full validity check (closed, 2-manifold, oriented outward, no
// degenerate triangles, no self-intersections). Anything the repair cannot fix is
// reported, never guessed at: a grain must be one closed piece.
#pragma once

#include <string>
#include <vector>

#include "vitrify/geometry/trimesh.h"

namespace vitrify {

struct RepairOptions {
  // Vertices closer than this (relative to the bounding-box diagonal) are one vertex:
  // STL stores every triangle's corners separately.
  double weld_tolerance = 1e-9;
  // Boundary loops of at most this many edges are closed by a fan from their centre;
  // larger holes are an error (filling them would invent geometry).
  int max_hole_edges = 8;
  // Larger meshes are refused: a grain is decimated to a few thousand faces, and the
  // checks must finish in bounded time.
  std::size_t max_triangles = 200000;
};

struct RepairReport {
  int welded_vertices = 0;     // duplicate vertices merged
  int degenerate_removed = 0;  // zero-area or repeated-index triangles dropped
  int duplicates_removed = 0;  // triangles over the same three vertices, all but one dropped
  int flipped = 0;             // triangles reversed to make the orientation consistent
  bool inverted = false;       // the whole mesh reversed to face outward
  int holes_filled = 0;        // small boundary loops closed
  int components = 0;          // connected pieces (over shared edges)
  std::vector<std::string> actions;  // what was done, in words
  std::vector<std::string> errors;   // why the mesh is not a valid grain (empty: it is)
  bool ok() const { return errors.empty(); }
};

struct RepairedMesh {
  TriMesh mesh;
  RepairReport report;
};

// Repair what is simple (duplicate vertices, degenerate and duplicate triangles,
// inconsistent or inward orientation, small holes) and check the rest.
RepairedMesh repair_grain_mesh(const TriMesh& input, const RepairOptions& options = {});

}  // namespace vitrify
