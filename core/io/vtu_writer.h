// VTK XML UnstructuredGrid (.vtu) output for viewing meshes in ParaView.
//
// Files are version 1.0, header_type UInt64, with every array in one
// appended raw binary block (<AppendedData encoding="raw">, host byte
// order, declared in byte_order). Points are Float64 triples (z = 0 in 2D):
// the grid point c is written as c / 2^K. Connectivity and offsets are Int32
// when they fit, Int64 otherwise; types are UInt8.
#ifndef DIAMESH_CORE_IO_VTU_WRITER_H_
#define DIAMESH_CORE_IO_VTU_WRITER_H_

#include <functional>
#include <ostream>
#include <vector>

#include "absl/status/status.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"

namespace diamesh {

// [in] mesh: dim 2 (cells VTK_TRIANGLE = 5) or 3 (VTK_TETRA = 10); vertex
// indices in range. Cell data arrays "level" and "diamond_class" (UInt8) are
// written when mesh.level / mesh.diamond_class are non-empty.
// [in] point_values: when not null, one value per vertex, written as the
// point data array "value" (Float32), e.g. the scalar field at the vertices.
// [out] os: receives the file.
// Returns INVALID_ARGUMENT for another dim or inconsistent arrays (nothing
// written), DATA_LOSS when the stream fails.
absl::Status WriteVtu(const SimplexMesh& mesh, std::ostream& os,
                      const std::vector<float>* point_values = nullptr);

// [in] mesh: dim 2 (cells VTK_PIXEL = 8) or 3 (VTK_VOXEL = 11), cubes in
// range. Shared corners are written once, on the grid of level
// MaxLevelOf(mesh). Cell data "level" (UInt8).
// [in] point_value: when set, called with each corner's 3 coordinates in
// [0,1] (z = 0 in 2D); the results are the point data array "value"
// (Float32).
// [out] os: receives the file.
// Returns INVALID_ARGUMENT for another dim (nothing written), DATA_LOSS when
// the stream fails.
absl::Status WriteCubesVtu(const CubeMesh& mesh, std::ostream& os,
                           const std::function<double(const double*)>& point_value = {});

}  // namespace diamesh

#endif  // DIAMESH_CORE_IO_VTU_WRITER_H_
