// absl::Status to Python exceptions: each status code raises one class of
// diamesh.errors (documented there), carrying the library's message.
#ifndef DIAMESH_PYTHON_EXT_STATUS_H_
#define DIAMESH_PYTHON_EXT_STATUS_H_

#include <pybind11/pybind11.h>

#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace diamesh::python {

// Raises diamesh.errors.error_for(code, message). [in] st not OK.
[[noreturn]] void RaiseStatus(const absl::Status& st);

inline void OkOrRaise(const absl::Status& st) {
  if (!st.ok()) RaiseStatus(st);
}

template <typename T>
T ValueOrRaise(absl::StatusOr<T> v) {
  if (!v.ok()) RaiseStatus(v.status());
  return *std::move(v);
}

}  // namespace diamesh::python

#endif  // DIAMESH_PYTHON_EXT_STATUS_H_
