#include "core/io/simplices_format.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "core/bisection/triangulate.h"
#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"

namespace diamesh {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

absl::StatusOr<SimplexMesh> Parse(const std::string& text) {
  std::istringstream in(text);
  return ReadSimplices(in, "m.simplices");
}

std::string ErrorOf(const std::string& text) {
  absl::StatusOr<SimplexMesh> m = Parse(text);
  EXPECT_FALSE(m.ok()) << "parsed:\n" << text;
  if (m.ok()) return "";
  EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string message(m.status().message());
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  return message;
}

// One triangle pair covering the unit square on a grid of level 1.
constexpr char kHead[] = "diamesh-simplices 1\ndim 2\ngrid 1\n";
constexpr char kVertices[] = "vertices 4\n0 0\n2 0\n0 2\n2 2\n";
constexpr char kSimplices[] = "simplices 2\n0 1 3\n0 2 3\n";

std::string Good() { return std::string(kHead) + kVertices + kSimplices; }

class SimplicesRoundTrip : public ::testing::TestWithParam<int> {};

TEST_P(SimplicesRoundTrip, TriangulatedMeshes) {
  const int d = GetParam();
  for (GeneratorKind kind : {GeneratorKind::kPoint, GeneratorKind::kRandom}) {
    absl::StatusOr<CubeMesh> gen = GenerateCubeMesh(d, kind, d <= 3 ? 5 : 3, 3);
    ASSERT_TRUE(gen.ok()) << gen.status();
    absl::StatusOr<SimplexMesh> mesh = Triangulate(Balance(*gen, Connectivity::kEdge));
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    std::ostringstream out;
    WriteSimplices(*mesh, out);
    ASSERT_TRUE(out.good());
    absl::StatusOr<SimplexMesh> back = Parse(out.str());
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->dim, mesh->dim);
    EXPECT_EQ(back->grid, mesh->grid);
    EXPECT_EQ(back->coords, mesh->coords);
    EXPECT_EQ(back->simplices, mesh->simplices);
    EXPECT_TRUE(back->level.empty());
    EXPECT_TRUE(back->diamond_class.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(D, SimplicesRoundTrip, ::testing::Values(2, 3, 4, 5));

TEST(SimplicesFormat, LargeMeshAcrossReadChunks) {
  absl::StatusOr<CubeMesh> gen = GenerateCubeMesh(2, GeneratorKind::kUniform, 8);
  ASSERT_TRUE(gen.ok());
  absl::StatusOr<SimplexMesh> mesh = Triangulate(*gen);
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  std::ostringstream out;
  WriteSimplices(*mesh, out);
  ASSERT_GT(out.str().size(), size_t{2} << 20);  // several of the reader's chunks
  absl::StatusOr<SimplexMesh> back = Parse(out.str());
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->coords, mesh->coords);
  EXPECT_EQ(back->simplices, mesh->simplices);
}

TEST(SimplicesFormat, WritesTheDocumentedLayout) {
  absl::StatusOr<SimplexMesh> m = Parse(Good());
  ASSERT_TRUE(m.ok()) << m.status();
  std::ostringstream out;
  WriteSimplices(*m, out);
  EXPECT_EQ(out.str(), Good());
}

TEST(SimplicesFormat, CommentsAnywhereAndNoFinalNewline) {
  absl::StatusOr<SimplexMesh> m = Parse(
      "# comment\ndiamesh-simplices 1\n\ndim 2\n# c\ngrid 1\nvertices 4\n0 0\n# c\n"
      "2 0\n0 2\n\n2 2\nsimplices 2\n0 1 3\n# c\n0 2 3");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->num_vertices(), 4u);
  EXPECT_EQ(m->num_simplices(), 2u);
}

TEST(SimplicesFormat, WrongHeader) {
  EXPECT_THAT(ErrorOf("diamesh-simplex 1\n"),
              AllOf(HasSubstr("m.simplices:1:"),
                    HasSubstr("expected the header 'diamesh-simplices 1'")));
  EXPECT_THAT(ErrorOf("diamesh-cubes 1\ndim 2\n0 0 0\n"),
              HasSubstr("this is a diamesh-cubes file"));
  EXPECT_THAT(ErrorOf("diamesh-simplices 3\n"),
              AllOf(HasSubstr("m.simplices:1:"),
                    HasSubstr("unsupported diamesh-simplices version '3'")));
  EXPECT_THAT(ErrorOf(""), AllOf(HasSubstr("m.simplices:1:"), HasSubstr("empty")));
}

TEST(SimplicesFormat, WrongDim) {
  EXPECT_THAT(ErrorOf("diamesh-simplices 1\ndim 7\n"),
              AllOf(HasSubstr("m.simplices:2:"),
                    HasSubstr("expected 'dim D' with D in [2, 6], got 'dim 7'")));
  EXPECT_THAT(ErrorOf("diamesh-simplices 1\ngrid 1\n"),
              AllOf(HasSubstr("m.simplices:2:"), HasSubstr("got 'grid 1'")));
}

TEST(SimplicesFormat, GridOutOfRange) {
  EXPECT_THAT(ErrorOf("diamesh-simplices 1\ndim 2\ngrid 0\n"),
              AllOf(HasSubstr("m.simplices:3:"),
                    HasSubstr("expected 'grid K' with K in [1, 31] for dim 2, got 'grid 0'")));
  EXPECT_THAT(ErrorOf("diamesh-simplices 1\ndim 3\ngrid 21\n"),
              HasSubstr("K in [1, 20] for dim 3, got 'grid 21'"));
}

TEST(SimplicesFormat, BadVertexLines) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + "vertices 4\n0 0\n3 0\n"),
              AllOf(HasSubstr("m.simplices:6:"),
                    HasSubstr("coordinate 3 on axis 1 of vertex 1 is outside [0, 2^1 = 2]")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "vertices 4\n0 0 0\n"),
              AllOf(HasSubstr("m.simplices:5:"),
                    HasSubstr("expected vertex 0 as 'c_1 c_2' with 2 coordinates, got 3")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "vertices 4\n0 -1\n"),
              HasSubstr("'-1' is not a non-negative integer"));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "vertices many\n"),
              AllOf(HasSubstr("m.simplices:4:"), HasSubstr("got 'vertices many'")));
}

TEST(SimplicesFormat, VertexIndexOutOfRange) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + kVertices + "simplices 2\n0 1 3\n0 2 4\n"),
              AllOf(HasSubstr("m.simplices:11:"),
                    HasSubstr("vertex index 4 of simplex 1 is out of range: there are 4 "
                              "vertices")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + kVertices + "simplices 1\n0 1\n"),
              AllOf(HasSubstr("m.simplices:10:"),
                    HasSubstr("expected simplex 0 as 'v_0 v_1 v_2' with 3 vertex indices, "
                              "got 2")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + kVertices + "simplices 1\n0 1 x\n"),
              HasSubstr("'x' is not a non-negative integer"));
}

TEST(SimplicesFormat, CountsThatDoNotMatch) {
  // Fewer vertex lines than announced: the 'simplices' line comes early.
  EXPECT_THAT(ErrorOf(std::string(kHead) + "vertices 5\n0 0\n2 0\n0 2\n2 2\n" + kSimplices),
              AllOf(HasSubstr("m.simplices:9:"),
                    HasSubstr("found 'simplices' after 4 of the 5 vertex lines")));
  // More vertex lines than announced.
  EXPECT_THAT(ErrorOf(std::string(kHead) + "vertices 3\n0 0\n2 0\n0 2\n2 2\n" + kSimplices),
              AllOf(HasSubstr("m.simplices:8:"), HasSubstr("expected 'simplices S'"),
                    HasSubstr("more vertex lines than the 3")));
  // More simplex lines than announced.
  EXPECT_THAT(ErrorOf(std::string(kHead) + kVertices + "simplices 1\n0 1 3\n0 2 3\n"),
              AllOf(HasSubstr("m.simplices:11:"), HasSubstr("trailing garbage"),
                    HasSubstr("'0 2 3'")));
}

TEST(SimplicesFormat, TruncatedFile) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + "vertices 4\n0 0\n2 0\n"),
              AllOf(HasSubstr("m.simplices:6:"),
                    HasSubstr("ends after 2 of the 4 vertex lines"), HasSubstr("truncated")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + kVertices),
              AllOf(HasSubstr("m.simplices:8:"), HasSubstr("expected 'simplices S'"),
                    HasSubstr("truncated")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + kVertices + "simplices 2\n0 1 3\n"),
              AllOf(HasSubstr("m.simplices:10:"),
                    HasSubstr("ends after 1 of the 2 simplex lines")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + kVertices + "simplices 2\n0 1 3\n0 2"),
              AllOf(HasSubstr("m.simplices:11:"), HasSubstr("ends mid-line")));
  EXPECT_THAT(ErrorOf("diamesh-simplices 1\ndim 2\n"),
              AllOf(HasSubstr("m.simplices:2:"), HasSubstr("expected 'grid K'")));
}

TEST(SimplicesFormat, TrailingGarbage) {
  EXPECT_THAT(ErrorOf(Good() + "end\n"),
              AllOf(HasSubstr("m.simplices:12:"), HasSubstr("trailing garbage"),
                    HasSubstr("'end'")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "vertices 4 4\n"),
              AllOf(HasSubstr("m.simplices:4:"), HasSubstr("trailing garbage '4'")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + kVertices + "simplices 2 x\n"),
              AllOf(HasSubstr("m.simplices:9:"), HasSubstr("trailing garbage 'x'")));
}

TEST(SimplicesFormat, HugeCountsDoNotAllocateUpFront) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + "vertices 4294967295\n0 0\n"),
              HasSubstr("ends after 1 of the 4294967295 vertex lines"));
  EXPECT_THAT(ErrorOf(std::string(kHead) + kVertices + "simplices 1000000000000\n"),
              HasSubstr("ends after 0 of the 1000000000000 simplex lines"));
}

}  // namespace
}  // namespace diamesh
