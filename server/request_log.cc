#include "server/request_log.h"

#include <cstdio>
#include <ctime>
#include <mutex>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace diamesh::server {

const char* StatusCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::UNKNOWN: return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS: return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED: return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE: return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED: return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS: return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    default: return "UNKNOWN";
  }
}

namespace {

std::string Now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const int ms = static_cast<int>(
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000);
  std::tm tm;
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return absl::StrFormat("%s.%03dZ", buf, ms);
}

std::mutex& LogMutex() {
  static std::mutex mu;
  return mu;
}

}  // namespace

void RequestLog::Line(const std::string& body) const {
  if (!enabled_) return;
  const std::string line = absl::StrCat(Now(), " ", body, "\n");
  std::lock_guard<std::mutex> lock(LogMutex());
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

void RequestLog::Rpc(std::string_view method, std::string_view mesh, const grpc::Status& status,
                     double ms, std::string_view extra) const {
  std::string body = absl::StrFormat("rpc=%s mesh=%s code=%s ms=%.3f", std::string(method),
                                     mesh.empty() ? "-" : std::string(mesh),
                                     StatusCodeName(status.error_code()), ms);
  if (!extra.empty()) absl::StrAppend(&body, " ", std::string(extra));
  if (!status.ok()) {
    std::string msg = status.error_message();
    for (char& c : msg) {
      if (c == '\n') c = ' ';
    }
    absl::StrAppend(&body, " message=\"", msg, "\"");
  }
  Line(body);
}

void RequestLog::Event(std::string_view name, std::string_view extra) const {
  std::string body = absl::StrCat("event=", std::string(name));
  if (!extra.empty()) absl::StrAppend(&body, " ", std::string(extra));
  Line(body);
}

}  // namespace diamesh::server
