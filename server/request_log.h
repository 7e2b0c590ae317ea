// One line per RPC or event on stderr, written whole (one fwrite under a
// mutex, so lines of concurrent calls never interleave):
//   2024-05-01T12:00:00.123Z rpc=Refine mesh=m code=OK ms=0.42 request_id=7 op=refine_point
//   2024-05-01T12:00:00.123Z event=listening address=127.0.0.1:50051
#ifndef DIAMESH_SERVER_REQUEST_LOG_H_
#define DIAMESH_SERVER_REQUEST_LOG_H_

#include <chrono>
#include <string>
#include <string_view>

#include <grpcpp/support/status.h>

namespace diamesh::server {

// "OK", "INVALID_ARGUMENT", ...
const char* StatusCodeName(grpc::StatusCode code);

class RequestLog {
 public:
  explicit RequestLog(bool enabled = true) : enabled_(enabled) {}
  // rpc=<method> mesh=<mesh> code=<code> ms=<ms> [extra]
  void Rpc(std::string_view method, std::string_view mesh, const grpc::Status& status,
           double ms, std::string_view extra = "") const;
  // event=<name> [extra]
  void Event(std::string_view name, std::string_view extra = "") const;

 private:
  void Line(const std::string& body) const;
  bool enabled_;
};

// Milliseconds since start.
inline double MillisSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace diamesh::server

#endif  // DIAMESH_SERVER_REQUEST_LOG_H_
