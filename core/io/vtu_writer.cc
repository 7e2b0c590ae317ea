#include "core/io/vtu_writer.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "core/io/chunk_writer.h"

namespace diamesh {
namespace {

constexpr uint8_t kVtkTriangle = 5;
constexpr uint8_t kVtkTetra = 10;
constexpr uint8_t kVtkPixel = 8;
constexpr uint8_t kVtkVoxel = 11;

struct CellArray {
  const char* name;
  const std::vector<uint8_t>* data;
};

// The optional point data array "value" (Float32, one per point).
constexpr const char* kPointValueName = "value";

// The point of grid coordinates c on a grid of level `grid`.
inline double GridToUnit(uint32_t c, int grid) { return std::ldexp(double(c), -grid); }

// Writes one UnstructuredGrid piece with every array appended raw.
// point(i, xyz): fills the 3 coordinates of point i.
// conn(cell, j): the index of the j-th point of a cell, j < vpc.
template <typename Index, typename PointFn, typename ConnFn>
void WriteGridAs(std::ostream& os, size_t np, size_t nc, int vpc, uint8_t type,
                 PointFn point, ConnFn conn, const std::vector<CellArray>& cells,
                 const std::vector<float>* point_values) {
  const char* index_type = sizeof(Index) == 4 ? "Int32" : "Int64";
  const uint64_t header = sizeof(uint64_t);
  uint64_t offset = 0;
  auto next = [&](uint64_t bytes) {
    const uint64_t here = offset;
    offset += header + bytes;
    return here;
  };
  const uint64_t points_at = next(uint64_t{np} * 3 * sizeof(double));
  const uint64_t conn_at = next(uint64_t{nc} * vpc * sizeof(Index));
  const uint64_t offsets_at = next(uint64_t{nc} * sizeof(Index));
  const uint64_t types_at = next(uint64_t{nc});
  std::vector<uint64_t> cells_at;
  for (size_t a = 0; a < cells.size(); ++a) cells_at.push_back(next(uint64_t{nc}));
  const uint64_t values_at = point_values ? next(uint64_t{np} * sizeof(float)) : 0;

  std::string xml = absl::StrCat(
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"",
      std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian",
      "\" header_type=\"UInt64\">\n"
      "  <UnstructuredGrid>\n"
      "    <Piece NumberOfPoints=\"", np, "\" NumberOfCells=\"", nc, "\">\n"
      "      <Points>\n"
      "        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" "
      "format=\"appended\" offset=\"", points_at, "\"/>\n"
      "      </Points>\n"
      "      <Cells>\n"
      "        <DataArray type=\"", index_type,
      "\" Name=\"connectivity\" format=\"appended\" offset=\"", conn_at, "\"/>\n"
      "        <DataArray type=\"", index_type,
      "\" Name=\"offsets\" format=\"appended\" offset=\"", offsets_at, "\"/>\n"
      "        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"",
      types_at, "\"/>\n"
      "      </Cells>\n");
  if (!cells.empty()) {
    absl::StrAppend(&xml, "      <CellData Scalars=\"", cells[0].name, "\">\n");
    for (size_t a = 0; a < cells.size(); ++a) {
      absl::StrAppend(&xml, "        <DataArray type=\"UInt8\" Name=\"", cells[a].name,
                      "\" format=\"appended\" offset=\"", cells_at[a], "\"/>\n");
    }
    absl::StrAppend(&xml, "      </CellData>\n");
  }
  if (point_values) {
    absl::StrAppend(&xml, "      <PointData Scalars=\"", kPointValueName, "\">\n",
                    "        <DataArray type=\"Float32\" Name=\"", kPointValueName,
                    "\" format=\"appended\" offset=\"", values_at, "\"/>\n",
                    "      </PointData>\n");
  }
  absl::StrAppend(&xml,
                  "    </Piece>\n"
                  "  </UnstructuredGrid>\n"
                  "  <AppendedData encoding=\"raw\">\n"
                  "   _");
  ChunkWriter w(os);
  w.Append(xml);

  w.AppendRaw(uint64_t{np} * 3 * sizeof(double));
  for (size_t i = 0; i < np; ++i) {
    double xyz[3] = {0, 0, 0};
    point(i, xyz);
    w.AppendBytes(xyz, sizeof(xyz));
  }
  w.AppendRaw(uint64_t{nc} * vpc * sizeof(Index));
  for (size_t c = 0; c < nc; ++c) {
    for (int j = 0; j < vpc; ++j) w.AppendRaw(static_cast<Index>(conn(c, j)));
  }
  w.AppendRaw(uint64_t{nc} * sizeof(Index));
  for (size_t c = 0; c < nc; ++c) w.AppendRaw(static_cast<Index>((c + 1) * vpc));
  w.AppendRaw(uint64_t{nc});
  for (size_t c = 0; c < nc; ++c) w.AppendRaw(type);
  for (const CellArray& a : cells) {
    w.AppendRaw(uint64_t{nc});
    w.AppendBytes(a.data->data(), nc);
  }
  if (point_values) {
    w.AppendRaw(uint64_t{np} * sizeof(float));
    w.AppendBytes(point_values->data(), np * sizeof(float));
  }
  w.Append("\n  </AppendedData>\n</VTKFile>\n");
  w.Flush();
}

template <typename PointFn, typename ConnFn>
absl::Status WriteGrid(std::ostream& os, size_t np, size_t nc, int vpc, uint8_t type,
                       PointFn point, ConnFn conn, const std::vector<CellArray>& cells,
                       const std::vector<float>* point_values = nullptr) {
  constexpr uint64_t kInt32Max = std::numeric_limits<int32_t>::max();
  if (np <= kInt32Max && uint64_t{nc} * vpc <= kInt32Max) {
    WriteGridAs<int32_t>(os, np, nc, vpc, type, point, conn, cells, point_values);
  } else {
    WriteGridAs<int64_t>(os, np, nc, vpc, type, point, conn, cells, point_values);
  }
  if (!os) return absl::DataLossError("writing the .vtu output failed");
  return absl::OkStatus();
}

}  // namespace

absl::Status WriteVtu(const SimplexMesh& mesh, std::ostream& os,
                      const std::vector<float>* point_values) {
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
  std::vector<CellArray> cells;
  for (auto [name, data] : {std::pair{"level", &mesh.level},
                            std::pair{"diamond_class", &mesh.diamond_class}}) {
    if (data->empty()) continue;
    if (data->size() != nc) {
      return absl::InvalidArgumentError(absl::StrCat(
          "the mesh's ", name, " array has ", data->size(), " entries for ", nc,
          " simplices"));
    }
    cells.push_back({name, data});
  }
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
  return WriteGrid(os, mesh.num_vertices(), nc, d + 1,
                   d == 2 ? kVtkTriangle : kVtkTetra, point, conn, cells, point_values);
}

absl::Status WriteCubesVtu(const CubeMesh& mesh, std::ostream& os,
                           const std::function<double(const double*)>& point_value) {
  const int d = mesh.dim;
  if (d != 2 && d != 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "VTU output supports dim 2 (pixels) and 3 (voxels), not dim ", d));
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
  auto cell_point = [&](size_t c, int j) { return conn[c * corners + j]; };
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
                   d == 2 ? kVtkPixel : kVtkVoxel, point, cell_point,
                   {CellArray{"level", &level}}, point_value ? &values : nullptr);
}

}  // namespace diamesh
