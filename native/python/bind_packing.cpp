// Stage 2: packing (HCP lattice, scaling or compaction, relaxation).
#include <pybind11/functional.h>
#include <pybind11/numpy.h>

#include <array>
#include <string>
#include <vector>

#include "bindings.h"
#include "convert.h"
#include "vitrify/packing.h"

namespace vitrify::binding {

namespace {

const char* const kAxes[3] = {"x", "y", "z"};

}  // namespace

void bind_packing(py::module_& m) {
  py::class_<PackingParams>(m, "PackingParams")
      .def(py::init<>())
      .def_property("box", [](const PackingParams& p) { return box_tuple(p.box); },
                    [](PackingParams& p, const BoxPair& b) { p.box = to_box(b); })
      .def_readwrite("volume_fraction", &PackingParams::volume_fraction)
      .def_property("method",
                    [](const PackingParams& p) { return p.method == PackingMethod::Paper ? "paper" : "monte_carlo"; },
                    [](PackingParams& p, const std::string& s) {
                      if (s == "paper") p.method = PackingMethod::Paper;
                      else if (s == "monte_carlo") p.method = PackingMethod::MonteCarlo;
                      else throw py::value_error("method must be 'paper' or 'monte_carlo', got '" + s + "'");
                    })
      .def_property("compact_toward",
                    [](const PackingParams& p) { return p.compact_toward == CompactionTarget::Center ? "center" : "plane"; },
                    [](PackingParams& p, const std::string& s) {
                      if (s == "center") p.compact_toward = CompactionTarget::Center;
                      else if (s == "plane") p.compact_toward = CompactionTarget::Plane;
                      else throw py::value_error("compact_toward must be 'center' or 'plane', got '" + s + "'");
                    })
      .def_property("plane_axis", [](const PackingParams& p) { return std::string(kAxes[p.plane_axis]); },
                    [](PackingParams& p, const std::string& s) {
                      for (int k = 0; k < 3; ++k)
                        if (s == kAxes[k]) return void(p.plane_axis = k);
                      throw py::value_error("plane_axis must be 'x', 'y' or 'z', got '" + s + "'");
                    })
      .def_readwrite("rotations", &PackingParams::rotations)
      .def_readwrite("relax", &PackingParams::relax)
      .def_readwrite("relax_sweeps", &PackingParams::relax_sweeps)
      .def_readwrite("min_gap_um", &PackingParams::min_gap)
      .def_readwrite("max_sweeps", &PackingParams::max_sweeps)
      .def_readwrite("periodic", &PackingParams::periodic)
      .def_readwrite("stickiness", &PackingParams::stickiness)
      .def_readwrite("contacts_by_removal", &PackingParams::contacts_by_removal)
      .def_readwrite("contact_range_um", &PackingParams::contact_range);

  // The packing statistics under the names of report.json's "packing" section and
  // its octant and core fractions (timings: the report's packing.* stage times).
  auto fractions = [](const std::array<double, 8>& a) { return std::vector<double>(a.begin(), a.end()); };
  py::class_<PackingStats>(m, "PackingStats")
      .def_readonly("initial_fraction", &PackingStats::initial_fraction)
      .def_readonly("lattice_radius_um", &PackingStats::lattice_radius)
      .def_readonly("lattice_scale", &PackingStats::lattice_scale)
      .def_readonly("fraction_before_cut", &PackingStats::fraction)
      .def_readonly("compaction_sweeps", &PackingStats::compaction_sweeps)
      .def_readonly("compaction_moves_accepted", &PackingStats::compaction_moves_accepted)
      .def_readonly("compaction_moves_tried", &PackingStats::compaction_moves_tried)
      .def_readonly("relaxed_grains", &PackingStats::relaxed_grains)
      .def_readonly("relax_sweeps", &PackingStats::relax_sweeps)
      .def_readonly("relax_moves_accepted", &PackingStats::relax_moves_accepted)
      .def_readonly("relax_moves_tried", &PackingStats::relax_moves_tried)
      .def_readonly("face_clearance_violations", &PackingStats::face_clearance_violations)
      .def_property_readonly("octant_grain_fractions", [fractions](const PackingStats& s) { return fractions(s.octant_grain_fractions); })
      .def_property_readonly("octant_grain_fractions_before_relaxation",
                             [fractions](const PackingStats& s) { return fractions(s.octant_grain_fractions_before_relaxation); })
      .def_readonly("core_grain_fraction", &PackingStats::core_grain_fraction)
      .def_readonly("core_grain_fraction_before_relaxation", &PackingStats::core_grain_fraction_before_relaxation)
      .def_readonly("lattice_seconds", &PackingStats::lattice_seconds)
      .def_readonly("compaction_seconds", &PackingStats::compaction_seconds)
      .def_readonly("relaxation_seconds", &PackingStats::relaxation_seconds)
      .def_property_readonly("cell_size_um", [](const PackingStats& s) { return std::array<double, 3>{s.cell_size.x, s.cell_size.y, s.cell_size.z}; })
      .def_readonly("start_fraction", &PackingStats::start_fraction)
      .def_readonly("shrinks_tried", &PackingStats::shrinks_tried)
      .def_readonly("shrinks_accepted", &PackingStats::shrinks_accepted)
      .def_readonly("pressure_sweeps", &PackingStats::pressure_sweeps)
      .def_readonly("volume_moves_accepted", &PackingStats::volume_moves_accepted)
      .def_readonly("final_pressure", &PackingStats::final_pressure)
      .def_property_readonly("box_offset_um", [](const PackingStats& s) { return std::array<double, 3>{s.box_offset.x, s.box_offset.y, s.box_offset.z}; })
      .def_readonly("images", &PackingStats::images)
      .def_readonly("cut_moves_tried", &PackingStats::cut_moves_tried)
      .def_readonly("cut_moves_accepted", &PackingStats::cut_moves_accepted)
      .def_readonly("mean_contacts", &PackingStats::mean_contacts)
      .def_readonly("jammed_fraction", &PackingStats::jammed_fraction)
      .def_readonly("removed_grains", &PackingStats::removed_grains);

  py::class_<Packing>(m, "Packing")
      .def_property_readonly("rotations", [](const Packing& p) {
        std::vector<Mat3> r;
        for (const Pose& q : p.poses) r.push_back(q.rotation);
        return matrices_array(r);
      })
      .def_property_readonly("translations", [](const Packing& p) {
        std::vector<Vec3> t;
        for (const Pose& q : p.poses) t.push_back(q.translation);
        return vertices_array(t);
      })
      .def_property_readonly("image_of", [](const Packing& p) { return p.image_of; },
                             "Monte Carlo: for each pose after the grains', the grain it is an image of.")
      .def_readonly("stats", &Packing::stats);
  m.def("with_images", &with_images, py::arg("grains"), py::arg("packing"),
        "The grains with one copy per image of the packing (new ids after the largest).");
  m.def("periodic_images",
        [](const std::vector<Grain>& grains, const Packing& packing, const std::array<double, 3>& shift, const BoxPair& box) {
          if (packing.poses.size() < grains.size())
            throw std::invalid_argument("periodic_images: the packing has fewer poses than grains");
          std::vector<Pose> poses(packing.poses.begin(), packing.poses.begin() + static_cast<std::ptrdiff_t>(grains.size()));
          for (Pose& p : poses) p.translation += Vec3{shift[0], shift[1], shift[2]};
          return periodic_images(grains, poses, to_box(box));
        },
        py::arg("grains"), py::arg("packing"), py::arg("shift"), py::arg("box"),
        "The periodic packing of the box from the grains' poses in the packing moved by the shift (wrapped "
        "into the box, with the images).");
  m.def("grains_filling", &grains_filling, py::arg("grains"), py::arg("volume_um3"),
        "The first grains whose volumes sum closest to the volume, scaled by one factor to sum to it.");
  m.def("grains_filling_count", &grains_filling_count, py::arg("grains"), py::arg("volume_um3"),
        "How many of the grains grains_filling takes (0: they hold too little).");
  m.def("pack_grains", &pack_grains, py::arg("grains"), py::arg("params"), py::arg("seed"),
        py::arg("progress") = ProgressCallback{}, py::call_guard<py::gil_scoped_release>());
}

}  // namespace vitrify::binding
