// Shared by the service tests: a real diameshd process (DIAMESHD) on a free
// loopback port with its own data directory, plus canonical simplex sets and
// offline models (cubes and diamond hierarchies) to compare the server with.
#ifndef DIAMESH_TESTS_SERVICE_FIXTURE_H_
#define DIAMESH_TESTS_SERVICE_FIXTURE_H_

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "client/mesh_client.h"
#include "core/balance.h"
#include "core/cube_mesh.h"
#include "core/diamond.h"
#include "core/diamond_encoding.h"
#include "core/diamond_hierarchy.h"
#include "core/simplex_mesh.h"
#include "core/sort_prefix.h"
#include "core/triangulate.h"
#include "core/validate.h"

#ifndef DIAMESHD
#error "DIAMESHD must name the diameshd binary"
#endif

// ASSERT that a StatusOr is OK and move its value into lhs.
#define DM_CONCAT_INNER_(a, b) a##b
#define DM_CONCAT_(a, b) DM_CONCAT_INNER_(a, b)
#define ASSERT_OK_AND_ASSIGN(lhs, expr) \
  ASSERT_OK_AND_ASSIGN_IMPL_(DM_CONCAT_(status_or_, __LINE__), lhs, expr)
#define ASSERT_OK_AND_ASSIGN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                               \
  ASSERT_TRUE(tmp.ok()) << tmp.status();           \
  lhs = std::move(*tmp)
#define ASSERT_OK(expr)                   \
  do {                                    \
    const absl::Status st_ = (expr);      \
    ASSERT_TRUE(st_.ok()) << st_;         \
  } while (0)
#define EXPECT_OK(expr)                   \
  do {                                    \
    const absl::Status st_ = (expr);      \
    EXPECT_TRUE(st_.ok()) << st_;         \
  } while (0)
// The status (of a Status or a StatusOr) has the code; streams a message.
#define EXPECT_CODE(expr, code_name)                                        \
  EXPECT_PRED_FORMAT2(::diamesh::testing::HasCode, ::diamesh::testing::StatusOf(expr), \
                      absl::StatusCode::code_name)

namespace diamesh::testing {

inline absl::Status StatusOf(const absl::Status& s) { return s; }
template <typename T>
absl::Status StatusOf(const absl::StatusOr<T>& s) {
  return s.status();
}
inline ::testing::AssertionResult HasCode(const char* expr, const char*,
                                          const absl::Status& st, absl::StatusCode code) {
  if (st.code() == code) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << expr << " is " << st << "; expected "
                                       << absl::StatusCodeToString(code);
}

namespace v1 = ::diamesh::v1;
using client::MeshClient;
using client::RequestStatusToAbsl;
using HealthStatus = grpc::health::v1::HealthCheckResponse::ServingStatus;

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
  ServerProcess() = default;
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;
  ~ServerProcess() { Kill(SIGKILL); }

  // Starts diameshd --listen=127.0.0.1:PORT --data_dir=DATA_DIR EXTRA...
  // (port 0: a free one) and waits (bounded, 10 s) until its health check
  // says SERVING. token: sent with the health checks.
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
      std::vector<std::string> args = {DIAMESHD, absl::StrCat("--listen=127.0.0.1:", port_),
                                       absl::StrCat("--data_dir=", data_dir)};
      args.insert(args.end(), extra.begin(), extra.end());
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      {
        std::ofstream(log_path_, std::ios::app)
            << "==== starting " << DIAMESHD << " on port " << port_ << "\n";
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
      last = WaitServing(token, std::chrono::seconds(10));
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
      ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(1000));
      ctx.set_wait_for_ready(true);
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
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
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

  // PEM root certificates for a server started with --tls_cert: the
  // health checks and Client() then use TLS.
  void set_tls_ca(std::string path) { tls_ca_ = std::move(path); }

  pid_t pid() const { return pid_; }
  int port() const { return port_; }
  std::string address() const { return absl::StrCat("127.0.0.1:", port_); }
  const std::string& exit_description() const { return exit_description_; }

  absl::StatusOr<MeshClient> Client(std::optional<std::string> token = std::nullopt,
                                    std::chrono::milliseconds deadline =
                                        std::chrono::seconds(60)) const {
    client::ClientOptions o;
    o.auth_token = std::move(token);
    o.deadline = deadline;
    o.max_reconnect_backoff_ms = 200;
    o.tls_root_cert_file = tls_ca_;
    return MeshClient::Connect(address(), o);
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

  pid_t pid_ = -1;
  int port_ = 0;
  std::string log_path_;
  std::string exit_description_;
  std::string tls_ca_;
};

// ------------------------------------------------------------ simplex sets

// A simplex as its sorted packed vertices; a mesh as the sorted simplices.
using SimplexKey = std::array<uint64_t, kMaxDim + 1>;
using SimplexSet = std::vector<SimplexKey>;

inline SimplexKey KeyOf(int d, const Point* pts) {
  SimplexKey k{};
  for (int j = 0; j <= d; ++j) k[j] = PackPoint(d, pts[j]);
  SortPrefix(k, d + 1);
  return k;
}

inline SimplexSet SetOf(const SimplexMesh& m) {
  SimplexSet s;
  s.reserve(m.num_simplices());
  Point pts[kMaxDim + 1];
  for (size_t t = 0; t < m.num_simplices(); ++t) {
    for (int j = 0; j <= m.dim; ++j) pts[j] = m.vertex(m.simplex(t)[j]);
    s.push_back(KeyOf(m.dim, pts));
  }
  std::sort(s.begin(), s.end());
  return s;
}

// The simplices of a wire message, as keys (unsorted, in wire order).
inline std::vector<SimplexKey> KeysOf(const v1::Simplices& w) {
  std::vector<SimplexKey> out;
  const int d = w.dim();
  if (d == 0) return out;
  const int per = (d + 1) * d;
  Point pts[kMaxDim + 1];
  for (int t = 0; t + per <= w.coords_size(); t += per) {
    for (int j = 0; j <= d; ++j) {
      pts[j] = Point{};
      for (int k = 0; k < d; ++k) pts[j][k] = w.coords(t + j * d + k);
    }
    out.push_back(KeyOf(d, pts));
  }
  return out;
}

inline size_t WireCount(const v1::Simplices& w) {
  const int per = (w.dim() + 1) * w.dim();
  return per ? w.coords_size() / per : 0;
}

inline bool HasDuplicates(const SimplexSet& s) {
  return std::adjacent_find(s.begin(), s.end()) != s.end();
}

// set := set - removed + added. An error if a removed simplex is not in the
// set or an added one already is (the response does not describe a change
// of this state).
inline absl::Status ApplyDelta(SimplexSet& set, const v1::RefineResponse& r) {
  std::vector<SimplexKey> removed = KeysOf(r.removed());
  std::vector<SimplexKey> added = KeysOf(r.added());
  std::sort(removed.begin(), removed.end());
  std::sort(added.begin(), added.end());
  SimplexSet rest;
  rest.reserve(set.size());
  std::set_difference(set.begin(), set.end(), removed.begin(), removed.end(),
                      std::back_inserter(rest));
  if (rest.size() + removed.size() != set.size()) {
    return absl::InternalError(absl::StrCat("request ", r.request_id(), " (version ",
                                            r.version(), ") removes ", removed.size(),
                                            " simplices of which ",
                                            removed.size() - (set.size() - rest.size()),
                                            " are not in the mesh"));
  }
  SimplexSet out;
  out.reserve(rest.size() + added.size());
  std::merge(rest.begin(), rest.end(), added.begin(), added.end(), std::back_inserter(out));
  if (HasDuplicates(out)) {
    return absl::InternalError(absl::StrCat("request ", r.request_id(), " (version ",
                                            r.version(),
                                            ") adds a simplex that is already in the mesh"));
  }
  set = std::move(out);
  return absl::OkStatus();
}

// A mesh from canonical keys (for CheckConforming etc.).
inline SimplexMesh MeshOfSet(int d, int grid, const SimplexSet& s) {
  std::vector<uint64_t> expanded;
  expanded.reserve(s.size() * (d + 1));
  for (const SimplexKey& k : s) expanded.insert(expanded.end(), k.begin(), k.begin() + d + 1);
  return IndexExpanded(d, grid, expanded);
}

// -------------------------------------------------------------- requests

inline v1::RefineRequest PointRequest(const std::string& name, const std::vector<double>& x,
                                      int level, uint64_t id = 0) {
  v1::RefineRequest r;
  r.set_name(name);
  r.set_request_id(id);
  for (double v : x) r.mutable_refine_point()->add_point(v);
  r.mutable_refine_point()->set_level(level);
  return r;
}

inline v1::RefineRequest DiamondRequest(const std::string& name, int d, const Point& c,
                                        bool coarsen = false, uint64_t id = 0) {
  v1::RefineRequest r;
  r.set_name(name);
  r.set_request_id(id);
  v1::DiamondRef* ref = coarsen ? r.mutable_coarsen_diamond() : r.mutable_refine_diamond();
  for (int k = 0; k < d; ++k) ref->add_centre(c[k]);
  return r;
}

inline v1::RefineRequest BoxRequest(const std::string& name, const std::vector<double>& lo,
                                    const std::vector<double>& hi, int level, uint64_t id = 0) {
  v1::RefineRequest r;
  r.set_name(name);
  r.set_request_id(id);
  v1::Box* b = r.mutable_refine_box()->mutable_box();
  for (double v : lo) b->add_lo(v);
  for (double v : hi) b->add_hi(v);
  r.mutable_refine_box()->set_level(level);
  return r;
}

// --------------------------------------------------------- offline models

// A CUBES mesh offline: the cubes, refined as the contract says and then
// edge-balanced (the coarsest balanced refinement, core/balance.h).
class CubeModel {
 public:
  CubeModel(int d, int max_level) : max_level_(max_level) {
    cubes_.dim = d;
    cubes_.cubes.push_back(Cube{});
  }
  // Replaces the cubes by Balance(c) (as UploadCubes does).
  void Upload(const CubeMesh& c) { cubes_ = Balance(c, Connectivity::kEdge); }

  int dim() const { return cubes_.dim; }
  const CubeMesh& cubes() const { return cubes_; }

  // The leaf holding the point (a point not on a cube face of level <=
  // max_level: no ties).
  size_t LeafAt(const std::vector<double>& x) const {
    const int d = cubes_.dim;
    Point cell{};
    const double side = std::ldexp(1.0, max_level_);
    for (int k = 0; k < d; ++k) {
      cell[k] = static_cast<uint32_t>(
          std::clamp(std::floor(x[k] * side), 0.0, side - 1.0));
    }
    for (size_t i = 0; i < cubes_.cubes.size(); ++i) {
      const Cube& c = cubes_.cubes[i];
      bool in = true;
      for (int k = 0; k < d && in; ++k) in = (cell[k] >> (max_level_ - c.level)) == c.pos[k];
      if (in) return i;
    }
    return SIZE_MAX;
  }
  int LevelAt(const std::vector<double>& x) const { return cubes_.cubes[LeafAt(x)].level; }

  // refine_point: split the leaf holding x until it reaches level.
  void RefinePoint(const std::vector<double>& x, int level) {
    while (true) {
      const size_t i = LeafAt(x);
      if (cubes_.cubes[i].level >= level) break;
      Split(i);
    }
    cubes_ = Balance(cubes_, Connectivity::kEdge);
  }
  // refine_box: split every leaf that meets the closed box until each has
  // at least level (bounds off every dyadic face: no ties).
  void RefineBox(const std::vector<double>& lo, const std::vector<double>& hi, int level) {
    const int d = cubes_.dim;
    bool again = true;
    while (again) {
      again = false;
      std::vector<Cube> next;
      next.reserve(cubes_.cubes.size());
      for (const Cube& c : cubes_.cubes) {
        bool meets = c.level < level;
        const double s = std::ldexp(1.0, -c.level);
        for (int k = 0; k < d && meets; ++k) {
          meets = c.pos[k] * s <= hi[k] && (c.pos[k] + 1) * s >= lo[k];
        }
        if (!meets) {
          next.push_back(c);
          continue;
        }
        for (unsigned j = 0; j < (1u << d); ++j) next.push_back(ChildCube(d, c, j));
        again = true;
      }
      cubes_.cubes = std::move(next);
    }
    cubes_ = Balance(cubes_, Connectivity::kEdge);
  }

  // The triangulation the server should serve, on grid max_level + 1.
  SimplexSet Expected() const {
    TriangulateOptions o;
    o.grid = max_level_ + 1;
    absl::StatusOr<SimplexMesh> m = Triangulate(cubes_, o);
    if (!m.ok()) return {};
    return SetOf(*m);
  }

 private:
  void Split(size_t i) {
    const Cube c = cubes_.cubes[i];
    cubes_.cubes.erase(cubes_.cubes.begin() + i);
    for (unsigned j = 0; j < (1u << cubes_.dim); ++j) {
      cubes_.cubes.push_back(ChildCube(cubes_.dim, c, j));
    }
  }

  int max_level_;
  CubeMesh cubes_;
};

// The diamond mesh of a hierarchy, as the server should serve it.
inline SimplexSet ExpectedDiamonds(const DiamondHierarchy& h) {
  return SetOf(DecodeToMesh(h.Encode()));
}

// A random diamond centre of the grid that can be refined (not a domain
// corner, not at the finest scale and class), drawn with rng().
template <typename Rng>
Point RandomRefinableCentre(int d, int grid, Rng& rng, int max_depth_scale = 0) {
  const uint32_t side = uint32_t{1} << grid;
  while (true) {
    Point c{};
    for (int k = 0; k < d; ++k) {
      c[k] = static_cast<uint32_t>(rng() % (side + 1));
      // Coarser centres when asked: clear the low bits.
      c[k] &= ~((uint32_t{1} << max_depth_scale) - 1);
    }
    std::optional<Diamond> dm = Diamond::FromCentre(d, grid, c);
    if (!dm) continue;
    if (dm->scale() == 0 && dm->cls() == d - 1) continue;
    return c;
  }
}

}  // namespace diamesh::testing

#endif  // DIAMESH_TESTS_SERVICE_FIXTURE_H_
