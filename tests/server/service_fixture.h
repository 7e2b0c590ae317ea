// Shared by the service tests: a real diameshd process (DIAMESHD) on a free
// loopback port with its own data directory, plus canonical simplex sets and
// offline models (cubes and diamond hierarchies) to compare the server with.
#ifndef DIAMESH_TESTS_SERVER_SERVICE_FIXTURE_H_
#define DIAMESH_TESTS_SERVER_SERVICE_FIXTURE_H_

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
#include "core/bisection/diamond.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/encoding/diamond_encoding.h"
#include "core/grid/cube_mesh.h"
#include "core/grid/simplex_mesh.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "core/util/sort_prefix.h"
#include "core/validate/validate.h"
#include "tests/server/server_process.h"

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

// The simplices of a wire message as they arrived, each with its own
// vertices (for orientation checks, which a SimplexSet cannot make).
inline SimplexMesh WireMesh(const v1::Simplices& w, int grid) {
  SimplexMesh m;
  m.dim = w.dim();
  m.grid = grid;
  if (m.dim == 0) return m;
  const int per = (m.dim + 1) * m.dim;
  const int whole = w.coords_size() / per * per;
  m.coords.assign(w.coords().begin(), w.coords().begin() + whole);
  m.simplices.resize(whole / m.dim);
  for (size_t i = 0; i < m.simplices.size(); ++i) m.simplices[i] = static_cast<uint32_t>(i);
  return m;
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
// Both lists must be positively oriented, as every output of diamesh.
inline absl::Status ApplyDelta(SimplexSet& set, const v1::RefineResponse& r) {
  for (const v1::Simplices* w : {&r.added(), &r.removed()}) {
    if (absl::Status st = CheckOrientation(WireMesh(*w, 31)); !st.ok()) {
      return absl::InternalError(absl::StrCat("request ", r.request_id(), " (version ",
                                              r.version(), "): ", st.message()));
    }
  }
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

// A mesh from canonical keys (for CheckConforming etc.). A set keeps no
// orientation, so each simplex is put in positive order (its first two
// vertices swapped where needed); orientation is checked on the wire form.
inline SimplexMesh MeshOfSet(int d, int grid, const SimplexSet& s) {
  std::vector<uint64_t> expanded;
  expanded.reserve(s.size() * (d + 1));
  for (const SimplexKey& k : s) expanded.insert(expanded.end(), k.begin(), k.begin() + d + 1);
  SimplexMesh m = IndexExpanded(d, grid, expanded);
  for (size_t t = 0; t < m.num_simplices(); ++t) {
    if (SignedScaledVolume(m, t) < 0) std::swap(m.simplices[t * (d + 1)], m.simplices[t * (d + 1) + 1]);
  }
  return m;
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
// edge-balanced (the coarsest balanced refinement, core/cubes/balance.h).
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

#endif  // DIAMESH_TESTS_SERVER_SERVICE_FIXTURE_H_
