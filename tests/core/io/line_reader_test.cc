#include "core/io/line_reader.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace diamesh {
namespace {

struct Line {
  std::string text;
  int64_t number;
};

// Every meaningful line of the text, with its physical line number.
std::vector<Line> ReadAll(const std::string& text) {
  std::istringstream is(text);
  LineReader r(is, "in.txt");
  std::vector<Line> out;
  while (r.Next()) out.push_back({std::string(r.line()), r.line_number()});
  EXPECT_FALSE(r.failed());
  return out;
}

TEST(LineReader, SkipsBlankAndCommentLinesAndCountsPhysicalLines) {
  const std::vector<Line> lines = ReadAll("a 1\n\n# note\n   \n  # indented note\nb 2\n");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].text, "a 1");
  EXPECT_EQ(lines[0].number, 1);
  EXPECT_EQ(lines[1].text, "b 2");
  EXPECT_EQ(lines[1].number, 6);
}

TEST(LineReader, EmptyInputHasNoLines) {
  std::istringstream is("");
  LineReader r(is, "empty.txt");
  EXPECT_FALSE(r.Next());
  EXPECT_EQ(r.line_number(), 0);
  EXPECT_FALSE(r.failed());
  EXPECT_EQ(r.EndOfInput("expected a header").message(), "empty.txt:1: expected a header");
}

TEST(LineReader, LastLineWithoutNewlineIsFlagged) {
  std::istringstream is("first\nlast");
  LineReader r(is, "t.txt");
  ASSERT_TRUE(r.Next());
  EXPECT_TRUE(r.has_newline());
  ASSERT_TRUE(r.Next());
  EXPECT_EQ(r.line(), "last");
  EXPECT_FALSE(r.has_newline());
  EXPECT_EQ(r.line_number(), 2);
  EXPECT_FALSE(r.Next());
}

TEST(LineReader, CrlfLinesSplitLikeLfLines) {
  const std::vector<Line> lines = ReadAll("dim 3\r\n\r\n1 2 3\r\n");
  ASSERT_EQ(lines.size(), 2u);
  std::string_view f[4];
  EXPECT_EQ(SplitFields(lines[0].text, f, 4), 2);
  EXPECT_EQ(f[0], "dim");
  EXPECT_EQ(f[1], "3");
  EXPECT_EQ(SplitFields(lines[1].text, f, 4), 3);
  EXPECT_EQ(f[2], "3");
  EXPECT_EQ(lines[1].number, 3);
}

// Lines of every length, in an input of several 1 MiB read chunks, cross
// the chunks' boundaries at every offset.
TEST(LineReader, RandomLinesAcrossBufferBoundariesReadBack) {
  std::mt19937 rng(20261217);
  std::uniform_int_distribution<int> kind(0, 9), len(0, 300), ch('a', 'z');
  std::string text;
  std::vector<Line> expected;
  int64_t number = 0;
  while (text.size() < (size_t{5} << 20)) {
    ++number;
    const int k = kind(rng);
    if (k == 0) {
      text += "\n";  // blank
      continue;
    }
    if (k == 1) {
      text += "# comment\n";
      continue;
    }
    std::string s(1, static_cast<char>(ch(rng)));
    s.resize(1 + len(rng) * (k == 2 ? 40 : 1), 'x');
    text += s + "\n";
    expected.push_back({s, number});
  }
  const std::vector<Line> got = ReadAll(text);
  ASSERT_EQ(got.size(), expected.size());
  for (size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].text, expected[i].text) << "line " << expected[i].number;
    ASSERT_EQ(got[i].number, expected[i].number);
  }
}

TEST(LineReader, LineLongerThanTheLargestChunkReadsWhole) {
  const std::string long_line(size_t{3} << 20, 'q');
  const std::vector<Line> lines = ReadAll("short\n" + long_line + "\nend");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1].text, long_line);
  EXPECT_EQ(lines[1].number, 2);
  EXPECT_EQ(lines[2].text, "end");
}

// A stream buffer that hands out its text, then fails as a broken disk or
// pipe would.
class FailingBuf : public std::streambuf {
 public:
  explicit FailingBuf(std::string text) : text_(std::move(text)) {
    setg(text_.data(), text_.data(), text_.data() + text_.size());
  }

 protected:
  int_type underflow() override { throw std::runtime_error("device error"); }

 private:
  std::string text_;
};

TEST(LineReader, AStreamThatFailsIsAReadErrorNotAnEnd) {
  std::string text;
  std::vector<std::string> all;
  for (int i = 1; i <= 400000; ++i) {  // 5.3 MB: several reads
    all.push_back("line " + std::to_string(i));
    text += all.back() + "\n";
  }
  FailingBuf buf(text + "partial");
  std::istream is(&buf);
  LineReader r(is, "disk.cubes");
  std::vector<std::string> lines;
  while (r.Next()) lines.emplace_back(r.line());
  EXPECT_TRUE(r.failed());
  // What is handed out before the failure is a prefix of the real lines,
  // never a line cut short; the read that failed is lost.
  ASSERT_FALSE(lines.empty());
  ASSERT_LT(lines.size(), all.size());
  EXPECT_TRUE(std::equal(lines.begin(), lines.end(), all.begin()));
  const absl::Status st = r.EndOfInput("unused");
  EXPECT_EQ(st.code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(st.message(),
            "disk.cubes:" + std::to_string(std::max<size_t>(lines.size(), 1)) +
                ": read error: the input stream failed");
}

TEST(LineReader, ABadStreamFailsAtOnce) {
  std::istringstream is("text\n");
  is.setstate(std::ios::badbit);
  LineReader r(is, "bad.txt");
  EXPECT_FALSE(r.Next());
  EXPECT_TRUE(r.failed());
  EXPECT_EQ(r.EndOfInput("unused").code(), absl::StatusCode::kDataLoss);
}

TEST(SplitFields, CountsAllFieldsAndStoresAtMostMax) {
  std::string_view f[2];
  EXPECT_EQ(SplitFields(" \t a  bb\tccc \f", f, 2), 3);
  EXPECT_EQ(f[0], "a");
  EXPECT_EQ(f[1], "bb");
  EXPECT_EQ(SplitFields("   ", f, 2), 0);
}

TEST(ParseInt, WholeFieldsOnly) {
  int64_t v = 0;
  EXPECT_EQ(ParseInt64("-42", &v), ParseIntResult::kOk);
  EXPECT_EQ(v, -42);
  EXPECT_EQ(ParseInt64("+42", &v), ParseIntResult::kNotInteger);
  EXPECT_EQ(ParseInt64("42x", &v), ParseIntResult::kNotInteger);
  EXPECT_EQ(ParseInt64("", &v), ParseIntResult::kNotInteger);
  EXPECT_EQ(ParseInt64("9223372036854775808", &v), ParseIntResult::kTooLarge);
  uint64_t u = 0;
  EXPECT_EQ(ParseUint64("18446744073709551615", &u), ParseIntResult::kOk);
  EXPECT_EQ(u, ~uint64_t{0});
  EXPECT_EQ(ParseUint64("-1", &u), ParseIntResult::kNotInteger);
  EXPECT_EQ(ParseUint64("18446744073709551616", &u), ParseIntResult::kTooLarge);
  EXPECT_EQ(DescribeBadInt("level", "1e3", ParseIntResult::kNotInteger, true),
            "level '1e3' is not a non-negative integer");
}

}  // namespace
}  // namespace diamesh
