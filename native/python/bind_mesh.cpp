// Stage 4: the tetrahedral mesh (TetGen in the worker process).
#include <pybind11/functional.h>

#include <array>
#include <cstdint>
#include <tuple>
#include <vector>

#include "bindings.h"
#include "convert.h"
#include "mesh/worker_process.h"
#include "vitrify/tetmesh.h"

namespace vitrify::binding {

void bind_mesh(py::module_& m) {
  py::class_<MeshOptions>(m, "MeshOptions")
      .def(py::init<>())
      .def_readwrite("max_tet_volume_um3", &MeshOptions::max_tet_volume)
      .def_readwrite("max_grain_face_area_um2", &MeshOptions::max_grain_face_area)
      .def_readwrite("worker", &MeshOptions::worker);
  py::class_<TetMesh>(m, "TetMesh")
      .def_property_readonly("points", [](const TetMesh& t) { return vertices_array(t.points); })
      .def_property_readonly("tets", [](const TetMesh& t) { return rows_array(t.tets); })
      .def_property_readonly("grain", [](const TetMesh& t) { return vector_array(t.grain); },
                             "Per tet: grain id, or -1 in the pore space.")
      .def_property_readonly("neighbours", [](const TetMesh& t) { return rows_array(t.neighbours); })
      .def_property_readonly("num_tets", [](const TetMesh& t) { return t.tets.size(); })
      .def_readonly("grain_region_error", &TetMesh::grain_region_error,
                    "Largest relative difference of a grain's region volume from its clipped volume.");
  m.def("mesh_element", &mesh_element, py::arg("element"), py::arg("options"),
        py::arg("progress") = ProgressCallback{}, py::call_guard<py::gil_scoped_release>(),
        "Tetrahedral mesh of a structure element by TetGen (in the vitrify-tetgen worker).");
  m.def("tetrahedralize_plc",
        [](const FloatArray& points, const std::vector<std::vector<std::vector<std::int32_t>>>& facets,
           const std::vector<std::tuple<std::array<double, 3>, double>>& regions, const MeshOptions& o) {
          Plc plc;
          plc.points = to_points(points, "points");
          plc.facets = facets;
          for (const auto& [seed, attr] : regions) plc.regions.push_back({{seed[0], seed[1], seed[2]}, attr});
          py::gil_scoped_release release;
          return tetrahedralize(plc, o);
        },
        py::arg("points"), py::arg("facets"), py::arg("regions"), py::arg("options"),
        "Tetrahedralize a raw PLC (facets: lists of polygons of point indices). For tests and tools.");
}

}  // namespace vitrify::binding
