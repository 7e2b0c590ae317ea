// diamesh._core: the extension under the Python package (python/diamesh).
// Its functions are the package's private half; diamesh/offline.py and
// diamesh/client.py check the arguments and document the public API.
#include <pybind11/pybind11.h>

#include "diamesh_version.h"

namespace diamesh::python {
void RegisterOffline(pybind11::module_& m);
void RegisterExtract(pybind11::module_& m);
}  // namespace diamesh::python

PYBIND11_MODULE(_core, m) {
  m.doc() = "diamesh's C++ core (private: use the diamesh package)";
  m.attr("__version__") = DIAMESH_VERSION;
  m.attr("git_describe") = DIAMESH_GIT_DESCRIBE;
  diamesh::python::RegisterOffline(m);
  diamesh::python::RegisterExtract(m);
}
