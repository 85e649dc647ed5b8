// vitrify-tetgen: runs TetGen on one PLC file and writes the mesh file, in its own
// process (see src/mesh/worker_process.h for why).
// Usage: vitrify-tetgen IN.plc OUT.mesh [PARENT_PID [CPU_SECONDS]]
// With PARENT_PID the worker dies with that process (it is the caller's: a caller
// killed by SIGKILL cannot kill it); CPU_SECONDS bounds its processor time.
// Exit status: tetgen_io::kExit*; a one-line reason on stderr.
#include <cstdlib>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <tetgen.h>
#include <unistd.h>

#include <algorithm>
#include <new>

#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "mesh/tetgen_io.h"

using namespace vitrify;
using namespace vitrify::tetgen_io;

namespace {

// Fills a tetgenio (which frees its arrays itself, with delete[]) from the PLC; a
// positive max_grain_face_area bounds the triangles of the grain-surface facets.
void fill(const Plc& plc, tetgenio& in, double max_grain_face_area) {
  in.firstnumber = 0;
  in.numberofpoints = static_cast<int>(plc.points.size());
  in.pointlist = new REAL[3 * plc.points.size()];
  for (std::size_t i = 0; i < plc.points.size(); ++i) {
    in.pointlist[3 * i] = plc.points[i].x;
    in.pointlist[3 * i + 1] = plc.points[i].y;
    in.pointlist[3 * i + 2] = plc.points[i].z;
  }
  in.numberoffacets = static_cast<int>(plc.facets.size());
  in.facetlist = new tetgenio::facet[plc.facets.size()];
  for (std::size_t i = 0; i < plc.facets.size(); ++i) {
    tetgenio::facet& f = in.facetlist[i];
    f.numberofpolygons = static_cast<int>(plc.facets[i].size());
    f.polygonlist = new tetgenio::polygon[plc.facets[i].size()];
    f.numberofholes = 0;
    f.holelist = nullptr;
    for (std::size_t k = 0; k < plc.facets[i].size(); ++k) {
      const auto& ring = plc.facets[i][k];
      f.polygonlist[k].numberofvertices = static_cast<int>(ring.size());
      f.polygonlist[k].vertexlist = new int[ring.size()];
      for (std::size_t v = 0; v < ring.size(); ++v) f.polygonlist[k].vertexlist[v] = ring[v];
    }
  }
  if (!plc.facet_markers.empty()) {
    in.facetmarkerlist = new int[plc.facets.size()];
    for (std::size_t i = 0; i < plc.facets.size(); ++i) in.facetmarkerlist[i] = plc.facet_markers[i];
  }
  if (max_grain_face_area > 0) {
    in.numberoffacetconstraints = kGrainSurfaceColours;
    in.facetconstraintlist = new REAL[2 * kGrainSurfaceColours];
    for (int c = 0; c < kGrainSurfaceColours; ++c) {
      in.facetconstraintlist[2 * c] = kGrainSurface + c;
      in.facetconstraintlist[2 * c + 1] = max_grain_face_area;
    }
  }
  in.numberofregions = static_cast<int>(plc.regions.size());
  in.regionlist = new REAL[5 * plc.regions.size()];
  for (std::size_t i = 0; i < plc.regions.size(); ++i) {
    const auto& r = plc.regions[i];
    REAL* p = in.regionlist + 5 * i;
    p[0] = r.seed.x;
    p[1] = r.seed.y;
    p[2] = r.seed.z;
    p[3] = r.attribute;
    p[4] = -1.0;  // no per-region volume bound: the global 'a' bound applies
  }
}

const char* tetgen_error(int code) {
  switch (code) {
    case 1: return "out of memory";
    case 2: return "internal error (please report the input)";
    case 3: return "a self-intersection was detected while meshing";
    case 4: return "a very small input feature (an edge or facet shorter than TetGen's tolerance)";
    case 5: return "two very close input facets";
    case 10: return "an input error was found";
    default: return "unknown error";
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3 || argc > 5) {
    std::fprintf(stderr, "usage: vitrify-tetgen IN.plc OUT.mesh [PARENT_PID [CPU_SECONDS]]\n");
    return kExitUsage;
  }
  if (argc >= 4) {
    // SIGKILL when the spawning thread's process goes (the caller waits for this
    // process on that thread, so it outlives it otherwise); a parent already gone
    // before the request took effect shows as another parent id (init's).
    const long parent = std::strtol(argv[3], nullptr, 10);
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != static_cast<pid_t>(parent)) {
      std::fprintf(stderr, "the process that started the TetGen worker is gone\n");
      return kExitOrphan;
    }
  }
  if (argc >= 5) {
    // SIGXCPU at the soft limit (the caller names it), SIGKILL one second later.
    const auto seconds = static_cast<rlim_t>(std::max(1.0, std::strtod(argv[4], nullptr)));
    const rlimit rl{seconds, seconds + 1};
    setrlimit(RLIMIT_CPU, &rl);
  }
  // A memory ceiling of three quarters of the machine: a mesh that would need more
  // (TetGen refining without bound around a tiny input feature) ends with "out of
  // memory" from this process, instead of the kernel's OOM killer choosing a victim,
  // which may be Blender.
  {
    const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    if (pages > 0 && page > 0) {
      const auto limit = static_cast<rlim_t>(static_cast<double>(pages) * static_cast<double>(page) * 0.75);
      const rlimit rl{limit, limit};
      setrlimit(RLIMIT_AS, &rl);
    }
  }
  std::set_new_handler([] {
    std::fputs("TetGen ran out of memory (more than 3/4 of the machine's RAM): the mesh is too fine for this "
               "element, or the element has a tiny feature TetGen refines without end\n", stderr);
    std::_Exit(kExitTetgen);
  });
  PlcFile input;
  try {
    input = read_plc(argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kExitIo;
  }
  // 1. The 'd' pass only reports intersecting facets (as trifaces) and never meshes,
  // so a bad PLC never reaches the meshing code, which can crash on one.
  {
    tetgenio in, out;
    fill(input.plc, in, 0.0);
    char sw[] = "pdQ";
    try {
      tetrahedralize(sw, &in, &out);
    } catch (int code) {
      std::fprintf(stderr, "TetGen's intersection check failed: %s (code %d)\n", tetgen_error(code), code);
      return kExitTetgen;
    }
    if (out.numberoftrifaces > 0) {
      std::fprintf(stderr, "the PLC has %d intersecting facet triangles (first at points %d %d %d)\n",
                   out.numberoftrifaces, out.trifacelist[0], out.trifacelist[1], out.trifacelist[2]);
      return kExitIntersecting;
    }
  }
  // 2. Meshing: p (PLC), q (radius-edge bound), a (volume bound), A (region
  // attributes), n (neighbours), Q (quiet), O2/3 (mesh optimisation by flips and
  // smoothing only: its default also inserts and deletes vertices, and then, on CT
  // elements, leaves tetrahedra just outside a grain facet with the grain's attribute
  // (up to 1.8e-5 of a grain's volume) and a stale list of subfaces). TetGen merges adjacent facets of equal
  // marker within 0.1 degrees of coplanar; neighbouring grain triangles never share a
  // marker (src/mesh/plc.h), so only the exactly coplanar box-face triangles merge. ('M',
  // which turns merging off, crashes Debian's TetGen 1.5.0 on element PLCs.)
  tetgenio in, out;
  fill(input.plc, in, input.max_grain_face_area);
  char sw[128];
  // Y (periodic elements): no Steiner points on the input surfaces (TetGen 1.5 then
  // neither splits nor merges any facet, the grains' included), which the PLC has
  // already refined (mesh/periodic_plc.h).
  std::snprintf(sw, sizeof sw, "p%sq%.6ga%.17gAnQO2/3", input.plc.keep_surfaces ? "Y" : "", input.radius_edge,
                input.max_tet_volume);
  try {
    tetrahedralize(sw, &in, &out);
  } catch (int code) {
    std::fprintf(stderr, "TetGen failed: %s (code %d)\n", tetgen_error(code), code);
    return kExitTetgen;
  }
  MeshFile m;
  m.points.resize(static_cast<std::size_t>(out.numberofpoints));
  for (std::size_t i = 0; i < m.points.size(); ++i)
    m.points[i] = {out.pointlist[3 * i], out.pointlist[3 * i + 1], out.pointlist[3 * i + 2]};
  const auto nt = static_cast<std::size_t>(out.numberoftetrahedra);
  m.tets.resize(nt);
  m.attributes.resize(nt);
  m.neighbours.resize(nt);
  for (std::size_t t = 0; t < nt; ++t) {
    for (std::size_t k = 0; k < 4; ++k) {
      m.tets[t][k] = out.tetrahedronlist[4 * t + k];
      m.neighbours[t][k] = out.neighborlist[4 * t + k];
    }
    m.attributes[t] = out.numberoftetrahedronattributes > 0 ? out.tetrahedronattributelist[t] : 0.0;
  }
  try {
    write_mesh(argv[2], m);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return kExitIo;
  }
  return kExitOk;
}
