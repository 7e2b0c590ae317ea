#include "cli/progress.h"

#include <fcntl.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

namespace diamesh::cli {
namespace {

using ::testing::EndsWith;
using ::testing::HasSubstr;

// What f writes on stderr (fd 2 pointed at a file meanwhile).
template <typename F>
std::string Stderr(F&& f) {
  const std::string path = ::testing::TempDir() + "/progress_stderr";
  std::fflush(stderr);
  const int saved = ::dup(2);
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  ::dup2(fd, 2);
  ::close(fd);
  f();
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  std::stringstream text;
  text << std::ifstream(path).rdbuf();
  return text.str();
}

TEST(StageProgress, DrawsTheStageAndClearsTheLine) {
  const std::string text = Stderr([] {
    StageProgress p("triangulate", /*enabled=*/1, std::chrono::milliseconds(0));
    p.Stage("balancing");
    std::this_thread::sleep_for(std::chrono::milliseconds(450));
    p.Stage("writing x.vtu");
    std::this_thread::sleep_for(std::chrono::milliseconds(450));
  });
  EXPECT_THAT(text, HasSubstr("\rtriangulate: balancing, 0."));
  EXPECT_THAT(text, HasSubstr("\rtriangulate: writing x.vtu, "));
  EXPECT_THAT(text, EndsWith("\r\033[K"));
}

// Quick runs print nothing; nor does a run whose stderr is not a terminal.
TEST(StageProgress, SilentWhenQuickOrPiped) {
  EXPECT_EQ(Stderr([] {
              StageProgress p("generate", /*enabled=*/1);
              p.Stage("generating cubes");
            }),
            "");
  EXPECT_EQ(Stderr([] {
              StageProgress p("generate", /*enabled=*/-1, std::chrono::milliseconds(0));
              p.Stage("generating cubes");
              std::this_thread::sleep_for(std::chrono::milliseconds(300));
            }),
            "");
}

TEST(Progress, CountsOnlyOnATerminal) {
  EXPECT_THAT(Stderr([] {
                Progress p("uploading cubes", 1);
                p.Update(5, 10);
              }),
              HasSubstr("\ruploading cubes:  50% (5 of 10)"));
  EXPECT_EQ(Stderr([] {
              Progress p("uploading cubes");  // stderr is a file here
              p.Update(5, 10);
            }),
            "");
}

}  // namespace
}  // namespace diamesh::cli
