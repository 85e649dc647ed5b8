// Binary exchange format between the library and the vitrify-tetgen worker (private).
// Native byte order: the worker is always built with, and run beside, the library.
#pragma once

#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "mesh/plc.h"

namespace vitrify::tetgen_io {

constexpr char kPlcMagic[8] = {'V', 'T', 'P', 'L', 'C', '2', 0, 0};
constexpr char kMeshMagic[8] = {'V', 'T', 'M', 'S', 'H', '1', 0, 0};

// Worker exit codes.
constexpr int kExitOk = 0;
constexpr int kExitUsage = 64;
constexpr int kExitIo = 65;
constexpr int kExitIntersecting = 66;  // the PLC has intersecting facets
constexpr int kExitTetgen = 67;        // TetGen threw (message on stderr)

class File {
 public:
  File(const std::string& path, const char* mode) : f_(std::fopen(path.c_str(), mode)), path_(path) {
    if (!f_) throw std::runtime_error("cannot open " + path);
  }
  ~File() {
    if (f_) std::fclose(f_);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;

  void write(const void* p, std::size_t n) {
    if (n && std::fwrite(p, 1, n, f_) != n) throw std::runtime_error("cannot write " + path_);
  }
  void read(void* p, std::size_t n) {
    if (n && std::fread(p, 1, n, f_) != n) throw std::runtime_error("truncated file " + path_);
  }
  void put_u64(std::uint64_t v) { write(&v, sizeof v); }
  std::uint64_t get_u64() {
    std::uint64_t v;
    read(&v, sizeof v);
    return v;
  }
  void close() {
    if (f_ && std::fclose(f_) != 0) {
      f_ = nullptr;
      throw std::runtime_error("cannot write " + path_);
    }
    f_ = nullptr;
  }

 private:
  std::FILE* f_;
  std::string path_;
};

struct PlcFile {
  Plc plc;
  double max_tet_volume = 0.0;
  double radius_edge = 0.0;
  double max_grain_face_area = 0.0;  // for facets marked kGrainSurface; 0: none
};

inline void write_plc(const std::string& path, const PlcFile& in) {
  File f(path, "wb");
  f.write(kPlcMagic, 8);
  f.write(&in.max_tet_volume, sizeof(double));
  f.write(&in.radius_edge, sizeof(double));
  f.write(&in.max_grain_face_area, sizeof(double));
  f.put_u64(in.plc.points.size());
  f.write(in.plc.points.data(), in.plc.points.size() * sizeof(Vec3));
  f.put_u64(in.plc.facets.size());
  for (const auto& facet : in.plc.facets) {
    f.put_u64(facet.size());
    for (const auto& poly : facet) {
      f.put_u64(poly.size());
      f.write(poly.data(), poly.size() * sizeof(std::int32_t));
    }
  }
  f.put_u64(in.plc.facet_markers.size());
  f.write(in.plc.facet_markers.data(), in.plc.facet_markers.size() * sizeof(std::int32_t));
  f.put_u64(in.plc.regions.size());
  for (const auto& r : in.plc.regions) {
    f.write(&r.seed, sizeof(Vec3));
    f.write(&r.attribute, sizeof(double));
  }
  f.close();
}

inline PlcFile read_plc(const std::string& path) {
  File f(path, "rb");
  char magic[8];
  f.read(magic, 8);
  if (std::string(magic, 8) != std::string(kPlcMagic, 8)) throw std::runtime_error(path + ": not a PLC file");
  PlcFile out;
  f.read(&out.max_tet_volume, sizeof(double));
  f.read(&out.radius_edge, sizeof(double));
  f.read(&out.max_grain_face_area, sizeof(double));
  out.plc.points.resize(f.get_u64());
  f.read(out.plc.points.data(), out.plc.points.size() * sizeof(Vec3));
  out.plc.facets.resize(f.get_u64());
  for (auto& facet : out.plc.facets) {
    facet.resize(f.get_u64());
    for (auto& poly : facet) {
      poly.resize(f.get_u64());
      f.read(poly.data(), poly.size() * sizeof(std::int32_t));
    }
  }
  out.plc.facet_markers.resize(f.get_u64());
  f.read(out.plc.facet_markers.data(), out.plc.facet_markers.size() * sizeof(std::int32_t));
  out.plc.regions.resize(f.get_u64());
  for (auto& r : out.plc.regions) {
    f.read(&r.seed, sizeof(Vec3));
    f.read(&r.attribute, sizeof(double));
  }
  return out;
}

// The raw mesh as the worker returns it: attributes still TetGen's.
struct MeshFile {
  std::vector<Vec3> points;
  std::vector<std::array<std::int32_t, 4>> tets;
  std::vector<double> attributes;
  std::vector<std::array<std::int32_t, 4>> neighbours;
};

inline void write_mesh(const std::string& path, const MeshFile& m) {
  File f(path, "wb");
  f.write(kMeshMagic, 8);
  f.put_u64(m.points.size());
  f.write(m.points.data(), m.points.size() * sizeof(Vec3));
  f.put_u64(m.tets.size());
  f.write(m.tets.data(), m.tets.size() * sizeof(m.tets[0]));
  f.write(m.attributes.data(), m.attributes.size() * sizeof(double));
  f.write(m.neighbours.data(), m.neighbours.size() * sizeof(m.neighbours[0]));
  f.close();
}

inline MeshFile read_mesh(const std::string& path) {
  File f(path, "rb");
  char magic[8];
  f.read(magic, 8);
  if (std::string(magic, 8) != std::string(kMeshMagic, 8)) throw std::runtime_error(path + ": not a mesh file");
  MeshFile m;
  m.points.resize(f.get_u64());
  f.read(m.points.data(), m.points.size() * sizeof(Vec3));
  const std::size_t nt = f.get_u64();
  m.tets.resize(nt);
  m.attributes.resize(nt);
  m.neighbours.resize(nt);
  f.read(m.tets.data(), nt * sizeof(m.tets[0]));
  f.read(m.attributes.data(), nt * sizeof(double));
  f.read(m.neighbours.data(), nt * sizeof(m.neighbours[0]));
  return m;
}

}  // namespace vitrify::tetgen_io
