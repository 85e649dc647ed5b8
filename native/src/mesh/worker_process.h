// Running TetGen in the worker process (private to the mesh stage).
//
// TetGen 1.5 as packaged by Debian frees memory twice on its error path and keeps
// global state (its predicates), so it runs in a separate process (vitrify-tetgen,
// native/tools/tetgen_worker.cpp): a failure there cannot take down the caller, and
// the same process can mesh again. The two exchange files in the format of
// mesh/tetgen_io.h.
#pragma once

#include "mesh/plc.h"
#include "vitrify/progress.h"
#include "vitrify/tetmesh.h"

namespace vitrify {

// Checks the PLC for intersecting facets (TetGen's 'd' switch) and, if there are
// none, tetrahedralizes it, both in the worker process. Throws MeshingError.
// `progress` gets an estimate while the worker runs (from the expected number of
// tetrahedra: TetGen reports none), about every 0.1 s; returning false kills the
// worker and throws Cancelled. The tets' `grain` is the region attribute - 1.
TetMesh tetrahedralize(const Plc& plc, const MeshOptions& options, const ProgressCallback& progress = {});

}  // namespace vitrify
