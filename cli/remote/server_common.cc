// Flags, errors and parsing shared by the server subcommands.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"
#include "cli/file_io.h"
#include "cli/progress.h"
#include "cli/remote/server_commands.h"
#include "fmt/core.h"
#include "grpc/support/log.h"

namespace diamesh::cli {
namespace {

// gRPC's words for a server that is not there ("failed to connect to all
// addresses; last error: UNKNOWN: ipv4:127.0.0.1:50999: Failed to connect
// to remote host: Connection refused"), said as what they mean; other
// messages as they are.
std::string InWords(const absl::Status& status) {
  std::string message(status.message());
  if (status.code() == absl::StatusCode::kDeadlineExceeded && message == "Deadline Exceeded") {
    return "no answer within the deadline (--timeout): is the address a diameshd, and is it "
           "overloaded?";
  }
  if (status.code() != absl::StatusCode::kUnavailable ||
      message.find("failed to connect to all addresses") == std::string::npos) {
    return message;
  }
  std::string address = "the server", reason;
  for (const char* family : {"ipv4:", "ipv6:", "unix:"}) {
    const size_t at = message.find(family);
    if (at == std::string::npos) continue;
    const size_t begin = at + std::strlen(family);
    const size_t end = message.find(": ", begin);
    address = message.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
    // gRPC escapes an IPv6 address's brackets.
    address = absl::StrReplaceAll(address, {{"%5B", "["}, {"%5D", "]"}});
    break;
  }
  const size_t last = message.rfind(": ");
  if (last != std::string::npos) reason = absl::AsciiStrToLower(message.substr(last + 2));
  // A TLS client's handshake with a plaintext server: OpenSSL's words.
  if (reason.find("wrong version number") != std::string::npos) {
    return absl::StrCat("diameshd at ", address,
                        " does not speak TLS: connect without --tls-ca, or start diameshd with "
                        "--tls-cert and --tls-key");
  }
  // A plaintext client's bytes make a TLS server close the connection.
  if (reason == "socket closed" || reason.find("connection reset") != std::string::npos) {
    return absl::StrCat("diameshd at ", address, " closed the connection (", reason,
                        "): if it serves TLS, connect with --tls-ca FILE");
  }
  return absl::StrCat("cannot reach diameshd at ", address,
                      reason.empty() ? "" : absl::StrCat(" (", reason, ")"), ": is it running?");
}

// gRPC's own log lines (handshake failures, ...) would repeat, in its
// words, what the one-line error says; GRPC_VERBOSITY set keeps them.
void DropGrpcLog(gpr_log_func_args*) {}

absl::string_view AbslView(std::string_view s) { return absl::string_view(s.data(), s.size()); }

// One line on stderr: "diamesh: [CODE: ]message".
int PrintStatus(const absl::Status& status, bool with_code, int exit_code) {
  ClearProgressLine();
  std::string message = InWords(status);
  for (char& c : message) {
    if (c == '\n') c = ' ';
  }
  if (with_code) {
    fmt::print(stderr, "diamesh: {}: {}\n", absl::StatusCodeToString(status.code()), message);
  } else {
    fmt::print(stderr, "diamesh: {}\n", message);
  }
  return exit_code;
}

// OK when target is HOST:PORT ([V6]:PORT) with a port in [1, 65535], or
// a gRPC target URI with a scheme (dns:, ipv4:, ipv6:, unix:, ...).
absl::Status CheckServerAddress(std::string_view target) {
  for (std::string_view scheme : {"dns:", "ipv4:", "ipv6:", "unix:", "unix-abstract:", "vsock:"}) {
    if (target.substr(0, scheme.size()) == scheme) return absl::OkStatus();
  }
  const size_t colon = target.rfind(':');
  std::string_view host = colon == std::string_view::npos ? target : target.substr(0, colon);
  const std::string_view port =
      colon == std::string_view::npos ? std::string_view() : target.substr(colon + 1);
  uint32_t p = 0;
  const bool v6 = host.size() >= 2 && host.front() == '[' && host.back() == ']';
  const bool bare_v6 = !v6 && host.find(':') != std::string_view::npos;
  if (host.empty() || bare_v6 || !absl::SimpleAtoi(AbslView(port), &p) || p == 0 || p > 65535 ||
      port.find_first_not_of("0123456789") != std::string_view::npos) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--server '", AbslView(target),
        "': expected HOST:PORT with a port in [1, 65535] (for example 127.0.0.1:50051 or "
        "[::1]:50051), or a gRPC target such as unix:/run/diameshd.sock"));
  }
  return absl::OkStatus();
}

}  // namespace

void AddServerFlags(CLI::App* sub, ServerFlags& flags) {
  sub->add_option("--server", flags.server, "the diameshd address HOST:PORT")
      ->capture_default_str();
  sub->add_option("--token-file", flags.token_file,
                  "a file holding the bearer token (sent as 'authorization: Bearer ...')");
  sub->add_option("--tls-ca", flags.tls_ca,
                  "PEM root certificates: connect with TLS (default: plaintext)");
  sub->add_option("--timeout", flags.timeout,
                  "the deadline of every call, streams included, in seconds (0: none); "
                  "default: 30 s for single calls, none for streams");
}

absl::StatusOr<client::MeshClient> ConnectWithFlags(const ServerFlags& flags,
                                                   bool fast_reconnect) {
  if (std::getenv("GRPC_VERBOSITY") == nullptr) gpr_set_log_function(DropGrpcLog);
  client::ClientOptions options;
  if (absl::Status st = CheckServerAddress(flags.server); !st.ok()) return st;
  if (absl::Status st = RefuseStdio("--token-file", flags.token_file); !st.ok()) return st;
  if (absl::Status st = RefuseStdio("--tls-ca", flags.tls_ca); !st.ok()) return st;
  if (!flags.timeout) {
    options.deadline = kDefaultUnaryTimeout;
  } else {
    if (!std::isfinite(*flags.timeout) || *flags.timeout < 0 || *flags.timeout > 1e9) {
      return absl::InvalidArgumentError(absl::StrCat(
          "--timeout ", *flags.timeout, " is not a number of seconds in [0, 1e9]"));
    }
    options.deadline = std::chrono::milliseconds(
        static_cast<int64_t>(std::ceil(*flags.timeout * 1000.0)));
    options.stream_deadline = options.deadline;
  }
  if (!flags.token_file.empty()) {
    errno = 0;
    std::ifstream in(flags.token_file, std::ios::binary);
    if (!in) {
      const int err = errno;
      return absl::NotFoundError(absl::StrCat("cannot open '", flags.token_file,
                                              "': ", err ? std::strerror(err) : "unknown error"));
    }
    std::string token((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    token = std::string(absl::StripAsciiWhitespace(token));
    if (token.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--token-file '", flags.token_file, "' holds no token"));
    }
    options.auth_token = token;
  }
  options.tls_root_cert_file = flags.tls_ca;
  // gRPC's backoff after a refused connection starts at 1 s.
  if (fast_reconnect) options.max_reconnect_backoff_ms = 200;
  return client::MeshClient::Connect(flags.server, options);
}

int ReportLocalError(const absl::Status& status) {
  return PrintStatus(status, /*with_code=*/false, kExitBadInput);
}

int ReportRpcError(const absl::Status& status) {
  return PrintStatus(status, /*with_code=*/true, kExitRpcError);
}

absl::StatusOr<std::vector<double>> ParseDoubleList(std::string_view text,
                                                    std::string_view flag) {
  std::vector<double> out;
  for (absl::string_view part : absl::StrSplit(AbslView(text), ',')) {
    double v;
    if (!absl::SimpleAtod(part, &v) || !std::isfinite(v)) {
      return absl::InvalidArgumentError(absl::StrCat(
          AbslView(flag), " '", AbslView(text), "': '", part, "' is not a number"));
    }
    out.push_back(v);
  }
  return out;
}

absl::StatusOr<std::vector<uint32_t>> ParseUintList(std::string_view text,
                                                    std::string_view flag) {
  std::vector<uint32_t> out;
  for (absl::string_view part : absl::StrSplit(AbslView(text), ',')) {
    uint32_t v;
    if (!absl::SimpleAtoi(part, &v)) {
      return absl::InvalidArgumentError(
          absl::StrCat(AbslView(flag), " '", AbslView(text), "': '", part,
                       "' is not an integer in [0, 2^32)"));
    }
    out.push_back(v);
  }
  return out;
}

absl::StatusOr<client::v1::Box> ParseBox(std::string_view text, std::string_view flag) {
  absl::StatusOr<std::vector<double>> v = ParseDoubleList(text, flag);
  if (!v.ok()) return v.status();
  if (v->size() % 2 != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(AbslView(flag), " '", AbslView(text), "': ", v->size(),
                     " numbers; expected lo_1,..,lo_d,hi_1,..,hi_d (2d numbers)"));
  }
  client::v1::Box box;
  const size_t d = v->size() / 2;
  for (size_t k = 0; k < d; ++k) {
    box.add_lo((*v)[k]);
    box.add_hi((*v)[d + k]);
  }
  return box;
}

std::string MeshKindName(client::v1::MeshKind kind) {
  switch (kind) {
    case client::v1::MESH_KIND_CUBES:
      return "CUBES";
    case client::v1::MESH_KIND_DIAMONDS:
      return "DIAMONDS";
    default:
      return absl::StrCat("KIND_", static_cast<int>(kind));
  }
}

std::string StorageFormName(client::v1::StorageForm form) {
  switch (form) {
    case client::v1::STORAGE_FORM_UNSPECIFIED:
    case client::v1::STORAGE_FORM_DIAMOND:
      return "DIAMOND";
    case client::v1::STORAGE_FORM_EXPLICIT:
      return "EXPLICIT";
    case client::v1::STORAGE_FORM_BOTH:
      return "BOTH";
    default:
      return absl::StrCat("STORAGE_", static_cast<int>(form));
  }
}

std::string DescribeMesh(const client::v1::Mesh& m) {
  std::string field = "none";
  if (m.field().has_synthetic()) {
    field = m.field().synthetic().kind();
  } else if (m.field().has_uploaded()) {
    field = m.has_field_samples() ? "uploaded" : "uploaded (no samples yet)";
  }
  const client::v1::MeshCounts& c = m.counts();
  std::string counts = absl::StrCat(c.simplices(), " simplices, ", c.vertices(), " vertices, ",
                                    c.diamonds(), " diamonds");
  if (m.kind() == client::v1::MESH_KIND_CUBES) absl::StrAppend(&counts, ", ", c.cubes(), " cubes");
  if (m.kind() == client::v1::MESH_KIND_DIAMONDS) {
    absl::StrAppend(&counts, ", ", c.refined_diamonds(), " refined diamonds");
  }
  return absl::StrCat(m.name(), ": ", MeshKindName(m.kind()), " dim ", m.dim(), " max level ",
                      m.max_level(), " grid ", m.grid(), ", storage ",
                      StorageFormName(m.storage()), ", field ", field, ", version ",
                      m.version(), ", ", counts);
}

}  // namespace diamesh::cli
