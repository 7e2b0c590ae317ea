#include "core/io/vtu_writer.h"

#include <libdeflate.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <thread>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/io/chunk_writer.h"

namespace diamesh {
namespace {

constexpr uint8_t kVtkTriangle = 5;
constexpr uint8_t kVtkTetra = 10;
constexpr uint8_t kVtkQuad = 9;
constexpr uint8_t kVtkHexahedron = 12;

// The bytes of one compressed block before compression (VTK's default).
constexpr uint64_t kBlockBytes = 1 << 16;

struct CellArray {
  const char* name;
  const std::vector<uint8_t>* data;
};

// The optional point data array "value" (Float32, one per point).
constexpr const char* kPointValueName = "value";

// The point of grid coordinates c on a grid of level `grid`.
inline double GridToUnit(uint32_t c, int grid) { return std::ldexp(double(c), -grid); }

enum class Scalar { kFloat64, kFloat32, kInt32, kInt64, kUInt8 };

size_t SizeOf(Scalar t) {
  switch (t) {
    case Scalar::kFloat64:
    case Scalar::kInt64:
      return 8;
    case Scalar::kFloat32:
    case Scalar::kInt32:
      return 4;
    case Scalar::kUInt8:
      return 1;
  }
  return 1;
}

const char* NameOf(Scalar t) {
  switch (t) {
    case Scalar::kFloat64: return "Float64";
    case Scalar::kFloat32: return "Float32";
    case Scalar::kInt32: return "Int32";
    case Scalar::kInt64: return "Int64";
    case Scalar::kUInt8: return "UInt8";
  }
  return "";
}

// One data array: `values` scalars of `type`, made on demand, a block at a
// time, by fill(first, n, out) (scalars first .. first + n - 1, as bytes).
struct Array {
  std::string name;
  Scalar type;
  int components;
  uint64_t values;
  std::function<void(uint64_t, uint64_t, uint8_t*)> fill;
  uint64_t bytes() const { return values * SizeOf(type); }
};

// The zlib blocks of one array (kZlib), made before the XML header, which
// gives every array's offset.
struct Compressed {
  std::vector<uint64_t> header;  // blocks, block size, last size, sizes
  std::string data;
  uint64_t bytes() const { return header.size() * sizeof(uint64_t) + data.size(); }
};

// The blocks [first, last) of a, compressed in zlib's format (what VTK's
// vtkZLibDataCompressor reads) by libdeflate. Appends each block's size to
// sizes and its bytes to data; false if a block did not compress.
bool CompressBlocks(const Array& a, uint64_t first_block, uint64_t last_block,
                    std::vector<uint64_t>& sizes, std::string& data) {
  const uint64_t total = a.bytes();
  const size_t per = SizeOf(a.type);
  // Level 2: a quarter of the raw size on meshes (zlib's level 1 makes
  // 13% less), at 1.4 times that level's speed; level 1 is hardly faster
  // and 5% larger.
  std::unique_ptr<libdeflate_compressor, void (*)(libdeflate_compressor*)> compressor(
      libdeflate_alloc_compressor(2), libdeflate_free_compressor);
  if (!compressor) return false;
  std::vector<uint8_t> raw(kBlockBytes);
  std::vector<uint8_t> out(libdeflate_zlib_compress_bound(compressor.get(), kBlockBytes));
  for (uint64_t b = first_block; b < last_block; ++b) {
    const uint64_t first = b * kBlockBytes, size = std::min(kBlockBytes, total - first);
    a.fill(first / per, size / per, raw.data());
    const size_t n =
        libdeflate_zlib_compress(compressor.get(), raw.data(), size, out.data(), out.size());
    if (n == 0) return false;
    sizes.push_back(n);
    data.append(reinterpret_cast<const char*>(out.data()), n);
  }
  return true;
}

// ok: false if compression failed (then the file is not written). Large
// arrays are compressed on up to four threads, each a run of blocks, and
// joined in order: the compressor, not the disk, bounds the writer.
Compressed Compress(const Array& a, bool* ok) {
  Compressed c;
  const uint64_t total = a.bytes();
  const uint64_t blocks = (total + kBlockBytes - 1) / kBlockBytes;
  c.header = {blocks, kBlockBytes, total % kBlockBytes};
  constexpr uint64_t kBlocksPerThread = 16;  // 1 MiB: below, one thread
  const unsigned threads = static_cast<unsigned>(std::clamp<uint64_t>(
      std::min<uint64_t>(std::thread::hardware_concurrency(), 4), 1,
      std::max<uint64_t>(1, blocks / kBlocksPerThread)));
  std::vector<std::vector<uint64_t>> sizes(threads);
  std::vector<std::string> data(threads);
  std::vector<char> good(threads, 1);
  auto run = [&](unsigned t) {
    const uint64_t lo = blocks * t / threads, hi = blocks * (t + 1) / threads;
    good[t] = CompressBlocks(a, lo, hi, sizes[t], data[t]);
  };
  std::vector<std::thread> workers;
  for (unsigned t = 1; t < threads; ++t) workers.emplace_back(run, t);
  run(0);
  for (std::thread& w : workers) w.join();
  size_t bytes = 0;
  for (const std::string& d : data) bytes += d.size();
  c.data.reserve(bytes);
  for (unsigned t = 0; t < threads; ++t) {
    *ok = *ok && good[t];
    c.header.insert(c.header.end(), sizes[t].begin(), sizes[t].end());
    c.data += data[t];
    std::string().swap(data[t]);
  }
  return c;
}

// The values of one array as text, a block at a time.
void WriteAscii(const Array& a, ChunkWriter& w) {
  const size_t per = SizeOf(a.type);
  const uint64_t chunk = kBlockBytes / 8;
  std::vector<uint8_t> raw(chunk * per);
  for (uint64_t first = 0; first < a.values; first += chunk) {
    const uint64_t n = std::min(chunk, a.values - first);
    a.fill(first, n, raw.data());
    for (uint64_t i = 0; i < n; ++i) {
      const uint8_t* p = raw.data() + i * per;
      switch (a.type) {
        case Scalar::kFloat64: { double v; std::memcpy(&v, p, 8); w.AppendFloat(v); break; }
        case Scalar::kFloat32: { float v; std::memcpy(&v, p, 4); w.AppendFloat(v); break; }
        case Scalar::kInt32: { int32_t v; std::memcpy(&v, p, 4); w.AppendInt(v); break; }
        case Scalar::kInt64: { int64_t v; std::memcpy(&v, p, 8); w.AppendInt(v); break; }
        case Scalar::kUInt8: w.AppendUint(*p); break;
      }
      w.AppendChar((first + i + 1) % 12 == 0 ? '\n' : ' ');
    }
  }
}

// The cell data arrays "level" and "diamond_class" that are present, each
// checked to have nc entries.
absl::StatusOr<std::vector<CellArray>> CellData(const std::vector<uint8_t>& level,
                                                const std::vector<uint8_t>& diamond_class,
                                                size_t nc) {
  std::vector<CellArray> cells;
  for (auto [name, data] : {std::pair{"level", &level}, std::pair{"diamond_class", &diamond_class}}) {
    if (data->empty()) continue;
    if (data->size() != nc) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the mesh's ", name, " array has ", data->size(), " entries for ", nc, " cells"));
    }
    cells.push_back({name, data});
  }
  return cells;
}

// Writes one UnstructuredGrid piece of np points and nc cells of vpc
// points each. point(i, xyz): fills the 3 coordinates of point i.
// conn(cell, j): the index of the j-th point of a cell, j < vpc.
template <typename Index, typename PointFn, typename ConnFn>
void WriteGridAs(std::ostream& os, size_t np, size_t nc, int vpc, uint8_t type,
                 PointFn point, bool float32_points, ConnFn conn,
                 const std::vector<CellArray>& cells, const std::vector<float>* point_values,
                 const VtuOptions& options) {
  const Scalar index = sizeof(Index) == 4 ? Scalar::kInt32 : Scalar::kInt64;
  // Points, the three cell arrays, cell data, point data: in this order.
  std::vector<Array> arrays;
  // Float32 when every coordinate is exact in it (grid points of a grid of
  // level <= 24): half the bytes to compress and to write.
  const Scalar point_type = float32_points ? Scalar::kFloat32 : Scalar::kFloat64;
  arrays.push_back({"Points", point_type, 3, uint64_t{np} * 3,
                    [&](uint64_t first, uint64_t n, uint8_t* out) {
                      double xyz[3];
                      for (uint64_t i = first; i < first + n; ++i) {
                        if (i % 3 == 0 || i == first) {
                          xyz[0] = xyz[1] = xyz[2] = 0;
                          point(i / 3, xyz);
                        }
                        if (float32_points) {
                          const float f = static_cast<float>(xyz[i % 3]);
                          std::memcpy(out + (i - first) * 4, &f, 4);
                        } else {
                          std::memcpy(out + (i - first) * 8, &xyz[i % 3], 8);
                        }
                      }
                    }});
  arrays.push_back({"connectivity", index, 1, uint64_t{nc} * vpc,
                    [&](uint64_t first, uint64_t n, uint8_t* out) {
                      for (uint64_t i = first; i < first + n; ++i) {
                        const Index v = static_cast<Index>(conn(i / vpc, static_cast<int>(i % vpc)));
                        std::memcpy(out + (i - first) * sizeof(Index), &v, sizeof(Index));
                      }
                    }});
  arrays.push_back({"offsets", index, 1, uint64_t{nc},
                    [&](uint64_t first, uint64_t n, uint8_t* out) {
                      for (uint64_t i = first; i < first + n; ++i) {
                        const Index v = static_cast<Index>((i + 1) * vpc);
                        std::memcpy(out + (i - first) * sizeof(Index), &v, sizeof(Index));
                      }
                    }});
  arrays.push_back({"types", Scalar::kUInt8, 1, uint64_t{nc},
                    [&](uint64_t, uint64_t n, uint8_t* out) { std::memset(out, type, n); }});
  for (const CellArray& c : cells) {
    arrays.push_back({c.name, Scalar::kUInt8, 1, uint64_t{nc},
                      [&c](uint64_t first, uint64_t n, uint8_t* out) {
                        std::memcpy(out, c.data->data() + first, n);
                      }});
  }
  if (point_values) {
    arrays.push_back({kPointValueName, Scalar::kFloat32, 1, uint64_t{np},
                      [&](uint64_t first, uint64_t n, uint8_t* out) {
                        std::memcpy(out, point_values->data() + first, n * sizeof(float));
                      }});
  }
  const bool zlib = options.encoding == VtuOptions::Encoding::kZlib;
  const bool ascii = options.encoding == VtuOptions::Encoding::kAscii;
  std::vector<Compressed> compressed;
  if (zlib) {
    bool ok = true;
    for (const Array& a : arrays) compressed.push_back(Compress(a, &ok));
    if (!ok) {
      os.setstate(std::ios::badbit);  // WriteGrid reports DATA_LOSS
      return;
    }
  }
  std::vector<uint64_t> offsets;
  uint64_t offset = 0;
  for (size_t i = 0; i < arrays.size(); ++i) {
    offsets.push_back(offset);
    offset += zlib ? compressed[i].bytes() : sizeof(uint64_t) + arrays[i].bytes();
  }

  ChunkWriter w(os);
  w.Append(absl::StrCat(
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"",
      std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian",
      "\" header_type=\"UInt64\"", zlib ? " compressor=\"vtkZLibDataCompressor\"" : "", ">\n"
      "  <UnstructuredGrid>\n"
      "    <Piece NumberOfPoints=\"", np, "\" NumberOfCells=\"", nc, "\">\n"));
  auto array_xml = [&](size_t i) {
    const Array& a = arrays[i];
    w.Append(absl::StrCat("        <DataArray type=\"", NameOf(a.type), "\" Name=\"", a.name, "\"",
                          a.components > 1 ? absl::StrCat(" NumberOfComponents=\"", a.components, "\"") : "",
                          " format=\"", ascii ? "ascii\">\n" : "appended\" offset=\"",
                          ascii ? "" : absl::StrCat(offsets[i], "\"/>\n")));
    if (ascii) {
      WriteAscii(a, w);
      w.Append("\n        </DataArray>\n");
    }
  };
  w.Append("      <Points>\n");
  array_xml(0);
  w.Append("      </Points>\n      <Cells>\n");
  for (size_t i = 1; i <= 3; ++i) array_xml(i);
  w.Append("      </Cells>\n");
  if (!cells.empty()) {
    w.Append(absl::StrCat("      <CellData Scalars=\"", cells[0].name, "\">\n"));
    for (size_t i = 0; i < cells.size(); ++i) array_xml(4 + i);
    w.Append("      </CellData>\n");
  }
  if (point_values) {
    w.Append(absl::StrCat("      <PointData Scalars=\"", kPointValueName, "\">\n"));
    array_xml(arrays.size() - 1);
    w.Append("      </PointData>\n");
  }
  w.Append("    </Piece>\n  </UnstructuredGrid>\n");
  if (!ascii) {
    w.Append("  <AppendedData encoding=\"raw\">\n   _");
    std::vector<uint8_t> raw(kBlockBytes);
    for (size_t i = 0; i < arrays.size(); ++i) {
      if (zlib) {
        w.AppendBytes(compressed[i].header.data(), compressed[i].header.size() * sizeof(uint64_t));
        w.AppendBytes(compressed[i].data.data(), compressed[i].data.size());
        continue;
      }
      const Array& a = arrays[i];
      w.AppendRaw(a.bytes());
      const size_t per = SizeOf(a.type);
      for (uint64_t first = 0; first < a.values; first += kBlockBytes / per) {
        const uint64_t n = std::min<uint64_t>(kBlockBytes / per, a.values - first);
        a.fill(first, n, raw.data());
        w.AppendBytes(raw.data(), n * per);
      }
    }
    w.Append("\n  </AppendedData>\n");
  }
  w.Append("</VTKFile>\n");
  w.Flush();
}

template <typename PointFn, typename ConnFn>
absl::Status WriteGrid(std::ostream& os, size_t np, size_t nc, int vpc, uint8_t type,
                       PointFn point, bool float32_points, ConnFn conn,
                       const std::vector<CellArray>& cells,
                       const std::vector<float>* point_values, const VtuOptions& options) {
  constexpr uint64_t kInt32Max = std::numeric_limits<int32_t>::max();
  if (np <= kInt32Max && uint64_t{nc} * vpc <= kInt32Max) {
    WriteGridAs<int32_t>(os, np, nc, vpc, type, point, float32_points, conn, cells,
                         point_values, options);
  } else {
    WriteGridAs<int64_t>(os, np, nc, vpc, type, point, float32_points, conn, cells,
                         point_values, options);
  }
  if (!os) return absl::DataLossError("writing the .vtu output failed");
  return absl::OkStatus();
}

}  // namespace

absl::Status WriteVtu(const SimplexMesh& mesh, std::ostream& os,
                      const std::vector<float>* point_values, const VtuOptions& options) {
  const int d = mesh.dim;
  if (d != 2 && d != 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "VTU output supports dim 2 (triangles) and 3 (tetrahedra), not dim ", d));
  }
  const size_t nc = mesh.num_simplices();
  if (mesh.coords.size() % d != 0 || mesh.simplices.size() != nc * (d + 1)) {
    return absl::InvalidArgumentError(
        "the mesh's coordinate or simplex array has a length that is not a "
        "multiple of its dim");
  }
  absl::StatusOr<std::vector<CellArray>> cells = CellData(mesh.level, mesh.diamond_class, nc);
  if (!cells.ok()) return cells.status();
  if (point_values && point_values->size() != mesh.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the point values have ", point_values->size(), " entries for ",
        mesh.num_vertices(), " vertices"));
  }
  const int grid = mesh.grid;
  auto point = [&](size_t v, double* xyz) {
    for (int k = 0; k < d; ++k) xyz[k] = GridToUnit(mesh.coords[v * d + k], grid);
  };
  auto conn = [&](size_t t, int j) { return mesh.simplices[t * (d + 1) + j]; };
  return WriteGrid(os, mesh.num_vertices(), nc, d + 1, d == 2 ? kVtkTriangle : kVtkTetra, point,
                   /*float32_points=*/grid <= 24, conn, *cells, point_values, options);
}

absl::Status WriteVtu(const PointMesh& mesh, std::ostream& os, const VtuOptions& options) {
  const int d = mesh.dim;
  if (d != 2 && d != 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "VTU output supports dim 2 (triangles) and 3 (tetrahedra), not dim ", d));
  }
  const size_t nc = mesh.num_cells(), np = mesh.num_points();
  if (mesh.points.size() % d != 0 || mesh.cells.size() != nc * (d + 1)) {
    return absl::InvalidArgumentError(
        "the mesh's point or cell array has a length that is not a multiple of its dim");
  }
  absl::StatusOr<std::vector<CellArray>> cells = CellData(mesh.level, mesh.diamond_class, nc);
  if (!cells.ok()) return cells.status();
  if (!mesh.values.empty() && mesh.values.size() != np) {
    return absl::InvalidArgumentError(absl::StrCat("the point values have ", mesh.values.size(),
                                                   " entries for ", np, " points"));
  }
  auto point = [&](size_t v, double* xyz) {
    for (int k = 0; k < d; ++k) xyz[k] = mesh.points[v * d + k];
  };
  auto conn = [&](size_t t, int j) { return mesh.cells[t * (d + 1) + j]; };
  return WriteGrid(os, np, nc, d + 1, d == 2 ? kVtkTriangle : kVtkTetra, point,
                   /*float32_points=*/false, conn, *cells,
                   mesh.values.empty() ? nullptr : &mesh.values, options);
}

absl::Status WriteCubesVtu(const CubeMesh& mesh, std::ostream& os,
                           const std::function<double(const double*)>& point_value,
                           const VtuOptions& options) {
  const int d = mesh.dim;
  if (d != 2 && d != 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "VTU output supports dim 2 (quads) and 3 (hexahedra), not dim ", d));
  }
  const int grid = MaxLevelOf(mesh);
  const int corners = 1 << d;
  // Number the distinct corners in order of first use.
  absl::flat_hash_map<uint64_t, uint32_t> index;
  std::vector<uint64_t> points;
  std::vector<uint32_t> conn(mesh.cubes.size() * corners);
  std::vector<uint8_t> level(mesh.cubes.size());
  for (size_t c = 0; c < mesh.cubes.size(); ++c) {
    level[c] = static_cast<uint8_t>(mesh.cubes[c].level);
    for (int j = 0; j < corners; ++j) {
      const uint64_t key = PackPoint(d, CubeCorner(d, grid, mesh.cubes[c], j));
      auto [it, inserted] = index.try_emplace(key, static_cast<uint32_t>(points.size()));
      if (inserted) points.push_back(key);
      conn[c * corners + j] = it->second;
    }
  }
  auto point = [&](size_t v, double* xyz) {
    const Point p = UnpackPoint(d, points[v]);
    for (int k = 0; k < d; ++k) xyz[k] = GridToUnit(p[k], grid);
  };
  // VTK's quad and hexahedron go round each face; CubeCorner's j counts
  // the axes in binary (bit k set: the far side along axis k).
  static constexpr int kAround[8] = {0, 1, 3, 2, 4, 5, 7, 6};
  auto cell_point = [&](size_t c, int j) { return conn[c * corners + kAround[j]]; };
  std::vector<float> values;
  if (point_value) {
    values.reserve(points.size());
    for (size_t v = 0; v < points.size(); ++v) {
      double xyz[3] = {0, 0, 0};
      point(v, xyz);
      values.push_back(static_cast<float>(point_value(xyz)));
    }
  }
  return WriteGrid(os, points.size(), mesh.cubes.size(), corners,
                   d == 2 ? kVtkQuad : kVtkHexahedron, point, /*float32_points=*/grid <= 24,
                   cell_point,
                   {CellArray{"level", &level}}, point_value ? &values : nullptr, options);
}

void WritePvd(const std::vector<PvdDataSet>& sets, std::ostream& os) {
  os << "<?xml version=\"1.0\"?>\n"
        "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
        "  <Collection>\n";
  char time[32];
  for (const PvdDataSet& s : sets) {
    std::snprintf(time, sizeof time, "%.17g", s.time);
    std::string file;  // an XML attribute value
    for (char c : s.file) {
      if (c == '&') file += "&amp;";
      else if (c == '<') file += "&lt;";
      else if (c == '>') file += "&gt;";
      else if (c == '"') file += "&quot;";
      else file += c;
    }
    os << "    <DataSet timestep=\"" << time << "\" group=\"\" part=\"0\" file=\"" << file
       << "\"/>\n";
  }
  os << "  </Collection>\n</VTKFile>\n";
}

}  // namespace diamesh
