// Line-oriented reading of the project's text formats (.cubes, .simplices).
//
// LineReader streams an std::istream in large chunks and hands out its
// meaningful lines: blank lines and lines whose first non-blank character is
// '#' are skipped. Fields are separated by blanks (space, tab, CR, VT, FF),
// so CRLF files read like LF files. Error messages have the form
//   SOURCE:LINE: what is wrong
// on one line.
#ifndef DIAMESH_CORE_IO_LINE_READER_H_
#define DIAMESH_CORE_IO_LINE_READER_H_

#include <cstdint>
#include <istream>
#include <memory>
#include <string>
#include <string_view>

#include "absl/status/status.h"

namespace diamesh {

class LineReader {
 public:
  // [in] is: read lazily, up to its end; must outlive the reader.
  // [in] source_name: names the input in messages.
  LineReader(std::istream& is, std::string_view source_name);

  // Advances to the next meaningful line. Returns false at the end of the
  // input or when the stream fails (then EndOfInput() reports the failure).
  bool Next();

  // The current line, without its newline; valid until the next Next().
  std::string_view line() const { return line_; }
  // The 1-based physical line number of the current line (of the last
  // line read once Next() has returned false; 0 for an empty input).
  int64_t line_number() const { return line_number_; }
  // False when the current line is the last one and has no newline: a
  // partial line of a truncated file looks like that.
  bool has_newline() const { return has_newline_; }

  // INVALID_ARGUMENT "source:line: what" for the current line.
  absl::Status Error(std::string_view what) const;
  // INVALID_ARGUMENT "source:line: what" for another line.
  absl::Status ErrorAt(int64_t line, std::string_view what) const;
  // At the end of the input: DATA_LOSS when the stream failed, otherwise
  // INVALID_ARGUMENT "source:last line: what".
  absl::Status EndOfInput(std::string_view what) const;

  const std::string& source_name() const { return source_; }
  // True once the stream has failed (an I/O error, not the end of input).
  bool failed() const { return failed_; }

 private:
  bool NextPhysical();
  bool Fill();

  std::istream& is_;
  std::string source_;
  std::unique_ptr<char[]> buf_;  // capacity_ bytes, the first end_ of them read
  size_t capacity_ = 0;
  size_t begin_ = 0;  // start of the unread data in buf_
  size_t end_ = 0;    // end of the data in buf_
  bool eof_ = false;
  bool failed_ = false;
  std::string_view line_;
  int64_t line_number_ = 0;
  bool has_newline_ = true;
};

// Splits a line into blank-separated fields. Returns the number of fields;
// the first max of them are stored in out[0..max).
int SplitFields(std::string_view line, std::string_view* out, int max);

enum class ParseIntResult { kOk, kNotInteger, kTooLarge };

// Parses a whole field as a decimal integer ('-' allowed for the signed one,
// no '+', no blanks). [out] value: set when kOk.
ParseIntResult ParseInt64(std::string_view field, int64_t* value);
ParseIntResult ParseUint64(std::string_view field, uint64_t* value);

// "'x' is not an integer" / "'99...9' is too large" (what: e.g. "level").
std::string DescribeBadInt(std::string_view what, std::string_view field,
                           ParseIntResult r, bool non_negative);

// The text quoted for a message: at most 60 characters, non-printable
// characters shown as '?', so that a message stays on one line.
std::string QuoteForMessage(std::string_view text);

// Reads the header line "MAGIC VERSION" (the first meaningful line).
// [in] other_magic: a sibling format's magic, named in the message when
// found instead. Errors as LineReader::Error.
absl::Status ReadHeaderLine(LineReader& r, std::string_view magic,
                            int version, std::string_view other_magic);

// Reads the next meaningful line as "KEY N" with lo <= N <= hi.
// [in] expected: how the message describes it, e.g. "'dim D' with D in
// [2, 6]"; [in] after: what came before, for the end-of-input message.
// [out] value: N.
absl::Status ReadKeyLine(LineReader& r, std::string_view key, int64_t lo,
                         int64_t hi, std::string_view expected,
                         std::string_view after, int64_t* value);

}  // namespace diamesh

#endif  // DIAMESH_CORE_IO_LINE_READER_H_
