// Flags, errors and parsing shared by the server subcommands.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"
#include "cli/remote/server_commands.h"
#include "fmt/core.h"

namespace diamesh::cli {
namespace {

// gRPC's words for a server that is not there ("failed to connect to all
// addresses; last error: UNKNOWN: ipv4:127.0.0.1:50999: Failed to connect
// to remote host: Connection refused"), said as what they mean; other
// messages as they are.
std::string InWords(const absl::Status& status) {
  std::string message(status.message());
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
  return absl::StrCat("cannot reach diameshd at ", address,
                      reason.empty() ? "" : absl::StrCat(" (", reason, ")"), ": is it running?");
}

int PrintStatus(const absl::Status& status, int exit_code) {
  std::string message = InWords(status);
  for (char& c : message) {
    if (c == '\n') c = ' ';
  }
  fmt::print(stderr, "diamesh: {}: {}\n", absl::StatusCodeToString(status.code()), message);
  return exit_code;
}

absl::string_view AbslView(std::string_view s) { return absl::string_view(s.data(), s.size()); }

}  // namespace

void AddServerFlags(CLI::App* sub, ServerFlags& flags) {
  sub->add_option("--server", flags.server, "the diameshd address HOST:PORT")
      ->capture_default_str();
  sub->add_option("--token-file", flags.token_file,
                  "a file holding the bearer token (sent as 'authorization: Bearer ...')");
  sub->add_option("--tls-ca", flags.tls_ca,
                  "PEM root certificates: connect with TLS (default: plaintext)");
  sub->add_option("--timeout", flags.timeout,
                  "the deadline of each call in seconds (0: none)")
      ->capture_default_str();
}

absl::StatusOr<client::MeshClient> ConnectWithFlags(const ServerFlags& flags) {
  client::ClientOptions options;
  if (!std::isfinite(flags.timeout) || flags.timeout < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("--timeout ", flags.timeout, " is not a number of seconds >= 0"));
  }
  options.deadline = std::chrono::milliseconds(
      static_cast<int64_t>(std::ceil(flags.timeout * 1000.0)));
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
  return client::MeshClient::Connect(flags.server, options);
}

int ReportLocalError(const absl::Status& status) { return PrintStatus(status, kExitBadInput); }

int ReportRpcError(const absl::Status& status) { return PrintStatus(status, kExitRpcError); }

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
