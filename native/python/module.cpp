// Python bindings of the native core: C++ names in snake_case, geometry as NumPy
// arrays ((N,3) float64 vertices, (M,3) int32 triangles). Long calls release the
// GIL; progress callbacks re-acquire it (pybind11's std::function wrapper does).
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include <cstring>

#include "mesh/worker_process.h"
#include "vitrify/bond.h"
#include "vitrify/element.h"
#include "vitrify/geometry/bounding_sphere.h"
#include "vitrify/geometry/decimate.h"
#include "vitrify/geometry/distance.h"
#include "vitrify/geometry/hull.h"
#include "vitrify/geometry/mesh_repair.h"
#include "vitrify/geometry/mesh_validity.h"
#include "vitrify/geometry/trimesh.h"
#include "vitrify/grains.h"
#include "vitrify/packing.h"
#include "vitrify/tetmesh.h"

namespace py = pybind11;
using namespace vitrify;

PYBIND11_MAKE_OPAQUE(std::vector<Grain>)
PYBIND11_MAKE_OPAQUE(std::vector<ElementGrain>)
PYBIND11_MAKE_OPAQUE(std::vector<Bridge>)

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

template <class T, std::size_t N>
py::array_t<T> rows_array(const std::vector<std::array<T, N>>& rows) {
  py::array_t<T> a({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(N)});
  if (!rows.empty()) std::memcpy(a.mutable_data(), rows.data(), rows.size() * N * sizeof(T));
  return a;
}

template <class T>
py::array_t<T> vector_array(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
  return a;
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
  static PyObject* unreachable_bond = PyErr_NewException("vitrify._native.UnreachableBond", PyExc_ValueError, nullptr);
  m.attr("UnreachableBond") = py::handle(unreachable_bond);
  py::register_exception<MeshingError>(m, "MeshingError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const UnreachableFraction& e) {
      py::object err = py::handle(unreachable)(e.what());
      err.attr("best") = e.best;
      PyErr_SetObject(unreachable, err.ptr());
    } catch (const UnreachableBond& e) {
      py::object err = py::handle(unreachable_bond)(e.what());
      err.attr("best") = e.best;
      PyErr_SetObject(unreachable_bond, err.ptr());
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
  m.def("bounding_sphere", [](const py::array_t<double, py::array::c_style | py::array::forcecast>& points) {
    const Sphere s = min_enclosing_sphere(to_points(points, "points"));
    return py::make_tuple(vec3(s.center), s.radius);
  }, py::arg("points"), "Smallest enclosing sphere (Welzl/Gaertner): (centre, radius).");
  m.def("decimate", [](py::array_t<double, py::array::c_style | py::array::forcecast> v,
                       py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> t, std::size_t target_faces,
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
    return py::make_tuple(vertices_array(out.vertices), triangles_array(out.triangles));
  }, py::arg("vertices"), py::arg("triangles"), py::arg("target_faces"), py::arg("max_normal_deviation_deg") = 60.0,
     "Quadric-error decimation (OpenMesh) of a closed 2-manifold mesh to about target_faces triangles.");
  m.def("repair_grain_mesh", [](py::array_t<double, py::array::c_style | py::array::forcecast> v,
                                py::array_t<std::int64_t, py::array::c_style | py::array::forcecast> t,
                                double weld_tolerance, int max_hole_edges, std::size_t max_triangles) {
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
      })
      .def_readonly("convex", &Grain::convex)
      .def_property_readonly("centre", [](const Grain& g) { return vec3(g.centre); });
  py::bind_vector<std::vector<Grain>>(m, "GrainList");

  m.def("platonic_solid", [](const std::string& shape) {
    const TriMesh s = platonic_solid(parse_shape(shape));
    return py::make_tuple(vertices_array(s.vertices), triangles_array(s.triangles));
  }, py::arg("shape"), "Regular solid with circumradius 1: (vertices, triangles).");
  m.def("grains_from_meshes", [](const std::vector<std::pair<py::array_t<double, py::array::c_style | py::array::forcecast>,
                                                            py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>>>& meshes,
                                  double nominal_size, int threads, const ProgressCallback& progress) {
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

  // --- stage 4: tetrahedral mesh ------------------------------------------------------
  py::class_<MeshOptions>(m, "MeshOptions")
      .def(py::init<>())
      .def_readwrite("max_tet_volume", &MeshOptions::max_tet_volume)
      .def_readwrite("radius_edge", &MeshOptions::radius_edge)
      .def_readwrite("max_grain_face_area", &MeshOptions::max_grain_face_area)
      .def_readwrite("worker", &MeshOptions::worker)
      .def_readwrite("timeout_s", &MeshOptions::timeout_s);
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
        [](const py::array_t<double, py::array::c_style | py::array::forcecast>& points,
           const std::vector<std::vector<std::vector<std::int32_t>>>& facets,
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

  // --- stage 5: bond --------------------------------------------------------------------
  py::class_<BondParams>(m, "BondParams")
      .def(py::init<>())
      .def_readwrite("target_fraction", &BondParams::target_fraction)
      .def_readwrite("tolerance", &BondParams::tolerance)
      .def_readwrite("max_iterations", &BondParams::max_iterations)
      .def_readwrite("adjacency_min", &BondParams::adjacency_min)
      .def_readwrite("adjacency_max", &BondParams::adjacency_max)
      .def_readwrite("alpha1_deg", &BondParams::alpha1_deg)
      .def_readwrite("alpha2_deg", &BondParams::alpha2_deg)
      .def_readwrite("circle_positions", &BondParams::circle_positions)
      .def_readwrite("subdivisions", &BondParams::subdivisions)
      .def_readwrite("rotations", &BondParams::rotations)
      .def_readwrite("max_factor", &BondParams::max_factor)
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
                    });
  py::class_<Bridge>(m, "Bridge")
      .def_readonly("grain_i", &Bridge::grain_i)
      .def_readonly("grain_j", &Bridge::grain_j)
      .def_readonly("adjacency_factor", &Bridge::adjacency_factor)
      .def_property_readonly("ci", [](const Bridge& b) { return vec3(b.ci); })
      .def_property_readonly("cj", [](const Bridge& b) { return vec3(b.cj); })
      .def_property_readonly("xi", [](const Bridge& b) { return vec3(b.xi); })
      .def_property_readonly("xj", [](const Bridge& b) { return vec3(b.xj); })
      .def_property_readonly("circle_i", [](const Bridge& b) { return vec3(b.circle_i); })
      .def_property_readonly("circle_j", [](const Bridge& b) { return vec3(b.circle_j); })
      .def_readonly("ri", &Bridge::ri)
      .def_readonly("rj", &Bridge::rj)
      .def_readonly("rm", &Bridge::rm)
      .def_property_readonly("profile", [](const Bridge& b) {
        py::array_t<double> a({static_cast<py::ssize_t>(b.profile.size()), py::ssize_t{2}});
        auto r = a.mutable_unchecked<2>();
        for (std::size_t k = 0; k < b.profile.size(); ++k) {
          r(static_cast<py::ssize_t>(k), 0) = b.profile[k].x;
          r(static_cast<py::ssize_t>(k), 1) = b.profile[k].y;
        }
        return a;
      }, "(t, d) points of the subdivided profile");
  py::bind_vector<std::vector<Bridge>>(m, "BridgeList");
  py::class_<BondResult>(m, "BondResult")
      .def_readonly("bridges", &BondResult::bridges)
      .def_property_readonly("cell_bridge", [](const BondResult& r) { return vector_array(r.cell_bridge); })
      .def_property_readonly("iterations", [](const BondResult& r) {
        py::list out;
        for (const BondIteration& it : r.iterations) out.append(py::make_tuple(it.factor, it.fraction));
        return out;
      })
      .def_readonly("converged", &BondResult::converged)
      .def_readonly("bond_volume", &BondResult::bond_volume)
      .def_readonly("bond_fraction", &BondResult::bond_fraction)
      .def_readonly("cells_in_several_bridges", &BondResult::cells_in_several_bridges)
      .def_readonly("init_seconds", &BondResult::init_seconds)
      .def_readonly("cells_seconds", &BondResult::cells_seconds)
      .def_readonly("query_seconds", &BondResult::query_seconds);
  m.def("make_bond",
        [](const TetMesh& mesh, const Element& element, const std::vector<Grain>& grains, const Packing& packing,
           const BondParams& params, std::uint64_t seed, int threads, const ProgressCallback& progress) {
          return make_bond(mesh, element, grains, packing.poses, params, seed, threads, progress);
        },
        py::arg("mesh"), py::arg("element"), py::arg("grains"), py::arg("packing"), py::arg("params"),
        py::arg("seed"), py::arg("threads") = 0, py::arg("progress") = ProgressCallback{},
        py::call_guard<py::gil_scoped_release>());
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
  m.def("bond_surface", [](const TetMesh& mesh, const py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>& cells) {
    std::vector<std::int32_t> c(cells.data(), cells.data() + cells.size());
    const BondSurface s = bond_surface(mesh, c);
    return py::make_tuple(vertices_array(s.mesh.vertices), triangles_array(s.mesh.triangles), vector_array(s.bridge));
  }, py::arg("mesh"), py::arg("cell_bridge"), "Boundary of the bond cells: (vertices, triangles, bridge id).");
  m.def("subdivide", [](const std::vector<std::pair<double, double>>& pts, int rounds) {
    std::vector<Vec2> p;
    for (const auto& [x, y] : pts) p.push_back({x, y});
    std::vector<std::pair<double, double>> out;
    for (const Vec2& q : subdivide(p, rounds)) out.emplace_back(q.x, q.y);
    return out;
  }, py::arg("polygon"), py::arg("rounds"), "Eq. 14: cubic edge splitting with fixed ends.");
}
