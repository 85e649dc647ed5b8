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

constexpr char kPlcMagic[8] = {'V', 'T', 'P', 'L', 'C', '3', 0, 0};
constexpr char kMeshMagic[8] = {'V', 'T', 'M', 'S', 'H', '1', 0, 0};

// Worker exit codes.
constexpr int kExitOk = 0;
constexpr int kExitUsage = 64;
constexpr int kExitIo = 65;
constexpr int kExitIntersecting = 66;  // the PLC has intersecting facets
constexpr int kExitTetgen = 67;        // TetGen threw (message on stderr)
constexpr int kExitOrphan = 68;        // the caller was gone before the worker started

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
  // A vector of plain values: its length (u64), then its bytes.
  template <class T>
  void put_vector(const std::vector<T>& v) {
    put_u64(v.size());
    write(v.data(), v.size() * sizeof(T));
  }
  template <class T>
  void get_vector(std::vector<T>& v) {
    v.resize(get_u64());
    read(v.data(), v.size() * sizeof(T));
  }
  // The 8-byte magic that starts each file.
  void put_magic(const char (&magic)[8]) { write(magic, 8); }
  void expect_magic(const char (&magic)[8], const char* what) {
    char m[8];
    read(m, 8);
    if (std::string(m, 8) != std::string(magic, 8)) throw std::runtime_error(path_ + ": not " + what);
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
  f.put_magic(kPlcMagic);
  f.write(&in.max_tet_volume, sizeof(double));
  f.write(&in.radius_edge, sizeof(double));
  f.write(&in.max_grain_face_area, sizeof(double));
  f.put_u64(in.plc.keep_surfaces ? 1 : 0);
  f.put_vector(in.plc.points);
  f.put_u64(in.plc.facets.size());
  for (const auto& facet : in.plc.facets) {
    f.put_u64(facet.size());
    for (const auto& poly : facet) f.put_vector(poly);
  }
  f.put_vector(in.plc.facet_markers);
  f.put_u64(in.plc.regions.size());
  for (const auto& r : in.plc.regions) {
    f.write(&r.seed, sizeof(Vec3));
    f.write(&r.attribute, sizeof(double));
  }
  f.close();
}

inline PlcFile read_plc(const std::string& path) {
  File f(path, "rb");
  f.expect_magic(kPlcMagic, "a PLC file");
  PlcFile out;
  f.read(&out.max_tet_volume, sizeof(double));
  f.read(&out.radius_edge, sizeof(double));
  f.read(&out.max_grain_face_area, sizeof(double));
  out.plc.keep_surfaces = f.get_u64() != 0;
  f.get_vector(out.plc.points);
  out.plc.facets.resize(f.get_u64());
  for (auto& facet : out.plc.facets) {
    facet.resize(f.get_u64());
    for (auto& poly : facet) f.get_vector(poly);
  }
  f.get_vector(out.plc.facet_markers);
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
  f.put_magic(kMeshMagic);
  f.put_vector(m.points);
  f.put_u64(m.tets.size());
  f.write(m.tets.data(), m.tets.size() * sizeof(m.tets[0]));
  f.write(m.attributes.data(), m.attributes.size() * sizeof(double));
  f.write(m.neighbours.data(), m.neighbours.size() * sizeof(m.neighbours[0]));
  f.close();
}

inline MeshFile read_mesh(const std::string& path) {
  File f(path, "rb");
  f.expect_magic(kMeshMagic, "a mesh file");
  MeshFile m;
  f.get_vector(m.points);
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
