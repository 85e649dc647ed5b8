// Quadric-error decimation with OpenMesh (decimate.h).
#include "vitrify/geometry/decimate.h"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <stdexcept>
#include <vector>

namespace vitrify {
namespace {

struct Traits : public OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec3d Point;
  typedef OpenMesh::Vec3d Normal;
};
using OMesh = OpenMesh::TriMesh_ArrayKernelT<Traits>;

}  // namespace

TriMesh decimate(const TriMesh& mesh, const DecimateOptions& options) {
  if (options.target_faces < 4) throw std::invalid_argument("decimate: target_faces must be >= 4");
  if (mesh.triangles.size() <= options.target_faces) return mesh;
  OMesh om;
  std::vector<OMesh::VertexHandle> vh;
  vh.reserve(mesh.vertices.size());
  for (const Vec3& p : mesh.vertices) vh.push_back(om.add_vertex(OMesh::Point(p.x, p.y, p.z)));
  for (const Triangle& t : mesh.triangles) {
    const OMesh::FaceHandle f = om.add_face(vh[static_cast<std::size_t>(t[0])], vh[static_cast<std::size_t>(t[1])],
                                            vh[static_cast<std::size_t>(t[2])]);
    if (!f.is_valid()) throw std::invalid_argument("decimate: the mesh is not 2-manifold (OpenMesh refused a face)");
  }
  om.request_face_normals();
  om.update_face_normals();
  OpenMesh::Decimater::DecimaterT<OMesh> dec(om);
  OpenMesh::Decimater::ModQuadricT<OMesh>::Handle quadric;
  OpenMesh::Decimater::ModNormalFlippingT<OMesh>::Handle flipping;
  dec.add(quadric);
  dec.add(flipping);
  dec.module(flipping).set_max_normal_deviation(options.max_normal_deviation_deg);
  if (!dec.initialize()) throw std::runtime_error("decimate: OpenMesh's decimater did not initialize");
  dec.decimate_to_faces(0, options.target_faces);
  om.garbage_collection();
  TriMesh out;
  out.vertices.reserve(om.n_vertices());
  for (const auto& v : om.vertices()) {
    const OMesh::Point& p = om.point(v);
    out.vertices.push_back({p[0], p[1], p[2]});
  }
  for (const auto& f : om.faces()) {
    Triangle t{};
    int k = 0;
    for (const auto& v : om.fv_range(f)) t[static_cast<std::size_t>(k++)] = static_cast<std::int32_t>(v.idx());
    out.triangles.push_back(t);
  }
  return out;
}

}  // namespace vitrify
