#include "core/field/volume_reader.h"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "core/io/line_reader.h"

namespace diamesh {
namespace {

constexpr size_t kChunkBytes = size_t{1} << 20;
constexpr int64_t kMaxNrrdHeaderBytes = int64_t{1} << 20;

enum class Compression { kAuto, kNone, kGzip };

std::string Str(std::string_view s) { return std::string(s); }
std::string Message(const absl::Status& st) {
  return std::string(st.message().data(), st.message().size());
}

absl::Status Invalid(std::string_view source, std::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(Str(source), ": ", Str(what)));
}

absl::Status ReadFailed(std::string_view source) {
  return absl::DataLossError(absl::StrCat(Str(source), ": read error"));
}

bool IsGzipMagic(const unsigned char* p, size_t n) {
  return n >= 3 && p[0] == 0x1f && p[1] == 0x8b && p[2] == 0x08;
}

// Reads is to its end and passes the bytes to sink(const unsigned char*,
// size_t) in pieces of at most [in] chunk_bytes, inflating them when they
// are gzip data (kAuto: when they start with the gzip magic). [out] gzip:
// whether they were.
template <typename Sink>
absl::Status ReadStream(std::istream& is, std::string_view source, Compression mode,
                        size_t chunk_bytes, Sink&& sink, bool* gzip) {
  std::vector<unsigned char> in(chunk_bytes);
  auto read_chunk = [&](size_t* n) -> absl::Status {
    is.read(reinterpret_cast<char*>(in.data()), static_cast<std::streamsize>(in.size()));
    *n = static_cast<size_t>(is.gcount());
    if (is.bad()) return ReadFailed(source);
    return absl::OkStatus();
  };
  size_t n = 0;
  if (absl::Status st = read_chunk(&n); !st.ok()) return st;
  const bool magic = IsGzipMagic(in.data(), n);
  if (mode == Compression::kGzip && !magic) {
    return Invalid(source,
                   "the encoding is gzip but the data do not start with the gzip "
                   "magic bytes 1f 8b 08");
  }
  *gzip = magic && mode != Compression::kNone;
  if (!*gzip) {
    while (n > 0) {
      sink(in.data(), n);
      if (is.eof()) break;
      if (absl::Status st = read_chunk(&n); !st.ok()) return st;
    }
    return absl::OkStatus();
  }

  z_stream zs{};
  if (inflateInit2(&zs, 16 + MAX_WBITS) != Z_OK) {
    return absl::InternalError(absl::StrCat(Str(source), ": zlib inflateInit2 failed"));
  }
  struct Ender {
    z_stream* z;
    ~Ender() { inflateEnd(z); }
  } ender{&zs};
  std::vector<unsigned char> out(chunk_bytes);
  bool member_done = false;
  int members = 1;
  for (;;) {
    zs.next_in = in.data();
    zs.avail_in = static_cast<uInt>(n);
    for (;;) {
      if (member_done) {
        if (zs.avail_in == 0) break;
        // Another gzip member follows (as gzip -d reads them).
        if (!IsGzipMagic(zs.next_in, zs.avail_in) && zs.avail_in >= 3) {
          return Invalid(source, absl::StrCat("unexpected bytes after gzip member ",
                                              members));
        }
        inflateReset(&zs);
        member_done = false;
        ++members;
      }
      zs.next_out = out.data();
      zs.avail_out = static_cast<uInt>(out.size());
      const int ret = inflate(&zs, Z_NO_FLUSH);
      const size_t produced = out.size() - zs.avail_out;
      if (produced > 0) sink(out.data(), produced);
      if (ret == Z_STREAM_END) {
        member_done = true;
        continue;
      }
      if (ret == Z_BUF_ERROR) break;  // needs more input
      if (ret == Z_MEM_ERROR) {
        return absl::ResourceExhaustedError(
            absl::StrCat(Str(source), ": out of memory inflating gzip data"));
      }
      if (ret != Z_OK) {
        return Invalid(source, absl::StrCat("corrupt gzip data: ",
                                            zs.msg ? zs.msg : "inflate failed"));
      }
      if (zs.avail_in == 0 && zs.avail_out != 0) break;
    }
    if (is.eof()) break;
    if (absl::Status st = read_chunk(&n); !st.ok()) return st;
    if (n == 0) break;
  }
  if (!member_done) {
    return Invalid(source, "truncated gzip data: the input ends inside a gzip member");
  }
  return absl::OkStatus();
}

float LoadSample(const unsigned char* p, SampleType type, bool swap) {
  switch (type) {
    case SampleType::kUint8:
      return p[0];
    case SampleType::kUint16: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      if (swap) v = static_cast<uint16_t>((v >> 8) | (v << 8));
      return v;
    }
    case SampleType::kFloat32: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      if (swap) v = __builtin_bswap32(v);
      return std::bit_cast<float>(v);
    }
  }
  return 0;
}

struct Layout {
  int dim = 0;
  std::array<int64_t, kMaxDim> size{1, 1, 1, 1, 1, 1};
  SampleType type = SampleType::kUint8;
  Endian endian = Endian::kLittle;
};

std::string PointString(const ScalarField& f, int64_t index) {
  std::string s = "(";
  for (int k = 0; k < f.dim; ++k) {
    absl::StrAppend(&s, k ? ", " : "", index % f.size[k]);
    index /= f.size[k];
  }
  return s + ")";
}

// Reads the samples of a volume of the given layout from is.
// [in] byte_skip: decoded bytes dropped before the samples.
absl::StatusOr<ScalarField> ReadSamples(std::istream& is, std::string_view source,
                                        const Layout& layout, Compression mode,
                                        int64_t byte_skip) {
  absl::StatusOr<ScalarField> made = MakeScalarField(layout.dim, layout.size);
  if (!made.ok()) return Invalid(source, Message(made.status()));
  ScalarField field = *std::move(made);
  const int bytes = SampleBytes(layout.type);
  const int64_t expected = field.SampleCount() * bytes;
  const bool swap = bytes > 1 && (layout.endian == Endian::kLittle) !=
                                     (std::endian::native == std::endian::little);
  int64_t skipped = 0, got = 0, next = 0;
  unsigned char partial[4];
  int npartial = 0;
  auto sink = [&](const unsigned char* p, size_t n) {
    if (skipped < byte_skip) {
      const int64_t k = std::min<int64_t>(byte_skip - skipped, n);
      skipped += k;
      p += k;
      n -= k;
    }
    got += n;
    // Bytes past the expected count are only counted.
    while (n > 0 && next < field.SampleCount()) {
      if (npartial > 0 || n < static_cast<size_t>(bytes)) {
        partial[npartial++] = *p++;
        --n;
        if (npartial == bytes) {
          field.values[next++] = LoadSample(partial, layout.type, swap);
          npartial = 0;
        }
        continue;
      }
      const int64_t whole =
          std::min<int64_t>(n / bytes, field.SampleCount() - next);
      float* out = field.values.data() + next;
      if (layout.type == SampleType::kUint8) {
        for (int64_t i = 0; i < whole; ++i) out[i] = p[i];
      } else {
        for (int64_t i = 0; i < whole; ++i) out[i] = LoadSample(p + i * bytes, layout.type, swap);
      }
      next += whole;
      p += whole * bytes;
      n -= whole * bytes;
    }
  };
  bool gzip = false;
  // A small volume gets a small buffer: a whole 1 MiB chunk would be
  // zero-filled (and faulted in) for a few KiB. One byte over the
  // expected size lets a single read also see the end of the stream.
  const size_t chunk = static_cast<size_t>(
      std::clamp<int64_t>(expected + byte_skip + 1, 4096, int64_t{kChunkBytes}));
  if (absl::Status st = ReadStream(is, source, mode, chunk, sink, &gzip); !st.ok()) return st;
  if (got != expected || skipped < byte_skip) {
    std::string how;
    if (gzip) how = " after gzip decompression";
    if (byte_skip > 0 && skipped == byte_skip) {
      absl::StrAppend(&how, gzip ? " and" : "", " after skipping ", byte_skip,
                      " bytes (byte skip)");
    } else if (byte_skip > 0) {
      absl::StrAppend(&how, " (the data end within the ", byte_skip,
                      " bytes of byte skip)");
    }
    return Invalid(source, absl::StrCat("expected ", expected, " bytes (",
                                        ShapeToString(field), " ",
                                        Str(SampleTypeName(layout.type)), "), got ",
                                        got, how));
  }
  if (layout.type == SampleType::kFloat32) {
    for (int64_t i = 0; i < field.SampleCount(); ++i) {
      const float v = field.values[i];
      if (!std::isfinite(v)) {
        return Invalid(source, absl::StrCat("sample ", i, " at ", PointString(field, i),
                                            " is ", std::isnan(v) ? "NaN" : "infinite"));
      }
    }
  }
  return field;
}

// ---- NRRD ----------------------------------------------------------------

// Reads one header line (without its newline, a trailing CR dropped).
// Returns false at the end of the input with no characters read.
// [in,out] budget: header bytes left; an error when exhausted.
absl::StatusOr<bool> ReadNrrdLine(std::istream& is, std::string_view source,
                                    int64_t* budget, std::string* line) {
  line->clear();
  std::streambuf* sb = is.rdbuf();
  bool any = false;
  for (;;) {
    const int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      is.setstate(std::ios::eofbit);
      break;
    }
    any = true;
    if (--*budget < 0) {
      return Invalid(source, absl::StrCat("the NRRD header is longer than ",
                                          kMaxNrrdHeaderBytes,
                                          " bytes (is the blank line after it missing?)"));
    }
    if (c == '\n') break;
    line->push_back(static_cast<char>(c));
  }
  if (!line->empty() && line->back() == '\r') line->pop_back();
  return any;
}

// The field name in a canonical form: lower case, no blanks or underscores.
std::string CanonicalField(std::string_view name) {
  std::string s;
  for (char c : name) {
    if (c == ' ' || c == '\t' || c == '_') continue;
    s.push_back(absl::ascii_tolower(static_cast<unsigned char>(c)));
  }
  return s;
}

// Lower case, blanks collapsed to one space, trimmed.
std::string CanonicalValue(std::string_view value) {
  std::string s;
  for (char c : value) {
    if (c == ' ' || c == '\t') {
      if (!s.empty() && s.back() != ' ') s.push_back(' ');
      continue;
    }
    s.push_back(absl::ascii_tolower(static_cast<unsigned char>(c)));
  }
  if (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

bool IsIgnoredField(std::string_view f) {
  static constexpr std::string_view kIgnored[] = {
      "content",     "spacings",     "space",          "spacedimension",
      "spacedirections", "spaceorigin", "spaceunits",   "axismins",
      "axismaxs",    "centers",      "centerings",     "kinds",
      "labels",      "units",        "thicknesses",    "min",
      "max",         "oldmin",       "oldmax",         "sampleunits",
      "measurementframe", "number",  "blocksize"};
  return std::find(std::begin(kIgnored), std::end(kIgnored), f) != std::end(kIgnored);
}

bool IsHandledField(std::string_view f) {
  static constexpr std::string_view kHandled[] = {
      "type", "dimension", "sizes", "endian", "encoding", "datafile",
      "lineskip", "byteskip"};
  return std::find(std::begin(kHandled), std::end(kHandled), f) != std::end(kHandled);
}

std::optional<SampleType> NrrdType(std::string_view v, bool* known) {
  *known = true;
  for (std::string_view n : {"uchar", "unsigned char", "uint8", "uint8_t"}) {
    if (v == n) return SampleType::kUint8;
  }
  for (std::string_view n :
       {"ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"}) {
    if (v == n) return SampleType::kUint16;
  }
  if (v == "float") return SampleType::kFloat32;
  static constexpr std::string_view kOther[] = {
      "signed char", "int8", "int8_t", "short", "short int", "signed short",
      "signed short int", "int16", "int16_t", "int", "signed int", "int32",
      "int32_t", "uint", "unsigned int", "uint32", "uint32_t", "longlong",
      "long long", "long long int", "signed long long", "signed long long int",
      "int64", "int64_t", "ulonglong", "unsigned long long",
      "unsigned long long int", "uint64", "uint64_t", "double", "block"};
  *known = std::find(std::begin(kOther), std::end(kOther), v) != std::end(kOther);
  return std::nullopt;
}

struct FieldValue {
  std::string value;  // as written, trimmed
  int64_t line = 0;
};

}  // namespace

std::optional<SampleType> ParseSampleType(std::string_view name) {
  if (name == "uint8") return SampleType::kUint8;
  if (name == "uint16") return SampleType::kUint16;
  if (name == "float32") return SampleType::kFloat32;
  return std::nullopt;
}

std::string_view SampleTypeName(SampleType type) {
  switch (type) {
    case SampleType::kUint8: return "uint8";
    case SampleType::kUint16: return "uint16";
    case SampleType::kFloat32: return "float32";
  }
  return "?";
}

int SampleBytes(SampleType type) {
  switch (type) {
    case SampleType::kUint8: return 1;
    case SampleType::kUint16: return 2;
    case SampleType::kFloat32: return 4;
  }
  return 1;
}

std::optional<Endian> ParseEndian(std::string_view name) {
  if (name == "little") return Endian::kLittle;
  if (name == "big") return Endian::kBig;
  return std::nullopt;
}

std::optional<RawVolumeSpec> RawVolumeSpecFromName(std::string_view file_name) {
  std::string_view name = file_name;
  if (const size_t slash = name.find_last_of('/'); slash != std::string_view::npos) {
    name.remove_prefix(slash + 1);
  }
  if (name.ends_with(".gz")) name.remove_suffix(3);
  if (!name.ends_with(".raw")) return std::nullopt;
  name.remove_suffix(4);
  const size_t last = name.rfind('_');
  if (last == std::string_view::npos || last == 0) return std::nullopt;
  const std::string_view type = name.substr(last + 1);
  const size_t prev = name.rfind('_', last - 1);
  const std::string_view dims = prev == std::string_view::npos
                                    ? name.substr(0, last)
                                    : name.substr(prev + 1, last - prev - 1);
  RawVolumeSpec spec;
  if (type == "uint8") {
    spec.type = SampleType::kUint8;
  } else if (type == "uint16" || type == "uint16le" || type == "uint16be") {
    spec.type = SampleType::kUint16;
    spec.endian = type == "uint16be" ? Endian::kBig : Endian::kLittle;
  } else if (type == "float32" || type == "float32le" || type == "float32be") {
    spec.type = SampleType::kFloat32;
    spec.endian = type == "float32be" ? Endian::kBig : Endian::kLittle;
  } else {
    return std::nullopt;
  }
  size_t start = 0;
  for (;;) {
    const size_t x = dims.find('x', start);
    const std::string_view part = dims.substr(start, x == std::string_view::npos ? x : x - start);
    int64_t v = 0;
    if (ParseInt64(part, &v) != ParseIntResult::kOk || v < 1) return std::nullopt;
    spec.dims.push_back(v);
    if (x == std::string_view::npos) break;
    start = x + 1;
  }
  if (!IsSupportedDim(static_cast<int>(spec.dims.size()))) return std::nullopt;
  return spec;
}

absl::StatusOr<ScalarField> ReadRawVolume(std::istream& is,
                                          std::string_view source_name,
                                          const RawVolumeSpec& spec) {
  const int d = static_cast<int>(spec.dims.size());
  if (!IsSupportedDim(d)) {
    return Invalid(source_name,
                   absl::StrCat("a raw volume needs ", kMinDim, " to ", kMaxDim,
                                " dimensions, got ", d));
  }
  Layout layout;
  layout.dim = d;
  for (int k = 0; k < d; ++k) layout.size[k] = spec.dims[k];
  layout.type = spec.type;
  layout.endian = spec.endian;
  return ReadSamples(is, source_name, layout, Compression::kAuto, 0);
}

absl::StatusOr<ScalarField> ReadNrrd(std::istream& header,
                                     std::string_view source_name,
                                     const OpenDetachedFn& open_detached) {
  const std::string source = Str(source_name);
  auto at = [&](int64_t line, std::string_view what) {
    return absl::InvalidArgumentError(absl::StrCat(source, ":", line, ": ", Str(what)));
  };
  int64_t budget = kMaxNrrdHeaderBytes;
  std::string line;
  absl::StatusOr<bool> got = ReadNrrdLine(header, source, &budget, &line);
  if (!got.ok()) return got.status();
  if (header.bad()) return ReadFailed(source);
  if (!*got) return Invalid(source, "empty input: expected a NRRD header");
  if (line.size() != 8 || !line.starts_with("NRRD000") || line[7] < '1' || line[7] > '5') {
    return at(1, absl::StrCat("not a NRRD header: the first line is '",
                              QuoteForMessage(line),
                              "', expected NRRD0001 to NRRD0005"));
  }
  absl::flat_hash_map<std::string, FieldValue> fields;
  bool blank_line = false;
  for (int64_t number = 2;; ++number) {
    got = ReadNrrdLine(header, source, &budget, &line);
    if (!got.ok()) return got.status();
    if (header.bad()) return ReadFailed(source);
    if (!*got) break;
    if (line.empty()) {
      blank_line = true;
      break;
    }
    if (line[0] == '#') continue;
    const size_t kv = line.find(":=");
    const size_t colon = line.find(": ");
    if (kv != std::string::npos && (colon == std::string::npos || kv < colon)) continue;
    size_t sep = colon;
    size_t value_start = colon + 2;
    if (sep == std::string::npos && !line.empty() && line.back() == ':') {
      sep = line.size() - 1;  // a field with an empty value
      value_start = line.size();
    }
    if (sep == std::string::npos) {
      return at(number, absl::StrCat("'", QuoteForMessage(line),
                                     "' is neither 'field: value' nor 'key:=value'"));
    }
    const std::string name = CanonicalField(std::string_view(line).substr(0, sep));
    std::string_view value = std::string_view(line).substr(value_start);
    while (!value.empty() && (value.front() == ' ' || value.front() == '\t')) value.remove_prefix(1);
    while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.remove_suffix(1);
    if (IsIgnoredField(name)) continue;
    if (!IsHandledField(name)) {
      return at(number, absl::StrCat("unsupported NRRD field '",
                                     QuoteForMessage(line.substr(0, sep)), "'"));
    }
    if (const auto it = fields.find(name); it != fields.end()) {
      return at(number, absl::StrCat("NRRD field '", QuoteForMessage(line.substr(0, sep)),
                                     "' repeats line ", it->second.line));
    }
    fields[name] = FieldValue{Str(value), number};
  }
  auto require = [&](std::string_view name) -> absl::StatusOr<const FieldValue*> {
    const auto it = fields.find(Str(name));
    if (it == fields.end()) {
      return Invalid(source, absl::StrCat("missing NRRD field '", Str(name), "'"));
    }
    return &it->second;
  };
  auto parse_int = [&](const FieldValue& f, std::string_view field, std::string_view text,
                       int64_t* v) -> absl::Status {
    const ParseIntResult r = ParseInt64(text, v);
    if (r != ParseIntResult::kOk) {
      return at(f.line, DescribeBadInt(field, text, r, false));
    }
    return absl::OkStatus();
  };

  Layout layout;
  // type
  absl::StatusOr<const FieldValue*> f = require("type");
  if (!f.ok()) return f.status();
  {
    const std::string v = CanonicalValue((*f)->value);
    bool known = false;
    const std::optional<SampleType> t = NrrdType(v, &known);
    if (!t) {
      return at((*f)->line,
                known ? absl::StrCat("NRRD type '", QuoteForMessage((*f)->value),
                                     "' is not supported (supported: uchar, ushort, float)")
                      : absl::StrCat("unknown NRRD type '", QuoteForMessage((*f)->value), "'"));
    }
    layout.type = *t;
  }
  // dimension and sizes
  f = require("dimension");
  if (!f.ok()) return f.status();
  int64_t dimension = 0;
  if (absl::Status st = parse_int(**f, "dimension", (*f)->value, &dimension); !st.ok()) return st;
  if (!IsSupportedDim(static_cast<int>(std::clamp<int64_t>(dimension, 0, 100)))) {
    return at((*f)->line, absl::StrCat("NRRD dimension ", dimension,
                                       " is not supported: must be in [", kMinDim,
                                       ", ", kMaxDim, "]"));
  }
  layout.dim = static_cast<int>(dimension);
  f = require("sizes");
  if (!f.ok()) return f.status();
  {
    std::string_view parts[kMaxDim + 1];
    const int n = SplitFields((*f)->value, parts, kMaxDim + 1);
    if (n != layout.dim) {
      return at((*f)->line, absl::StrCat("sizes has ", n, " entries, but dimension is ",
                                         layout.dim));
    }
    for (int k = 0; k < n; ++k) {
      if (absl::Status st = parse_int(**f, "sizes entry", parts[k], &layout.size[k]); !st.ok()) {
        return st;
      }
    }
  }
  // encoding
  f = require("encoding");
  if (!f.ok()) return f.status();
  Compression compression = Compression::kNone;
  {
    const std::string v = CanonicalValue((*f)->value);
    if (v == "raw") {
      compression = Compression::kNone;
    } else if (v == "gzip" || v == "gz") {
      compression = Compression::kGzip;
    } else if (v == "ascii" || v == "text" || v == "txt" || v == "hex" || v == "bzip2" ||
               v == "bz2" || v == "zrl") {
      return at((*f)->line, absl::StrCat("NRRD encoding '", QuoteForMessage((*f)->value),
                                         "' is not supported (supported: raw, gzip)"));
    } else {
      return at((*f)->line,
                absl::StrCat("unknown NRRD encoding '", QuoteForMessage((*f)->value), "'"));
    }
  }
  // endian
  if (const auto it = fields.find("endian"); it != fields.end()) {
    const std::optional<Endian> e = ParseEndian(CanonicalValue(it->second.value));
    if (!e) {
      return at(it->second.line, absl::StrCat("unknown endian '",
                                              QuoteForMessage(it->second.value),
                                              "' (expected little or big)"));
    }
    layout.endian = *e;
  } else if (SampleBytes(layout.type) > 1) {
    return Invalid(source, absl::StrCat("missing NRRD field 'endian', required for type ",
                                        Str(SampleTypeName(layout.type))));
  }
  // skips
  int64_t line_skip = 0, byte_skip = 0;
  for (auto [name, out] : {std::pair{"lineskip", &line_skip}, std::pair{"byteskip", &byte_skip}}) {
    const auto it = fields.find(std::string(name));
    if (it == fields.end()) continue;
    if (absl::Status st = parse_int(it->second, name == std::string_view("lineskip") ? "line skip" : "byte skip",
                                    it->second.value, out);
        !st.ok()) {
      return st;
    }
    if (*out < 0) {
      return at(it->second.line,
                absl::StrCat(name == std::string_view("lineskip") ? "line skip " : "byte skip ",
                             *out, " is not supported (must be >= 0)"));
    }
  }

  // The data: detached or after the blank line.
  std::unique_ptr<std::istream> detached;
  std::istream* data = &header;
  std::string data_source = source;
  if (const auto it = fields.find("datafile"); it != fields.end()) {
    const std::string& name = it->second.value;
    std::string_view parts[3];
    const int n = SplitFields(name, parts, 3);
    if (name == "LIST" || (n >= 2 && name.find('%') != std::string::npos)) {
      return at(it->second.line, absl::StrCat("multi-file 'data file: ", QuoteForMessage(name),
                                              "' is not supported (one data file only)"));
    }
    if (name.empty()) return at(it->second.line, "'data file' is empty");
    if (!open_detached) {
      return at(it->second.line, absl::StrCat("detached data file '", QuoteForMessage(name),
                                              "' but no way to open it was given"));
    }
    absl::StatusOr<std::unique_ptr<std::istream>> opened = open_detached(name);
    if (!opened.ok()) {
      return absl::Status(opened.status().code(),
                          absl::StrCat(source, ":", it->second.line, ": cannot open data file '",
                                       name, "': ", Message(opened.status())));
    }
    if (*opened == nullptr) {
      return at(it->second.line, absl::StrCat("cannot open data file '", name, "'"));
    }
    detached = *std::move(opened);
    data = detached.get();
    data_source = absl::StrCat(name, " (data file of ", source, ")");
  } else if (!blank_line) {
    return Invalid(source,
                   "the NRRD header has no 'data file' field and no blank line before "
                   "attached data");
  }
  for (int64_t i = 0; i < line_skip; ++i) {
    data->ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    if (data->bad()) return ReadFailed(data_source);
    if (data->eof()) {
      return Invalid(data_source, absl::StrCat("the data end within the ", line_skip,
                                               " lines of 'line skip'"));
    }
  }
  return ReadSamples(*data, data_source, layout, compression, byte_skip);
}

}  // namespace diamesh
