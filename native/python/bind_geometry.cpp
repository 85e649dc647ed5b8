// Geometry: mass properties, validity, spheres, decimation, import repair.
#include <pybind11/numpy.h>

#include "bindings.h"
#include "convert.h"
#include "vitrify/geometry/bounding_sphere.h"
#include "vitrify/geometry/decimate.h"
#include "vitrify/geometry/distance.h"
#include "vitrify/geometry/mesh_repair.h"
#include "vitrify/geometry/mesh_validity.h"
#include "vitrify/geometry/trimesh.h"

namespace vitrify::binding {

void bind_geometry(py::module_& m) {
  m.def("mass_properties", [](const FloatArray& v, const IndexArray& t) {
    const MassProperties mp = mass_properties(to_mesh(v, t));
    py::dict d;
    d["volume"] = mp.volume;
    d["centroid"] = vec3(mp.centroid);
    d["inertia"] = matrix_array(mp.inertia);
    return d;
  }, py::arg("vertices"), py::arg("triangles"), "Volume, centroid and inertia (unit density).");
  m.def("check_mesh", [](const FloatArray& v, const IndexArray& t) {
    const MeshValidity mv = check_mesh(to_mesh(v, t));
    py::dict d;
    d["ok"] = mv.ok();
    d["closed"] = mv.closed;
    d["manifold"] = mv.manifold;
    d["consistently_oriented"] = mv.consistently_oriented;
    d["outward"] = mv.outward;
    d["no_degenerate_triangles"] = mv.no_degenerate_triangles;
    d["self_intersection_free"] = mv.self_intersection_free;
    d["problems"] = mv.problems;
    return d;
  }, py::arg("vertices"), py::arg("triangles"));
  m.def("bounding_sphere", [](const FloatArray& points) {
    const Sphere s = min_enclosing_sphere(to_points(points, "points"));
    return py::make_tuple(vec3(s.center), s.radius);
  }, py::arg("points"), "Smallest enclosing sphere (Welzl/Gaertner): (centre, radius).");
  m.def("decimate", [](const FloatArray& v, const IndexArray& t, std::size_t target_faces,
                       double max_normal_deviation_deg) {
    DecimateOptions o;
    o.target_faces = target_faces;
    o.max_normal_deviation_deg = max_normal_deviation_deg;
    const TriMesh in = to_mesh(v, t);
    TriMesh out;
    {
      py::gil_scoped_release release;
      out = decimate(in, o);
    }
    return mesh_tuple(out);
  }, py::arg("vertices"), py::arg("triangles"), py::arg("target_faces"), py::arg("max_normal_deviation_deg") = 60.0,
     "Quadric-error decimation (OpenMesh) of a closed 2-manifold mesh to about target_faces triangles.");
  m.def("repair_grain_mesh", [](const FloatArray& v, const IndexArray& t, double weld_tolerance, int max_hole_edges,
                                std::size_t max_triangles) {
    RepairOptions o;
    o.weld_tolerance = weld_tolerance;
    o.max_hole_edges = max_hole_edges;
    o.max_triangles = max_triangles;
    const TriMesh in = to_mesh(v, t);
    RepairedMesh rm;
    {
      py::gil_scoped_release release;
      rm = repair_grain_mesh(in, o);
    }
    const RepairReport& r = rm.report;
    py::dict d;
    d["ok"] = r.ok();
    d["welded_vertices"] = r.welded_vertices;
    d["degenerate_removed"] = r.degenerate_removed;
    d["duplicates_removed"] = r.duplicates_removed;
    d["flipped"] = r.flipped;
    d["inverted"] = r.inverted;
    d["holes_filled"] = r.holes_filled;
    d["components"] = r.components;
    d["actions"] = r.actions;
    d["errors"] = r.errors;
    return py::make_tuple(vertices_array(rm.mesh.vertices), triangles_array(rm.mesh.triangles), d);
  }, py::arg("vertices"), py::arg("triangles"), py::arg("weld_tolerance") = 1e-9, py::arg("max_hole_edges") = 8,
     py::arg("max_triangles") = 200000,
     "Repair simple defects of an imported grain mesh and check it (mesh_repair.h): returns vertices, "
     "triangles and a report whose 'errors' is empty for a valid grain.");
  m.def("mesh_surface_distance", [](const FloatArray& va, const IndexArray& ta, const FloatArray& vb,
                                    const IndexArray& tb) {
    return mesh_surface_distance(to_mesh(va, ta), to_mesh(vb, tb));
  }, "Minimum triangle-to-triangle distance (brute force reference).");
}

}  // namespace vitrify::binding
