// Runs the built diamesh binary (DIAMESH_CLI) on temporary files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Not;

struct Result {
  int status = -1;
  std::string out;
  std::string err;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::path(::testing::TempDir()) / "diamesh_cli_XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A path in the test's directory.
  std::string P(const std::string& name) const { return (dir_ / name).string(); }

  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(P(name), std::ios::binary) << text;
    return P(name);
  }

  // Runs "diamesh ARGS" in the test directory.
  Result Run(const std::string& args) const {
    const std::string cmd = "cd '" + dir_.string() + "' && '" DIAMESH_CLI "' " + args +
                            " >'" + P("stdout") + "' 2>'" + P("stderr") + "'";
    const int rc = std::system(cmd.c_str());
    Result r;
    r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
    r.out = Slurp(P("stdout"));
    r.err = Slurp(P("stderr"));
    return r;
  }

  // Expects exit status 2 and one stderr line "diamesh: ..." with every part.
  void ExpectBadInput(const std::string& args,
                      std::initializer_list<std::string> parts) const {
    const Result r = Run(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_TRUE(r.err.starts_with("diamesh: ")) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    for (const std::string& part : parts) EXPECT_THAT(r.err, HasSubstr(part)) << args;
  }

  fs::path dir_;
};

constexpr char kHead2[] = "diamesh-cubes 1\ndim 2\n";

TEST_F(CliTest, GoodPathGenerateTriangulateCheck) {
  Result r = Run("generate --dim 3 --kind point --level 5 --seed 3 --out in.cubes");
  ASSERT_EQ(r.status, 0) << r.err;
  r = Run("balance --in in.cubes --out balanced.cubes");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("cubes out:"));
  r = Run("triangulate --in in.cubes --out out.simplices --vtu out.vtu --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  // Exactly one JSON object on stdout with every key.
  EXPECT_TRUE(std::regex_match(r.out, std::regex("\\{[^{}]*\\}\n"))) << r.out;
  auto field = [&](const std::string& key) {
    std::smatch m;
    EXPECT_TRUE(std::regex_search(r.out, m, std::regex("\"" + key + "\": ([0-9.]+)")))
        << key << " in " << r.out;
    return m.empty() ? -1.0 : std::stod(m[1]);
  };
  EXPECT_EQ(field("dim"), 3);
  const double cubes = field("cubes");
  EXPECT_GT(cubes, field("cubes_in"));
  EXPECT_GT(field("vertices"), 0);
  EXPECT_GT(field("diamonds"), 0);
  EXPECT_EQ(field("theorem51_lower"), cubes * 6);
  EXPECT_EQ(field("theorem51_upper"), cubes * 48);
  EXPECT_GE(field("simplices"), field("theorem51_lower"));
  EXPECT_LE(field("simplices"), field("theorem51_upper"));
  EXPECT_GE(field("seconds"), 0);
  EXPECT_TRUE(fs::exists(P("out.vtu")));
  EXPECT_FALSE(fs::exists(P("out.simplices.tmp")));

  r = Run("check --mesh out.simplices --cubes balanced.cubes");
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_THAT(r.out, AllOf(HasSubstr("PASS conforming"), HasSubstr("PASS volume"),
                           HasSubstr("PASS shape classes"), HasSubstr("PASS max valence"),
                           HasSubstr("PASS edge-balanced"), HasSubstr("PASS theorem 5.1"),
                           Not(HasSubstr("FAIL"))));

  // The balanced mesh triangulates the same with --no-balance.
  r = Run("triangulate --in balanced.cubes --out again.simplices --no-balance");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, AllOf(HasSubstr("simplices:"), HasSubstr("diamonds:"),
                           HasSubstr("|C| d!"), HasSubstr("time:")));
  EXPECT_EQ(Slurp(P("again.simplices")), Slurp(P("out.simplices")));
}

TEST_F(CliTest, CheckFailuresExitOne) {
  ASSERT_EQ(Run("generate --dim 2 --kind point --level 6 --out in.cubes").status, 0);
  ASSERT_EQ(Run("triangulate --in in.cubes --out t.simplices").status, 0);
  // Against the unbalanced input the cube checks fail.
  Result r = Run("check --mesh t.simplices --cubes in.cubes");
  EXPECT_EQ(r.status, 1);
  EXPECT_THAT(r.out, AllOf(HasSubstr("FAIL edge-balanced"), HasSubstr("FAIL theorem 5.1")));
  // Dropping the last simplex leaves a hole.
  std::string text = Slurp(P("t.simplices"));
  text.erase(text.rfind('\n', text.size() - 2) + 1);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex("\nsimplices (\\d+)\n")));
  const long n = std::stol(m[1]);
  text.replace(m.position(1), m.length(1), std::to_string(n - 1));
  Write("holed.simplices", text);
  r = Run("check --mesh holed.simplices");
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_THAT(r.out, AllOf(HasSubstr("FAIL conforming"), HasSubstr("FAIL volume")));
}

TEST_F(CliTest, WrongHeader) {
  Write("bad.cubes", "diamesh-cube 1\ndim 2\n0 0 0\n");
  ExpectBadInput("triangulate --in bad.cubes --out o.simplices", {"bad.cubes:1:",
                 "expected the header 'diamesh-cubes 1'"});
  Write("bad.simplices", "diamesh-cubes 1\ndim 2\n0 0 0\n");
  ExpectBadInput("check --mesh bad.simplices", {"bad.simplices:1:",
                 "this is a diamesh-cubes file"});
}

TEST_F(CliTest, WrongDim) {
  Write("bad.cubes", "diamesh-cubes 1\n# comment\ndim 9\n0 0 0\n");
  ExpectBadInput("balance --in bad.cubes --out o.cubes", {"bad.cubes:3: expected 'dim D' with D in [2, 6], got 'dim 9'"});
}

TEST_F(CliTest, IndexOutOfRange) {
  Write("bad.cubes", std::string(kHead2) + "1 0 0\n1 0 2\n");
  ExpectBadInput("triangulate --in bad.cubes --out o.simplices", {"bad.cubes:4:",
                 "index 2 on axis 2 is outside [0, 2^1)"});
  Write("bad.simplices",
        "diamesh-simplices 1\ndim 2\ngrid 1\nvertices 3\n0 0\n2 0\n0 2\nsimplices 1\n0 1 3\n");
  ExpectBadInput("check --mesh bad.simplices", {"bad.simplices:9:",
                 "vertex index 3 of simplex 0 is out of range"});
}

TEST_F(CliTest, LevelOutOfRange) {
  Write("bad.cubes", std::string(kHead2) + "31 0 0\n");
  ExpectBadInput("balance --in bad.cubes --out o.cubes", {"bad.cubes:3:",
                 "level 31 is outside [0, 30]"});
}

TEST_F(CliTest, OverlappingCubes) {
  Write("bad.cubes", std::string(kHead2) + "0 0 0\n1 0 0\n");
  ExpectBadInput("triangulate --in bad.cubes --out o.simplices", {"bad.cubes:4:",
                 "overlaps", "on line 3"});
}

TEST_F(CliTest, CubesThatDoNotTile) {
  Write("bad.cubes", std::string(kHead2) + "1 0 0\n1 1 0\n1 1 1\n");
  ExpectBadInput("triangulate --in bad.cubes --out o.simplices", {"bad.cubes:5:", "gap",
                 "do not tile the domain"});
}

TEST_F(CliTest, UnbalancedInputWithNoBalance) {
  ASSERT_EQ(Run("generate --dim 2 --kind point --level 6 --out in.cubes").status, 0);
  ExpectBadInput("triangulate --in in.cubes --out o.simplices --no-balance", {"in.cubes:",
                 "not edge-balanced", "(line ", "levels differ by more than one"});
  EXPECT_FALSE(fs::exists(P("o.simplices")));
  EXPECT_FALSE(fs::exists(P("o.simplices.tmp")));
}

TEST_F(CliTest, TruncatedFiles) {
  Write("bad.cubes", std::string(kHead2));
  ExpectBadInput("triangulate --in bad.cubes --out o.simplices", {"bad.cubes:2:",
                 "no cube lines", "truncated"});
  Write("partial.cubes", std::string(kHead2) + "1 0 0\n1 1 0\n1 0 1\n1 1");
  ExpectBadInput("triangulate --in partial.cubes --out o.simplices", {"partial.cubes:6:",
                 "ends mid-line"});
  Write("bad.simplices",
        "diamesh-simplices 1\ndim 2\ngrid 1\nvertices 4\n0 0\n2 0\n0 2\n2 2\nsimplices 2\n"
        "0 1 3\n");
  ExpectBadInput("check --mesh bad.simplices", {"bad.simplices:10:",
                 "ends after 1 of the 2 simplex lines"});
}

TEST_F(CliTest, TrailingGarbage) {
  Write("bad.cubes", std::string(kHead2) + "0 0 0 0\n");
  ExpectBadInput("balance --in bad.cubes --out o.cubes", {"bad.cubes:3:", "got 4"});
  Write("bad.simplices",
        "diamesh-simplices 1\ndim 2\ngrid 1\nvertices 4\n0 0\n2 0\n0 2\n2 2\nsimplices 2\n"
        "0 1 3\n0 2 3\nmore\n");
  ExpectBadInput("check --mesh bad.simplices", {"bad.simplices:12:", "trailing garbage"});
}

TEST_F(CliTest, DimOutsideTheSupportedRange) {
  ExpectBadInput("generate --dim 7 --kind uniform --level 1 --out o.cubes", {"--dim 7 is outside the supported range [2, 6]"});
  ExpectBadInput("generate --dim 1 --kind uniform --level 1 --out o.cubes", {"--dim 1"});
  ExpectBadInput("generate --dim 2 --kind uniform --level 31 --out o.cubes", {"--level 31 is outside [0, 30]"});
  EXPECT_FALSE(fs::exists(P("o.cubes")));
}

TEST_F(CliTest, VtuNeedsDimTwoOrThree) {
  ASSERT_EQ(Run("generate --dim 4 --kind uniform --level 1 --out in.cubes").status, 0);
  ExpectBadInput("triangulate --in in.cubes --out o.simplices --vtu o.vtu", {"--vtu needs dim 2 or 3", "in.cubes", "dim 4"});
  EXPECT_FALSE(fs::exists(P("o.simplices")));
}

TEST_F(CliTest, MissingOrUnreadableFiles) {
  ExpectBadInput("triangulate --in missing.cubes --out o.simplices", {"cannot open 'missing.cubes'", "No such file"});
  ExpectBadInput("check --mesh missing.simplices", {"cannot open 'missing.simplices'"});
  fs::create_directory(P("adir"));
  ExpectBadInput("balance --in adir --out o.cubes", {"'adir'", "is a directory"});
  ASSERT_EQ(Run("generate --dim 2 --kind uniform --level 2 --out in.cubes").status, 0);
  ExpectBadInput("balance --in in.cubes --out nodir/o.cubes", {"cannot write 'nodir/o.cubes'"});
}

TEST_F(CliTest, FailedRunKeepsTheOldOutput) {
  Write("o.simplices", "old");
  Write("bad.cubes", std::string(kHead2) + "0 0 0\n1 0 0\n");
  ExpectBadInput("triangulate --in bad.cubes --out o.simplices", {"overlaps"});
  EXPECT_EQ(Slurp(P("o.simplices")), "old");
  EXPECT_FALSE(fs::exists(P("o.simplices.tmp")));
}

TEST_F(CliTest, BadFlagValues) {
  ASSERT_EQ(Run("generate --dim 2 --kind uniform --level 2 --out in.cubes").status, 0);
  ExpectBadInput("balance --in in.cubes --out o.cubes --connect diagonal", {"--connect",
                 "diagonal"});
  ExpectBadInput("generate --dim 2 --kind blob --level 2 --out o.cubes", {"--kind", "blob"});
  ExpectBadInput("generate --dim two --kind uniform --level 2 --out o.cubes", {"--dim"});
  ExpectBadInput("generate --dim 2 --kind uniform --level 2", {"--out"});
  ExpectBadInput("triangulate --in in.cubes --out o.simplices --bogus", {"--bogus"});
  ExpectBadInput("", {"subcommand"});
  ExpectBadInput("frobnicate", {"frobnicate"});
}

TEST_F(CliTest, HelpExitsZero) {
  Result r = Run("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, AllOf(HasSubstr("triangulate"), HasSubstr("generate")));
  r = Run("triangulate --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, HasSubstr("--no-balance"));
}

}  // namespace
