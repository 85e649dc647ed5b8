// Stage 3: the structure element (box cut with caps, exact grain fraction).
#include "bindings.h"
#include "convert.h"
#include "vitrify/element.h"
#include "vitrify/packing.h"

namespace vitrify::binding {

void bind_element(py::module_& m) {
  py::class_<ElementGrain>(m, "ElementGrain")
      .def_readonly("id", &ElementGrain::id)
      .def_readonly("volume", &ElementGrain::volume)
      .def_readonly("cut", &ElementGrain::cut)
      .def_readonly("source_id", &ElementGrain::source_id, "The grain this one is an image of, else its own id.")
      .def_property_readonly("vertices", [](const ElementGrain& g) { return vertices_array(g.mesh.vertices); })
      .def_property_readonly("triangles", [](const ElementGrain& g) { return triangles_array(g.mesh.triangles); })
      .def_property_readonly("face_tags", [](const ElementGrain& g) { return vector_array(g.face_tags); },
                             "Per triangle: box face of a cap (0 x-min, 1 x-max, 2 y-min, 3 y-max, 4 z-min, "
                             "5 z-max), -1 grain surface.");
  py::bind_vector<std::vector<ElementGrain>>(m, "ElementGrainList");
  py::class_<Element>(m, "Element")
      .def_readonly("grains", &Element::grains)
      .def_readonly("grain_fraction", &Element::grain_fraction)
      .def_readonly("periodic", &Element::periodic)
      .def_property_readonly("box", [](const Element& e) { return box_tuple(e.box); });
  m.def("cut_element",
        [](const std::vector<Grain>& grains, const Packing& packing, const BoxPair& box, int threads, bool periodic) {
          return cut_element(grains, packing.poses, to_box(box), threads, periodic, packing.image_of);
        },
        py::arg("grains"), py::arg("packing"), py::arg("box"), py::arg("threads") = 0, py::arg("periodic") = false,
        py::call_guard<py::gil_scoped_release>());
}

}  // namespace vitrify::binding
