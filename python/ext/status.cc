#include "python/ext/status.h"

#include <string>

namespace diamesh::python {

void RaiseStatus(const absl::Status& st) {
  namespace py = pybind11;
  py::object error = py::module_::import("diamesh.errors")
                         .attr("error_for")(absl::StatusCodeToString(st.code()),
                                            std::string(st.message()));
  PyErr_SetObject(reinterpret_cast<PyObject*>(Py_TYPE(error.ptr())), error.ptr());
  throw py::error_already_set();
}

}  // namespace diamesh::python
