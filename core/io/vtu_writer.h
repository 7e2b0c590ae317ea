// VTK XML UnstructuredGrid (.vtu) output, as ParaView (VTK), meshio and
// other VTK readers read it.
//
// Files are version 1.0, header_type UInt64, host byte order (declared in
// byte_order). By default every array is appended, compressed as VTK's
// vtkZLibDataCompressor writes it: a header of UInt64 (number of blocks,
// block size, size of the last block or 0 if it is full, then each block's
// compressed size) followed by the blocks, each compressed on its own in
// zlib's format (by libdeflate, on up to four threads). VtuOptions also give appended raw arrays (a UInt64 byte count, then
// the bytes) or ASCII arrays inline (for reading by eye). Points are
// triples (z = 0 in 2D): the grid point c is written as c / 2^K, Float32
// when that is exact (K <= 24), Float64 otherwise and for real points.
// Connectivity and offsets are Int32 when they fit, Int64 otherwise; types
// are UInt8.
#ifndef DIAMESH_CORE_IO_VTU_WRITER_H_
#define DIAMESH_CORE_IO_VTU_WRITER_H_

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/point_mesh.h"
#include "core/grid/simplex_mesh.h"

namespace diamesh {

struct VtuOptions {
  enum class Encoding {
    kZlib,   // appended, zlib-compressed blocks (the default)
    kRaw,    // appended, uncompressed
    kAscii,  // inline text
  };
  Encoding encoding = Encoding::kZlib;
};

// [in] mesh: dim 2 (cells VTK_TRIANGLE = 5) or 3 (VTK_TETRA = 10); vertex
// indices in range. Cell data arrays "level" and "diamond_class" (UInt8) are
// written when mesh.level / mesh.diamond_class are non-empty.
// [in] point_values: when not null, one value per vertex, written as the
// point data array "value" (Float32), e.g. the scalar field at the vertices.
// [out] os: receives the file.
// Returns INVALID_ARGUMENT for another dim or inconsistent arrays (nothing
// written), DATA_LOSS when the stream fails.
absl::Status WriteVtu(const SimplexMesh& mesh, std::ostream& os,
                      const std::vector<float>* point_values = nullptr,
                      const VtuOptions& options = {});

// As above for a mesh of real points (a slice, core/surface/axis_slice.h):
// its values, when present, are the point data "value".
absl::Status WriteVtu(const PointMesh& mesh, std::ostream& os, const VtuOptions& options = {});

// A ParaView data collection (.pvd): the files, relative to the .pvd, with
// their time steps.
struct PvdDataSet {
  double time;
  std::string file;
};
void WritePvd(const std::vector<PvdDataSet>& sets, std::ostream& os);

// [in] mesh: dim 2 (cells VTK_QUAD = 9) or 3 (VTK_HEXAHEDRON = 12: the
// linear cells every reader knows, where VTK_PIXEL and VTK_VOXEL are not;
// meshio drops those), cubes in range. Shared corners are written once, on the grid of level
// MaxLevelOf(mesh). Cell data "level" (UInt8).
// [in] point_value: when set, called with each corner's 3 coordinates in
// [0,1] (z = 0 in 2D); the results are the point data array "value"
// (Float32).
// [out] os: receives the file.
// Returns INVALID_ARGUMENT for another dim (nothing written), DATA_LOSS when
// the stream fails.
absl::Status WriteCubesVtu(const CubeMesh& mesh, std::ostream& os,
                           const std::function<double(const double*)>& point_value = {},
                           const VtuOptions& options = {});

}  // namespace diamesh

#endif  // DIAMESH_CORE_IO_VTU_WRITER_H_
