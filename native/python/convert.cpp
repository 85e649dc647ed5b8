#include "convert.h"

#include <string>

namespace vitrify::binding {

std::vector<Vec3> to_points(const FloatArray& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(what) + " must be an (N, 3) float array");
  auto r = a.unchecked<2>();
  std::vector<Vec3> v(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) v[static_cast<std::size_t>(i)] = {r(i, 0), r(i, 1), r(i, 2)};
  return v;
}

TriMesh to_mesh(const FloatArray& vertices, const IndexArray& triangles) {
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

Aabb to_box(const BoxPair& b) {
  return {{b.first[0], b.first[1], b.first[2]}, {b.second[0], b.second[1], b.second[2]}};
}

py::array_t<double> vertices_array(const std::vector<Vec3>& v) { return coordinates_array<3>(v); }

py::array_t<double> matrices_array(const std::vector<Mat3>& ms) {
  py::array_t<double> a({static_cast<py::ssize_t>(ms.size()), py::ssize_t{3}, py::ssize_t{3}});
  auto r = a.mutable_unchecked<3>();
  for (std::size_t i = 0; i < ms.size(); ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r(static_cast<py::ssize_t>(i), j, k) = ms[i](j, k);
  return a;
}

py::array_t<double> matrix_array(const Mat3& m) {
  py::array_t<double> a({py::ssize_t{3}, py::ssize_t{3}});
  auto r = a.mutable_unchecked<2>();
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 3; ++k) r(j, k) = m(j, k);
  return a;
}

py::array_t<std::int32_t> triangles_array(const std::vector<Triangle>& t) { return rows_array(t); }

py::tuple vec3(const Vec3& v) { return py::make_tuple(v.x, v.y, v.z); }

py::tuple mesh_tuple(const TriMesh& m) { return py::make_tuple(vertices_array(m.vertices), triangles_array(m.triangles)); }

py::tuple box_tuple(const Aabb& b) { return py::make_tuple(vec3(b.lo), vec3(b.hi)); }

}  // namespace vitrify::binding
