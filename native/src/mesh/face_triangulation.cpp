#include "mesh/face_triangulation.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <map>
#include <stdexcept>

namespace vitrify {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<std::int32_t, Kernel>;
using FaceBase = CGAL::Constrained_triangulation_face_base_2<Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
// Exact_predicates_tag: crossing constraints would get a constructed intersection
// point; finding one below is how a crossing is reported (no exception mid-build).
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::Exact_predicates_tag>;

std::vector<std::array<std::int32_t, 3>> triangulate(const std::vector<Point2>& points, const std::vector<std::int32_t>& ids,
                                                     const std::vector<std::pair<std::int32_t, std::int32_t>>& constraints,
                                                     const std::string& what, bool inside_only) {
  if (points.size() != ids.size()) throw std::invalid_argument("triangulate_face: one id per point");
  Cdt cdt;
  std::vector<Cdt::Vertex_handle> handle(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    handle[i] = cdt.insert(Kernel::Point_2(points[i].x, points[i].y));
    if (cdt.number_of_vertices() != i + 1)  // insert() returned an existing vertex
      throw std::runtime_error(what + ": two points at the same position");
    handle[i]->info() = static_cast<std::int32_t>(i);
  }
  for (const auto& [a, b] : constraints) cdt.insert_constraint(handle[static_cast<std::size_t>(a)], handle[static_cast<std::size_t>(b)]);
  if (cdt.number_of_vertices() != points.size())
    throw std::runtime_error(what + ": the outlines of grains cut there cross each other");
  for (const auto& [a, b] : constraints) {
    Cdt::Face_handle f;
    int k = 0;
    // A point inside a constraint splits it: the grain's own edge would then meet the
    // face's triangles in a T, which TetGen refuses.
    if (!cdt.is_edge(handle[static_cast<std::size_t>(a)], handle[static_cast<std::size_t>(b)], f, k))
      throw std::runtime_error(what + ": a point lies on the outline of a grain cut there");
  }
  // Nesting depth by flood fill from the infinite faces, crossing constraints adds one.
  std::map<Cdt::Face_handle, int> depth;
  if (inside_only) {
    std::vector<Cdt::Face_handle> front{cdt.infinite_face()}, next;
    depth[cdt.infinite_face()] = 0;
    for (int level = 0; !front.empty(); ++level) {
      while (!front.empty()) {
        const Cdt::Face_handle f = front.back();
        front.pop_back();
        for (int k = 0; k < 3; ++k) {
          const Cdt::Face_handle n = f->neighbor(k);
          if (depth.count(n)) continue;
          if (cdt.is_constrained({f, k})) {
            next.push_back(n);
          } else {
            depth[n] = level;
            front.push_back(n);
          }
        }
      }
      for (const Cdt::Face_handle& f : next)
        if (!depth.count(f)) depth[f] = level + 1, front.push_back(f);
      next.clear();
    }
  }
  std::vector<std::array<std::int32_t, 3>> out;
  out.reserve(static_cast<std::size_t>(cdt.number_of_faces()));
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f)
    if (!inside_only || depth[f] % 2 == 1)
    out.push_back({ids[static_cast<std::size_t>(f->vertex(0)->info())], ids[static_cast<std::size_t>(f->vertex(1)->info())],
                   ids[static_cast<std::size_t>(f->vertex(2)->info())]});
  return out;
}

}  // namespace

std::vector<std::array<std::int32_t, 3>> triangulate_face(const std::vector<Point2>& points,
                                                          const std::vector<std::int32_t>& ids,
                                                          const std::vector<std::pair<std::int32_t, std::int32_t>>& constraints,
                                                          const std::string& what) {
  return triangulate(points, ids, constraints, what, false);
}

std::vector<std::array<std::int32_t, 3>> triangulate_region(const std::vector<Point2>& points,
                                                            const std::vector<std::int32_t>& ids,
                                                            const std::vector<std::pair<std::int32_t, std::int32_t>>& constraints,
                                                            const std::string& what) {
  return triangulate(points, ids, constraints, what, true);
}

}  // namespace vitrify
