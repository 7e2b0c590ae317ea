// A real diameshd process on a free loopback port, for the service tests
// and service_bench: start it, wait until its health check says SERVING,
// stop or kill it, read its log. No test framework here, so that the
// benchmark can use it too.
#ifndef DIAMESH_TESTS_SERVER_SERVER_PROCESS_H_
#define DIAMESH_TESTS_SERVER_SERVER_PROCESS_H_

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "client/mesh_client.h"

namespace diamesh::testing {

// A port that was free a moment ago on 127.0.0.1.
inline int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  int port = -1;
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0) {
    socklen_t len = sizeof(addr);
    if (getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0) {
      port = ntohs(addr.sin_port);
    }
  }
  close(fd);
  return port;
}

inline std::string MakeTempDir(const std::string& prefix) {
  const char* base = std::getenv("TMPDIR");
  std::string tmpl =
      (std::filesystem::path(base && *base ? base : "/tmp") / (prefix + "_XXXXXX")).string();
  if (mkdtemp(tmpl.data()) == nullptr) return "";
  return tmpl;
}

// One diameshd process. Its stdout and stderr go to LOG (in the data
// directory's parent, so that restarts append to one log).
class ServerProcess {
 public:
  // [in] binary: the diameshd executable to run.
  explicit ServerProcess(std::string binary) : binary_(std::move(binary)) {}
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;
  ~ServerProcess() { Kill(SIGKILL); }

  // Starts diameshd --listen=127.0.0.1:PORT --data-dir=DATA_DIR EXTRA...
  // (port 0: a free one) and waits (bounded: serve_timeout, 10 s unless
  // set) until its health check says SERVING. token: sent with the health
  // checks.
  absl::Status Start(const std::string& data_dir, const std::string& log_path,
                     const std::vector<std::string>& extra = {}, int port = 0,
                     std::optional<std::string> token = std::nullopt) {
    if (pid_ > 0) return absl::FailedPreconditionError("already running");
    log_path_ = log_path;
    // Try a few ports: another process may take the free one meanwhile.
    absl::Status last;
    for (int attempt = 0; attempt < 3; ++attempt) {
      port_ = port ? port : FreePort();
      if (port_ <= 0) return absl::InternalError("no free port");
      std::vector<std::string> args = {binary_, absl::StrCat("--listen=127.0.0.1:", port_),
                                       absl::StrCat("--data-dir=", data_dir)};
      args.insert(args.end(), extra.begin(), extra.end());
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      {
        std::ofstream(log_path_, std::ios::app)
            << "==== starting " << binary_ << " on port " << port_ << "\n";
      }
      const pid_t pid = fork();
      if (pid < 0) return absl::InternalError("fork failed");
      if (pid == 0) {
        // Only async-signal-safe calls until exec.
        prctl(PR_SET_PDEATHSIG, SIGKILL);
        const int fd = open(log_path_.c_str(), O_WRONLY | O_APPEND | O_CREAT, 0644);
        if (fd >= 0) {
          dup2(fd, 1);
          dup2(fd, 2);
        }
        execv(argv[0], argv.data());
        _exit(127);
      }
      pid_ = pid;
      last = WaitServing(token, serve_timeout_);
      if (last.ok()) return last;
      const bool exited = !Running();
      Kill(SIGKILL);
      if (!exited || port) break;  // a hang, or a fixed port: do not retry
      // It exited: maybe the port was taken. Retry only if the log says so.
      if (Log().find("ddress already in use") == std::string::npos) break;
    }
    return absl::UnavailableError(absl::StrCat(last.message(), "\n---- server log:\n", Log()));
  }

  // Polls grpc.health.v1 until SERVING. Each attempt uses a new channel
  // with its own subchannel: a channel that failed to connect (the server
  // not listening yet) may wait seconds before it tries again.
  absl::Status WaitServing(const std::optional<std::string>& token,
                           std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    absl::Status last = absl::DeadlineExceededError("no health check answered");
    while (std::chrono::steady_clock::now() < end) {
      if (!Running()) {
        return absl::UnavailableError(absl::StrCat("diameshd exited (", exit_description_,
                                                   ") before serving"));
      }
      grpc::ChannelArguments args;
      args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
      std::shared_ptr<grpc::ChannelCredentials> creds = grpc::InsecureChannelCredentials();
      if (!tls_ca_.empty()) {
        std::ifstream in(tls_ca_, std::ios::binary);
        std::stringstream pem;
        pem << in.rdbuf();
        grpc::SslCredentialsOptions ssl;
        ssl.pem_root_certs = pem.str();
        creds = grpc::SslCredentials(ssl);
      }
      auto channel = grpc::CreateCustomChannel(address(), creds, args);
      auto stub = grpc::health::v1::Health::NewStub(channel);
      grpc::ClientContext ctx;
      // Not wait_for_ready: a refused connection fails at once, and the
      // next attempt (a new subchannel) comes 20 ms later, not after the
      // channel's reconnect backoff of about a second.
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(1000));
      if (token) ctx.AddMetadata("authorization", "Bearer " + *token);
      grpc::health::v1::HealthCheckRequest req;
      grpc::health::v1::HealthCheckResponse resp;
      const grpc::Status st = stub->Check(&ctx, req, &resp);
      if (st.ok() && resp.status() == grpc::health::v1::HealthCheckResponse::SERVING) {
        return absl::OkStatus();
      }
      last = st.ok() ? absl::UnavailableError(
                           absl::StrCat("health says ", client::ServingStatusName(resp.status())))
                     : client::GrpcToAbsl(st);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return absl::DeadlineExceededError(
        absl::StrCat("diameshd not SERVING within the time limit; last: ", last.ToString()));
  }

  // Whether the process is still alive (reaps it when it has exited).
  bool Running() {
    if (pid_ <= 0) return false;
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == 0) return true;
    if (r == pid_) Reaped(status);
    pid_ = -1;
    return false;
  }

  // Sends sig and waits for the process to end (SIGTERM: up to 10 s, then
  // SIGKILL). Returns the wait status, or -1 if it was not running.
  int Kill(int sig) {
    if (pid_ <= 0) return -1;
    kill(pid_, sig);
    int status = 0;
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (true) {
      const pid_t r = waitpid(pid_, &status, sig == SIGKILL ? 0 : WNOHANG);
      if (r == pid_ || r < 0) break;
      if (std::chrono::steady_clock::now() > end) {
        kill(pid_, SIGKILL);
        waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    Reaped(status);
    pid_ = -1;
    return status;
  }

  // How long Start waits for SERVING (a server loading big meshes needs
  // more than the default).
  void set_serve_timeout(std::chrono::milliseconds t) { serve_timeout_ = t; }

  // utime + stime of the running process, in seconds (0 if unknown).
  double CpuSeconds() const {
    std::ifstream in(absl::StrCat("/proc/", pid_, "/stat"));
    std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t close_paren = s.rfind(')');
    if (close_paren == std::string::npos) return 0;
    std::istringstream fields(s.substr(close_paren + 2));
    std::string f;
    unsigned long long ut = 0, st = 0;
    for (int i = 3; i <= 15 && fields >> f; ++i) {
      if (i == 14) ut = std::stoull(f);
      if (i == 15) st = std::stoull(f);
    }
    return static_cast<double>(ut + st) / static_cast<double>(sysconf(_SC_CLK_TCK));
  }

  // PEM root certificates for a server started with --tls-cert: the
  // health checks and Client() then use TLS.
  void set_tls_ca(std::string path) { tls_ca_ = std::move(path); }

  pid_t pid() const { return pid_; }
  int port() const { return port_; }
  std::string address() const { return absl::StrCat("127.0.0.1:", port_); }
  const std::string& exit_description() const { return exit_description_; }

  absl::StatusOr<client::MeshClient> Client(std::optional<std::string> token = std::nullopt,
                                    std::chrono::milliseconds deadline =
                                        std::chrono::seconds(60)) const {
    client::ClientOptions o;
    o.auth_token = std::move(token);
    o.deadline = deadline;
    o.stream_deadline = deadline;
    o.max_reconnect_backoff_ms = 200;
    o.tls_root_cert_file = tls_ca_;
    return client::MeshClient::Connect(address(), o);
  }

  std::string Log() const {
    std::ifstream in(log_path_, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    std::string text = s.str();
    constexpr size_t kTail = 6000;
    if (text.size() > kTail) text = "..." + text.substr(text.size() - kTail);
    return text;
  }

 private:
  void Reaped(int status) {
    if (WIFEXITED(status)) {
      exit_description_ = absl::StrCat("exit status ", WEXITSTATUS(status));
    } else if (WIFSIGNALED(status)) {
      exit_description_ = absl::StrCat("signal ", WTERMSIG(status));
    }
  }

  std::string binary_;
  std::chrono::milliseconds serve_timeout_ = std::chrono::seconds(10);
  pid_t pid_ = -1;
  int port_ = 0;
  std::string log_path_;
  std::string exit_description_;
  std::string tls_ca_;
};

}  // namespace diamesh::testing

#endif  // DIAMESH_TESTS_SERVER_SERVER_PROCESS_H_
