#include "core/io/line_reader.h"

#include <algorithm>
#include <charconv>
#include <cstring>
#include <memory>

#include "absl/strings/str_cat.h"

namespace diamesh {
namespace {

// Reads go in chunks of up to 1 MiB. The buffer is not zero-filled, so a
// small file touches only the pages its bytes land on (a zero-filled
// megabyte was 256 fresh pages, about 1 ms on this project's VM).
constexpr size_t kChunk = size_t{1} << 20;

bool IsBlank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

}  // namespace

LineReader::LineReader(std::istream& is, std::string_view source_name)
    : is_(is),
      source_(source_name),
      buf_(std::make_unique_for_overwrite<char[]>(kChunk)),
      capacity_(kChunk) {
  if (!is_) failed_ = eof_ = true;
}

bool LineReader::Fill() {
  if (eof_) return false;
  if (begin_ > 0) {
    std::memmove(buf_.get(), buf_.get() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  if (capacity_ - end_ < kChunk / 2) {  // a line longer than half a chunk
    auto bigger = std::make_unique_for_overwrite<char[]>(capacity_ * 2);
    std::memcpy(bigger.get(), buf_.get(), end_);
    buf_ = std::move(bigger);
    capacity_ *= 2;
  }
  is_.read(buf_.get() + end_, static_cast<std::streamsize>(capacity_ - end_));
  const size_t n = static_cast<size_t>(is_.gcount());
  end_ += n;
  if (is_.bad()) failed_ = true;
  if (n == 0 || !is_) eof_ = true;
  return n > 0;
}

bool LineReader::NextPhysical() {
  size_t scanned = begin_;
  while (true) {
    const char* base = buf_.get();
    const void* nl = std::memchr(base + scanned, '\n', end_ - scanned);
    if (nl != nullptr) {
      const size_t pos = static_cast<const char*>(nl) - base;
      line_ = std::string_view(base + begin_, pos - begin_);
      begin_ = pos + 1;
      has_newline_ = true;
      ++line_number_;
      return true;
    }
    if (eof_ || failed_) {
      if (begin_ == end_ || failed_) return false;
      line_ = std::string_view(base + begin_, end_ - begin_);
      begin_ = end_;
      has_newline_ = false;
      ++line_number_;
      return true;
    }
    const size_t offset = scanned - begin_;
    Fill();
    scanned = begin_ + offset;
  }
}

bool LineReader::Next() {
  while (NextPhysical()) {
    size_t i = 0;
    while (i < line_.size() && IsBlank(line_[i])) ++i;
    if (i == line_.size() || line_[i] == '#') continue;
    return true;
  }
  return false;
}

absl::Status LineReader::Error(std::string_view what) const {
  return ErrorAt(line_number_, what);
}

absl::Status LineReader::ErrorAt(int64_t line, std::string_view what) const {
  return absl::InvalidArgumentError(
      absl::StrCat(source_, ":", std::max<int64_t>(line, 1), ": ", std::string(what)));
}

absl::Status LineReader::EndOfInput(std::string_view what) const {
  if (failed_) {
    return absl::DataLossError(
        absl::StrCat(source_, ":", std::max<int64_t>(line_number_, 1),
                     ": read error: the input stream failed"));
  }
  return Error(what);
}

int SplitFields(std::string_view line, std::string_view* out, int max) {
  int n = 0;
  size_t i = 0;
  const size_t size = line.size();
  while (true) {
    while (i < size && IsBlank(line[i])) ++i;
    if (i == size) return n;
    const size_t start = i;
    while (i < size && !IsBlank(line[i])) ++i;
    if (n < max) out[n] = line.substr(start, i - start);
    ++n;
  }
}

ParseIntResult ParseInt64(std::string_view field, int64_t* value) {
  const char* end = field.data() + field.size();
  auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  if (ec == std::errc::result_out_of_range) return ParseIntResult::kTooLarge;
  if (ec != std::errc() || ptr != end) return ParseIntResult::kNotInteger;
  return ParseIntResult::kOk;
}

ParseIntResult ParseUint64(std::string_view field, uint64_t* value) {
  const char* end = field.data() + field.size();
  auto [ptr, ec] = std::from_chars(field.data(), end, *value);
  if (ec == std::errc::result_out_of_range) return ParseIntResult::kTooLarge;
  if (ec != std::errc() || ptr != end) return ParseIntResult::kNotInteger;
  return ParseIntResult::kOk;
}

std::string DescribeBadInt(std::string_view what, std::string_view field,
                           ParseIntResult r, bool non_negative) {
  if (r == ParseIntResult::kTooLarge) {
    return absl::StrCat(std::string(what), " '", QuoteForMessage(field),
                        "' is too large");
  }
  return absl::StrCat(std::string(what), " '", QuoteForMessage(field), "' is not ",
                      non_negative ? "a non-negative integer" : "an integer");
}

std::string QuoteForMessage(std::string_view text) {
  constexpr size_t kMax = 60;
  // Trim blanks at both ends: they only confuse the message.
  size_t b = 0, e = text.size();
  while (b < e && IsBlank(text[b])) ++b;
  while (e > b && IsBlank(text[e - 1])) --e;
  text = text.substr(b, e - b);
  std::string out;
  for (size_t i = 0; i < text.size() && i < kMax; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    out.push_back(c >= 0x20 && c < 0x7f ? static_cast<char>(c) : '?');
  }
  if (text.size() > kMax) out += "...";
  return out;
}

absl::Status ReadHeaderLine(LineReader& r, std::string_view magic, int version,
                            std::string_view other_magic) {
  const std::string expected = absl::StrCat("'", std::string(magic), " ", version, "'");
  if (!r.Next()) {
    return r.EndOfInput(absl::StrCat("the input is empty: expected the header ",
                                     expected));
  }
  std::string_view f[2];
  const int n = SplitFields(r.line(), f, 2);
  if (f[0] != magic) {
    std::string hint;
    if (!other_magic.empty() && f[0] == other_magic) {
      hint = absl::StrCat(" (this is a ", std::string(other_magic), " file)");
    }
    return r.Error(absl::StrCat("expected the header ", expected, ", got '",
                                QuoteForMessage(r.line()), "'", hint));
  }
  if (n < 2) {
    return r.Error(absl::StrCat("expected the header ", expected,
                                ", got no version: '", QuoteForMessage(r.line()),
                                "'"));
  }
  int64_t v = 0;
  if (ParseInt64(f[1], &v) != ParseIntResult::kOk || v != version) {
    return r.Error(absl::StrCat("unsupported ", std::string(magic), " version '",
                                QuoteForMessage(f[1]), "': this reader knows version ",
                                version));
  }
  if (n > 2) {
    std::string_view rest[3];
    SplitFields(r.line(), rest, 3);
    return r.Error(absl::StrCat("trailing garbage '", QuoteForMessage(rest[2]),
                                "' after the header ", expected));
  }
  return absl::OkStatus();
}

absl::Status ReadKeyLine(LineReader& r, std::string_view key, int64_t lo,
                         int64_t hi, std::string_view expected,
                         std::string_view after, int64_t* value) {
  if (!r.Next()) {
    return r.EndOfInput(absl::StrCat("the input ends after ", std::string(after),
                                     ": expected ", std::string(expected),
                                     " (truncated file?)"));
  }
  std::string_view f[3];
  const int n = SplitFields(r.line(), f, 3);
  int64_t v = 0;
  const bool good = n >= 2 && f[0] == key &&
                    ParseInt64(f[1], &v) == ParseIntResult::kOk && v >= lo &&
                    v <= hi;
  if (!good) {
    return r.Error(absl::StrCat("expected ", std::string(expected), ", got '",
                                QuoteForMessage(r.line()), "'"));
  }
  if (n > 2) {
    return r.Error(absl::StrCat("trailing garbage '", QuoteForMessage(f[2]),
                                "' after '", std::string(key), " ", v, "'"));
  }
  *value = v;
  return absl::OkStatus();
}

}  // namespace diamesh
