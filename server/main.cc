// diameshd: the diamesh mesh service (diamesh.v1.MeshService over gRPC, an
// embedded RocksDB under --data-dir).
//
// Flags:
//   --listen HOST:PORT      default 127.0.0.1:50051 (port 0: any free port;
//                           the chosen address is logged as
//                           "event=listening address=HOST:PORT")
//   --data-dir DIR          default ./data
//   --sync=true|false       fsync the WAL before answering (default true);
//   --no-sync               the same as --sync=false
//   --max-message-bytes N   gRPC receive and send limit (default 64 MiB)
//   --max-cells N           the most simplices a mesh may have (default:
//                           half the memory at 64 B each); requests whose
//                           estimated result is
//                           over it are refused with RESOURCE_EXHAUSTED
//                           before the work (an upload of more than N/d!
//                           cubes, a refine_box whose lower bound passes it)
//   --tls-cert F --tls-key F  PEM files, both or neither (then plaintext)
//   --auth-token-file F     require "authorization: Bearer <token>"
//   --quiet                 no per-RPC log lines
//   --cache-bytes N         the open meshes' memory and the block cache
// Every flag with a hyphen also takes underscores (--data_dir), the older
// spelling. Bad flags or unreadable files: one line on stderr, exit status 2. A
// database that cannot be opened or a port that cannot be bound: exit 1.
// SIGTERM / SIGINT: a dedicated thread (sigwait) shuts the server down with
// a 2 s deadline for calls in flight, then the DB is closed; exit 0.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <signal.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "core/util/machine_memory.h"
#include "diamesh_version.h"
#include "server/auth.h"
#include "server/mesh_service.h"
#include "server/reflection_v1.h"
#include "server/request_log.h"
#include "store/mesh_store.h"

namespace {

int Fail(int code, const std::string& msg) {
  std::fprintf(stderr, "diameshd: %s\n", msg.c_str());
  return code;
}

bool ReadFile(const std::string& path, std::string* out, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    *error = std::strerror(errno);
    return false;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  *out = ss.str();
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  // Block the shutdown signals first, so that every thread (they inherit
  // the mask) leaves them to the one thread that waits for them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  using diamesh::server::MeshServiceImpl;
  using diamesh::server::MeshStore;
  CLI::App app{"diameshd: the diamesh mesh service (gRPC, RocksDB)"};
  std::string listen = "127.0.0.1:50051";
  std::string data_dir = "./data";
  bool sync = true;
  bool no_sync = false;
  int64_t max_message_bytes = int64_t{64} << 20;
  // What fits: the memory this process can have (the cgroup's limit in a
  // container). An upload peaks at 49-59 bytes per tetrahedron
  // (refine_latency_bench), and the budget below leaves half for it.
  const uint64_t memory = std::max<uint64_t>(diamesh::MachineMemoryBytes(), uint64_t{1} << 30);
  uint64_t max_cells = memory / 2 / 64;
  uint64_t cache_bytes = memory / 4;
  std::string tls_cert, tls_key, auth_token_file;
  bool quiet = false;
  app.set_version_flag("--version",
                       std::string("diameshd ") + DIAMESH_VERSION + " (" + DIAMESH_GIT_DESCRIBE + ")");
  app.add_option("--listen", listen, "address to listen on, HOST:PORT")->capture_default_str();
  app.add_option("--data-dir,--data_dir", data_dir, "the RocksDB directory")->capture_default_str();
  app.add_option("--sync", sync, "fsync the WAL before answering (true|false)")->capture_default_str();
  app.add_flag("--no-sync", no_sync, "the same as --sync=false");
  app.add_option("--max-message-bytes,--max_message_bytes", max_message_bytes, "gRPC message size limit")
      ->capture_default_str()
      ->check(CLI::Range(int64_t{4096}, int64_t{INT32_MAX}));
  app.add_option("--max-cells,--max_cells", max_cells,
                 "most simplices a mesh may have (default: half of this machine's memory at 64 bytes "
                 "each); larger requests are refused before the work")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--cache-bytes,--cache_bytes", cache_bytes,
                 "memory for the meshes held open (their structures and fields; the least recently "
                 "used are evicted past it) and RocksDB's block cache (a quarter of it)")
      ->capture_default_str()
      ->check(CLI::Range(uint64_t{1} << 20, uint64_t{1} << 50));
  app.add_option("--tls-cert,--tls_cert", tls_cert, "PEM certificate chain (with --tls-key)");
  app.add_option("--tls-key,--tls_key", tls_key, "PEM private key (with --tls-cert)");
  app.add_option("--auth-token-file,--auth_token_file", auth_token_file, "file holding the bearer token");
  app.add_flag("--quiet", quiet, "no per-RPC log lines");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    std::printf("%s\n", e.what());
    return 0;
  } catch (const CLI::ParseError& e) {
    return Fail(2, absl::StrCat(e.what(), " (see --help)"));
  }
  if (no_sync) sync = false;
  if (tls_cert.empty() != tls_key.empty()) {
    return Fail(2, "--tls-cert and --tls-key go together: give both or neither");
  }
  std::shared_ptr<grpc::ServerCredentials> creds = grpc::InsecureServerCredentials();
  if (!tls_cert.empty()) {
    std::string cert, key, error;
    if (!ReadFile(tls_cert, &cert, &error)) {
      return Fail(2, absl::StrCat("cannot read --tls-cert ", tls_cert, ": ", error));
    }
    if (!ReadFile(tls_key, &key, &error)) {
      return Fail(2, absl::StrCat("cannot read --tls-key ", tls_key, ": ", error));
    }
    if (cert.find("-----BEGIN") == std::string::npos || key.find("-----BEGIN") == std::string::npos) {
      return Fail(2, "--tls-cert and --tls-key must be PEM files");
    }
    grpc::SslServerCredentialsOptions ssl;
    ssl.pem_key_cert_pairs.push_back({key, cert});
    creds = grpc::SslServerCredentials(ssl);
  }
  std::string token;
  if (!auth_token_file.empty()) {
    absl::StatusOr<std::string> t = diamesh::server::ReadTokenFile(auth_token_file);
    if (!t.ok()) return Fail(2, absl::StrCat("--auth-token-file: ", std::string(t.status().message())));
    token = *t;
  }

  diamesh::server::RequestLog log(true);
  MeshStore::Options store_options;
  store_options.block_cache_bytes = cache_bytes / 4;
  // A data directory this start creates is removed again if it cannot
  // serve (the port taken, say): a failed start leaves nothing behind.
  std::error_code exists_error;
  const bool created_dir = !std::filesystem::exists(data_dir, exists_error);
  absl::StatusOr<std::unique_ptr<MeshStore>> store = MeshStore::Open(data_dir, store_options);
  if (!store.ok()) return Fail(1, std::string(store.status().message()));
  MeshServiceImpl::Options options;
  options.limits.max_cells = max_cells;
  options.limits.sync = sync;
  options.limits.max_message_bytes = static_cast<size_t>(max_message_bytes);
  options.cache_bytes = cache_bytes - cache_bytes / 4;
  options.auth_token = token;
  options.log = !quiet;
  absl::StatusOr<std::unique_ptr<MeshServiceImpl>> service = MeshServiceImpl::Create(store->get(), options);
  if (!service.ok()) return Fail(1, absl::StrCat("cannot load the meshes: ", std::string(service.status().message())));

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  int port = 0;
  // No SO_REUSEPORT: a second server on the same port must fail to start
  // ("Address already in use"), not share the port's connections.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.AddListeningPort(listen, creds, &port);
  builder.SetMaxReceiveMessageSize(static_cast<int>(max_message_bytes));
  builder.SetMaxSendMessageSize(static_cast<int>(max_message_bytes));
  builder.RegisterService(service->get());
  // grpc.reflection.v1 too: the plugin above serves only v1alpha.
  builder.SetOption(diamesh::server::ReflectionV1Option());
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server || port == 0) {
    service->reset();
    (*store)->Close().IgnoreError();
    store->reset();
    if (created_dir) {
      std::error_code ec;
      std::filesystem::remove_all(data_dir, ec);
    }
    return Fail(1, absl::StrCat("cannot listen on ", listen, " (bad address, or the port is in use)"));
  }
  grpc::HealthCheckServiceInterface* health = server->GetHealthCheckService();
  if (health) {
    health->SetServingStatus("", true);
    health->SetServingStatus("diamesh.v1.MeshService", true);
  }
  const std::string host = listen.substr(0, listen.rfind(':'));
  log.Event("listening",
            absl::StrCat("address=", host, ":", port, " data_dir=", data_dir, " sync=", sync ? "true" : "false",
                         " compression=", (*store)->compression(), " meshes=", (*service)->num_meshes(),
                         " cache_bytes=", cache_bytes, " max_cells=", max_cells,
                         " tls=", tls_cert.empty() ? "off" : "on", " auth=", token.empty() ? "off" : "on"));

  std::thread waiter([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    log.Event("shutdown", absl::StrCat("signal=", sig == SIGTERM ? "SIGTERM" : "SIGINT"));
    if (health) health->Shutdown();
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  });
  server->Wait();
  waiter.join();
  server.reset();
  service->reset();
  // The memtables to SST files, so that the next start has no write-ahead
  // log to replay (seconds per few hundred MB written since the last
  // flush); after a crash the log is replayed instead.
  if (absl::Status st = (*store)->Flush(); !st.ok()) {
    log.Event("flush_failed", absl::StrCat("message=\"", std::string(st.message()), "\""));
  }
  if (absl::Status st = (*store)->Close(); !st.ok()) {
    return Fail(1, absl::StrCat("closing the database: ", std::string(st.message())));
  }
  log.Event("stopped");
  return 0;
}
