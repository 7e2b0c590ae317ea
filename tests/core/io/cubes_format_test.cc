#include "core/io/cubes_format.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <sstream>
#include <string>

#include "core/cubes/balance.h"
#include "core/cubes/cube_mesh_generators.h"

namespace diamesh {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

absl::StatusOr<CubeMesh> Parse(const std::string& text,
                               std::vector<int64_t>* lines = nullptr) {
  std::istringstream in(text);
  return ReadCubes(in, "in.cubes", lines);
}

// The message of a failed parse (the test fails if it parses).
std::string ErrorOf(const std::string& text) {
  absl::StatusOr<CubeMesh> m = Parse(text);
  EXPECT_FALSE(m.ok()) << "parsed:\n" << text;
  if (m.ok()) return "";
  EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string message(m.status().message());
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  return message;
}

constexpr char kHead[] = "diamesh-cubes 1\ndim 2\n";

class CubesRoundTrip : public ::testing::TestWithParam<int> {};

TEST_P(CubesRoundTrip, GeneratedBalancedMeshes) {
  const int d = GetParam();
  for (GeneratorKind kind : {GeneratorKind::kUniform, GeneratorKind::kPoint,
                             GeneratorKind::kRandom, GeneratorKind::kSphere}) {
    absl::StatusOr<CubeMesh> gen = GenerateCubeMesh(d, kind, d <= 3 ? 5 : 2, 7);
    ASSERT_TRUE(gen.ok()) << gen.status();
    const CubeMesh mesh = Balance(*gen, Connectivity::kEdge);
    std::ostringstream out;
    WriteCubes(mesh, out);
    ASSERT_TRUE(out.good());
    std::vector<int64_t> lines;
    absl::StatusOr<CubeMesh> back = Parse(out.str(), &lines);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->dim, d);
    EXPECT_EQ(back->cubes, mesh.cubes);
    ASSERT_EQ(lines.size(), mesh.cubes.size());
    EXPECT_EQ(lines.front(), 3);
    EXPECT_EQ(lines.back(), static_cast<int64_t>(mesh.cubes.size()) + 2);
  }
}

INSTANTIATE_TEST_SUITE_P(D, CubesRoundTrip, ::testing::Values(2, 3, 4, 5, 6));

// A file in any order reads into Morton order, each cube with its line.
TEST(CubesFormat, ReadsIntoMortonOrderKeepingLines) {
  absl::StatusOr<CubeMesh> gen = GenerateCubeMesh(3, GeneratorKind::kSphere, 4, 1);
  ASSERT_TRUE(gen.ok()) << gen.status();
  CubeMesh shuffled = *gen;
  std::mt19937_64 rng(5);
  std::shuffle(shuffled.cubes.begin(), shuffled.cubes.end(), rng);
  ASSERT_FALSE(shuffled.cubes == gen->cubes);
  std::ostringstream out;
  WriteCubes(shuffled, out);
  std::vector<int64_t> lines;
  absl::StatusOr<CubeMesh> back = Parse(out.str(), &lines);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_TRUE(back->cubes == gen->cubes);
  ASSERT_EQ(lines.size(), back->cubes.size());
  for (size_t i = 0; i < lines.size(); ++i) {
    // Line 3 holds shuffled cube 0.
    EXPECT_EQ(shuffled.cubes[lines[i] - 3], back->cubes[i]) << i;
  }
  EXPECT_TRUE(MortonPermutation(*back).empty());
}

TEST(CubesFormat, WritesTheDocumentedLayout) {
  CubeMesh m{2, {Cube{0, {}}}};
  std::ostringstream out;
  WriteCubes(m, out);
  EXPECT_EQ(out.str(), "diamesh-cubes 1\ndim 2\n0 0 0\n");
}

TEST(CubesFormat, CommentsBlankLinesCrlfAndNoFinalNewline) {
  absl::StatusOr<CubeMesh> m = Parse(
      "# a comment\n\ndiamesh-cubes 1\r\n  # indented comment\ndim 2\r\n\n"
      "1 0 0\n# between cubes\n1 1 0\n\t\n1 0 1\r\n1 1 1");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->dim, 2);
  EXPECT_EQ(m->cubes.size(), 4u);
  EXPECT_EQ(m->cubes[3].pos[0], 1u);
}

TEST(CubesFormat, EmptyInput) {
  EXPECT_THAT(ErrorOf(""), AllOf(HasSubstr("in.cubes:1:"), HasSubstr("empty"),
                                 HasSubstr("'diamesh-cubes 1'")));
  EXPECT_THAT(ErrorOf("# only a comment\n\n"), HasSubstr("empty"));
}

TEST(CubesFormat, WrongHeader) {
  EXPECT_THAT(ErrorOf("diamesh-cube 1\ndim 2\n0 0 0\n"),
              AllOf(HasSubstr("in.cubes:1:"),
                    HasSubstr("expected the header 'diamesh-cubes 1', got 'diamesh-cube 1'")));
  EXPECT_THAT(ErrorOf("0 0 0\n"), AllOf(HasSubstr("in.cubes:1:"), HasSubstr("header")));
  EXPECT_THAT(ErrorOf("diamesh-simplices 1\ndim 2\n"),
              HasSubstr("this is a diamesh-simplices file"));
  EXPECT_THAT(ErrorOf("diamesh-cubes\ndim 2\n0 0 0\n"),
              AllOf(HasSubstr("in.cubes:1:"), HasSubstr("no version")));
}

TEST(CubesFormat, WrongVersion) {
  EXPECT_THAT(ErrorOf("diamesh-cubes 2\ndim 2\n0 0 0\n"),
              AllOf(HasSubstr("in.cubes:1:"),
                    HasSubstr("unsupported diamesh-cubes version '2'")));
}

TEST(CubesFormat, TrailingGarbageOnHeaderAndDimLines) {
  EXPECT_THAT(ErrorOf("diamesh-cubes 1 extra\ndim 2\n0 0 0\n"),
              AllOf(HasSubstr("in.cubes:1:"), HasSubstr("trailing garbage 'extra'")));
  EXPECT_THAT(ErrorOf("diamesh-cubes 1\ndim 2 3\n0 0 0\n"),
              AllOf(HasSubstr("in.cubes:2:"), HasSubstr("trailing garbage '3'")));
}

TEST(CubesFormat, MissingDim) {
  EXPECT_THAT(ErrorOf("diamesh-cubes 1\n0 0 0\n"),
              AllOf(HasSubstr("in.cubes:2:"),
                    HasSubstr("expected 'dim D' with D in [2, 6], got '0 0 0'")));
  EXPECT_THAT(ErrorOf("diamesh-cubes 1\n"),
              AllOf(HasSubstr("in.cubes:1:"), HasSubstr("ends after the header"),
                    HasSubstr("truncated")));
  EXPECT_THAT(ErrorOf("diamesh-cubes 1\ndim\n0 0 0\n"),
              AllOf(HasSubstr("in.cubes:2:"), HasSubstr("got 'dim'")));
}

TEST(CubesFormat, DimOutOfRange) {
  EXPECT_EQ(ErrorOf("diamesh-cubes 1\n# dims are 2..6\ndim 9\n0 0 0\n"),
            "in.cubes:3: expected 'dim D' with D in [2, 6], got 'dim 9'");
  EXPECT_THAT(ErrorOf("diamesh-cubes 1\ndim 1\n0 0\n"), HasSubstr("got 'dim 1'"));
  EXPECT_THAT(ErrorOf("diamesh-cubes 1\ndim two\n0 0 0\n"), HasSubstr("got 'dim two'"));
}

TEST(CubesFormat, WrongNumberOfFields) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1 0\n"),
              AllOf(HasSubstr("in.cubes:3:"),
                    HasSubstr("expected a cube line 'L i_1 i_2' with 3 fields, got 2")));
}

TEST(CubesFormat, TrailingGarbageOnACubeLine) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + "0 0 0 junk\n"),
              AllOf(HasSubstr("in.cubes:3:"), HasSubstr("with 3 fields, got 4"),
                    HasSubstr("'0 0 0 junk'")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "0 0 0\nthe end\n"),
              AllOf(HasSubstr("in.cubes:4:"), HasSubstr("got 2")));
}

TEST(CubesFormat, NonIntegerFields) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1 x 0\n"),
              AllOf(HasSubstr("in.cubes:3:"),
                    HasSubstr("index on axis 1 'x' is not an integer")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1.5 0 0\n"),
              AllOf(HasSubstr("in.cubes:3:"), HasSubstr("level '1.5' is not an integer")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1 0 99999999999999999999\n"),
              HasSubstr("is too large"));
}

TEST(CubesFormat, LevelOutOfRange) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + "31 0 0\n"),
              AllOf(HasSubstr("in.cubes:3:"),
                    HasSubstr("level 31 is outside [0, 30], the supported range for dim 2")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "-1 0 0\n"),
              HasSubstr("level -1 is outside [0, 30]"));
  EXPECT_THAT(ErrorOf("diamesh-cubes 1\ndim 6\n9 0 0 0 0 0 0\n"),
              HasSubstr("level 9 is outside [0, 8]"));
}

TEST(CubesFormat, IndexOutOfRange) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1 0 0\n1 0 2\n"),
              AllOf(HasSubstr("in.cubes:4:"),
                    HasSubstr("index 2 on axis 2 is outside [0, 2^1) for level 1")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1 -1 0\n"),
              HasSubstr("index -1 on axis 1 is outside [0, 2^1)"));
}

TEST(CubesFormat, OverlappingCubesNameBothLines) {
  const std::string message =
      ErrorOf(std::string(kHead) + "0 0 0\n# the root's child:\n1 0 0\n");
  EXPECT_THAT(message, AllOf(HasSubstr("in.cubes:5:"), HasSubstr("overlaps"),
                             HasSubstr("on line 3")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1 0 0\n1 1 0\n1 0 1\n1 1 1\n1 1 0\n"),
              AllOf(HasSubstr("in.cubes:7: cube level 1 position 1 0 overlaps cube level 1 "
                              "position 1 0 on line 4")));
}

TEST(CubesFormat, CubesThatDoNotTile) {
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1 0 0\n1 1 0\n1 1 1\n"),
              AllOf(HasSubstr("in.cubes:"), HasSubstr("gap"),
                    HasSubstr("do not tile the domain")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1 0 0\n1 1 0\n1 0 1\n"),
              AllOf(HasSubstr("in.cubes:5:"), HasSubstr("gap after cube level 1 position 0 1")));
}

TEST(CubesFormat, TruncatedFile) {
  EXPECT_THAT(ErrorOf(kHead),
              AllOf(HasSubstr("in.cubes:2:"), HasSubstr("no cube lines"),
                    HasSubstr("truncated")));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "# nothing\n"), HasSubstr("no cube lines"));
  EXPECT_THAT(ErrorOf(std::string(kHead) + "1 0 0\n1 1 0\n1 0 1\n1 1"),
              AllOf(HasSubstr("in.cubes:6:"), HasSubstr("got 2"),
                    HasSubstr("ends mid-line")));
  // A complete last line without its newline is fine.
  EXPECT_TRUE(Parse(std::string(kHead) + "1 0 0\n1 1 0\n1 0 1\n1 1 1").ok());
}

TEST(CubesFormat, StreamFailureIsDataLoss) {
  std::istringstream in(std::string(kHead) + "0 0 0\n");
  in.setstate(std::ios::badbit);
  absl::StatusOr<CubeMesh> m = ReadCubes(in, "in.cubes");
  EXPECT_EQ(m.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(m.status().message(), HasSubstr("in.cubes"));
}

TEST(CubesFormat, LongLinesAcrossReadChunks) {
  // A comment longer than the reader's chunk, then a valid mesh.
  std::string text = "diamesh-cubes 1\n#" + std::string(3 << 20, 'x') + "\ndim 3\n0 0 0 0\n";
  absl::StatusOr<CubeMesh> m = Parse(text);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->cubes.size(), 1u);
}

}  // namespace
}  // namespace diamesh
