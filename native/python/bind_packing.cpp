// Stage 2: packing (HCP lattice, scaling or compaction, relaxation).
#include <pybind11/functional.h>
#include <pybind11/numpy.h>

#include <string>
#include <vector>

#include "bindings.h"
#include "convert.h"
#include "vitrify/packing.h"

namespace vitrify::binding {

namespace {

py::dict stats_dict(const PackingStats& s) {
  py::dict d;
  d["lattice_radius_um"] = s.lattice_radius;
  d["lattice_scale"] = s.lattice_scale;
  d["initial_fraction"] = s.initial_fraction;
  d["fraction"] = s.fraction;
  d["compaction_sweeps"] = s.compaction_sweeps;
  d["compaction_moves_tried"] = s.compaction_moves_tried;
  d["compaction_moves_accepted"] = s.compaction_moves_accepted;
  d["relax_sweeps"] = s.relax_sweeps;
  d["relaxed_grains"] = s.relaxed_grains;
  d["relax_moves_tried"] = s.relax_moves_tried;
  d["relax_moves_accepted"] = s.relax_moves_accepted;
  d["octants_before_relax"] = std::vector<double>(s.octants_before_relax.begin(), s.octants_before_relax.end());
  d["octants"] = std::vector<double>(s.octants.begin(), s.octants.end());
  d["core_fraction_before_relax"] = s.core_fraction_before_relax;
  d["core_fraction"] = s.core_fraction;
  d["face_clearance_violations"] = s.face_clearance_violations;
  d["lattice_seconds"] = s.lattice_seconds;
  d["compaction_seconds"] = s.compaction_seconds;
  d["relaxation_seconds"] = s.relaxation_seconds;
  return d;
}

}  // namespace

void bind_packing(py::module_& m) {
  py::class_<PackingParams>(m, "PackingParams")
      .def(py::init<>())
      .def_property("box", [](const PackingParams& p) { return box_tuple(p.box); },
                    [](PackingParams& p, const BoxPair& b) { p.box = to_box(b); })
      .def_readwrite("target_fraction", &PackingParams::target_fraction)
      .def_property("toward",
                    [](const PackingParams& p) { return p.toward == CompactionTarget::Center ? "center" : "plane"; },
                    [](PackingParams& p, const std::string& s) {
                      if (s == "center") p.toward = CompactionTarget::Center;
                      else if (s == "plane") p.toward = CompactionTarget::Plane;
                      else throw py::value_error("toward must be 'center' or 'plane', got '" + s + "'");
                    })
      .def_readwrite("plane_axis", &PackingParams::plane_axis)
      .def_readwrite("rotations", &PackingParams::rotations)
      .def_readwrite("relax", &PackingParams::relax)
      .def_readwrite("relax_sweeps", &PackingParams::relax_sweeps)
      .def_readwrite("min_gap", &PackingParams::min_gap)
      .def_readwrite("max_compaction_sweeps", &PackingParams::max_compaction_sweeps)
      .def_readwrite("fraction_tolerance", &PackingParams::fraction_tolerance);

  py::class_<Packing>(m, "Packing")
      .def_property_readonly("rotations", [](const Packing& p) {
        py::array_t<double> a({static_cast<py::ssize_t>(p.poses.size()), py::ssize_t{3}, py::ssize_t{3}});
        auto r = a.mutable_unchecked<3>();
        for (std::size_t i = 0; i < p.poses.size(); ++i)
          for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) r(static_cast<py::ssize_t>(i), j, k) = p.poses[i].rotation(j, k);
        return a;
      })
      .def_property_readonly("translations", [](const Packing& p) {
        std::vector<Vec3> t;
        for (const Pose& q : p.poses) t.push_back(q.translation);
        return vertices_array(t);
      })
      .def_property_readonly("stats", [](const Packing& p) { return stats_dict(p.stats); });
  m.def("pack_grains", &pack_grains, py::arg("grains"), py::arg("params"), py::arg("seed"),
        py::arg("progress") = ProgressCallback{}, py::call_guard<py::gil_scoped_release>());
}

}  // namespace vitrify::binding
