// Client.extract's C++ half: the Python layer runs Extract over grpcio and
// hands each response's serialized bytes to an Assembler, which checks and
// decodes them with the C++ client library (client::MeshAssembler): the
// same checks and the same mesh as diamesh extract.
#include <pybind11/pybind11.h>

#include <string>

#include "client/mesh_client.h"
#include "python/ext/arrays.h"
#include "python/ext/status.h"

namespace diamesh::python {

namespace {

v1::ExtractRequest ParseRequest(const py::bytes& request) {
  v1::ExtractRequest r;
  const std::string_view bytes = request;
  if (!r.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    OkOrRaise(absl::InvalidArgumentError("request: not a serialized ExtractRequest"));
  }
  return r;
}

class Assembler {
 public:
  Assembler(const py::bytes& request, uint64_t hint_simplices)
      : assembler_(ParseRequest(request), client::ExtractSizeHint{hint_simplices}) {}

  static py::bytes RequestFor(const py::bytes& request) {
    return py::bytes(client::MeshAssembler::RequestFor(ParseRequest(request)).SerializeAsString());
  }
  void Add(const py::bytes& message) {
    const std::string_view bytes = message;
    absl::Status st;
    {
      py::gil_scoped_release release;
      st = assembler_.AddSerialized(bytes);
    }
    OkOrRaise(st);
  }
  py::dict Finish() {
    absl::StatusOr<client::ExtractedMesh> got;
    {
      py::gil_scoped_release release;
      got = std::move(assembler_).Finish();
    }
    client::ExtractedMesh m = ValueOrRaise(std::move(got));
    py::dict out = MeshToDict(std::move(m.mesh));
    out["version"] = m.version;
    out["chunks"] = m.chunks;
    const auto nv = static_cast<py::ssize_t>(m.vertex_values.size());
    out["values"] = m.vertex_values.empty()
                        ? py::object(py::none())
                        : py::object(TakeArray<float>(std::move(m.vertex_values), {nv}));
    return out;
  }

 private:
  client::MeshAssembler assembler_;
};

}  // namespace

void RegisterExtract(py::module_& m) {
  py::class_<Assembler>(m, "ExtractAssembler")
      .def(py::init<const py::bytes&, uint64_t>(), py::arg("request"), py::arg("hint_simplices") = 0)
      .def_static("request_for", &Assembler::RequestFor)
      .def("add", &Assembler::Add)
      .def("finish", &Assembler::Finish);
}

}  // namespace diamesh::python
