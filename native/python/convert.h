// Conversions between the core's geometry and NumPy arrays at the binding boundary:
// (N, 3) float64 points, (M, 3) int32 triangles (int64 or any integer accepted on
// input), (N, k) rows and flat vectors. Each binding file names these types instead
// of spelling out the pybind11 array type.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <utility>
#include <vector>

#include "vitrify/geometry/trimesh.h"
#include "vitrify/geometry/vec.h"

namespace vitrify::binding {

namespace py = pybind11;

// Inputs: C-contiguous, converted from any compatible dtype.
using FloatArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IndexArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
using Int32Array = py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>;
// A box as Python passes it: ((x0, y0, z0), (x1, y1, z1)).
using BoxPair = std::pair<std::array<double, 3>, std::array<double, 3>>;
// A (min, max) range, as the spec writes one.
using Range = std::pair<double, double>;

// (N, 3) float array -> points; `what` names the argument in the ValueError.
std::vector<Vec3> to_points(const FloatArray& a, const char* what);
// (N, 3) vertices and (M, 3) triangles -> mesh; indices are range-checked.
TriMesh to_mesh(const FloatArray& vertices, const IndexArray& triangles);
Aabb to_box(const BoxPair& b);

py::tuple vec3(const Vec3& v);
// (vertices, triangles) of a mesh.
py::tuple mesh_tuple(const TriMesh& m);
// ((lo), (hi)) of a box.
py::tuple box_tuple(const Aabb& b);

// (N, K) array of fixed-size rows (tetrahedra, neighbours).
template <class T, std::size_t N>
py::array_t<T> rows_array(const std::vector<std::array<T, N>>& rows) {
  py::array_t<T> a({static_cast<py::ssize_t>(rows.size()), static_cast<py::ssize_t>(N)});
  if (!rows.empty()) std::memcpy(a.mutable_data(), rows.data(), rows.size() * N * sizeof(T));
  return a;
}

// (N, 3) float64 vertices, (M, 3) int32 triangles.
py::array_t<double> vertices_array(const std::vector<Vec3>& v);
py::array_t<std::int32_t> triangles_array(const std::vector<Triangle>& t);

// (3, 3) float64 matrix; (N, 3, 3) for a list of them.
py::array_t<double> matrix_array(const Mat3& m);
py::array_t<double> matrices_array(const std::vector<Mat3>& ms);

// (N,) array of a vector.
template <class T>
py::array_t<T> vector_array(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
  return a;
}

// (N, K) float64 array of points that are plain structs of K doubles (Vec3).
template <std::size_t K, class P>
py::array_t<double> coordinates_array(const std::vector<P>& p) {
  static_assert(std::is_standard_layout_v<P> && sizeof(P) == K * sizeof(double), "K packed doubles");
  py::array_t<double> a({static_cast<py::ssize_t>(p.size()), static_cast<py::ssize_t>(K)});
  if (!p.empty()) std::memcpy(a.mutable_data(), p.data(), p.size() * sizeof(P));
  return a;
}

}  // namespace vitrify::binding
