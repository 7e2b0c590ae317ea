// numpy arrays to and from the library's types. Arrays handed to the
// extension are C-contiguous and of the stated dtype (the Python layer,
// diamesh/offline.py, checks and converts them, with messages naming the
// argument); results take over the library's buffers without a copy.
#ifndef DIAMESH_PYTHON_EXT_ARRAYS_H_
#define DIAMESH_PYTHON_EXT_ARRAYS_H_

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/grid/hypercube.h"
#include "core/grid/simplex_mesh.h"
#include "python/ext/status.h"

namespace diamesh::python {

namespace py = pybind11;

template <typename T>
using CArray = py::array_t<T, py::array::c_style | py::array::forcecast>;

// An array over v's buffer, which it then owns (a capsule frees it).
template <typename Out, typename In>
py::array_t<Out> TakeArray(std::vector<In>&& v, std::vector<py::ssize_t> shape) {
  static_assert(sizeof(Out) == sizeof(In));
  auto* owned = new std::vector<In>(std::move(v));
  py::capsule free(owned, [](void* p) { delete static_cast<std::vector<In>*>(p); });
  return py::array_t<Out>(std::move(shape), reinterpret_cast<const Out*>(owned->data()), free);
}

// A mesh as the dict the Python layer's Mesh is made from: dim, grid,
// vertices (V, d) uint32, simplices (S, d+1) int32, level and
// diamond_class (S,) uint8 or None. Takes over mesh's buffers.
inline py::dict MeshToDict(SimplexMesh&& mesh) {
  const auto d = static_cast<py::ssize_t>(mesh.dim);
  const auto nv = static_cast<py::ssize_t>(mesh.num_vertices());
  const auto ns = static_cast<py::ssize_t>(mesh.num_simplices());
  py::dict out;
  out["dim"] = mesh.dim;
  out["grid"] = mesh.grid;
  out["level"] = mesh.level.size() == static_cast<size_t>(ns)
                     ? py::object(TakeArray<uint8_t>(std::move(mesh.level), {ns}))
                     : py::object(py::none());
  out["diamond_class"] =
      mesh.diamond_class.size() == static_cast<size_t>(ns)
          ? py::object(TakeArray<uint8_t>(std::move(mesh.diamond_class), {ns}))
          : py::object(py::none());
  out["vertices"] = TakeArray<uint32_t>(std::move(mesh.coords), {nv, d});
  out["simplices"] = TakeArray<int32_t>(std::move(mesh.simplices), {ns, d + 1});
  return out;
}

// The mesh of the Python layer's arrays (copied), every entry checked, so
// that no validator, writer or encoder sees an index past the vertices:
// dim in [2, 6], grid in [1, MaxGridLevel(dim)], vertices (V, dim) with
// coordinates <= 2^grid, simplices (S, dim+1) with indices in [0, V),
// level and diamond_class empty or (S,), level < grid, class < dim.
// InvalidArgumentError naming the array and the entry otherwise.
inline SimplexMesh MeshFromArrays(int dim, int grid, const CArray<uint32_t>& vertices,
                                  const CArray<int32_t>& simplices, const CArray<uint8_t>& level,
                                  const CArray<uint8_t>& diamond_class) {
  auto bad = [](auto&&... parts) {
    OkOrRaise(absl::InvalidArgumentError(absl::StrCat("mesh: ", parts...)));
  };
  if (!IsSupportedDim(dim)) bad("dim ", dim, " is outside [", kMinDim, ", ", kMaxDim, "]");
  if (grid < 1 || grid > MaxGridLevel(dim)) {
    bad("grid ", grid, " is outside [1, ", MaxGridLevel(dim), "] for dim ", dim);
  }
  if (vertices.ndim() != 2 || vertices.shape(1) != dim) bad("vertices: expected shape (V, ", dim, ")");
  if (simplices.ndim() != 2 || simplices.shape(1) != dim + 1) {
    bad("simplices: expected shape (S, ", dim + 1, ")");
  }
  const int64_t nv = vertices.shape(0), ns = simplices.shape(0);
  const uint64_t side = uint64_t{1} << grid;
  const uint32_t* c = vertices.data();
  for (int64_t i = 0; i < nv * dim; ++i) {
    if (c[i] > side) bad("vertices[", i / dim, "]: coordinate ", c[i], " is beyond 2^grid = ", side);
  }
  const int32_t* t = simplices.data();
  for (int64_t i = 0; i < ns * (dim + 1); ++i) {
    if (t[i] < 0 || t[i] >= nv) {
      bad("simplices[", i / (dim + 1), "]: vertex index ", t[i], " is outside [0, ", nv, ")");
    }
  }
  for (const auto* labels : {&level, &diamond_class}) {
    const bool is_level = labels == &level;
    if (labels->size() != 0 && labels->size() != ns) {
      bad(is_level ? "level" : "diamond_class", ": ", labels->size(), " entries for ", ns,
          " simplices");
    }
    const int limit = is_level ? grid : dim;
    for (int64_t i = 0; i < labels->size(); ++i) {
      if (labels->data()[i] >= limit) {
        bad(is_level ? "level[" : "diamond_class[", i, "] = ", int{labels->data()[i]},
            " is not below ", limit);
      }
    }
  }
  SimplexMesh m;
  m.dim = dim;
  m.grid = grid;
  m.coords.assign(vertices.data(), vertices.data() + vertices.size());
  m.simplices.resize(simplices.size());
  if (simplices.size()) std::memcpy(m.simplices.data(), simplices.data(), simplices.size() * 4);
  m.level.assign(level.data(), level.data() + level.size());
  m.diamond_class.assign(diamond_class.data(), diamond_class.data() + diamond_class.size());
  return m;
}

}  // namespace diamesh::python

#endif  // DIAMESH_PYTHON_EXT_ARRAYS_H_
