// Every simplex diamesh produces is positively oriented (exact det > 0), on
// every offline path, in d = 2..6, on random inputs with fixed seeds: the
// diamonds themselves, Triangulate (Sigma_h and the every-centre variant),
// the diamond encoding's decoder, the hierarchy of diamonds (Sigma_d), the
// error-driven builds, Plantinga-Vegter, and the .simplices round trip.
#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "core/adapt/error_refinement.h"
#include "core/baseline/plantinga_vegter.h"
#include "core/bisection/diamond.h"
#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"
#include "core/encoding/diamond_encoding.h"
#include "core/field/synthetic_fields.h"
#include "core/hierarchy/diamond_hierarchy.h"
#include "core/io/simplices_format.h"
#include "core/validate/validate.h"

namespace diamesh {
namespace {

void ExpectOriented(const SimplexMesh& m, const std::string& what) {
  ASSERT_GT(m.num_simplices(), 0u) << what;
  const absl::Status o = CheckOrientation(m);
  EXPECT_TRUE(o.ok()) << what << ": " << o;
  const absl::Status v = CheckVolume(m);
  EXPECT_TRUE(v.ok()) << what << ": " << v;
}

// The largest level that keeps a d-dimensional test mesh small.
int SmallLevel(int d) { return d == 2 ? 6 : (d == 3 ? 4 : (d == 4 ? 3 : 2)); }

class OrientationDims : public ::testing::TestWithParam<int> {};

TEST_P(OrientationDims, EveryDiamondSimplexIsPositive) {
  const int d = GetParam();
  const int grid = d <= 3 ? 3 : 2;
  const uint32_t top = 1u << grid;
  int64_t diamonds = 0, simplices = 0;
  // Every centre of the grid: interior and boundary diamonds, all classes,
  // both spine directions.
  Point c{};
  std::function<void(int)> visit = [&](int k) {
    if (k == d) {
      const auto dm = Diamond::FromCentre(d, grid, c);
      if (!dm) return;
      ++diamonds;
      SimplexMesh m;
      m.dim = d;
      m.grid = grid;
      dm->ForEachSimplex([&](int, const Point&, const SimplexPoints& s) {
        for (int v = 0; v <= d; ++v) {
          for (int j = 0; j < d; ++j) m.coords.push_back(s[v][j]);
          m.simplices.push_back(static_cast<uint32_t>(m.simplices.size()));
        }
      });
      simplices += static_cast<int64_t>(m.num_simplices());
      const absl::Status o = CheckOrientation(m);
      EXPECT_TRUE(o.ok()) << "diamond class " << dm->cls() << " scale " << dm->scale() << ": "
                          << o;
      return;
    }
    for (uint32_t x = 0; x <= top; ++x) {
      c[k] = x;
      visit(k + 1);
    }
  };
  visit(0);
  EXPECT_GT(diamonds, 0);
  EXPECT_GT(simplices, diamonds);
}

TEST_P(OrientationDims, TriangulateAndDecodeOnRandomMeshes) {
  const int d = GetParam();
  for (GeneratorKind kind : {GeneratorKind::kRandom, GeneratorKind::kSphere,
                             GeneratorKind::kPoint}) {
    // 6D meshes of level 2 hold about 10^6 simplices: the point cascade
    // alone there (all levels, every class of diamond).
    if (d == 6 && kind != GeneratorKind::kPoint) continue;
    for (uint64_t seed : {1u, 2u, 3u}) {
      if (d == 6 && seed > 1) break;
      absl::StatusOr<CubeMesh> cubes = GenerateCubeMesh(d, kind, SmallLevel(d), seed);
      ASSERT_TRUE(cubes.ok()) << cubes.status();
      const CubeMesh balanced = Balance(*cubes, Connectivity::kEdge);
      for (bool every_centre : {false, true}) {
        const std::string what = absl::StrCat("d=", d, " kind=", static_cast<int>(kind),
                                              " seed=", seed, " every_centre=", every_centre);
        TriangulateOptions o;
        o.refine_every_cube_centre = every_centre;
        absl::StatusOr<SimplexMesh> t = Triangulate(balanced, o);
        ASSERT_TRUE(t.ok()) << what << ": " << t.status();
        ExpectOriented(*t, what);
        absl::StatusOr<DiamondRecords> records = EncodeSimplices(*t);
        ASSERT_TRUE(records.ok()) << what << ": " << records.status();
        ExpectOriented(DecodeToMesh(*records), what + " decoded");
        // A finer vertex grid than needed keeps the same orientation.
        if (d == 6) continue;
        o.grid = std::min(MaxGridLevel(d), MaxLevelOf(balanced) + 2);
        absl::StatusOr<SimplexMesh> fine = Triangulate(balanced, o);
        ASSERT_TRUE(fine.ok()) << what << ": " << fine.status();
        ExpectOriented(*fine, what + " fine grid");
      }
    }
  }
}

TEST_P(OrientationDims, HierarchyMeshesStayPositiveUnderRandomRefinement) {
  const int d = GetParam();
  const int grid = d == 2 ? 6 : (d == 3 ? 4 : 2);
  absl::StatusOr<DiamondHierarchy> h = DiamondHierarchy::Create(d, grid);
  ASSERT_TRUE(h.ok()) << h.status();
  std::mt19937_64 rng(77 + d);
  for (int step = 0; step < 12; ++step) {
    std::array<double, kMaxDim> x{};
    for (int k = 0; k < d; ++k) x[k] = std::uniform_real_distribution<double>(0, 1)(rng);
    const Point leaf = h->LocateLeaf(x);
    const auto dm = Diamond::FromCentre(d, grid, leaf);
    if (dm && !dm->Children().empty()) ASSERT_TRUE(h->Refine(leaf).ok());
    ExpectOriented(DecodeToMesh(h->Encode()), absl::StrCat("d=", d, " step ", step));
  }
}

TEST_P(OrientationDims, ErrorDrivenMeshesArePositive) {
  const int d = GetParam();
  const int N = d == 2 ? 6 : (d == 3 ? 4 : 2);
  absl::StatusOr<ScalarField> f = SampleSynthetic(SyntheticKind::kSphere, d, N);
  ASSERT_TRUE(f.ok()) << f.status();
  absl::StatusOr<DiamondHierarchy> h = RefineDiamondsByError(*f, N, 0.02);
  ASSERT_TRUE(h.ok()) << h.status();
  ExpectOriented(DecodeToMesh(h->Encode()), "Sigma_d");
  absl::StatusOr<CubeMesh> c = RefineCubesByError(*f, N, 0.02);
  ASSERT_TRUE(c.ok()) << c.status();
  absl::StatusOr<SimplexMesh> t = Triangulate(Balance(*c, Connectivity::kEdge));
  ASSERT_TRUE(t.ok()) << t.status();
  ExpectOriented(*t, "Sigma_h");
}

TEST_P(OrientationDims, SimplicesFileRoundTripKeepsOrientation) {
  const int d = GetParam();
  absl::StatusOr<CubeMesh> cubes = GenerateCubeMesh(d, GeneratorKind::kRandom, SmallLevel(d), 9);
  ASSERT_TRUE(cubes.ok());
  absl::StatusOr<SimplexMesh> t = Triangulate(Balance(*cubes, Connectivity::kEdge));
  ASSERT_TRUE(t.ok());
  std::stringstream ss;
  WriteSimplices(*t, ss);
  absl::StatusOr<SimplexMesh> back = ReadSimplices(ss, "round trip");
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectOriented(*back, ".simplices");
}

INSTANTIATE_TEST_SUITE_P(D, OrientationDims, ::testing::Values(2, 3, 4, 5, 6));

TEST(Orientation, PlantingaVegterIsPositive) {
  for (uint64_t seed : {1u, 2u}) {
    absl::StatusOr<CubeMesh> cubes = GenerateCubeMesh(3, GeneratorKind::kRandom, 4, seed);
    ASSERT_TRUE(cubes.ok());
    absl::StatusOr<SimplexMesh> t =
        TriangulatePlantingaVegter(Balance(*cubes, Connectivity::kEdge));
    ASSERT_TRUE(t.ok()) << t.status();
    ExpectOriented(*t, absl::StrCat("Sigma_p seed ", seed));
  }
}

TEST(Orientation, TheCheckFailsOnAnInvertedSimplexInEveryDimension) {
  for (int d = 2; d <= 6; ++d) {
    CubeMesh root;
    root.dim = d;
    root.cubes.push_back(Cube{});
    absl::StatusOr<SimplexMesh> t = Triangulate(root);
    ASSERT_TRUE(t.ok());
    ASSERT_TRUE(CheckOrientation(*t).ok());
    SimplexMesh bad = *t;
    std::swap(bad.simplices[bad.simplices.size() - 1], bad.simplices[bad.simplices.size() - 2]);
    const absl::Status o = CheckOrientation(bad);
    EXPECT_FALSE(o.ok()) << "d=" << d;
    EXPECT_NE(std::string(o.message()).find(absl::StrCat("simplex ", bad.num_simplices() - 1)),
              std::string::npos)
        << o;
    EXPECT_FALSE(CheckVolume(bad).ok()) << "d=" << d;
  }
}

}  // namespace
}  // namespace diamesh
