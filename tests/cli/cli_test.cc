// Runs the built diamesh binary (DIAMESH_CLI) on temporary files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <initializer_list>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::AnyOf;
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

// A simplex as its vertices' coordinates (scaled to the grid of level 32),
// sorted: independent of vertex numbering and order.
using CoordSimplex = std::vector<std::vector<uint64_t>>;

// The simplices of a .simplices text as a set; count = the simplex lines.
std::set<CoordSimplex> SimplexSet(const std::string& text, size_t* count = nullptr) {
  std::istringstream in(text);
  std::string line, word;
  std::vector<std::string> lines;
  while (std::getline(in, line)) {
    const size_t at = line.find_first_not_of(" \t");
    if (at != std::string::npos && line[at] != '#') lines.push_back(line);
  }
  auto value = [&](size_t i, const std::string& key) {
    std::istringstream l(lines.at(i));
    std::string k;
    long v = -1;
    l >> k >> v;
    EXPECT_EQ(k, key);
    return v;
  };
  const long d = value(1, "dim"), grid = value(2, "grid"), nv = value(3, "vertices");
  std::vector<std::vector<uint64_t>> vertices;
  for (long v = 0; v < nv; ++v) {
    std::istringstream l(lines.at(4 + v));
    std::vector<uint64_t> c(d);
    for (uint64_t& x : c) {
      l >> x;
      x <<= 32 - grid;
    }
    vertices.push_back(c);
  }
  const long ns = value(4 + nv, "simplices");
  std::set<CoordSimplex> out;
  for (long t = 0; t < ns; ++t) {
    std::istringstream l(lines.at(5 + nv + t));
    CoordSimplex s(d + 1);
    for (auto& p : s) {
      size_t v;
      l >> v;
      p = vertices.at(v);
    }
    std::sort(s.begin(), s.end());
    out.insert(s);
  }
  if (count) *count = static_cast<size_t>(ns);
  return out;
}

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
  ExpectBadInput("triangulate --in in.cubes --out o.simplices --vtu o.vtu",
                 {"--vtu 'o.vtu': .vtu holds dim 2 or 3; the mesh has dim 4"});
  EXPECT_FALSE(fs::exists(P("o.simplices")));
  ExpectBadInput("triangulate --in in.cubes --out o.vtu",
                 {"--out 'o.vtu': .vtu holds dim 2 or 3; the mesh has dim 4"});
  EXPECT_FALSE(fs::exists(P("o.vtu")));
}

// Both binaries name the project's version (CMakeLists.txt) and the tree's
// commit, on stdout, exit 0.
TEST_F(CliTest, VersionNamesTheProjectVersion) {
  Result r = Run("--version");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::StartsWith("diamesh " DIAMESH_PROJECT_VERSION " ("));
  EXPECT_TRUE(r.out.ends_with(")\n")) << r.out;
  const std::string cmd = "'" DIAMESHD_BINARY "' --version >'" + P("d.out") + "'";
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 0);
  EXPECT_THAT(Slurp(P("d.out")), ::testing::StartsWith("diameshd " DIAMESH_PROJECT_VERSION " ("));
  // CITATION.cff repeats the version: it must be project()'s.
  EXPECT_THAT(Slurp(DIAMESH_SOURCE_DIR "/CITATION.cff"),
              HasSubstr("\nversion: " DIAMESH_PROJECT_VERSION "\n"));
}

// An output that exists keeps its mode, or is refused with its real
// reason and kept; one that cannot be written names why.
TEST_F(CliTest, OutputsKeepTheirModeOrSayWhyNot) {
  ASSERT_EQ(Run("generate --dim 2 --kind point --level 3 --out in.cubes").status, 0);
  Write("ro.simplices", "old\n");
  fs::permissions(P("ro.simplices"), fs::perms::owner_read | fs::perms::group_read |
                                          fs::perms::others_read);
  const Result r = Run("triangulate --in in.cubes --out ro.simplices");
  if (getuid() == 0) {
    // root may write a read-only file: it is replaced, and stays read-only.
    EXPECT_EQ(r.status, 0) << r.err;
    EXPECT_NE(Slurp(P("ro.simplices")), "old\n");
  } else {
    EXPECT_EQ(r.status, 2);
    EXPECT_THAT(r.err, HasSubstr("read-only"));
    EXPECT_EQ(Slurp(P("ro.simplices")), "old\n");
  }
  EXPECT_EQ(fs::status(P("ro.simplices")).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  // A file of /proc cannot be written: the reason is the file's, not that
  // of a temporary beside it.
  const Result proc = Run("triangulate --in in.cubes --out /proc/version.simplices");
  EXPECT_EQ(proc.status, 2);
  ExpectBadInput("generate --dim 2 --kind point --level 3 --out /proc/version",
                 {"cannot write '/proc/version': "});
  const Result p2 = Run("generate --dim 2 --kind point --level 3 --out /proc/version");
  EXPECT_THAT(p2.err, ::testing::AnyOf(HasSubstr("Permission denied"),
                                       HasSubstr("its temporary '/proc/version.tmp' cannot be created")));
  ExpectBadInput("triangulate --in in.cubes --out /nonexistent-dir/t.simplices",
                 {"cannot write '/nonexistent-dir/t.simplices': No such file or directory"});
}

// The format of a mesh output is its extension's, for every command; an
// unknown one is refused before any work, naming the known ones.
// triangulate --out F.diamonds encodes from the cubes (EncodeCubes, no
// simplex made): the file is byte for byte encode's (EncodeSimplices of the
// triangulation), in 2D to 4D, and the vertices are said not to be counted.
TEST_F(CliTest, TriangulateToDiamondsEncodesFromTheCubes) {
  for (int d = 2; d <= 4; ++d) {
    SCOPED_TRACE(d);
    ASSERT_EQ(Run("generate --dim " + std::to_string(d) + " --kind random --level " +
                  std::to_string(d == 4 ? 3 : 4) + " --seed 2 --out r.cubes").status, 0);
    Result r = Run("triangulate --in r.cubes --out t.diamonds");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("vertices:   not counted"));
    EXPECT_THAT(r.out, HasSubstr("encode from the cubes"));
    ASSERT_EQ(Run("encode --in r.cubes --out e.diamonds").status, 0);
    EXPECT_EQ(Slurp(P("t.diamonds")), Slurp(P("e.diamonds")));
    r = Run("triangulate --in r.cubes --out t.diamonds --json");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_THAT(r.out, HasSubstr("\"vertices\": null"));
  }
}

TEST_F(CliTest, MeshOutputsByExtension) {
  ASSERT_EQ(Run("generate --dim 3 --kind point --level 3 --out in.cubes").status, 0);
  for (const char* cmd : {"triangulate --in in.cubes", "decode --in in.diamonds"}) {
    ExpectBadInput(std::string(cmd) + " --out t.vtk",
                   {"--out 't.vtk': unknown extension", ".simplices", ".vtu"});
    ExpectBadInput(std::string(cmd) + " --out t.simplices --vtu t.txt",
                   {"--vtu 't.txt': expected a .vtu file"});
  }
  EXPECT_FALSE(fs::exists(P("t.vtk")));
  Result r = Run("triangulate --in in.cubes --out t.vtu");
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string vtu = Slurp(P("t.vtu"));
  EXPECT_TRUE(vtu.starts_with("<?xml")) << vtu.substr(0, 40);
  EXPECT_THAT(vtu, HasSubstr("compressor=\"vtkZLibDataCompressor\""));
  EXPECT_THAT(vtu, HasSubstr("Name=\"level\""));
  EXPECT_THAT(vtu, HasSubstr("Name=\"diamond_class\""));
  r = Run("triangulate --in in.cubes --out a.vtu --ascii");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(Slurp(P("a.vtu")), HasSubstr("format=\"ascii\""));
  ASSERT_EQ(Run("encode --in in.cubes --out in.diamonds").status, 0);
  r = Run("decode --in in.diamonds --out d.vtu");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(Slurp(P("d.vtu")), HasSubstr("Name=\"diamond_class\""));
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

// encode then decode gives the triangulation triangulate writes, in every
// dimension; triangulate and check read the .diamonds file too.
TEST_F(CliTest, EncodeDecodeMatchesTriangulate) {
  struct Case {
    const char* generate;
    bool vtu;
  };
  for (const Case& c : {Case{"--dim 2 --kind point --level 6 --seed 2", true},
                        Case{"--dim 3 --kind sphere --level 4", true},
                        Case{"--dim 4 --kind random --level 3 --seed 5", false}}) {
    SCOPED_TRACE(c.generate);
    fs::remove(P("d.vtu"));
    ASSERT_EQ(Run(std::string("generate ") + c.generate + " --out in.cubes").status, 0);
    ASSERT_EQ(Run("balance --in in.cubes --out balanced.cubes").status, 0);
    Result r = Run("triangulate --in in.cubes --out t.simplices");
    ASSERT_EQ(r.status, 0) << r.err;
    r = Run("encode --in in.cubes --out m.diamonds");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(r.err.empty()) << r.err;
    EXPECT_THAT(r.out, AllOf(HasSubstr("cubes:"), HasSubstr("simplices:"),
                             HasSubstr("diamonds:"), HasSubstr("simplices per diamond:"),
                             HasSubstr("in memory"), HasSubstr("serialized"),
                             HasSubstr("zstd -3"), HasSubstr("lz4"),
                             HasSubstr("explicit/encoding")));
    EXPECT_FALSE(fs::exists(P("m.diamonds.tmp")));
    r = Run(std::string("decode --in m.diamonds --out d.simplices") +
            (c.vtu ? " --vtu d.vtu" : ""));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_THAT(r.out, AllOf(HasSubstr("diamonds:"), HasSubstr("vertices:"),
                             HasSubstr("simplices:")));
    EXPECT_EQ(fs::exists(P("d.vtu")), c.vtu);
    if (c.vtu) {
      EXPECT_THAT(Slurp(P("d.vtu")), HasSubstr("diamond_class"));
    }
    size_t nt = 0, nd = 0;
    const std::set<CoordSimplex> t = SimplexSet(Slurp(P("t.simplices")), &nt);
    const std::set<CoordSimplex> dec = SimplexSet(Slurp(P("d.simplices")), &nd);
    EXPECT_EQ(nt, t.size());  // no duplicates
    EXPECT_EQ(nd, dec.size());
    EXPECT_GT(nt, 0u);
    EXPECT_TRUE(t == dec) << nt << " triangulated vs " << nd << " decoded simplices";

    // triangulate on the .diamonds file decodes it.
    r = Run("triangulate --in m.diamonds --out t2.simplices");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_TRUE(r.err.empty()) << r.err;
    EXPECT_EQ(Slurp(P("t2.simplices")), Slurp(P("d.simplices")));
    // check on the .diamonds file: the usual checks plus the record count.
    r = Run("check --mesh m.diamonds --cubes balanced.cubes");
    EXPECT_EQ(r.status, 0) << r.out << r.err;
    EXPECT_THAT(r.out, AllOf(HasSubstr("PASS diamonds"), HasSubstr("PASS conforming"),
                             HasSubstr("PASS volume"), HasSubstr("PASS theorem 5.1"),
                             Not(HasSubstr("hierarchy")), Not(HasSubstr("FAIL"))));
  }
}

TEST_F(CliTest, EncodeJsonAndNoBalance) {
  ASSERT_EQ(Run("generate --dim 3 --kind point --level 5 --seed 3 --out in.cubes").status, 0);
  Result r = Run("encode --in in.cubes --out m.diamonds --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::regex_match(r.out, std::regex("\\{[^{}]*\\}\n"))) << r.out;
  auto field = [&](const std::string& key) {
    std::smatch m;
    EXPECT_TRUE(std::regex_search(r.out, m, std::regex("\"" + key + "\": ([0-9.]+)")))
        << key << " in " << r.out;
    return m.empty() ? -1.0 : std::stod(m[1]);
  };
  const double simplices = field("simplices"), diamonds = field("diamonds");
  EXPECT_GT(simplices, 0);
  EXPECT_GT(diamonds, 0);
  EXPECT_NEAR(field("simplices_per_diamond"), simplices / diamonds, 1e-3);
  EXPECT_EQ(field("encoding_file_bytes"), static_cast<double>(fs::file_size(P("m.diamonds"))));
  EXPECT_EQ(field("explicit_memory_bytes"), simplices * 4 * 4 + field("vertices") * 3 * 4);
  for (const char* row : {"memory", "file", "zstd", "lz4"}) {
    const std::string k(row);
    EXPECT_GT(field("encoding_" + k + "_bytes"), 0) << k;
    EXPECT_NEAR(field("ratio_" + k),
                field("explicit_" + k + "_bytes") / field("encoding_" + k + "_bytes"), 1e-2)
        << k;
    EXPECT_NEAR(field("encoding_" + k + "_per_simplex"),
                field("encoding_" + k + "_bytes") / simplices, 1e-3)
        << k;
  }
  // An unbalanced input with --no-balance: exit 2, no output.
  ExpectBadInput("encode --in in.cubes --out o.diamonds --no-balance",
                 {"in.cubes:", "not edge-balanced", "(line "});
  EXPECT_FALSE(fs::exists(P("o.diamonds")));
  EXPECT_FALSE(fs::exists(P("o.diamonds.tmp")));
  // A balanced one encodes the same with --no-balance.
  ASSERT_EQ(Run("balance --in in.cubes --out balanced.cubes").status, 0);
  r = Run("encode --in balanced.cubes --out again.diamonds --no-balance");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(Slurp(P("again.diamonds")), Slurp(P("m.diamonds")));
}

TEST_F(CliTest, HierarchyThenCheck) {
  Result r = Run("hierarchy --dim 3 --level 5 --refine-point 0.3,0.4,0.5 "
                 "--refine-point 0.9,0.1,0.2 --depth 12 --out h.diamonds");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, AllOf(HasSubstr("refined diamonds:"), HasSubstr("records:"),
                           HasSubstr("simplices:"), HasSubstr("leaf depth 12")));
  r = Run("check --mesh h.diamonds");
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  EXPECT_THAT(r.out, AllOf(HasSubstr("diamond mesh"), HasSubstr("PASS diamonds"),
                           HasSubstr("PASS hierarchy"), HasSubstr("PASS conforming"),
                           HasSubstr("PASS volume"), HasSubstr("PASS shape classes"),
                           Not(HasSubstr("FAIL"))));
  r = Run("decode --in h.diamonds --out h.simplices --vtu h.vtu");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(P("h.vtu")));

  // Detected by its magic bytes whatever its name; --no-balance is ignored
  // with a note.
  fs::copy_file(P("h.diamonds"), P("h.bin"));
  r = Run("triangulate --in h.bin --out t.simplices --no-balance");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.err, AllOf(HasSubstr("note"), HasSubstr("--no-balance is ignored")));
  EXPECT_EQ(Slurp(P("t.simplices")), Slurp(P("h.simplices")));
  r = Run("check --mesh h.bin");
  EXPECT_EQ(r.status, 0) << r.out << r.err;

  // The maximum depth D*N - 1 in 2D, the JSON figures, depth 0 = the root.
  r = Run("hierarchy --dim 2 --level 4 --refine-point 0.1,0.2 --depth 7 --out f.diamonds "
          "--json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::regex_match(r.out, std::regex("\\{[^{}]*\\}\n"))) << r.out;
  EXPECT_THAT(r.out, AllOf(HasSubstr("\"refined\": "), HasSubstr("\"diamonds\": "),
                           HasSubstr("\"simplices\": ")));
  EXPECT_EQ(Run("check --mesh f.diamonds").status, 0);
  r = Run("hierarchy --dim 4 --level 2 --refine-point 0.5,0.5,0.5,0.5 --depth 0 "
          "--out root.diamonds --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, AllOf(HasSubstr("\"refined\": 0"), HasSubstr("\"diamonds\": 1,"),
                           HasSubstr("\"simplices\": 24")));
  EXPECT_EQ(Run("check --mesh root.diamonds").status, 0);
  // The finest grid of dim 2 (level 31): coordinates up to 2^31.
  r = Run("hierarchy --dim 2 --level 31 --refine-point 0.3,0.7 --refine-point 1,1 "
          "--depth 61 --out deep.diamonds");
  ASSERT_EQ(r.status, 0) << r.err;
  r = Run("check --mesh deep.diamonds");
  EXPECT_EQ(r.status, 0) << r.out << r.err;
}

TEST_F(CliTest, BadHierarchyFlags) {
  const std::string tail = " --depth 4 --out h.diamonds";
  ExpectBadInput("hierarchy --dim 3 --level 4 --refine-point 0.5,0.5" + tail,
                 {"--refine-point '0.5,0.5'", "expected 3", "got 2"});
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point 0.5,0.5,0.5" + tail,
                 {"expected 2", "got 3"});
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point 1.5,0.5" + tail,
                 {"1.5", "outside [0, 1]"});
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point=-0.1,0.5" + tail,
                 {"-0.1", "outside [0, 1]"});
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point 0.5,abc" + tail,
                 {"'abc' is not a number"});
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point 0.5,0.5x" + tail,
                 {"'0.5x' is not a number"});
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point 0.5,nan" + tail,
                 {"'nan' is not a number"});
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point 0.5, --depth 4 --out h.diamonds",
                 {"is not a number"});
  // A good point, then a bad one: still rejected before any work.
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point 0.5,0.5 --refine-point 2,2" + tail,
                 {"'2,2'", "outside [0, 1]"});
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point 0.5,0.5 --depth 8 --out h.diamonds",
                 {"--depth 8 is outside [0, 7]"});
  ExpectBadInput("hierarchy --dim 2 --level 4 --refine-point 0.5,0.5 --depth -1 --out h.diamonds",
                 {"--depth"});
  ExpectBadInput("hierarchy --dim 2 --level 0 --refine-point 0.5,0.5" + tail, {"--level 0"});
  ExpectBadInput("hierarchy --dim 3 --level 21 --refine-point 0.5,0.5,0.5" + tail,
                 {"--level 21 is outside [1, 20]"});
  ExpectBadInput("hierarchy --dim 7 --level 2 --refine-point 0.5,0.5" + tail, {"--dim 7"});
  ExpectBadInput("hierarchy --dim 2 --level 4" + tail, {"--refine-point"});
  EXPECT_FALSE(fs::exists(P("h.diamonds")));
}

TEST_F(CliTest, MalformedDiamondsFiles) {
  ASSERT_EQ(Run("generate --dim 3 --kind sphere --level 4 --out in.cubes").status, 0);
  ASSERT_EQ(Run("encode --in in.cubes --out m.diamonds").status, 0);
  const std::string good = Slurp(P("m.diamonds"));
  ASSERT_GT(good.size(), 64u);
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  Write("flipped.diamonds", flipped);
  Write("half.diamonds", good.substr(0, good.size() / 2));
  Write("nocrc.diamonds", good.substr(0, good.size() - 1));
  Write("header.diamonds", good.substr(0, 20));
  Write("magic.diamonds", good.substr(0, 5));
  Write("empty.diamonds", "");
  for (const char* name : {"flipped", "half", "nocrc", "header", "magic", "empty"}) {
    const std::string f = std::string(name) + ".diamonds";
    SCOPED_TRACE(f);
    for (const std::string& cmd : {"decode --in " + f + " --out o.simplices",
                                   "check --mesh " + f,
                                   "triangulate --in " + f + " --out o.simplices"}) {
      const Result r = Run(cmd);
      EXPECT_EQ(r.status, 2) << cmd << "\n" << r.out << r.err;
      EXPECT_TRUE(r.err.starts_with("diamesh: " + f + ": ")) << r.err;
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
      EXPECT_THAT(r.err, AnyOf(HasSubstr("checksum"), HasSubstr("truncated"))) << cmd;
    }
    EXPECT_FALSE(fs::exists(P("o.simplices")));
  }
  // Not a .diamonds file at all, by its name.
  Write("text.diamonds", "diamesh-simplices 1\n");
  ExpectBadInput("decode --in text.diamonds --out o.simplices",
                 {"text.diamonds: ", "not a .diamonds file"});
  ExpectBadInput("decode --in missing.diamonds --out o.simplices",
                 {"cannot open 'missing.diamonds'"});
  ExpectBadInput("decode --in m.diamonds --out o.simplices --vtu o.simplices",
                 {"name the same file"});
  // A .diamonds file in 4D has no .vtu.
  ASSERT_EQ(Run("generate --dim 4 --kind uniform --level 1 --out u.cubes").status, 0);
  ASSERT_EQ(Run("encode --in u.cubes --out u.diamonds").status, 0);
  ExpectBadInput("decode --in u.diamonds --out o.simplices --vtu o.vtu",
                 {".vtu holds dim 2 or 3", "dim 4"});
  EXPECT_FALSE(fs::exists(P("o.simplices")));
}


// ------------------------------------------------------------------ table1

// The integer after "KEY": in the JSON row of MESH ({"mesh": "MESH", ...}).
int64_t RowField(const std::string& json, const std::string& mesh, const std::string& key) {
  const size_t row = json.find("{\"mesh\": \"" + mesh + "\"");
  if (row == std::string::npos) return -1;
  const size_t end = json.find('}', row);
  const std::string text = json.substr(row, end - row);
  std::smatch m;
  if (!std::regex_search(text, m, std::regex("\"" + key + "\": (\\d+)"))) return -1;
  return std::stoll(m[1]);
}

TEST_F(CliTest, Table1SyntheticRowsAreConsistent) {
  const Result r = Run(
      "table1 --synthetic hydrogen --level 5 --error 0.02 --relative --json --iso 0.1 "
      "--surface-prefix s");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, AllOf(HasSubstr("\"pass\": true}"), Not(HasSubstr("\"pass\": false"))));
  const int64_t cubes = RowField(r.out, "C", "primitives");
  const int64_t tets_h = RowField(r.out, "sigma_h", "simplices");
  const int64_t tets_hv = RowField(r.out, "sigma_h_centres", "simplices");
  const int64_t tets_p = RowField(r.out, "sigma_p", "simplices");
  const int64_t tets_d = RowField(r.out, "sigma_d", "simplices");
  ASSERT_GT(cubes, 0);
  // Theorem 5.1: |C| d! <= |Sigma_h| <= |C| 2^d d!; the variant refines at
  // least every cube's centre (12 per cube).
  EXPECT_GE(tets_h, cubes * 6);
  EXPECT_LE(tets_h, cubes * 48);
  EXPECT_GE(tets_hv, cubes * 12);
  EXPECT_GT(tets_hv, tets_h);
  EXPECT_GT(tets_p, 0);
  EXPECT_GT(tets_d, 0);
  // Sigma_h's and Sigma_d's primitives are their .diamonds records, which
  // cannot outnumber the simplices.
  EXPECT_LE(RowField(r.out, "sigma_h", "primitives"), tets_h);
  EXPECT_LE(RowField(r.out, "sigma_d", "primitives"), tets_d);
  // Conforming meshes give watertight surfaces; the octree cell by cell
  // does not.
  EXPECT_THAT(r.out, HasSubstr("{\"mesh\": \"Sigma_h\", \"triangles\""));
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      r.out, m, std::regex("\\{\"mesh\": \"C\", \"triangles\": \\d+, \"vertices\": \\d+, "
                           "\"watertight\": false, \"open_interior_facets\": (\\d+)")))
      << r.out;
  EXPECT_GT(std::stoll(m[1]), 0);
  for (const char* mesh : {"Sigma_h", "Sigma_h'", "Sigma_p", "Sigma_d"}) {
    EXPECT_TRUE(std::regex_search(r.out, std::regex(std::string("\\{\"mesh\": \"") + mesh +
                                                    "\", \"triangles\": \\d+, \"vertices\": "
                                                    "\\d+, \"watertight\": true")))
        << mesh;
  }
  EXPECT_TRUE(fs::exists(P("s_sigma_h.ply")));
}

TEST_F(CliTest, Table1TargetCubesAndFourDimensions) {
  // A 4D time-varying field: no Sigma_p row, everything else checked.
  Result r = Run("table1 --synthetic sphere --dim 4 --level 3 --error 0.05 --relative --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, AllOf(HasSubstr("\"pass\": true}"), Not(HasSubstr("\"mesh\": \"sigma_p\""))));
  // --target-cubes: |C| within 1% of the target, or a note saying why not.
  r = Run("table1 --synthetic marschner-lobb --level 5 --target-cubes 3000 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const int64_t cubes = RowField(r.out, "C", "primitives");
  EXPECT_GE(cubes, 2970);
  EXPECT_LE(cubes, 3030);
}

TEST_F(CliTest, Table1BadInput) {
  ExpectBadInput("table1 --synthetic hydrogen --level 5", {"exactly one of --error"});
  ExpectBadInput("table1 --level 5 --error 1", {"exactly one of --volume FILE and --synthetic"});
  ExpectBadInput("table1 --volume nowhere.raw --dims 4,4,4 --type uint8 --error 1",
                 {"cannot open 'nowhere.raw'"});
  Write("v.raw", std::string(60, 'x'));
  ExpectBadInput("table1 --volume v.raw --dims 4,4,4 --type uint8 --error 1",
                 {"v.raw", "expected 64 bytes"});
  ExpectBadInput("table1 --volume v.raw --dims 4,4,4 --error 1", {"--type"});
  ExpectBadInput("table1 --synthetic nothing --level 5 --error 1", {"nothing"});
}

TEST_F(CliTest, Table1FuelRow) {
  const std::string fuel =
      std::string(DIAMESH_DATA_DIR) + "/fuel_64x64x64_uint8.raw";
  if (!fs::exists(fuel)) GTEST_SKIP() << "skipped: " << fuel << " is absent";
  const Result r = Run("table1 --volume '" + fuel + "' --target-cubes 15300 --json");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\"pass\": true}"));
  // The paper's |C| = 15.3K; Sigma_h' (every cube's centre refined) matches
  // its 218K tetrahedra within 1%, Sigma_p its 206K within 3%.
  EXPECT_NEAR(RowField(r.out, "C", "primitives"), 15300, 153);
  EXPECT_NEAR(RowField(r.out, "sigma_h_centres", "simplices"), 218000, 2180);
  EXPECT_NEAR(RowField(r.out, "sigma_p", "simplices"), 206000, 6180);
}

// --- refusing what cannot fit (issue 17, part 5) ---

// The number N in "LABEL N" of a command's output, or -1.
long long OutputNumber(const std::string& out, const std::string& label) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex(label + " *([0-9]+)"))) return -1;
  return std::stoll(m[1]);
}

double SecondsOf(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

TEST_F(CliTest, GenerateRefusesWhatCannotFitAtOnce) {
  // Each of these would take minutes and every byte of memory before
  // failing; the default limit comes from the machine's memory.
  for (const auto& [d, level] : {std::pair{3, 19}, std::pair{6, 8}, std::pair{2, 30}}) {
    const std::string args = "generate --dim " + std::to_string(d) +
                             " --kind uniform --level " + std::to_string(level) +
                             " --out u.cubes";
    const double s = SecondsOf([&] {
      ExpectBadInput(args, {"would make " + std::to_string(uint64_t{1} << (d * level)) +
                                " ",
                            "cubes, over the limit of", "half of this machine's memory",
                            "--max-cells"});
    });
    EXPECT_LT(s, 5.0) << args;
    EXPECT_FALSE(fs::exists(P("u.cubes")));
  }
  // A random mesh is counted (nothing stored) until past the limit.
  const double s = SecondsOf([&] {
    ExpectBadInput("generate --dim 3 --kind random --level 19 --out r.cubes",
                   {"would make at least", "over the limit of"});
  });
  EXPECT_LT(s, 30.0);
}

TEST_F(CliTest, GenerateMaxCellsIsExactForExactCounts) {
  // 2^(3*3) = 512 cubes: 512 fits, 511 does not.
  Result r = Run("generate --dim 3 --kind uniform --level 3 --max-cells 512 --out u.cubes");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(OutputNumber(r.out, "generated"), 512);
  ExpectBadInput("generate --dim 3 --kind uniform --level 3 --max-cells 511 --out v.cubes",
                 {"would make 512 cubes, over the limit of 511 cubes (--max-cells)"});
  // Kinds with a bound are counted when the bound is over: the actual size
  // fits exactly, one less does not.
  for (const std::string kind : {"sphere", "random", "point"}) {
    const std::string base = "generate --dim 4 --kind " + kind + " --level 4 --seed 3 ";
    r = Run(base + "--out a.cubes");
    ASSERT_EQ(r.status, 0) << r.err;
    const long long n = OutputNumber(r.out, "generated");
    ASSERT_GT(n, 1) << r.out;
    r = Run(base + "--max-cells " + std::to_string(n) + " --out b.cubes");
    EXPECT_EQ(r.status, 0) << kind << ": " << r.err;
    EXPECT_EQ(Slurp(P("a.cubes")), Slurp(P("b.cubes"))) << kind;
    ExpectBadInput(base + "--max-cells " + std::to_string(n - 1) + " --out c.cubes",
                   {"over the limit of " + std::to_string(n - 1) + " cubes"});
  }
}

TEST_F(CliTest, TriangulateDecodeAndBalanceRefuseOverMaxCells) {
  ASSERT_EQ(Run("generate --dim 3 --kind sphere --level 4 --out s.cubes").status, 0);
  Result r = Run("triangulate --in s.cubes --out s.simplices");
  ASSERT_EQ(r.status, 0) << r.err;
  const long long simplices = OutputNumber(r.out, "simplices:");
  ASSERT_GT(simplices, 0) << r.out;
  // The exact count (closed form) decides: the actual size fits.
  r = Run("triangulate --in s.cubes --out t.simplices --max-cells " + std::to_string(simplices));
  EXPECT_EQ(r.status, 0) << r.err;
  ExpectBadInput("triangulate --in s.cubes --out u.simplices --max-cells " +
                     std::to_string(simplices - 1),
                 {"would make " + std::to_string(simplices) + " simplices, over the limit of " +
                  std::to_string(simplices - 1)});
  EXPECT_FALSE(fs::exists(P("u.simplices")));
  // encode triangulates the same way; decode knows its count from the records.
  ASSERT_EQ(Run("encode --in s.cubes --out s.diamonds").status, 0);
  ExpectBadInput("encode --in s.cubes --out e.diamonds --max-cells 10",
                 {"over the limit of 10 simplices"});
  r = Run("decode --in s.diamonds --out d.simplices --max-cells " + std::to_string(simplices));
  EXPECT_EQ(r.status, 0) << r.err;
  ExpectBadInput("decode --in s.diamonds --out f.simplices --max-cells " +
                     std::to_string(simplices - 1),
                 {"decoding", "would make " + std::to_string(simplices) + " simplices"});
  // The balancer counts its result before it builds it: the exact size
  // fits, one less is refused with a count it reached, and no file is left.
  r = Run("balance --in s.cubes --out b.cubes");
  ASSERT_EQ(r.status, 0) << r.err;
  const long long out = OutputNumber(r.out, "cubes out:");
  ASSERT_GT(out, 1) << r.out;
  ExpectBadInput("balance --in s.cubes --out c.cubes --max-cells " + std::to_string(out - 1),
                 {"balancing 's.cubes'", "would make at least",
                  "over the limit of " + std::to_string(out - 1) + " cubes (--max-cells)"});
  EXPECT_FALSE(fs::exists(P("c.cubes")));
  r = Run("balance --in s.cubes --out c.cubes --max-cells " + std::to_string(out));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(Slurp(P("b.cubes")), Slurp(P("c.cubes")));
}

TEST_F(CliTest, HelpSaysWhatFits) {
  const Result r = Run("generate --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_THAT(r.out, AllOf(HasSubstr("--max-cells"), HasSubstr("half of this machine's memory"),
                           HasSubstr("the finest uniform level that fits: d=2:")));
  EXPECT_THAT(Run("triangulate --help").out, HasSubstr("simplices"));
}

// Slice flags are checked before any work, in words.
TEST_F(CliTest, SliceFlagsCheckedFirst) {
  ASSERT_EQ(Run("generate --dim 4 --kind point --level 3 --out p.cubes").status, 0);
  ExpectBadInput("triangulate --in p.cubes --out p.vtu --slice t=0.5 --slice 4=0.25",
                 {"--slice: axis 4 is cut twice"});
  ExpectBadInput("triangulate --in p.cubes --out p.pvd --slice t=0.5 --series t=4",
                 {"--series: axis 4 is also cut by --slice"});
  ExpectBadInput("triangulate --in p.cubes --out p.pvd", {"give --series AXIS=FRAMES"});
  ExpectBadInput("triangulate --in p.cubes --out p.pvd --vtu p.vtu --series t=4",
                 {"--vtu cannot go with it"});
  ExpectBadInput("triangulate --in p.cubes --out p.simplices --slice t=0.5",
                 {"off the grid that .simplices holds"});
  ExpectBadInput("triangulate --in p.cubes --out p.vtu --slice t=2", {"outside [0, 1]"});
  ExpectBadInput("triangulate --in p.cubes --out p.vtu --series t=1", {"FRAMES in [2, 10000]"});
  EXPECT_FALSE(fs::exists(P("p.vtu")));
  EXPECT_EQ(Run("triangulate --in p.cubes --out p.vtu --slice t=0.5").status, 0);
}

// diamesh help [COMMAND] prints what --help prints.
TEST_F(CliTest, HelpCommand) {
  Result r = Run("help");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out, Run("--help").out);
  for (const char* sub : {"balance", "extract", "health"}) {
    r = Run(std::string("help ") + sub);
    EXPECT_EQ(r.status, 0) << sub;
    EXPECT_EQ(r.out, Run(std::string(sub) + " --help").out) << sub;
    EXPECT_THAT(r.out, HasSubstr(std::string("Usage: diamesh ") + sub));
  }
  ExpectBadInput("help nope", {"help: unknown subcommand 'nope'"});
}

// "-" is stdin and stdout: a pipeline gives the files' results, the data
// alone on stdout and the status lines on stderr.
TEST_F(CliTest, DashIsStdinAndStdout) {
  ASSERT_EQ(Run("generate --dim 3 --kind sphere --level 4 --out s.cubes").status, 0);
  ASSERT_EQ(Run("balance --in s.cubes --out b.cubes").status, 0);
  ASSERT_EQ(Run("triangulate --in b.cubes --out t.simplices").status, 0);
  ASSERT_EQ(Run("encode --in b.cubes --out e.diamonds").status, 0);
  const std::string dir = dir_.string();
  auto sh = [&](const std::string& line) {
    const std::string cmd = "cd '" + dir + "' && " + line;
    return std::system(cmd.c_str());
  };
  const std::string d = "'" DIAMESH_CLI "'";
  ASSERT_EQ(sh(d + " generate --dim 3 --kind sphere --level 4 --out - 2>gen.err | " + d +
               " balance --in - --out - 2>bal.err | " + d +
               " triangulate --in - --out - --json 2>tri.err >p.simplices"),
            0);
  EXPECT_TRUE(Slurp(P("p.simplices")) == Slurp(P("t.simplices")));
  EXPECT_THAT(Slurp(P("bal.err")), HasSubstr("cubes out:"));
  EXPECT_THAT(Slurp(P("tri.err")), HasSubstr("\"simplices\": "));
  ASSERT_EQ(sh(d + " encode --in - --out - <b.cubes 2>/dev/null | " + d +
               " decode --in - --out - >q.simplices 2>dec.err"),
            0);
  ASSERT_EQ(Run("decode --in e.diamonds --out d.simplices").status, 0);
  EXPECT_TRUE(Slurp(P("q.simplices")) == Slurp(P("d.simplices")));
  ASSERT_EQ(sh(d + " check --mesh - --cubes b.cubes <t.simplices >check.out 2>&1"), 0)
      << Slurp(P("check.out"));
  // Read errors name <stdin>; two outputs cannot share stdout; flags whose
  // file cannot be a stream refuse "-".
  ASSERT_NE(sh("printf 'diamesh-cubes 1\\ndim 2\\n1 0 0\\n' | " + d +
               " balance --in - --out x.cubes 2>bad.err"),
            0);
  EXPECT_THAT(Slurp(P("bad.err")), HasSubstr("<stdin>:"));
  ExpectBadInput("triangulate --in b.cubes --out - --vtu -", {"name the same file '-'"});
  ExpectBadInput("table1 --synthetic torus --level 3 --error 0.1 --vtu-prefix -",
                 {"--vtu-prefix '-': this flag needs a file name"});
}

}  // namespace
