// ReadVolumeFile: how the CLI opens volumes (upload, table1), and the
// messages for bad paths and flags.
#include "cli/file_io.h"

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace diamesh::cli {
namespace {

using ::testing::HasSubstr;

class ReadVolumeFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("file_io_test_" + std::to_string(getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& bytes) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
  }

  std::filesystem::path dir_;
};

std::string Bytes(int n) {
  std::string s;
  for (int i = 0; i < n; ++i) s.push_back(static_cast<char>(i));
  return s;
}

TEST_F(ReadVolumeFileTest, RawWithFlags) {
  const std::string path = Write("v.raw", Bytes(2 * 3 * 4));
  std::string description;
  absl::StatusOr<ScalarField> f = ReadVolumeFile({path, "2,3,4", "uint8", ""}, &description);
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->dim, 3);
  EXPECT_EQ(f->size[0], 2);
  EXPECT_EQ(f->size[2], 4);
  EXPECT_EQ(f->values[23], 23.0f);
  EXPECT_EQ(description, "uint8");
  // XxYxZ is accepted as well.
  EXPECT_TRUE(ReadVolumeFile({path, "2x3x4", "uint8", ""}).ok());
}

TEST_F(ReadVolumeFileTest, RawShapeFromName) {
  const std::string path = Write("blob_2x2x2_uint16be.raw", Bytes(16));
  std::string description;
  absl::StatusOr<ScalarField> f = ReadVolumeFile({path, "", "", ""}, &description);
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->SampleCount(), 8);
  EXPECT_EQ(f->values[1], 2 * 256 + 3);  // big-endian bytes 02 03
  EXPECT_EQ(description, "uint16 big-endian");
}

TEST_F(ReadVolumeFileTest, BadPathsAndFlagsAreNamed) {
  const std::string raw = Write("v.raw", Bytes(8));
  struct Case {
    VolumeFileSpec spec;
    absl::StatusCode code;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{dir_.string(), "", "", ""}, absl::StatusCode::kInvalidArgument, "it is a directory"},
      {{(dir_ / "missing.raw").string(), "2,2,2", "uint8", ""},
       absl::StatusCode::kNotFound,
       "cannot open"},
      {{raw, "", "", ""}, absl::StatusCode::kInvalidArgument, "is not named NAME_XxYxZ_TYPE"},
      {{raw, "2,2,2", "", ""}, absl::StatusCode::kInvalidArgument, "--type"},
      {{raw, "2,0,2", "uint8", ""}, absl::StatusCode::kInvalidArgument,
       "'0' is not a positive integer"},
      {{raw, "2,two,2", "uint8", ""}, absl::StatusCode::kInvalidArgument, "'two'"},
      {{raw, "8", "uint8", ""}, absl::StatusCode::kInvalidArgument, "1 values; expected 2 to"},
      {{raw, "2,2,2", "int7", ""}, absl::StatusCode::kInvalidArgument, "--type 'int7'"},
      {{raw, "2,2,2", "uint8", "middle"}, absl::StatusCode::kInvalidArgument,
       "--endian 'middle'"},
      {{raw, "3,3,3", "uint8", ""}, absl::StatusCode::kInvalidArgument, "expected 27 bytes"},
      {{Write("h.nrrd", "NRRD0004\n"), "2,2,2", "", ""}, absl::StatusCode::kInvalidArgument,
       "a NRRD header gives them"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<ScalarField> f = ReadVolumeFile(c.spec);
    ASSERT_FALSE(f.ok()) << c.message;
    EXPECT_EQ(f.status().code(), c.code) << f.status();
    EXPECT_THAT(std::string(f.status().message()), HasSubstr(c.message));
  }
}

TEST_F(ReadVolumeFileTest, NrrdWithDetachedData) {
  Write("d.raw", Bytes(8));
  const std::string header = Write(
      "d.nhdr",
      "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: d.raw\n");
  std::string description;
  absl::StatusOr<ScalarField> f = ReadVolumeFile({header, "", "", ""}, &description);
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->values[7], 7.0f);
  EXPECT_EQ(description, "NRRD");
  // A detached file that is missing is named.
  std::filesystem::remove(dir_ / "d.raw");
  f = ReadVolumeFile({header, "", "", ""});
  ASSERT_FALSE(f.ok());
  EXPECT_THAT(std::string(f.status().message()), HasSubstr("d.raw"));
}

}  // namespace
}  // namespace diamesh::cli
