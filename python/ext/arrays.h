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

#include "core/grid/simplex_mesh.h"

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

// The mesh of the Python layer's arrays (copied). [in] vertices (V, d)
// uint32, simplices (S, d+1) int32, level and diamond_class (S,) uint8 or
// empty. Index ranges are the validators' and writers' to check.
inline SimplexMesh MeshFromArrays(int dim, int grid, const CArray<uint32_t>& vertices,
                                  const CArray<int32_t>& simplices, const CArray<uint8_t>& level,
                                  const CArray<uint8_t>& diamond_class) {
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
