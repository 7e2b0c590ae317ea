// The diamesh subcommands that talk to a diameshd server: create, upload,
// refine, extract, stats, list, delete and health. They share the flags
//   --server HOST:PORT   (default 127.0.0.1:50051)
//   --token-file FILE    a bearer token (surrounding whitespace ignored)
//   --tls-ca FILE        PEM root certificates: use TLS (default plaintext)
//   --timeout SECONDS    the deadline of every call, streams included
//                        (default: 30 s for unary calls, none for streams)
// Exit status: 0 success; 1 the server answered but the outcome is a
// failure (a refine request failed, health not SERVING); 2 bad local input
// (flags, files); 3 an RPC error. Errors print one line on stderr:
//   diamesh: <GRPC_CODE_NAME>: <message>     (an RPC error)
//   diamesh: <message>                       (a local one)
#ifndef DIAMESH_CLI_REMOTE_SERVER_COMMANDS_H_
#define DIAMESH_CLI_REMOTE_SERVER_COMMANDS_H_

#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "cli/commands.h"
#include "client/mesh_client.h"

namespace diamesh::cli {

inline constexpr int kExitRpcError = 3;

inline constexpr std::chrono::seconds kDefaultUnaryTimeout{30};

struct ServerFlags {
  std::string server = "127.0.0.1:50051";
  std::string token_file;
  std::string tls_ca;
  std::optional<double> timeout;  // unset: kDefaultUnaryTimeout, streams none
};

// Adds --server, --token-file, --tls-ca and --timeout to sub.
void AddServerFlags(CLI::App* sub, ServerFlags& flags);
// A client from the flags; errors are local (bad address, token file or
// timeout). fast_reconnect: retry a refused connection within 200 ms, for a
// client that waits for a server to come up.
absl::StatusOr<client::MeshClient> ConnectWithFlags(const ServerFlags& flags,
                                                   bool fast_reconnect = false);

// "diamesh: message" on stderr; returns kExitBadInput.
int ReportLocalError(const absl::Status& status);
// "diamesh: CODE: message" on stderr; returns kExitRpcError.
int ReportRpcError(const absl::Status& status);

// "0.3,0.3,0.3" -> {0.3, 0.3, 0.3}. INVALID_ARGUMENT naming flag otherwise.
absl::StatusOr<std::vector<double>> ParseDoubleList(std::string_view text,
                                                    std::string_view flag);
absl::StatusOr<std::vector<uint32_t>> ParseUintList(std::string_view text,
                                                    std::string_view flag);
// 2d numbers "lo_1,..,lo_d,hi_1,..,hi_d" -> a Box.
absl::StatusOr<client::v1::Box> ParseBox(std::string_view text, std::string_view flag);

// The refine request file: one request per line, fields separated by
// blanks; '#' starts a comment; blank lines are ignored.
//   point X_1 .. X_d level L           refine_point (X in [0,1])
//   diamond C_1 .. C_d                 refine_diamond (grid coordinates)
//   coarsen C_1 .. C_d                 coarsen_diamond
//   box LO_1 .. LO_d HI_1 .. HI_d level L   refine_box
//   error EPS [relative] [box LO_1 .. LO_d HI_1 .. HI_d]   refine_to_error
// Requests get ids 1, 2, ... in file order and all name mesh.
// INVALID_ARGUMENT "SOURCE:LINE: what is wrong" on the first bad line.
absl::StatusOr<std::vector<client::v1::RefineRequest>> ParseRefineRequests(
    std::string_view text, std::string_view source, const std::string& mesh);

Command AddCreateCommand(CLI::App& app);
Command AddUploadCommand(CLI::App& app);
Command AddRefineCommand(CLI::App& app);
Command AddExtractCommand(CLI::App& app);
Command AddStatsCommand(CLI::App& app);
Command AddListCommand(CLI::App& app);
Command AddDeleteCommand(CLI::App& app);
Command AddHealthCommand(CLI::App& app);

// Names for printing: "CUBES", "DIAMONDS"; "DIAMOND", "EXPLICIT", "BOTH".
std::string MeshKindName(client::v1::MeshKind kind);
std::string StorageFormName(client::v1::StorageForm form);
// One line describing a mesh: name, kind, dim, level, storage, version,
// counts.
std::string DescribeMesh(const client::v1::Mesh& mesh);

}  // namespace diamesh::cli

#endif  // DIAMESH_CLI_REMOTE_SERVER_COMMANDS_H_
