// Python bindings of the native core: C++ names in snake_case, geometry as NumPy
// arrays ((N,3) float64 vertices, (M,3) int32 triangles). Long calls release the
// GIL; progress callbacks re-acquire it (pybind11's std::function wrapper does).
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include "vitrify/bounding_sphere.h"
#include "vitrify/distance.h"
#include "vitrify/element.h"
#include "vitrify/grains.h"
#include "vitrify/hull.h"
#include "vitrify/packing.h"
#include "vitrify/trimesh.h"

namespace py = pybind11;
using namespace vitrify;

PYBIND11_MAKE_OPAQUE(std::vector<Grain>)
PYBIND11_MAKE_OPAQUE(std::vector<ElementGrain>)

namespace {

py::array_t<double> vertices_array(const std::vector<Vec3>& v) {
  py::array_t<double> a({static_cast<py::ssize_t>(v.size()), py::ssize_t{3}});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i) {
    m(static_cast<py::ssize_t>(i), 0) = v[i].x;
    m(static_cast<py::ssize_t>(i), 1) = v[i].y;
    m(static_cast<py::ssize_t>(i), 2) = v[i].z;
  }
  return a;
}

py::array_t<std::int32_t> triangles_array(const std::vector<Triangle>& t) {
  py::array_t<std::int32_t> a({static_cast<py::ssize_t>(t.size()), py::ssize_t{3}});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < t.size(); ++i)
    for (py::ssize_t k = 0; k < 3; ++k) m(static_cast<py::ssize_t>(i), k) = t[i][static_cast<std::size_t>(k)];
  return a;
}

std::vector<Vec3> to_points(const py::array_t<double, py::array::c_style | py::array::forcecast>& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(what) + " must be an (N, 3) float array");
  auto r = a.unchecked<2>();
  std::vector<Vec3> v(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v[static_cast<std::size_t>(i)] = {r(i, 0), r(i, 1), r(i, 2)};
  return v;
}

TriMesh to_mesh(const py::array_t<double, py::array::c_style | py::array::forcecast>& vertices,
                const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& triangles) {
  TriMesh m;
  m.vertices = to_points(vertices, "vertices");
  if (triangles.ndim() != 2 || triangles.shape(1) != 3)
    throw py::value_error("triangles must be an (M, 3) integer array");
  auto r = triangles.unchecked<2>();
  const auto nv = static_cast<std::int64_t>(m.vertices.size());
  for (py::ssize_t i = 0; i < triangles.shape(0); ++i) {
    Triangle t;
    for (py::ssize_t k = 0; k < 3; ++k) {
      const std::int64_t id = r(i, k);
      if (id < 0 || id >= nv)
        throw py::value_error("triangles: index " + std::to_string(id) + " out of range [0, " + std::to_string(nv) + ")");
      t[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(id);
    }
    m.triangles.push_back(t);
  }
  return m;
}

py::tuple vec3(const Vec3& v) { return py::make_tuple(v.x, v.y, v.z); }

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

PYBIND11_MODULE(_native, m) {
  m.doc() = "Vitrify native core: grains, packing, box cut";
  m.attr("__version__") = VITRIFY_VERSION;

  py::register_exception<Cancelled>(m, "Cancelled", PyExc_RuntimeError);
  // UnreachableFraction carries the best fraction found as `best`. The class is a
  // deliberately leaked reference: a static py::object would be released after the
  // interpreter is gone (at exit, or when Blender reloads the add-on).
  static PyObject* unreachable = PyErr_NewException("vitrify._native.UnreachableFraction", PyExc_ValueError, nullptr);
  m.attr("UnreachableFraction") = py::handle(unreachable);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const UnreachableFraction& e) {
      py::object err = py::handle(unreachable)(e.what());
      err.attr("best") = e.best;
      PyErr_SetObject(unreachable, err.ptr());
    }
  });

  // --- geometry -----------------------------------------------------------------
  m.def("convex_hull", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& pts) {
    const TriMesh h = convex_hull(to_points(pts, "points"));
    return py::make_tuple(vertices_array(h.vertices), triangles_array(h.triangles));
  }, py::arg("points"), "Convex hull (Quickhull): returns (vertices, triangles).");
  m.def("mass_properties", [](py::array_t<double, py::array::c_style | py::array::forcecast> v,
                              py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> t) {
    const MassProperties mp = mass_properties(to_mesh(v, t));
    py::array_t<double> inertia({3, 3});
    auto r = inertia.mutable_unchecked<2>();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r(i, j) = mp.inertia(i, j);
    py::dict d;
    d["volume"] = mp.volume;
    d["centroid"] = vec3(mp.centroid);
    d["inertia"] = inertia;
    return d;
  }, py::arg("vertices"), py::arg("triangles"), "Volume, centroid and inertia (unit density).");
  m.def("check_mesh", [](py::array_t<double, py::array::c_style | py::array::forcecast> v,
                         py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> t) {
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
  m.def("mesh_surface_distance", [](py::array_t<double, py::array::c_style | py::array::forcecast> va,
                                    py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> ta,
                                    py::array_t<double, py::array::c_style | py::array::forcecast> vb,
                                    py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> tb) {
    return mesh_surface_distance(to_mesh(va, ta), to_mesh(vb, tb));
  }, "Minimum triangle-to-triangle distance (brute force reference).");
  m.def("min_enclosing_sphere", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& pts) {
    const Sphere s = min_enclosing_sphere(to_points(pts, "points"));
    return py::make_tuple(vec3(s.center), s.radius);
  }, py::arg("points"));

  // --- stage 1: grains ------------------------------------------------------------
  py::class_<GrainRandomization>(m, "GrainRandomization")
      .def(py::init<>())
      .def_readwrite("stretch", &GrainRandomization::stretch)
      .def_readwrite("vertex_jitter", &GrainRandomization::vertex_jitter)
      .def_readwrite("corner_cut_probability", &GrainRandomization::corner_cut_probability)
      .def_readwrite("corner_cut_depth_min", &GrainRandomization::corner_cut_depth_min)
      .def_readwrite("corner_cut_depth_max", &GrainRandomization::corner_cut_depth_max)
      .def_readwrite("edge_cut_probability", &GrainRandomization::edge_cut_probability)
      .def_readwrite("edge_cut_depth_min", &GrainRandomization::edge_cut_depth_min)
      .def_readwrite("edge_cut_depth_max", &GrainRandomization::edge_cut_depth_max)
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
      .def_readwrite("size", &GrainParams::size)
      .def_readwrite("size_spread", &GrainParams::size_spread)
      .def_readwrite("randomization", &GrainParams::randomization);

  py::class_<Grain>(m, "Grain")
      .def_readonly("id", &Grain::id)
      .def_property_readonly("shape", [](const Grain& g) { return std::string(shape_name(g.shape)); })
      .def_readonly("volume", &Grain::volume)
      .def_readonly("size", &Grain::size)
      .def_readonly("mean_width", &Grain::mean_width)
      .def_property_readonly("vertices", [](const Grain& g) { return vertices_array(g.mesh.vertices); })
      .def_property_readonly("triangles", [](const Grain& g) { return triangles_array(g.mesh.triangles); })
      .def_property_readonly("bounding_sphere", [](const Grain& g) {
        return py::make_tuple(vec3(g.bounding_sphere.center), g.bounding_sphere.radius);
      });
  py::bind_vector<std::vector<Grain>>(m, "GrainList");

  m.def("platonic_solid", [](const std::string& shape) {
    const TriMesh s = platonic_solid(parse_shape(shape));
    return py::make_tuple(vertices_array(s.vertices), triangles_array(s.triangles));
  }, py::arg("shape"), "Regular solid with circumradius 1: (vertices, triangles).");
  m.def("make_grains", &make_grains, py::arg("params"), py::arg("seed"), py::arg("threads") = 0,
        py::arg("progress") = ProgressCallback{}, py::call_guard<py::gil_scoped_release>());

  // --- stage 2: packing -----------------------------------------------------------
  py::class_<PackingParams>(m, "PackingParams")
      .def(py::init<>())
      .def_property("box",
                    [](const PackingParams& p) { return py::make_tuple(vec3(p.box.lo), vec3(p.box.hi)); },
                    [](PackingParams& p, const std::pair<std::array<double, 3>, std::array<double, 3>>& b) {
                      p.box = {{b.first[0], b.first[1], b.first[2]}, {b.second[0], b.second[1], b.second[2]}};
                    })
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

  // --- stage 3: element -----------------------------------------------------------
  py::class_<ElementGrain>(m, "ElementGrain")
      .def_readonly("id", &ElementGrain::id)
      .def_readonly("volume", &ElementGrain::volume)
      .def_readonly("cut", &ElementGrain::cut)
      .def_property_readonly("vertices", [](const ElementGrain& g) { return vertices_array(g.mesh.vertices); })
      .def_property_readonly("triangles", [](const ElementGrain& g) { return triangles_array(g.mesh.triangles); })
      .def_property_readonly("face_tags", [](const ElementGrain& g) {
        py::array_t<std::int32_t> a(static_cast<py::ssize_t>(g.face_tags.size()));
        std::copy(g.face_tags.begin(), g.face_tags.end(), a.mutable_data());
        return a;
      }, "Per triangle: box face of a cap (0 x-min, 1 x-max, 2 y-min, 3 y-max, 4 z-min, 5 z-max), -1 grain surface.");
  py::bind_vector<std::vector<ElementGrain>>(m, "ElementGrainList");
  py::class_<Element>(m, "Element")
      .def_readonly("grains", &Element::grains)
      .def_readonly("grain_volume", &Element::grain_volume)
      .def_readonly("grain_fraction", &Element::grain_fraction)
      .def_property_readonly("box", [](const Element& e) { return py::make_tuple(vec3(e.box.lo), vec3(e.box.hi)); });
  m.def("cut_element",
        [](const std::vector<Grain>& grains, const Packing& packing,
           const std::pair<std::array<double, 3>, std::array<double, 3>>& box, int threads) {
          const Aabb b{{box.first[0], box.first[1], box.first[2]}, {box.second[0], box.second[1], box.second[2]}};
          return cut_element(grains, packing.poses, b, threads);
        },
        py::arg("grains"), py::arg("packing"), py::arg("box"), py::arg("threads") = 0,
        py::call_guard<py::gil_scoped_release>());
}
