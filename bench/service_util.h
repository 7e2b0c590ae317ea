// Helpers of the benchmarks that run the diameshd next to them: start and
// stop it, connect, time single Refine requests, pick refinement targets,
// quantiles, and the server's memory from /proc.
#ifndef DIAMESH_BENCH_SERVICE_UTIL_H_
#define DIAMESH_BENCH_SERVICE_UTIL_H_

#include <errno.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "bench/bench_util.h"
#include "client/mesh_client.h"
#include "core/grid/cube_mesh.h"
#include "tests/server/server_process.h"

namespace diamesh::bench {

// "PROGRAM: what" on stderr, exit status 2.
[[noreturn]] inline void Die(const std::string& what) {
  std::fprintf(stderr, "%s: %s\n", program_invocation_short_name, what.c_str());
  std::exit(2);
}

template <typename T>
T Must(absl::StatusOr<T> v, const std::string& what) {
  if (!v.ok()) Die(absl::StrCat(what, ": ", v.status().ToString()));
  return *std::move(v);
}

inline void Must(const absl::Status& st, const std::string& what) {
  if (!st.ok()) Die(absl::StrCat(what, ": ", st.ToString()));
}

// The directory of this executable (diameshd is built next to it).
inline std::string SelfDir() {
  return std::filesystem::read_symlink("/proc/self/exe").parent_path().string();
}

using Server = testing::ServerProcess;

// The diameshd next to this binary, on a free loopback port, serving, with
// the flags (e.g. "--sync=true", "--quiet"). Stop it with StopServer before
// a restart on the same data: its destructor kills it.
inline std::unique_ptr<Server> StartServer(const std::string& data_dir,
                                           const std::string& log_path,
                                           const std::vector<std::string>& flags) {
  const std::string binary = SelfDir() + "/diameshd";
  if (!std::filesystem::exists(binary)) Die(binary + " not found (build the diameshd target)");
  auto server = std::make_unique<Server>(binary);
  server->set_serve_timeout(std::chrono::seconds(60));  // a big mesh may load first
  Must(server->Start(data_dir, log_path, flags), "start diameshd");
  return server;
}

// A clean shutdown (SIGTERM: diameshd flushes its memtables, then closes
// the database), waiting up to `patience` before SIGKILL: ServerProcess's
// Kill(SIGTERM) gives a server 10 s, less than a flush after a big upload
// may take. Returns the seconds it took.
inline double StopServer(Server& server, std::chrono::seconds patience = std::chrono::seconds(300)) {
  const auto t0 = Clock::now();
  if (server.pid() <= 0) return 0;
  kill(server.pid(), SIGTERM);
  while (server.Running() && Clock::now() - t0 < patience) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (server.Running()) {
    std::fprintf(stderr, "diameshd did not stop within %lld s of SIGTERM: killed\n",
                 static_cast<long long>(patience.count()));
    server.Kill(SIGKILL);
  }
  return SecondsSince(t0);
}

// Waits until the server has used less than `fraction` of a CPU over
// `window` (e.g. RocksDB's background flushes and compactions are done),
// for at most `limit`. Returns the seconds waited.
inline double WaitServerIdle(const Server& server, double fraction = 0.05,
                             std::chrono::milliseconds window = std::chrono::seconds(1),
                             std::chrono::seconds limit = std::chrono::seconds(300)) {
  const auto t0 = Clock::now();
  const double w = std::chrono::duration<double>(window).count();
  while (Clock::now() - t0 < limit) {
    const double c0 = server.CpuSeconds();
    std::this_thread::sleep_for(window);
    if (server.CpuSeconds() - c0 < fraction * w) break;
  }
  return SecondsSince(t0);
}

inline client::MeshClient Connect(const Server& s,
                                  std::chrono::milliseconds deadline = std::chrono::minutes(10)) {
  client::ClientOptions o;
  o.deadline = deadline;
  o.stream_deadline = deadline;
  return Must(client::MeshClient::Connect(s.address(), o), "connect");
}

inline double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

// The q-quantile (nearest rank); 0 for no values.
inline double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(std::ceil(q * v.size()));
  return v[std::min(v.size() - 1, i == 0 ? 0 : i - 1)];
}

inline double Max(const std::vector<double>& v) {
  return v.empty() ? 0 : *std::max_element(v.begin(), v.end());
}

// Latencies of Refine requests: those that changed the mesh, and how many
// changed nothing (their cell was refined meanwhile by an earlier
// request's closure), which are left out.
struct RefineRound {
  std::vector<double> ms;
  uint64_t noops = 0;
  void Add(double latency_ms, bool changed) {
    if (changed) {
      ms.push_back(latency_ms);
    } else {
      ++noops;
    }
  }
};

// Single Refine requests on one stream, one in flight: Time sends one and
// waits for its answer. A request changed its mesh when the answer's
// version is past the last one seen for that mesh (first from GetMesh,
// which does not open a mesh that is not open yet, so that the first
// timed request on a restarted server is the one that loads it).
class RefineTimer {
 public:
  explicit RefineTimer(const client::MeshClient& c) : c_(c), stream_(c.Refine()) {}
  RefineTimer(const RefineTimer&) = delete;
  RefineTimer& operator=(const RefineTimer&) = delete;
  ~RefineTimer() { Finish(); }

  // The latency in ms from Send to Read; sets *changed. Exits on an error
  // (the request's or the stream's).
  double Time(v1::RefineRequest req, bool* changed) {
    auto [it, fresh] = versions_.try_emplace(req.name(), 0);
    if (fresh) it->second = Must(c_.GetMesh(req.name()), "GetMesh " + req.name()).version();
    req.set_request_id(++id_);
    v1::RefineResponse resp;
    const auto t0 = Clock::now();
    if (!stream_->Send(req) || !stream_->Read(&resp)) {
      Die(absl::StrCat("the Refine stream broke: ", stream_->Finish().ToString()));
    }
    const double ms = SecondsSince(t0) * 1e3;
    Must(client::RequestStatusToAbsl(resp.status()), absl::StrCat("Refine on ", req.name()));
    *changed = resp.version() > it->second;
    it->second = std::max(it->second, resp.version());
    return ms;
  }
  // Times req and adds it to round.
  void TimeInto(const v1::RefineRequest& req, RefineRound& round) {
    bool changed = false;
    const double ms = Time(req, &changed);
    round.Add(ms, changed);
  }
  // Ends the stream (WritesDone, drains, Finish); exits on its error.
  void Finish() {
    if (!stream_) return;
    stream_->WritesDone();
    v1::RefineResponse ignored;
    while (stream_->Read(&ignored)) {
    }
    Must(stream_->Finish(), "Refine finish");
    stream_.reset();
  }

 private:
  const client::MeshClient& c_;
  std::unique_ptr<client::RefineSession> stream_;
  absl::flat_hash_map<std::string, uint64_t> versions_;
  uint64_t id_ = 0;
};

inline v1::RefineRequest RefineDiamondRequest(const std::string& name, int d, const Point& centre) {
  v1::RefineRequest req;
  req.set_name(name);
  for (int k = 0; k < d; ++k) req.mutable_refine_diamond()->add_centre(centre[k]);
  return req;
}

// The centres (on grid N+1) of the leaves below level N, shuffled.
inline std::vector<Point> LeafCentres(const CubeMesh& cubes, int N, std::mt19937_64& rng) {
  std::vector<Point> out;
  for (const Cube& c : cubes.cubes) {
    if (c.level >= N) continue;
    Point p{};
    for (int k = 0; k < cubes.dim; ++k) p[k] = (2 * c.pos[k] + 1) << (N - c.level);
    out.push_back(p);
  }
  std::shuffle(out.begin(), out.end(), rng);
  return out;
}

// /proc/PID/status of another process: a field ("VmRSS", "VmHWM") in
// bytes, or -1; and resetting its VmHWM to its VmRSS (false when the
// kernel does not allow it).
inline long long ProcessStatusBytes(pid_t pid, const char* field) {
  return ProcStatusBytes(field, absl::StrCat("/proc/", pid, "/status").c_str());
}
inline bool ResetProcessPeakRss(pid_t pid) {
  return ResetPeakRss(absl::StrCat("/proc/", pid, "/clear_refs").c_str());
}

}  // namespace diamesh::bench

#endif  // DIAMESH_BENCH_SERVICE_UTIL_H_
