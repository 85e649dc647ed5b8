// Stage 5: the bond (bridges, eqs. 1-16; cells, growth and the iteration, eqs. 17-22).
#include <pybind11/functional.h>

#include <array>
#include <cstdint>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "bindings.h"
#include "convert.h"
#include "vitrify/bond.h"
#include "vitrify/bridges.h"
#include "vitrify/packing.h"

namespace vitrify::binding {

void bind_bond(py::module_& m) {
  py::class_<BondParams>(m, "BondParams")
      .def(py::init<>())
      .def_readwrite("volume_fraction", &BondParams::volume_fraction)
      .def_readwrite("tolerance", &BondParams::tolerance)
      .def_readwrite("max_iterations", &BondParams::max_iterations)
      .def_property("adjacency_factor", [](const BondParams& p) { return Range{p.adjacency_min, p.adjacency_max}; },
                    [](BondParams& p, const Range& r) { std::tie(p.adjacency_min, p.adjacency_max) = r; },
                    "(min, max) of R in eq. 1")
      .def_readwrite("alpha1_deg", &BondParams::alpha1_deg)
      .def_readwrite("alpha2_deg", &BondParams::alpha2_deg)
      .def_readwrite("circle_positions", &BondParams::circle_positions)
      .def_readwrite("skip_occluded", &BondParams::skip_occluded)
      .def_readwrite("skip_unspannable", &BondParams::skip_unspannable)
      .def_property("queries",
                    [](const BondParams& p) {
                      return p.queries == BondParams::Queries::Auto ? "auto" : p.queries == BondParams::Queries::Embree ? "embree" : "plain";
                    },
                    [](BondParams& p, const std::string& q) {
                      if (q == "auto") p.queries = BondParams::Queries::Auto;
                      else if (q == "embree") p.queries = BondParams::Queries::Embree;
                      else if (q == "plain") p.queries = BondParams::Queries::Plain;
                      else throw py::value_error("queries must be 'auto', 'embree' or 'plain', got '" + q + "'");
                    })
      .def_property("model", [](const BondParams& p) { return p.model == BondParams::Model::Paper ? "paper" : "solid"; },
                    [](BondParams& p, const std::string& name) {
                      if (name == "paper") p.model = BondParams::Model::Paper;
                      else if (name == "solid") p.model = BondParams::Model::Solid;
                      else throw py::value_error("model must be 'paper' or 'solid', got '" + name + "'");
                    })
      .def_readwrite("width", &BondParams::attachment_width)
      .def_readwrite("thickness", &BondParams::attachment_thickness);
  py::class_<BridgeMeasures>(m, "BridgeMeasures")
      .def_readonly("length_um", &BridgeMeasures::length)
      .def_readonly("neck_radius_um", &BridgeMeasures::neck_radius)
      .def_readonly("volume_um3", &BridgeMeasures::volume)
      .def_readonly("body_volume_um3", &BridgeMeasures::body_volume)
      .def_readonly("contact_area_i_um2", &BridgeMeasures::contact_area_i)
      .def_readonly("contact_area_j_um2", &BridgeMeasures::contact_area_j)
      .def_readonly("angle_i_deg", &BridgeMeasures::angle_i_deg)
      .def_readonly("angle_j_deg", &BridgeMeasures::angle_j_deg);
  py::class_<Bridge>(m, "Bridge")
      .def_readonly("grain_i", &Bridge::grain_i)
      .def_readonly("grain_j", &Bridge::grain_j)
      .def_readonly("ri", &Bridge::ri)
      .def_readonly("rj", &Bridge::rj)
      .def_property_readonly("axis_um", [](const Bridge& b) {
        auto t = [](const Vec3& v) { return std::array<double, 3>{v.x, v.y, v.z}; };
        return py::make_tuple(t(b.circle_i), t(b.circle_j));
      }, "the end circles' centres (eq. 5): the axis of the surface of revolution")
      .def_property_readonly("exits_um", [](const Bridge& b) {
        auto t = [](const Vec3& v) { return std::array<double, 3>{v.x, v.y, v.z}; };
        return py::make_tuple(t(b.xi), t(b.xj));
      }, "where the axis leaves each grain (eqs. 3-4)")
      .def_property_readonly("normal", [](const Bridge& b) { return std::array<double, 3>{b.normal.x, b.normal.y, b.normal.z}; },
                             "a unit vector perpendicular to the axis (eq. 16's first rotation)")
      .def_property_readonly("neck_radius_um", &bridge_neck_radius,
                             "narrowest profile radius between the two axis exits");
  py::bind_vector<std::vector<Bridge>>(m, "BridgeList");
  // One step of the iteration (eq. 20), as report.json's bond_iterations lists it.
  py::class_<BondIteration>(m, "BondIteration")
      .def_readonly("factor", &BondIteration::factor)
      .def_readonly("bond_volume_fraction", &BondIteration::fraction);
  py::class_<BondResult>(m, "BondResult")
      .def_readonly("bridges", &BondResult::bridges)
      .def_readonly("measures", &BondResult::measures)
      .def_readonly("body_volume", &BondResult::body_volume)
      .def_readonly("bond_volume", &BondResult::bond_volume)
      .def_readonly("bond_fraction", &BondResult::bond_fraction, "of the last factor evaluated")
      .def_property_readonly("cell_bridge", [](const BondResult& r) { return vector_array(r.cell_bridge); })
      .def_readonly("iterations", &BondResult::iterations)
      .def_readonly("converged", &BondResult::converged)
      .def_readonly("cells_in_several_bridges", &BondResult::cells_in_several_bridges)
      // The report's bond.* stage times.
      .def_readonly("init_seconds", &BondResult::init_seconds)
      .def_readonly("cells_seconds", &BondResult::cells_seconds)
      .def_readonly("queries_seconds", &BondResult::queries_seconds);
  m.def("make_bond",
        [](const TetMesh& mesh, const Element& element, const std::vector<Grain>& grains, const Packing& packing,
           const BondParams& params, std::uint64_t seed, int threads, const ProgressCallback& progress) {
          return make_bond(mesh, element, grains, packing.poses, params, seed, threads, progress);
        },
        py::arg("mesh"), py::arg("element"), py::arg("grains"), py::arg("packing"), py::arg("params"),
        py::arg("seed"), py::arg("threads") = 0, py::arg("progress") = ProgressCallback{},
        py::call_guard<py::gil_scoped_release>());
  m.def("make_solid_bond",
        [](const Element& element, const std::vector<Grain>& grains, const Packing& packing, const BondParams& params,
           std::uint64_t seed, int threads, const ProgressCallback& progress) {
          return make_solid_bond(element, grains, packing.poses, params, seed, threads, progress);
        },
        py::arg("element"), py::arg("grains"), py::arg("packing"), py::arg("params"), py::arg("seed"),
        py::arg("threads") = 0, py::arg("progress") = ProgressCallback{}, py::call_guard<py::gil_scoped_release>(),
        "The solid bond model without a mesh; label_bond_cells labels a mesh afterwards.");
  m.def("label_bond_cells", &label_bond_cells, py::arg("bond"), py::arg("mesh"), py::call_guard<py::gil_scoped_release>(),
        "Label the mesh's pore cells whose centres lie in a bridge's solid (solid model).");
  m.def("bridge_surfaces", [](const std::vector<Bridge>& bridges, int rotations) {
    std::vector<Vec3> v;
    std::vector<Triangle> t;
    std::vector<std::int32_t> id;
    for (std::size_t k = 0; k < bridges.size(); ++k) {
      const TriMesh s = bridge_surface(bridges[k], rotations);
      const auto off = static_cast<std::int32_t>(v.size());
      v.insert(v.end(), s.vertices.begin(), s.vertices.end());
      for (const Triangle& tri : s.triangles) {
        t.push_back({tri[0] + off, tri[1] + off, tri[2] + off});
        id.push_back(static_cast<std::int32_t>(k));
      }
    }
    return py::make_tuple(vertices_array(v), triangles_array(t), vector_array(id));
  }, py::arg("bridges"), py::arg("rotations") = 30, "All bridge surfaces (eqs. 15-16): (vertices, triangles, bridge id).");
  m.def("bond_surface", [](const TetMesh& mesh, const Int32Array& cells) {
    std::vector<std::int32_t> c(cells.data(), cells.data() + cells.size());
    const BondSurface s = bond_surface(mesh, c);
    return py::make_tuple(vertices_array(s.mesh.vertices), triangles_array(s.mesh.triangles), vector_array(s.bridge));
  }, py::arg("mesh"), py::arg("cell_bridge"), "Boundary of the bond cells: (vertices, triangles, bridge id).");
  m.def("solid_bond_surface", [](const BondResult& r, int threads) {
    BondSurface s;
    {
      py::gil_scoped_release release;
      s = solid_bond_surface(r, threads);
    }
    return py::make_tuple(vertices_array(s.mesh.vertices), triangles_array(s.mesh.triangles), vector_array(s.bridge),
                          vector_array(s.grain));
  }, py::arg("bond"), py::arg("threads") = 0,
     "The solid bond's surface: (vertices, triangles, bridge id, grain id or -1 where it meets pore or the box).");
  m.def("subdivide", [](const std::vector<std::pair<double, double>>& pts, int rounds) {
    std::vector<Vec2> p;
    for (const auto& [x, y] : pts) p.push_back({x, y});
    std::vector<std::pair<double, double>> out;
    for (const Vec2& q : subdivide(p, rounds)) out.emplace_back(q.x, q.y);
    return out;
  }, py::arg("polygon"), py::arg("rounds"), "Eq. 14: cubic edge splitting with fixed ends.");
}

}  // namespace vitrify::binding
