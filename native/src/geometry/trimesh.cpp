#include "vitrify/geometry/trimesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <utility>

namespace vitrify {

Aabb TriMesh::bounds() const {
  Aabb box;
  if (vertices.empty()) return box;
  box.lo = box.hi = vertices.front();
  for (const Vec3& v : vertices) {
    box.lo = cwise_min(box.lo, v);
    box.hi = cwise_max(box.hi, v);
  }
  return box;
}

TriMesh TriMesh::transformed(const Pose& pose) const {
  TriMesh out;
  out.triangles = triangles;
  out.vertices.reserve(vertices.size());
  for (const Vec3& v : vertices) out.vertices.push_back(pose.apply(v));
  return out;
}

void TriMesh::translate(const Vec3& d) {
  for (Vec3& v : vertices) v += d;
}

void TriMesh::scale(double s) {
  for (Vec3& v : vertices) v *= s;
}

double signed_volume(const TriMesh& mesh) {
  // Sum of signed tetrahedra (origin, a, b, c): the divergence theorem with the
  // field x/3. Relative to the first vertex to limit cancellation far from the origin.
  if (mesh.vertices.empty()) return 0.0;
  const Vec3 o = mesh.vertices.front();
  double six_v = 0.0;
  for (const Triangle& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[static_cast<std::size_t>(t[0])] - o;
    const Vec3 b = mesh.vertices[static_cast<std::size_t>(t[1])] - o;
    const Vec3 c = mesh.vertices[static_cast<std::size_t>(t[2])] - o;
    six_v += dot(a, cross(b, c));
  }
  return six_v / 6.0;
}

double surface_area(const TriMesh& mesh) {
  double area2 = 0.0;
  for (const Triangle& t : mesh.triangles) {
    const Vec3& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vec3& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vec3& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    area2 += norm(cross(b - a, c - a));
  }
  return 0.5 * area2;
}

MassProperties mass_properties(const TriMesh& mesh) {
  // Eberly (2002): integrate 1, x, y, z, x^2, y^2, z^2, xy, yz, zx over the solid by
  // the divergence theorem, one triangle at a time. Coordinates are taken relative
  // to a reference point (the first vertex) to keep the sums well conditioned.
  MassProperties mp;
  if (mesh.vertices.empty() || mesh.triangles.empty()) return mp;
  const Vec3 ref = mesh.vertices.front();
  double intg[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  auto subexpressions = [](double w0, double w1, double w2, double& f1, double& f2, double& f3,
                           double& g0, double& g1, double& g2) {
    const double temp0 = w0 + w1;
    f1 = temp0 + w2;
    const double temp1 = w0 * w0;
    const double temp2 = temp1 + w1 * temp0;
    f2 = temp2 + w2 * f1;
    f3 = w0 * temp1 + w1 * temp2 + w2 * f2;
    g0 = f2 + w0 * (f1 + w0);
    g1 = f2 + w1 * (f1 + w1);
    g2 = f2 + w2 * (f1 + w2);
  };
  for (const Triangle& t : mesh.triangles) {
    const Vec3 p0 = mesh.vertices[static_cast<std::size_t>(t[0])] - ref;
    const Vec3 p1 = mesh.vertices[static_cast<std::size_t>(t[1])] - ref;
    const Vec3 p2 = mesh.vertices[static_cast<std::size_t>(t[2])] - ref;
    const Vec3 d = cross(p1 - p0, p2 - p0);
    double f1x, f2x, f3x, g0x, g1x, g2x, f1y, f2y, f3y, g0y, g1y, g2y, f1z, f2z, f3z, g0z, g1z, g2z;
    subexpressions(p0.x, p1.x, p2.x, f1x, f2x, f3x, g0x, g1x, g2x);
    subexpressions(p0.y, p1.y, p2.y, f1y, f2y, f3y, g0y, g1y, g2y);
    subexpressions(p0.z, p1.z, p2.z, f1z, f2z, f3z, g0z, g1z, g2z);
    intg[0] += d.x * f1x;
    intg[1] += d.x * f2x;
    intg[2] += d.y * f2y;
    intg[3] += d.z * f2z;
    intg[4] += d.x * f3x;
    intg[5] += d.y * f3y;
    intg[6] += d.z * f3z;
    intg[7] += d.x * (p0.y * g0x + p1.y * g1x + p2.y * g2x);
    intg[8] += d.y * (p0.z * g0y + p1.z * g1y + p2.z * g2y);
    intg[9] += d.z * (p0.x * g0z + p1.x * g1z + p2.x * g2z);
  }
  const double mult[10] = {1.0 / 6,  1.0 / 24, 1.0 / 24, 1.0 / 24, 1.0 / 60,
                           1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
  for (int i = 0; i < 10; ++i) intg[i] *= mult[i];
  const double v = intg[0];
  mp.volume = v;
  if (v == 0.0) return mp;
  const Vec3 c{intg[1] / v, intg[2] / v, intg[3] / v};
  mp.centroid = c + ref;
  // Inertia about the centroid (parallel-axis theorem applied to the reference-point
  // moments).
  const double ixx = intg[5] + intg[6] - v * (c.y * c.y + c.z * c.z);
  const double iyy = intg[4] + intg[6] - v * (c.z * c.z + c.x * c.x);
  const double izz = intg[4] + intg[5] - v * (c.x * c.x + c.y * c.y);
  const double ixy = -(intg[7] - v * c.x * c.y);
  const double iyz = -(intg[8] - v * c.y * c.z);
  const double ixz = -(intg[9] - v * c.z * c.x);
  mp.inertia.m = {ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz};
  return mp;
}

std::vector<TriMesh> connected_pieces(const TriMesh& mesh) {
  // Union-find over vertices joined by triangles.
  std::vector<std::int32_t> parent(mesh.vertices.size());
  for (std::size_t v = 0; v < parent.size(); ++v) parent[v] = static_cast<std::int32_t>(v);
  auto root = [&](std::int32_t v) {
    while (parent[static_cast<std::size_t>(v)] != v) {
      parent[static_cast<std::size_t>(v)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
      v = parent[static_cast<std::size_t>(v)];
    }
    return v;
  };
  for (const Triangle& t : mesh.triangles)
    for (int k = 1; k < 3; ++k) {
      const std::int32_t a = root(t[0]), b = root(t[static_cast<std::size_t>(k)]);
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  // Pieces in order of their lowest vertex; vertices renumbered in input order.
  std::map<std::int32_t, std::size_t> piece_of_root;
  std::vector<TriMesh> pieces;
  std::vector<std::int32_t> local(mesh.vertices.size(), -1);
  for (const Triangle& t : mesh.triangles) {
    const std::int32_t r = root(t[0]);
    auto it = piece_of_root.find(r);
    if (it == piece_of_root.end()) {
      it = piece_of_root.emplace(r, pieces.size()).first;
      pieces.emplace_back();
    }
    TriMesh& p = pieces[it->second];
    Triangle out{};
    for (std::size_t k = 0; k < 3; ++k) {
      auto& l = local[static_cast<std::size_t>(t[k])];
      if (l < 0) {
        l = static_cast<std::int32_t>(p.vertices.size());
        p.vertices.push_back(mesh.vertices[static_cast<std::size_t>(t[k])]);
      }
      out[k] = l;
    }
    p.triangles.push_back(out);
  }
  std::sort(pieces.begin(), pieces.end(), [](const TriMesh& a, const TriMesh& b) {
    const Vec3 &x = a.vertices.front(), &y = b.vertices.front();
    return x.x != y.x ? x.x < y.x : (x.y != y.y ? x.y < y.y : x.z < y.z);
  });
  return pieces;
}

}  // namespace vitrify
