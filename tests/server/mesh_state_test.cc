// diameshd's per-mesh state: refine sequences keep the stored records equal
// to a full re-encoding, failed requests change nothing, and a reopened
// store gives the same state.
#include "server/mesh_state.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <map>
#include <set>
#include <random>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/mesh_client.h"
#include "core/adapt/interpolation_error.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/encoding/diamond_encoding.h"
#include "core/field/synthetic_fields.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "core/validate/validate.h"
#include "store/mesh_reader.h"
#include "store/mesh_store.h"
#include "store/storage_keys.h"

namespace diamesh::server {
namespace {

namespace v1 = diamesh::v1;

// MeshState::Refine with its answer as one response (as the client
// library's RefineSession::Read merges it): the messages of
// WriteRefineAnswer at their default size, merged in order.
absl::Status RefineInto(MeshState& m, const v1::RefineRequest& req, const InterruptCheck& interrupt,
                        v1::RefineResponse* resp) {
  resp->Clear();
  absl::StatusOr<RefineAnswer> answer = m.Refine(req, interrupt);
  if (!answer.ok()) return answer.status();
  absl::StatusOr<AnswerOptions> options = ParseAnswerOptions(req, size_t{64} << 20);
  if (!options.ok()) return options.status();
  int messages = 0;
  const bool written = WriteRefineAnswer(*answer, *options, req.request_id(),
                                         [&](const v1::RefineResponse& r) {
                                           EXPECT_FALSE(resp->last()) << "a message after the last";
                                           resp->MergeFrom(r);
                                           ++messages;
                                           return true;
                                         });
  EXPECT_TRUE(written);
  EXPECT_TRUE(resp->last());
  EXPECT_GE(messages, 1);
  return absl::OkStatus();
}

class TempStore {
 public:
  TempStore() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "diamesh_state_XXXXXX").string();
    EXPECT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    Open();
  }
  ~TempStore() {
    store_.reset();
    std::filesystem::remove_all(dir_);
  }
  void Open() {
    absl::StatusOr<std::unique_ptr<MeshStore>> s = MeshStore::Open(dir_);
    ASSERT_TRUE(s.ok()) << s.status();
    store_ = *std::move(s);
  }
  void Close() {
    ASSERT_TRUE(store_->Close().ok());
    store_.reset();
  }
  MeshStore* get() { return store_.get(); }

 private:
  std::string dir_;
  std::unique_ptr<MeshStore> store_;
};

v1::CreateMeshRequest MakeCreate(const std::string& name, int d, int N, v1::MeshKind kind,
                                 v1::StorageForm storage = v1::STORAGE_FORM_BOTH,
                                 const std::string& field = "") {
  return client::CreateMeshRequestOf(name, d, N, kind, storage, field);
}

// The mesh as stored at its latest version.
struct Stored {
  v1::Mesh mesh;
  RecordMap records;
  CubeMesh cubes;
  std::vector<std::vector<uint32_t>> diamond_simplices;   // sorted
  std::vector<std::vector<uint32_t>> explicit_simplices;  // sorted
  bool operator==(const Stored& o) const {
    return mesh.SerializeAsString() == o.mesh.SerializeAsString() && records == o.records &&
           cubes.cubes == o.cubes.cubes && diamond_simplices == o.diamond_simplices &&
           explicit_simplices == o.explicit_simplices;
  }
};

std::vector<std::vector<uint32_t>> Collect(const std::vector<v1::Simplices>& msgs, int d) {
  std::vector<std::vector<uint32_t>> out;
  for (const auto& m : msgs) {
    const int w = (d + 1) * d;
    for (int i = 0; i + w <= m.coords_size(); i += w) {
      out.emplace_back(m.coords().begin() + i, m.coords().begin() + i + w);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::vector<uint32_t>> ExtractAll(MeshStore& store, const MeshState& state, bool from_explicit,
                                              const std::optional<GridBox>& box = std::nullopt,
                                              uint64_t version = 0) {
  absl::StatusOr<MeshState::View> view = state.Read(version);
  EXPECT_TRUE(view.ok()) << view.status();
  std::vector<v1::Simplices> msgs;
  SimplexChunker chunker(state.dim(), state.grid(), 37, nullptr, [&](v1::Simplices& s) {
    msgs.push_back(s);
    return true;
  });
  const absl::Status st =
      from_explicit ? ExtractFromExplicit(store, view->snapshot.get(), state.id(), state.dim(),
                                          state.grid(), box, nullptr, chunker)
                    : ExtractFromRecords(store, view->snapshot.get(), state.id(), state.dim(),
                                         state.grid(), box, nullptr, chunker);
  EXPECT_TRUE(st.ok()) << st;
  for (size_t i = 0; i + 1 < msgs.size(); ++i) {
    EXPECT_EQ(msgs[i].coords_size(), 37 * state.dim() * (state.dim() + 1));
  }
  return Collect(msgs, state.dim());
}

Stored ReadStored(MeshStore& store, const MeshState& state) {
  Stored s;
  absl::StatusOr<MeshState::View> view = state.Read(0);
  EXPECT_TRUE(view.ok()) << view.status();
  s.mesh = view->mesh;
  const int d = state.dim();
  if (state.stores_diamonds()) {
    EXPECT_TRUE(LoadRecords(store, view->snapshot.get(), state.id(), d, state.grid(), &s.records).ok());
    s.diamond_simplices = ExtractAll(store, state, false);
  } else {
    EXPECT_TRUE(LoadRecordsFromExplicit(store, view->snapshot.get(), state.id(), d, state.grid(), &s.records)
                    .ok());
  }
  if (state.stores_explicit()) s.explicit_simplices = ExtractAll(store, state, true);
  if (state.kind() == v1::MESH_KIND_CUBES) {
    EXPECT_TRUE(LoadCubes(store, view->snapshot.get(), state.id(), d, state.max_level(), &s.cubes).ok());
  }
  return s;
}

RecordMap ToMap(const DiamondRecords& rec) {
  RecordMap m;
  for (size_t r = 0; r < rec.size(); ++r) {
    Mask mk{};
    std::copy(rec.mask(r), rec.mask(r) + MaskBytes(rec.dim), mk.begin());
    m.emplace(rec.keys[r], mk);
  }
  return m;
}

// CUBES: the stored records are the encoding of the offline triangulation
// of the stored cubes, and the counts match.
void ExpectCubesConsistent(MeshStore& store, const MeshState& state) {
  const Stored s = ReadStored(store, state);
  ASSERT_TRUE(IsBalanced(s.cubes, Connectivity::kEdge));
  TriangulateOptions opt;
  opt.grid = state.max_level() + 1;
  absl::StatusOr<SimplexMesh> tri = Triangulate(s.cubes, opt);
  ASSERT_TRUE(tri.ok()) << tri.status();
  const DiamondRecords rec = *EncodeSimplices(*tri);
  EXPECT_EQ(s.records, ToMap(rec));
  EXPECT_EQ(s.mesh.counts().cubes(), s.cubes.cubes.size());
  EXPECT_EQ(s.mesh.counts().simplices(), tri->num_simplices());
  EXPECT_EQ(s.mesh.counts().vertices(), tri->num_vertices());
  EXPECT_EQ(s.mesh.counts().diamonds(), rec.size());
  if (state.stores_diamonds() && state.stores_explicit()) {
    EXPECT_EQ(s.diamond_simplices, s.explicit_simplices);
  }
  EXPECT_TRUE(CheckConforming(*tri).ok());
}

v1::RefineRequest PointRequest(const std::vector<double>& x, int level) {
  v1::RefineRequest r;
  for (double v : x) r.mutable_refine_point()->add_point(v);
  r.mutable_refine_point()->set_level(level);
  return r;
}

v1::RefineRequest CentreRequest(int d, const Point& c, bool refine) {
  v1::RefineRequest r;
  v1::DiamondRef* ref = refine ? r.mutable_refine_diamond() : r.mutable_coarsen_diamond();
  for (int k = 0; k < d; ++k) ref->add_centre(c[k]);
  return r;
}

v1::RefineRequest BoxRequest(const std::vector<double>& lo, const std::vector<double>& hi, int level) {
  v1::RefineRequest r;
  for (double v : lo) r.mutable_refine_box()->mutable_box()->add_lo(v);
  for (double v : hi) r.mutable_refine_box()->mutable_box()->add_hi(v);
  r.mutable_refine_box()->set_level(level);
  return r;
}

Point CubeCentre(int d, int grid, const Cube& c) {
  Point p{};
  for (int k = 0; k < d; ++k) p[k] = ((2 * c.pos[k] + 1) << (grid - c.level - 1));
  return p;
}

TEST(MeshState, CubesRefineSequenceMatchesTheOfflineTriangulation) {
  TempStore ts;
  for (int d = 2; d <= 3; ++d) {
    const int N = d == 2 ? 5 : 4;
    absl::StatusOr<std::unique_ptr<MeshState>> made =
        MeshState::Create(ts.get(), d, MakeCreate(absl::StrCat("c", d), d, N, v1::MESH_KIND_CUBES), {});
    ASSERT_TRUE(made.ok()) << made.status();
    MeshState& m = **made;
    ExpectCubesConsistent(*ts.get(), m);
    EXPECT_EQ(m.Descriptor()->counts().simplices(), static_cast<uint64_t>(Factorial(d)));
    std::mt19937 rng(11 + d);
    uint64_t version = 1;
    for (int step = 0; step < 30; ++step) {
      const Stored before = ReadStored(*ts.get(), m);
      v1::RefineRequest req;
      const int op = rng() % 4;
      std::vector<double> x(d);
      for (double& v : x) v = std::uniform_real_distribution<double>(0, 1)(rng);
      const Cube pick = before.cubes.cubes[rng() % before.cubes.cubes.size()];
      if (op == 0) {
        req = PointRequest(x, 1 + rng() % N);
      } else if (op == 1) {
        req = CentreRequest(d, CubeCentre(d, N + 1, pick), true);
      } else if (op == 2 && pick.level > 0) {
        Cube parent{pick.level - 1, {}};
        for (int k = 0; k < d; ++k) parent.pos[k] = pick.pos[k] / 2;
        req = CentreRequest(d, CubeCentre(d, N + 1, parent), false);
      } else {
        std::vector<double> lo(d), hi(d);
        for (int k = 0; k < d; ++k) {
          lo[k] = x[k] * 0.8;
          hi[k] = lo[k] + 0.15;
        }
        req = BoxRequest(lo, hi, 1 + rng() % (N - 1));
      }
      v1::RefineResponse resp;
      const absl::Status st = RefineInto(m, req, nullptr, &resp);
      const Stored after = ReadStored(*ts.get(), m);
      if (!st.ok()) {
        EXPECT_TRUE(st.code() == absl::StatusCode::kFailedPrecondition ||
                    st.code() == absl::StatusCode::kInvalidArgument)
            << st;
        EXPECT_TRUE(before == after) << "a failed request changed the mesh: " << st;
        continue;
      }
      const uint64_t removed = resp.removed().coords_size() / (d * (d + 1));
      const uint64_t added = resp.added().coords_size() / (d * (d + 1));
      if (removed + added > 0) ++version;
      EXPECT_EQ(resp.version(), version);
      EXPECT_EQ(after.mesh.version(), version);
      EXPECT_EQ(after.mesh.counts().simplices(), before.mesh.counts().simplices() - removed + added);
      EXPECT_EQ(resp.counts().SerializeAsString(), after.mesh.counts().SerializeAsString());
      // The response's removed simplices were in the mesh, the added ones are.
      std::vector<v1::Simplices> rm{resp.removed()}, ad{resp.added()};
      for (const auto& s : Collect(rm, d)) {
        EXPECT_TRUE(std::binary_search(before.diamond_simplices.begin(), before.diamond_simplices.end(), s));
      }
      for (const auto& s : Collect(ad, d)) {
        EXPECT_TRUE(std::binary_search(after.diamond_simplices.begin(), after.diamond_simplices.end(), s));
      }
      ExpectCubesConsistent(*ts.get(), m);
    }
    EXPECT_GT(version, 5u);
  }
}

TEST(MeshState, DiamondsRefineSequenceMatchesTheHierarchy) {
  TempStore ts;
  for (int d = 2; d <= 3; ++d) {
    const int N = d == 2 ? 6 : 4;
    absl::StatusOr<std::unique_ptr<MeshState>> made =
        MeshState::Create(ts.get(), d, MakeCreate(absl::StrCat("h", d), d, N, v1::MESH_KIND_DIAMONDS), {});
    ASSERT_TRUE(made.ok()) << made.status();
    MeshState& m = **made;
    DiamondHierarchy replay = *DiamondHierarchy::Create(d, N);
    std::mt19937 rng(5 + d);
    for (int step = 0; step < 40; ++step) {
      const Stored before = ReadStored(*ts.get(), m);
      v1::RefineRequest req;
      const int op = rng() % 4;
      std::vector<double> x(d);
      for (double& v : x) v = std::uniform_real_distribution<double>(0, 1)(rng);
      auto it = before.records.begin();
      std::advance(it, rng() % before.records.size());
      const Point leaf = CentreOfKey(d, it->first);
      std::vector<Point> refined = replay.RefinedCentres();
      std::sort(refined.begin(), refined.end());
      if (op == 0) {
        req = PointRequest(x, rng() % N);
      } else if (op == 1) {
        req = CentreRequest(d, leaf, true);
      } else if (op == 2 && !refined.empty()) {
        req = CentreRequest(d, refined[rng() % refined.size()], false);
      } else {
        std::vector<double> lo(d), hi(d);
        for (int k = 0; k < d; ++k) {
          lo[k] = x[k] * 0.8;
          hi[k] = lo[k] + 0.2;
        }
        req = BoxRequest(lo, hi, rng() % (N - 1));
      }
      v1::RefineResponse resp;
      const absl::Status st = RefineInto(m, req, nullptr, &resp);
      const Stored after = ReadStored(*ts.get(), m);
      if (!st.ok()) {
        EXPECT_TRUE(before == after) << st;
        EXPECT_NE(req.operation_case(), v1::RefineRequest::kRefinePoint) << st;
        continue;
      }
      // Replay the operation on a hierarchy of our own.
      if (req.has_refine_diamond()) {
        ASSERT_TRUE(replay.Refine(leaf).ok());
      } else if (req.has_coarsen_diamond()) {
        Point c{};
        for (int k = 0; k < d; ++k) c[k] = req.coarsen_diamond().centre(k);
        ASSERT_TRUE(replay.Coarsen(c).ok());
      } else {
        // refine_point / refine_box: rebuild from what was stored.
        DiamondRecords rec;
        rec.dim = d;
        rec.grid = N;
        for (const auto& [k, mk] : after.records) {
          rec.keys.push_back(k);
          rec.masks.insert(rec.masks.end(), mk.begin(), mk.begin() + MaskBytes(d));
        }
        absl::StatusOr<DiamondHierarchy> h = DiamondHierarchy::FromRecords(rec);
        ASSERT_TRUE(h.ok()) << h.status();
        for (const Point& c : replay.RefinedCentres()) EXPECT_TRUE(h->IsRefined(c));
        replay = *std::move(h);
      }
      EXPECT_EQ(after.records, ToMap(replay.Encode()));
      EXPECT_EQ(after.mesh.counts().refined_diamonds(), replay.num_refined());
      EXPECT_EQ(after.mesh.counts().vertices(), (uint64_t{1} << d) + replay.num_refined());
      const SimplexMesh mesh = DecodeToMesh(replay.Encode());
      EXPECT_EQ(after.mesh.counts().simplices(), mesh.num_simplices());
      EXPECT_EQ(after.mesh.counts().vertices(), mesh.num_vertices());
      EXPECT_EQ(after.diamond_simplices, after.explicit_simplices);
      EXPECT_TRUE(CheckConforming(mesh).ok());
    }
    EXPECT_GT(replay.num_refined(), 3u);
  }
}

// refine_box's lower bound never refuses what fits: for random boxes (some
// flat on an axis, some on dyadic planes) and levels, on meshes already
// refined at a point, a limit equal to the result's exact count is granted
// and gives that count, and one less is refused with nothing changed. For
// the whole domain at the finest level the bound is the exact count, and
// refuses before any split.
TEST(MeshState, RefineBoxLimitIsTheExactResultCount) {
  TempStore ts;
  std::mt19937_64 rng(17);
  uint32_t id = 1;
  int compared = 0, from_bound = 0;
  for (const int d : {2, 3}) {
    for (v1::MeshKind kind : {v1::MESH_KIND_CUBES, v1::MESH_KIND_DIAMONDS}) {
      const int N = d == 2 ? 6 : 4;
      const int max_level = kind == v1::MESH_KIND_CUBES ? N : N - 1;
      for (int trial = 0; trial < 12; ++trial) {
        SCOPED_TRACE(absl::StrCat("d=", d, " kind=", kind, " trial=", trial));
        std::vector<double> lo(d), hi(d), x(d);
        for (int k = 0; k < d; ++k) {
          auto coord = [&] {
            return rng() % 3 == 0 ? static_cast<double>(rng() % 9) / 8 : (rng() % 1000) / 999.0;
          };
          lo[k] = coord();
          hi[k] = rng() % 5 == 0 ? lo[k] : coord();
          if (lo[k] > hi[k]) std::swap(lo[k], hi[k]);
          x[k] = (rng() % 1000) / 999.0;
        }
        int level = 1 + static_cast<int>(rng() % max_level);
        if (trial == 0) {  // the whole domain, finest: the bound is exact
          std::fill(lo.begin(), lo.end(), 0.0);
          std::fill(hi.begin(), hi.end(), 1.0);
          level = max_level;
        }
        const v1::RefineRequest box = BoxRequest(lo, hi, level);
        auto make = [&](uint64_t max_cells) -> std::unique_ptr<MeshState> {
          Limits limits;
          limits.max_cells = max_cells;
          limits.sync = false;
          const uint32_t my = id++;
          absl::StatusOr<std::unique_ptr<MeshState>> m =
              MeshState::Create(ts.get(), my, MakeCreate(absl::StrCat("m", my), d, N, kind), limits);
          EXPECT_TRUE(m.ok()) << m.status();
          if (!m.ok()) return nullptr;
          v1::RefineResponse r;
          EXPECT_TRUE(RefineInto(*(*m), PointRequest(x, 2), nullptr, &r).ok());
          return *std::move(m);
        };
        std::unique_ptr<MeshState> free = make(uint64_t{1} << 40);
        ASSERT_NE(free, nullptr);
        const uint64_t before = free->Descriptor()->counts().simplices();
        v1::RefineResponse r;
        ASSERT_TRUE(RefineInto(*free, box, nullptr, &r).ok());
        const uint64_t exact = r.counts().simplices();
        ASSERT_GE(exact, before);
        if (exact == before) continue;  // nothing to refine: no limit is passed
        std::unique_ptr<MeshState> at = make(exact);
        ASSERT_NE(at, nullptr);
        v1::RefineResponse ra;
        const absl::Status st = RefineInto(*at, box, nullptr, &ra);
        ASSERT_TRUE(st.ok()) << st;
        EXPECT_EQ(ra.counts().simplices(), exact);
        std::unique_ptr<MeshState> under = make(exact - 1);
        ASSERT_NE(under, nullptr);
        const Stored unchanged = ReadStored(*ts.get(), *under);
        v1::RefineResponse ru;
        const absl::Status refused = RefineInto(*under, box, nullptr, &ru);
        EXPECT_EQ(refused.code(), absl::StatusCode::kResourceExhausted) << refused;
        EXPECT_NE(refused.message().find(absl::StrCat("over the server's limit of ", exact - 1)),
                  std::string_view::npos)
            << refused;
        EXPECT_TRUE(ReadStored(*ts.get(), *under) == unchanged);
        ++compared;
        // Refused from the lower bound, before any split, when it is exact.
        if (absl::StartsWith(refused.message(), "refine_box to level")) ++from_bound;
      }
    }
  }
  EXPECT_GT(compared, 24);
  EXPECT_EQ(from_bound, 4);  // the whole-domain trials
}

TEST(MeshState, FailedRequestsChangeNothing) {
  TempStore ts;
  Limits limits;
  limits.max_cells = 1000;
  for (v1::MeshKind kind : {v1::MESH_KIND_CUBES, v1::MESH_KIND_DIAMONDS}) {
    const int d = 3, N = 4;
    absl::StatusOr<std::unique_ptr<MeshState>> made = MeshState::Create(
        ts.get(), kind, MakeCreate(absl::StrCat("f", kind), d, N, kind), limits);
    ASSERT_TRUE(made.ok()) << made.status();
    MeshState& m = **made;
    v1::RefineResponse resp;
    ASSERT_TRUE(RefineInto(m, PointRequest({0.3, 0.3, 0.3}, 2), nullptr, &resp).ok());
    const Stored before = ReadStored(*ts.get(), m);
    std::vector<std::pair<v1::RefineRequest, absl::StatusCode>> bad;
    bad.push_back({v1::RefineRequest(), absl::StatusCode::kInvalidArgument});  // no operation
    bad.push_back({PointRequest({0.5, 0.5}, 2), absl::StatusCode::kInvalidArgument});
    bad.push_back({PointRequest({0.5, 0.5, 1.5}, 2), absl::StatusCode::kInvalidArgument});
    bad.push_back({PointRequest({0.5, 0.5, 0.5}, N + 1), absl::StatusCode::kInvalidArgument});
    bad.push_back({CentreRequest(d, Point{1, 2, 100000}, true), absl::StatusCode::kInvalidArgument});
    bad.push_back({CentreRequest(d, Point{0, 0, 0}, true), absl::StatusCode::kInvalidArgument});
    bad.push_back({BoxRequest({0.6, 0, 0}, {0.5, 1, 1}, 2), absl::StatusCode::kInvalidArgument});
    // Too many cells: RESOURCE_EXHAUSTED, with nothing kept of the splits
    // that came before the limit.
    bad.push_back({BoxRequest({0, 0, 0}, {1, 1, 1}, N - 1), absl::StatusCode::kResourceExhausted});
    v1::RefineRequest to_error;
    to_error.mutable_refine_to_error()->set_epsilon(0.1);
    bad.push_back({to_error, absl::StatusCode::kFailedPrecondition});  // no field
    if (kind == v1::MESH_KIND_CUBES) {
      // Merging the root: its children are not all leaves.
      bad.push_back({CentreRequest(d, Point{16, 16, 16}, false), absl::StatusCode::kFailedPrecondition});
      // A face centre is no cube centre.
      bad.push_back({CentreRequest(d, Point{16, 16, 0}, true), absl::StatusCode::kInvalidArgument});
    } else {
      // The root has refined children.
      bad.push_back({CentreRequest(d, Point{8, 8, 8}, false), absl::StatusCode::kFailedPrecondition});
    }
    for (const auto& [req, code] : bad) {
      v1::RefineResponse r;
      const absl::Status st = RefineInto(m, req, nullptr, &r);
      EXPECT_EQ(st.code(), code) << req.ShortDebugString() << " -> " << st;
      EXPECT_TRUE(ReadStored(*ts.get(), m) == before) << req.ShortDebugString();
    }
    // An interrupted request (deadline) changes nothing either.
    int calls = 0;
    const InterruptCheck late = [&]() -> absl::Status {
      return ++calls > 2 ? absl::DeadlineExceededError("deadline") : absl::OkStatus();
    };
    Limits big;
    absl::StatusOr<std::unique_ptr<MeshState>> m2 = MeshState::Create(
        ts.get(), 10 + kind, MakeCreate(absl::StrCat("g", kind), d, N, kind), big);
    ASSERT_TRUE(m2.ok());
    const Stored before2 = ReadStored(*ts.get(), **m2);
    EXPECT_EQ(RefineInto(*(*m2), BoxRequest({0, 0, 0}, {1, 1, 1}, N - 1), late, &resp).code(),
              absl::StatusCode::kDeadlineExceeded);
    EXPECT_TRUE(ReadStored(*ts.get(), **m2) == before2);
    // And the state in memory was reverted: the next request is consistent.
    ASSERT_TRUE(RefineInto(m, PointRequest({0.7, 0.2, 0.6}, 2), nullptr, &resp).ok());
    ASSERT_TRUE(RefineInto(*(*m2), PointRequest({0.7, 0.2, 0.6}, 3), nullptr, &resp).ok());
    if (kind == v1::MESH_KIND_CUBES) {
      ExpectCubesConsistent(*ts.get(), m);
      ExpectCubesConsistent(*ts.get(), **m2);
    } else {
      const Stored s = ReadStored(*ts.get(), **m2);
      EXPECT_EQ(s.mesh.counts().simplices(), s.diamond_simplices.size());
    }
  }
}

TEST(MeshState, RefineToErrorMeetsEpsilon) {
  TempStore ts;
  const int d = 2, N = 5;
  for (v1::MeshKind kind : {v1::MESH_KIND_CUBES, v1::MESH_KIND_DIAMONDS}) {
    absl::StatusOr<std::unique_ptr<MeshState>> made = MeshState::Create(
        ts.get(), kind, MakeCreate(absl::StrCat("e", kind), d, N, kind, v1::STORAGE_FORM_DIAMOND, "sphere"),
        {});
    ASSERT_TRUE(made.ok()) << made.status();
    MeshState& m = **made;
    EXPECT_TRUE(m.Descriptor()->has_field_samples());
    v1::RefineRequest req;
    req.mutable_refine_to_error()->set_epsilon(0.02);
    req.mutable_refine_to_error()->set_relative(true);
    v1::RefineResponse resp;
    ASSERT_TRUE(RefineInto(m, req, nullptr, &resp).ok());
    EXPECT_FALSE(resp.added().values().empty());
    EXPECT_EQ(resp.added().values_size() * d, resp.added().coords_size());
    const ScalarField field = *SampleSynthetic(SyntheticKind::kSphere, d, N);
    const double eps = 0.02 * field.range().span();
    const Stored s = ReadStored(*ts.get(), m);
    if (kind == v1::MESH_KIND_CUBES) {
      for (const Cube& c : s.cubes.cubes) {
        if (c.level < N) {
          EXPECT_LE(CubeError(field, N, c), eps);
        }
      }
      ExpectCubesConsistent(*ts.get(), m);
    } else {
      for (const auto& [key, mask] : s.records) {
        const Diamond dm = *Diamond::FromCentre(d, N, CentreOfKey(d, key));
        if (dm.cls() == d - 1 && dm.scale() == 0) continue;
        EXPECT_LE(DiamondError(field, N, dm), eps);
      }
    }
    EXPECT_GT(s.records.size(), 20u);
    // Values: a vertex on the field's grid has the field's value.
    const v1::Simplices& a = resp.added();
    const int shift = m.grid() - N;
    for (int v = 0; v < a.values_size(); ++v) {
      Point p{};
      bool on = true;
      for (int k = 0; k < d; ++k) {
        const uint32_t c = a.coords(v * d + k);
        on = on && (c % (1u << shift)) == 0;
        p[k] = c >> shift;
      }
      if (on) {
        EXPECT_EQ(a.values(v), field.at(p));
      }
    }
  }
}

// Records live in pages of 2^DiamondPageShift(d) keys: on a grid of many
// pages, refinements and coarsenings rewrite exactly the pages they touch,
// boxes read whole pages and keep the records inside, and a reload agrees.
TEST(MeshState, DiamondPagesFollowRefinementsAndBoxes) {
  TempStore ts;
  const int d = 3, N = 6;  // 65^3 vertices: keys of 21 bits, 512 pages
  absl::StatusOr<std::unique_ptr<MeshState>> made = MeshState::Create(
      ts.get(), 1, MakeCreate("p", d, N, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH), {});
  ASSERT_TRUE(made.ok()) << made.status();
  MeshState& m = **made;
  DiamondHierarchy replay = *DiamondHierarchy::Create(d, N);
  std::mt19937 rng(11);
  for (int step = 0; step < 60; ++step) {
    const DiamondRecords now = replay.Encode();
    std::vector<Point> refined = replay.RefinedCentres();
    std::sort(refined.begin(), refined.end());
    const bool coarsen = step % 3 == 2 && !refined.empty();
    const Point c = coarsen ? refined[rng() % refined.size()]
                            : CentreOfKey(d, now.keys[rng() % now.size()]);
    const auto dm = Diamond::FromCentre(d, N, c);
    if (!coarsen && dm->scale() == 0 && dm->cls() == d - 1) continue;
    v1::RefineResponse resp;
    const absl::Status st = RefineInto(m, CentreRequest(d, c, !coarsen), nullptr, &resp);
    if (coarsen) {
      EXPECT_EQ(st.ok(), replay.Coarsen(c).ok()) << st;
    } else {
      ASSERT_TRUE(st.ok()) << st;
      ASSERT_TRUE(replay.Refine(c).ok());
    }
    const Stored s = ReadStored(*ts.get(), m);
    ASSERT_EQ(s.records, ToMap(replay.Encode())) << "step " << step;
    EXPECT_EQ(s.diamond_simplices, s.explicit_simplices);
  }
  const Stored s = ReadStored(*ts.get(), m);
  std::set<uint64_t> pages;
  for (const auto& [k, mk] : s.records) pages.insert(DiamondPageOf(d, k));
  EXPECT_GT(pages.size(), 3u);
  for (int b = 0; b < 8; ++b) {
    GridBox box;
    for (int k = 0; k < d; ++k) {
      box.lo[k] = rng() % 65;
      box.hi[k] = std::min<uint32_t>(64, box.lo[k] + rng() % 40);
    }
    DiamondRecords inside;
    inside.dim = d;
    inside.grid = N;
    for (const auto& [k, mk] : s.records) {
      if (!box.Contains(d, CentreOfKey(d, k))) continue;
      inside.keys.push_back(k);
      inside.masks.insert(inside.masks.end(), mk.begin(), mk.begin() + MaskBytes(d));
    }
    std::vector<uint64_t> packed;
    DecodeRecords(inside, 0, inside.size(), packed);
    v1::Simplices expect;
    AppendSimplices(d, packed.data(), packed.size() / (d + 1), nullptr, &expect);
    EXPECT_EQ(ExtractAll(*ts.get(), m, false, box), Collect({expect}, d)) << "box " << b;
    EXPECT_EQ(ExtractAll(*ts.get(), m, true, box), Collect({expect}, d)) << "box " << b;
  }
  const v1::Mesh desc = *m.Descriptor();
  made->reset();
  absl::StatusOr<std::unique_ptr<MeshState>> again = MeshState::Load(ts.get(), 1, desc, {});
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(ReadStored(*ts.get(), **again).records, s.records);
  EXPECT_EQ((*again)->Descriptor()->counts().SerializeAsString(), desc.counts().SerializeAsString());
}

TEST(MeshState, ExtractBoxesVersionsAndLevelsOfDetail) {
  TempStore ts;
  const int d = 3, N = 4;
  absl::StatusOr<std::unique_ptr<MeshState>> made = MeshState::Create(
      ts.get(), 1, MakeCreate("x", d, N, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_BOTH, "torus"), {});
  ASSERT_TRUE(made.ok()) << made.status();
  MeshState& m = **made;
  const auto v1_simplices = ExtractAll(*ts.get(), m, false);
  v1::RefineResponse resp;
  std::mt19937 rng(1);
  for (int i = 0; i < 400 && m.Descriptor()->version() <= kKeptVersions + 4; ++i) {
    std::vector<double> x(d);
    for (double& v : x) v = std::uniform_real_distribution<double>(0, 1)(rng);
    ASSERT_TRUE(RefineInto(m, PointRequest(x, 3), nullptr, &resp).ok());
  }
  const uint64_t current = m.Descriptor()->version();
  EXPECT_GT(current, kKeptVersions);
  // Old versions: held ones read as they were, older ones are OUT_OF_RANGE.
  EXPECT_EQ(m.Read(1).status().code(), absl::StatusCode::kOutOfRange);
  EXPECT_EQ(m.Read(current + 1).status().code(), absl::StatusCode::kOutOfRange);
  ASSERT_TRUE(m.Read(current - kKeptVersions + 1).ok());
  EXPECT_NE(ExtractAll(*ts.get(), m, false, std::nullopt, current - 3), ExtractAll(*ts.get(), m, false));
  // Boxes: exactly the simplices of the diamonds whose centre is inside.
  const auto all = ExtractAll(*ts.get(), m, false);
  GridBox box;
  box.lo = Point{2, 4, 0};
  box.hi = Point{9, 16, 7};
  const Stored s = ReadStored(*ts.get(), m);
  DiamondRecords inside;
  inside.dim = d;
  inside.grid = N;
  for (const auto& [k, mk] : s.records) {
    if (!box.Contains(d, CentreOfKey(d, k))) continue;
    inside.keys.push_back(k);
    inside.masks.insert(inside.masks.end(), mk.begin(), mk.begin() + MaskBytes(d));
  }
  std::vector<uint64_t> packed;
  DecodeRecords(inside, 0, inside.size(), packed);
  v1::Simplices expect;
  AppendSimplices(d, packed.data(), packed.size() / (d + 1), nullptr, &expect);
  const auto in_box = ExtractAll(*ts.get(), m, false, box);
  EXPECT_EQ(in_box, Collect({expect}, d));
  EXPECT_EQ(ExtractAll(*ts.get(), m, true, box), in_box);
  EXPECT_LT(in_box.size(), all.size());
  EXPECT_GT(in_box.size(), 0u);
  // Levels of detail: a huge threshold gives the root, 0 gives everything.
  absl::StatusOr<MeshState::View> view = m.Read(0);
  std::vector<v1::Simplices> msgs;
  SimplexChunker chunker(d, N, 1000, nullptr, [&](v1::Simplices& x) {
    msgs.push_back(x);
    return true;
  });
  ASSERT_TRUE(ExtractLevelOfDetail(*ts.get(), view->snapshot.get(), m.id(), d, N, *view->field, 1e9,
                                   std::nullopt, nullptr, chunker)
                  .ok());
  EXPECT_EQ(Collect(msgs, d), v1_simplices);
  msgs.clear();
  SimplexChunker chunker2(d, N, 1000, nullptr, [&](v1::Simplices& x) {
    msgs.push_back(x);
    return true;
  });
  ASSERT_TRUE(ExtractLevelOfDetail(*ts.get(), view->snapshot.get(), m.id(), d, N, *view->field, 1e-12,
                                   std::nullopt, nullptr, chunker2)
                  .ok());
  const auto fine = Collect(msgs, d);
  EXPECT_LE(fine.size(), all.size());
  EXPECT_GT(fine.size(), v1_simplices.size());
}

TEST(MeshState, ReplaceCubesAndSetField) {
  TempStore ts;
  const int d = 2, N = 4;
  absl::StatusOr<std::unique_ptr<MeshState>> made =
      MeshState::Create(ts.get(), 1, MakeCreate("u", d, N, v1::MESH_KIND_CUBES), {});
  ASSERT_TRUE(made.ok());
  MeshState& m = **made;
  // Four level-1 cubes, one split to level 3 on a corner: balance adds more.
  CubeMesh cubes{d, {}};
  for (unsigned j = 1; j < 4; ++j) cubes.cubes.push_back(ChildCube(d, Cube{}, j));
  absl::StatusOr<CubeMesh> fine = RefineWhile(d, 3, [](const Cube& c) { return c.pos[0] == 0 && c.pos[1] == 0; });
  for (const Cube& c : fine->cubes) {
    if (c.pos[0] < (1u << (c.level - 1)) && c.pos[1] < (1u << (c.level - 1))) cubes.cubes.push_back(c);
  }
  absl::StatusOr<v1::Mesh> done = m.ReplaceCubes(cubes);
  ASSERT_TRUE(done.ok()) << done.status();
  EXPECT_EQ(done->version(), 2u);
  ExpectCubesConsistent(*ts.get(), m);
  // Overlaps and gaps are INVALID_ARGUMENT and change nothing.
  const Stored before = ReadStored(*ts.get(), m);
  CubeMesh gap = cubes;
  gap.cubes.pop_back();
  EXPECT_EQ(m.ReplaceCubes(gap).status().code(), absl::StatusCode::kInvalidArgument);
  CubeMesh overlap = cubes;
  overlap.cubes.push_back(Cube{});
  EXPECT_EQ(m.ReplaceCubes(overlap).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(ReadStored(*ts.get(), m) == before);
  // A field on the mesh's grid.
  absl::StatusOr<v1::Mesh> f = m.SetField(*SampleSynthetic(SyntheticKind::kTorus, d, N));
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_TRUE(f->has_field_samples());
  EXPECT_TRUE(f->field().has_uploaded());
  EXPECT_EQ(m.SetField(*SampleSynthetic(SyntheticKind::kTorus, d, N + 1)).status().code(),
            absl::StatusCode::kInvalidArgument);
  // A DIAMONDS mesh takes no cubes.
  absl::StatusOr<std::unique_ptr<MeshState>> h =
      MeshState::Create(ts.get(), 2, MakeCreate("v", d, N, v1::MESH_KIND_DIAMONDS), {});
  EXPECT_EQ((*h)->ReplaceCubes(cubes).status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(MeshState, ReopenGivesTheSameState) {
  TempStore ts;
  std::map<std::string, Stored> saved;
  std::map<std::string, uint32_t> ids;
  {
    std::vector<std::unique_ptr<MeshState>> meshes;
    uint32_t id = 1;
    for (auto [kind, storage] : std::vector<std::pair<v1::MeshKind, v1::StorageForm>>{
             {v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH},
             {v1::MESH_KIND_CUBES, v1::STORAGE_FORM_EXPLICIT},
             {v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_DIAMOND},
             {v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_EXPLICIT}}) {
      const std::string name = absl::StrCat("r", id);
      absl::StatusOr<std::unique_ptr<MeshState>> made =
          MeshState::Create(ts.get(), id, MakeCreate(name, 3, 4, kind, storage, "sphere"), {});
      ASSERT_TRUE(made.ok()) << made.status();
      v1::RefineResponse resp;
      ASSERT_TRUE(RefineInto(*(*made), PointRequest({0.2, 0.7, 0.4}, 3), nullptr, &resp).ok());
      ASSERT_TRUE(RefineInto(*(*made), BoxRequest({0.5, 0.5, 0.5}, {0.8, 0.9, 1}, 2), nullptr, &resp).ok());
      saved[name] = ReadStored(*ts.get(), **made);
      ids[name] = id++;
      meshes.push_back(*std::move(made));
    }
    // A deleted mesh is gone after the reopen.
    absl::StatusOr<std::unique_ptr<MeshState>> gone =
        MeshState::Create(ts.get(), 99, MakeCreate("gone", 2, 3, v1::MESH_KIND_CUBES), {});
    ASSERT_TRUE((*gone)->Delete().ok());
    EXPECT_EQ((*gone)->Descriptor().status().code(), absl::StatusCode::kNotFound);
  }
  ts.Close();
  ts.Open();
  RangeIterator it(ts.get()->db(), ts.get()->meshes(), nullptr, "", "\x7f");
  size_t n = 0;
  for (; it.Valid(); it.Next(), ++n) {
    const std::string name = it.key().ToString();
    uint32_t id;
    v1::Mesh desc;
    ASSERT_TRUE(DecodeMeshValue(name, std::string_view(it.value().data(), it.value().size()), &id, &desc).ok());
    ASSERT_TRUE(saved.contains(name)) << name;
    EXPECT_EQ(id, ids[name]);
    absl::StatusOr<std::unique_ptr<MeshState>> m = MeshState::Load(ts.get(), id, desc, {});
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_TRUE(ReadStored(*ts.get(), **m) == saved[name]) << name;
    // And it goes on from where it was.
    v1::RefineResponse resp;
    ASSERT_TRUE(RefineInto(*(*m), PointRequest({0.9, 0.1, 0.1}, 3), nullptr, &resp).ok());
    EXPECT_EQ(resp.version(), saved[name].mesh.version() + 1);
    if ((*m)->kind() == v1::MESH_KIND_CUBES) ExpectCubesConsistent(*ts.get(), **m);
    EXPECT_FALSE(resp.added().values().empty());
  }
  EXPECT_EQ(n, saved.size());
}

// A CUBES mesh stored with one entry per cube (before the cube pages)
// loads the same, and its next refinement stores its cubes as pages.
TEST(MeshState, CubesStoredPerCubeStillLoad) {
  TempStore ts;
  const int d = 3, N = 4;
  absl::StatusOr<std::unique_ptr<MeshState>> made =
      MeshState::Create(ts.get(), 1, MakeCreate("old", d, N, v1::MESH_KIND_CUBES), {});
  ASSERT_TRUE(made.ok()) << made.status();
  v1::RefineResponse resp;
  ASSERT_TRUE(RefineInto(*(*made), PointRequest({0.2, 0.7, 0.4}, 4), nullptr, &resp).ok());
  const Stored saved = ReadStored(*ts.get(), **made);
  const v1::Mesh desc = *(*made)->Descriptor();
  made->reset();
  rocksdb::WriteBatch batch;
  batch.DeleteRange(ts.get()->cubes(), MeshPrefix(1), MeshEnd(1));
  for (const Cube& c : saved.cubes.cubes) {
    batch.Put(ts.get()->cubes(), LegacyCubeKey(1, AnchorKey(d, N, c), c.level), LegacyCubeValue());
  }
  ASSERT_TRUE(ts.get()->Write(&batch, true).ok());
  absl::StatusOr<std::unique_ptr<MeshState>> m = MeshState::Load(ts.get(), 1, desc, {});
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_TRUE(ReadStored(*ts.get(), **m) == saved);
  ASSERT_TRUE(RefineInto(*(*m), PointRequest({0.9, 0.1, 0.1}, 3), nullptr, &resp).ok());
  ExpectCubesConsistent(*ts.get(), **m);
  RangeIterator it(ts.get()->db(), ts.get()->cubes(), nullptr, MeshPrefix(1), MeshEnd(1));
  size_t pages = 0;
  for (; it.Valid(); it.Next(), ++pages) EXPECT_EQ(it.key().size(), kCubePageKeySize);
  EXPECT_GE(pages, 1u);
}

TEST(MeshState, CorruptStoreIsDataLoss) {
  TempStore ts;
  absl::StatusOr<std::unique_ptr<MeshState>> made =
      MeshState::Create(ts.get(), 1, MakeCreate("k", 2, 3, v1::MESH_KIND_DIAMONDS, v1::STORAGE_FORM_DIAMOND, "sphere"), {});
  ASSERT_TRUE(made.ok());
  const v1::Mesh desc = *(*made)->Descriptor();
  made->reset();
  ASSERT_TRUE(MeshState::Load(ts.get(), 1, desc, {}).ok());
  // The mesh is its root diamond, alone in its page.
  const uint64_t root_key = CentreKey(2, Point{4, 4});
  const std::string root = DiamondKey(1, DiamondPageOf(2, root_key));
  const uint8_t mask[1] = {0x03};
  for (int what = 0; what < 2; ++what) {
    rocksdb::WriteBatch batch;
    if (what == 0) {
      batch.Put(ts.get()->diamonds(), root, std::string("\x07\x01\x00\x03", 4));  // unknown format
    } else {
      batch.Put(ts.get()->diamonds(), root, DiamondPageValue(2, &root_key, mask, 1));  // repaired
      batch.Put(ts.get()->fields(), FieldKey(1, 0), "\x01garbage");
    }
    ASSERT_TRUE(ts.get()->Write(&batch, true).ok());
    // Opening reads only the descriptor; what reads the bad data fails, and
    // a change that cannot load its structures breaks the mesh.
    absl::StatusOr<std::unique_ptr<MeshState>> m = MeshState::Load(ts.get(), 1, desc, {});
    ASSERT_TRUE(m.ok()) << m.status();
    if (what == 0) {
      v1::RefineResponse resp;
      EXPECT_EQ(RefineInto(**m, PointRequest({0.3, 0.3}, 2), nullptr, &resp).code(),
                absl::StatusCode::kDataLoss);
      EXPECT_EQ((*m)->Descriptor().status().code(), absl::StatusCode::kDataLoss);
      EXPECT_EQ((*m)->Read(0).status().code(), absl::StatusCode::kDataLoss);
    } else {
      EXPECT_EQ((*m)->Read(0).status().code(), absl::StatusCode::kDataLoss);
      v1::RefineResponse resp;
      EXPECT_EQ(RefineInto(**m, PointRequest({0.3, 0.3}, 2), nullptr, &resp).code(),
                absl::StatusCode::kDataLoss);
    }
  }
  // An impossible descriptor is refused at the open.
  v1::Mesh bad = desc;
  bad.set_dim(99);
  EXPECT_EQ(MeshState::Load(ts.get(), 1, bad, {}).status().code(), absl::StatusCode::kDataLoss);
}

// Evicting the structures and fields between changes changes nothing a
// reader or a writer sees: the same operations on an evicted twin give the
// same stored mesh, and every held version reads the same after an
// eviction as before it.
TEST(MeshState, EvictionIsInvisible) {
  for (const v1::MeshKind kind : {v1::MESH_KIND_CUBES, v1::MESH_KIND_DIAMONDS}) {
    for (const v1::StorageForm storage : {v1::STORAGE_FORM_DIAMOND, v1::STORAGE_FORM_EXPLICIT}) {
      SCOPED_TRACE(absl::StrCat(kind, " ", storage));
      const int d = 3, N = kind == v1::MESH_KIND_CUBES ? 4 : 5;
      TempStore kept_store, evicted_store;
      auto kept = MeshState::Create(kept_store.get(), 1, MakeCreate("e", d, N, kind, storage, "sphere"), {});
      auto evicted =
          MeshState::Create(evicted_store.get(), 1, MakeCreate("e", d, N, kind, storage, "sphere"), {});
      ASSERT_TRUE(kept.ok() && evicted.ok());
      MeshState& a = **kept;
      MeshState& b = **evicted;
      EXPECT_GT(b.ResidentBytes(), 0u);
      std::mt19937 rng(7);
      std::vector<Stored> held;
      std::vector<uint64_t> versions;
      for (int i = 0; i < 8; ++i) {
        std::vector<double> x(d);
        for (double& v : x) v = std::uniform_real_distribution<double>(0, 1)(rng);
        v1::RefineRequest req = PointRequest(x, 1 + rng() % (N - 1));
        if (i == 5) {
          req.Clear();
          req.mutable_refine_to_error()->set_epsilon(0.2);
          req.mutable_refine_to_error()->set_relative(true);
        }
        v1::RefineResponse ra, rb;
        ASSERT_TRUE(RefineInto(a, req, nullptr, &ra).ok());
        ASSERT_TRUE(b.Evict());
        EXPECT_EQ(b.ResidentBytes(), 0u);
        ASSERT_TRUE(RefineInto(b, req, nullptr, &rb).ok());
        EXPECT_EQ(ra.SerializeAsString(), rb.SerializeAsString());
        held.push_back(ReadStored(*evicted_store.get(), b));
        versions.push_back(b.Read(0)->version);
      }
      EXPECT_TRUE(ReadStored(*kept_store.get(), a) == ReadStored(*evicted_store.get(), b));
      // A reader holding a view across the eviction, and readers of every
      // held version after it.
      absl::StatusOr<MeshState::View> view = b.Read(versions[2]);
      ASSERT_TRUE(view.ok());
      const auto before = ExtractAll(*evicted_store.get(), b, b.stores_explicit(), std::nullopt, versions[2]);
      ASSERT_TRUE(b.Evict());
      EXPECT_EQ(ExtractAll(*evicted_store.get(), b, b.stores_explicit(), std::nullopt, versions[2]), before);
      ASSERT_TRUE(b.Read(versions[2]).ok());
      EXPECT_EQ(b.Read(versions[2])->field->values, view->field->values);
      EXPECT_EQ(ReadStored(*evicted_store.get(), b).mesh.SerializeAsString(),
                held.back().mesh.SerializeAsString());
      if (kind == v1::MESH_KIND_CUBES) ExpectCubesConsistent(*evicted_store.get(), b);
    }
  }
}

// A field a reader loaded is the writer's too, with its range: after an
// upload (which loads no field), refine_to_error relative to the range
// refines as on a mesh no reader touched.
TEST(MeshState, FieldLoadedByAReaderKeepsItsRange) {
  const int d = 3, N = 4;
  TempStore touched, untouched;
  std::vector<v1::RefineResponse> answers;
  for (TempStore* ts : {&touched, &untouched}) {
    v1::Mesh desc;
    {
      auto made = MeshState::Create(ts->get(), 1, MakeCreate("r", d, N, v1::MESH_KIND_CUBES,
                                                             v1::STORAGE_FORM_DIAMOND, "sphere"),
                                    {});
      ASSERT_TRUE(made.ok());
      desc = *(*made)->Descriptor();
    }
    auto m = MeshState::Load(ts->get(), 1, desc, {});
    ASSERT_TRUE(m.ok());
    if (ts == &touched) ASSERT_TRUE((*m)->Read(0).ok());  // caches the field
    absl::StatusOr<CubeMesh> cubes = GenerateCubeMesh(d, GeneratorKind::kSphere, 3, 1);
    ASSERT_TRUE(cubes.ok());
    ASSERT_TRUE((*m)->ReplaceCubes(*cubes).ok());
    v1::RefineRequest req;
    req.mutable_refine_to_error()->set_epsilon(0.1);
    req.mutable_refine_to_error()->set_relative(true);
    v1::RefineResponse resp;
    ASSERT_TRUE(RefineInto(**m, req, nullptr, &resp).ok());
    answers.push_back(resp);
  }
  EXPECT_EQ(answers[0].counts().simplices(), answers[1].counts().simplices());
  EXPECT_EQ(answers[0].SerializeAsString(), answers[1].SerializeAsString());
}

// A writer holds the mesh: Evict does nothing then.
TEST(MeshState, EvictWaitsForNoWriter) {
  TempStore ts;
  auto made = MeshState::Create(ts.get(), 1, MakeCreate("w", 2, 4, v1::MESH_KIND_CUBES), {});
  ASSERT_TRUE(made.ok());
  MeshState& m = **made;
  bool evicted_inside = true;
  m.SetCommitHookForTesting([&](std::vector<RecordChange>&) { evicted_inside = m.Evict(); });
  v1::RefineResponse resp;
  ASSERT_TRUE(RefineInto(m, PointRequest({0.3, 0.6}, 3), nullptr, &resp).ok());
  EXPECT_FALSE(evicted_inside);
  EXPECT_GT(m.ResidentBytes(), 0u);
  EXPECT_TRUE(m.Evict());
  EXPECT_EQ(m.ResidentBytes(), 0u);
  ExpectCubesConsistent(*ts.get(), m);
}

// Writers on one mesh are serialized, readers run beside them: the final
// state is consistent and every version a reader saw was a whole one.
TEST(MeshState, ConcurrentWritersAndReaders) {
  TempStore ts;
  const int d = 3, N = 4;
  absl::StatusOr<std::unique_ptr<MeshState>> made =
      MeshState::Create(ts.get(), 1, MakeCreate("cc", d, N, v1::MESH_KIND_CUBES), {});
  ASSERT_TRUE(made.ok());
  MeshState& m = **made;
  std::atomic<int> ok{0};
  std::atomic<bool> done{false};
  std::vector<std::thread> writers;
  for (int t = 0; t < 4; ++t) {
    writers.emplace_back([&, t] {
      std::mt19937 rng(100 + t);
      for (int i = 0; i < 12; ++i) {
        std::vector<double> x(d);
        for (double& v : x) v = std::uniform_real_distribution<double>(0, 1)(rng);
        v1::RefineResponse resp;
        if (RefineInto(m, PointRequest(x, 1 + rng() % 3), nullptr, &resp).ok()) ++ok;
      }
    });
  }
  std::thread reader([&] {
    while (!done) {
      absl::StatusOr<MeshState::View> view = m.Read(0);
      ASSERT_TRUE(view.ok());
      std::vector<v1::Simplices> msgs;
      SimplexChunker chunker(d, m.grid(), 1000, nullptr, [&](v1::Simplices& s) {
        msgs.push_back(s);
        return true;
      });
      ASSERT_TRUE(ExtractFromRecords(*ts.get(), view->snapshot.get(), m.id(), d, m.grid(), std::nullopt,
                                     nullptr, chunker)
                      .ok());
      // The snapshot's descriptor is at least as new as the snapshot.
      EXPECT_GE(view->mesh.version(), view->version);
      EXPECT_GT(chunker.total(), 0u);
    }
  });
  for (auto& w : writers) w.join();
  done = true;
  reader.join();
  EXPECT_EQ(ok.load(), 48);
  ExpectCubesConsistent(*ts.get(), m);
}

TEST(MeshState, CreateValidatesItsRequest) {
  auto code = [](const v1::CreateMeshRequest& r) { return MeshState::ValidateCreate(r).code(); };
  EXPECT_EQ(code(MakeCreate("ok", 3, 4, v1::MESH_KIND_CUBES)), absl::StatusCode::kOk);
  EXPECT_EQ(code(MakeCreate("", 3, 4, v1::MESH_KIND_CUBES)), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate("a/b", 3, 4, v1::MESH_KIND_CUBES)), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate(std::string(129, 'a'), 3, 4, v1::MESH_KIND_CUBES)), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate("a", 1, 4, v1::MESH_KIND_CUBES)), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate("a", 7, 4, v1::MESH_KIND_CUBES)), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate("a", 3, 0, v1::MESH_KIND_CUBES)), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate("a", 3, MaxLevel(3) + 1, v1::MESH_KIND_CUBES)), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate("a", 3, MaxGridLevel(3), v1::MESH_KIND_DIAMONDS)), absl::StatusCode::kOk);
  EXPECT_EQ(code(MakeCreate("a", 3, 4, v1::MESH_KIND_UNSPECIFIED)), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate("a", 3, 4, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH, "cube")),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate("a", 2, 4, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH, "hydrogen")),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(code(MakeCreate("a", 3, 15, v1::MESH_KIND_CUBES, v1::STORAGE_FORM_BOTH, "sphere")),
            absl::StatusCode::kInvalidArgument);
  const absl::Status st = MeshState::ValidateCreate(MakeCreate("a", 9, 4, v1::MESH_KIND_CUBES));
  EXPECT_NE(std::string(st.message()).find("dim"), std::string::npos);
}

}  // namespace
}  // namespace diamesh::server
