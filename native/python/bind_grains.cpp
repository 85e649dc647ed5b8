// Stage 1: grains (randomized platonic solids, grains from meshes and libraries).
#include <pybind11/functional.h>

#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "bindings.h"
#include "convert.h"
#include "vitrify/grains.h"

namespace vitrify::binding {

void bind_grains(py::module_& m) {
  py::class_<GrainRandomization>(m, "GrainRandomization")
      .def(py::init<>())
      .def_readwrite("stretch", &GrainRandomization::stretch)
      .def_readwrite("vertex_jitter", &GrainRandomization::vertex_jitter)
      .def_readwrite("corner_cut_probability", &GrainRandomization::corner_cut_probability)
      .def_property("corner_cut_depth",
                    [](const GrainRandomization& r) { return Range{r.corner_cut_depth_min, r.corner_cut_depth_max}; },
                    [](GrainRandomization& r, const Range& d) { std::tie(r.corner_cut_depth_min, r.corner_cut_depth_max) = d; },
                    "(min, max)")
      .def_readwrite("edge_cut_probability", &GrainRandomization::edge_cut_probability)
      .def_property("edge_cut_depth",
                    [](const GrainRandomization& r) { return Range{r.edge_cut_depth_min, r.edge_cut_depth_max}; },
                    [](GrainRandomization& r, const Range& d) { std::tie(r.edge_cut_depth_min, r.edge_cut_depth_max) = d; },
                    "(min, max)")
      .def_readwrite("cut_tilt_deg", &GrainRandomization::cut_tilt_deg);

  py::class_<GrainParams>(m, "GrainParams")
      .def(py::init<>())
      .def_property("shapes",
                    [](const GrainParams& p) {
                      std::vector<std::string> s;
                      for (GrainShape g : p.shapes) s.emplace_back(shape_name(g));
                      return s;
                    },
                    [](GrainParams& p, const std::vector<std::string>& names) {
                      p.shapes.clear();
                      for (const auto& n : names) p.shapes.push_back(parse_shape(n));
                    })
      .def_readwrite("count", &GrainParams::count)
      .def_readwrite("size_um", &GrainParams::size)
      .def_readwrite("size_spread", &GrainParams::size_spread)
      .def_readwrite("randomization", &GrainParams::randomization);

  py::class_<Grain>(m, "Grain")
      .def_readonly("id", &Grain::id)
      .def_property_readonly("shape", [](const Grain& g) { return std::string(shape_name(g.shape)); })
      .def_readonly("volume", &Grain::volume)
      .def_readonly("size", &Grain::size)
      .def_property_readonly("vertices", [](const Grain& g) { return vertices_array(g.mesh.vertices); })
      .def_property_readonly("triangles", [](const Grain& g) { return triangles_array(g.mesh.triangles); })
      .def_property_readonly("bounding_sphere", [](const Grain& g) {
        return py::make_tuple(vec3(g.bounding_sphere.center), g.bounding_sphere.radius);
      })
      .def_readonly("convex", &Grain::convex);
  py::bind_vector<std::vector<Grain>>(m, "GrainList");

  m.def("platonic_solid", [](const std::string& shape) { return mesh_tuple(platonic_solid(parse_shape(shape))); },
        py::arg("shape"), "Regular solid with circumradius 1: (vertices, triangles).");
  m.def("grains_from_meshes", [](const std::vector<std::pair<FloatArray, IndexArray>>& meshes, double nominal_size,
                                 int threads, const ProgressCallback& progress) {
    std::vector<TriMesh> in;
    for (const auto& vt : meshes) in.push_back(to_mesh(vt.first, vt.second));
    py::gil_scoped_release release;
    return grains_from_meshes(in, nominal_size, threads, progress);
  }, py::arg("meshes"), py::arg("nominal_size"), py::arg("threads") = 0, py::arg("progress") = ProgressCallback{},
     "Grains from (vertices, triangles) meshes (grain i gets id i), scaled by one factor to the mean "
     "sieve size 0.92 x nominal_size.");
  m.def("draw_from_library", &draw_from_library, py::arg("library_size"), py::arg("count"), py::arg("seed"),
        "Indices of `count` library grains from the seed: without replacement while the library lasts.");
  m.def("make_grains", &make_grains, py::arg("params"), py::arg("seed"), py::arg("threads") = 0,
        py::arg("progress") = ProgressCallback{}, py::call_guard<py::gil_scoped_release>());
}

}  // namespace vitrify::binding
