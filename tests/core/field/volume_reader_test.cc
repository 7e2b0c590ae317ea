// Tests for core/field/volume_reader.h: raw volumes of each type and byte order,
// transparent gzip, attached and detached NRRD, every error, and the real
// volumes of /work/shared/data when present.
#include "core/field/volume_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace diamesh {
namespace {

using ::testing::HasSubstr;

// Bytes of a value in the given byte order.
template <typename T>
std::string Bytes(T v, Endian e) {
  std::string s(sizeof(T), '\0');
  std::memcpy(s.data(), &v, sizeof(T));
  if ((e == Endian::kLittle) != (std::endian::native == std::endian::little)) {
    std::reverse(s.begin(), s.end());
  }
  return s;
}

std::string Gzip(const std::string& data) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, 9, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&zs, data.size()) + 64, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

absl::StatusOr<ScalarField> Raw(const std::string& bytes, RawVolumeSpec spec) {
  std::istringstream in(bytes);
  return ReadRawVolume(in, "vol.raw", spec);
}

std::string ErrorOf(const absl::StatusOr<ScalarField>& r) {
  EXPECT_FALSE(r.ok());
  if (r.ok()) return "";
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
  const std::string m(r.status().message());
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  return m;
}

// 2x3x2 samples with value 10 * index + 1 (fits every type).
std::string Volume232(SampleType type, Endian e) {
  std::string s;
  for (int i = 0; i < 12; ++i) {
    const int v = 10 * i + 1;
    switch (type) {
      case SampleType::kUint8: s += static_cast<char>(v); break;
      case SampleType::kUint16: s += Bytes<uint16_t>(static_cast<uint16_t>(v * 300), e); break;
      case SampleType::kFloat32: s += Bytes<float>(v * 0.5f, e); break;
    }
  }
  return s;
}

float Expected232(SampleType type, int i) {
  const int v = 10 * i + 1;
  switch (type) {
    case SampleType::kUint8: return v;
    case SampleType::kUint16: return v * 300;
    case SampleType::kFloat32: return v * 0.5f;
  }
  return 0;
}

class RawTypes : public ::testing::TestWithParam<std::tuple<SampleType, Endian, bool>> {};

TEST_P(RawTypes, ReadsEveryTypeAndByteOrderPlainAndGzipped) {
  const auto [type, endian, gz] = GetParam();
  std::string bytes = Volume232(type, endian);
  if (gz) bytes = Gzip(bytes);
  absl::StatusOr<ScalarField> f = Raw(bytes, {{2, 3, 2}, type, endian});
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->dim, 3);
  EXPECT_EQ(ShapeToString(*f), "2x3x2");
  ASSERT_EQ(f->values.size(), 12u);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(f->values[i], Expected232(type, i)) << i;
  // x fastest: sample (1, 2, 1) is index 1 + 2 * (2 + 3 * 1) = 11.
  EXPECT_EQ(f->at(Point{1, 2, 1}), Expected232(type, 11));
}

INSTANTIATE_TEST_SUITE_P(
    All, RawTypes,
    ::testing::Combine(::testing::Values(SampleType::kUint8, SampleType::kUint16,
                                         SampleType::kFloat32),
                       ::testing::Values(Endian::kLittle, Endian::kBig),
                       ::testing::Bool()));

TEST(RawVolume, TwoAndFourDimensions) {
  absl::StatusOr<ScalarField> f2 = Raw(std::string("\x01\x02\x03\x04\x05\x06", 6),
                                       {{3, 2}, SampleType::kUint8});
  ASSERT_TRUE(f2.ok()) << f2.status();
  EXPECT_EQ(f2->at(Point{2, 1}), 6);
  std::string b(2 * 2 * 2 * 3, '\0');
  b.back() = 7;
  absl::StatusOr<ScalarField> f4 = Raw(b, {{2, 2, 2, 3}, SampleType::kUint8});
  ASSERT_TRUE(f4.ok()) << f4.status();
  EXPECT_EQ(f4->dim, 4);
  EXPECT_EQ(f4->at(Point{1, 1, 1, 2}), 7);
}

TEST(RawVolume, GzipLargerThanOneChunkAndConcatenatedMembers) {
  // 160^3 uint8 = 4 MB decompressed: several inflate pieces.
  std::string data(160 * 160 * 160, '\0');
  for (size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>((i * 7 + i / 977) & 0xff);
  absl::StatusOr<ScalarField> f = Raw(Gzip(data), {{160, 160, 160}, SampleType::kUint8});
  ASSERT_TRUE(f.ok()) << f.status();
  for (size_t i = 0; i < data.size(); i += 4099) {
    ASSERT_EQ(f->values[i], static_cast<unsigned char>(data[i])) << i;
  }
  // Two gzip members read as one stream (as gzip -d does).
  const std::string half1 = data.substr(0, 5000), half2 = data.substr(5000, 3000);
  f = Raw(Gzip(half1) + Gzip(half2), {{80, 100}, SampleType::kUint8});
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->values[4999], static_cast<unsigned char>(data[4999]));
  EXPECT_EQ(f->values[7999], static_cast<unsigned char>(data[7999]));
}

TEST(RawVolume, ByteCountMismatch) {
  EXPECT_EQ(ErrorOf(Raw(std::string(11, 'a'), {{2, 3, 2}, SampleType::kUint8})),
            "vol.raw: expected 12 bytes (2x3x2 uint8), got 11");
  EXPECT_EQ(ErrorOf(Raw(std::string(25, 'a'), {{2, 3, 2}, SampleType::kUint16})),
            "vol.raw: expected 24 bytes (2x3x2 uint16), got 25");
  EXPECT_EQ(ErrorOf(Raw("", {{2, 3, 2}, SampleType::kFloat32})),
            "vol.raw: expected 48 bytes (2x3x2 float32), got 0");
  EXPECT_EQ(ErrorOf(Raw(Gzip(std::string(13, 'a')), {{2, 3, 2}, SampleType::kUint8})),
            "vol.raw: expected 12 bytes (2x3x2 uint8), got 13 after gzip decompression");
}

TEST(RawVolume, InputLargerThanItsBufferIsReadInPieces) {
  // The read buffer is the expected size plus one byte (at least 4 KiB),
  // so longer inputs take several pieces: incompressible data whose gzip
  // form is longer than the samples, and inputs longer than expected.
  std::string noise(6000, '\0');
  uint32_t x = 12345;
  for (char& c : noise) {
    x = x * 1664525u + 1013904223u;
    c = static_cast<char>(x >> 24);
  }
  const std::string gz = Gzip(noise);
  ASSERT_GT(gz.size(), noise.size() + 1);
  absl::StatusOr<ScalarField> f = Raw(gz, {{60, 100}, SampleType::kUint8});
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->values[0], static_cast<unsigned char>(noise[0]));
  EXPECT_EQ(f->values[5999], static_cast<unsigned char>(noise[5999]));
  const std::string four = noise + noise + noise + noise;
  EXPECT_EQ(ErrorOf(Raw(four, {{60, 100}, SampleType::kUint8})),
            "vol.raw: expected 6000 bytes (60x100 uint8), got 24000");
  EXPECT_EQ(ErrorOf(Raw(Gzip(four), {{60, 100}, SampleType::kUint8})),
            "vol.raw: expected 6000 bytes (60x100 uint8), got 24000 after gzip decompression");
}

TEST(RawVolume, CorruptAndTruncatedGzip) {
  const std::string gz = Gzip(std::string(1000, 'x'));
  EXPECT_EQ(ErrorOf(Raw(gz.substr(0, gz.size() / 2), {{10, 100}, SampleType::kUint8})),
            "vol.raw: truncated gzip data: the input ends inside a gzip member");
  std::string bad = gz;
  bad[12] ^= 0x55;
  bad[13] ^= 0x55;
  EXPECT_THAT(ErrorOf(Raw(bad, {{10, 100}, SampleType::kUint8})),
              HasSubstr("vol.raw: corrupt gzip data: "));
  EXPECT_EQ(ErrorOf(Raw(gz + "junk", {{10, 100}, SampleType::kUint8})),
            "vol.raw: unexpected bytes after gzip member 1");
}

TEST(RawVolume, NanAndInfiniteSamples) {
  std::string b;
  for (int i = 0; i < 6; ++i) {
    b += Bytes<float>(i == 4 ? std::numeric_limits<float>::quiet_NaN() : 1.0f, Endian::kLittle);
  }
  EXPECT_EQ(ErrorOf(Raw(b, {{3, 2}, SampleType::kFloat32, Endian::kLittle})),
            "vol.raw: sample 4 at (1, 1) is NaN");
  b.clear();
  for (int i = 0; i < 6; ++i) {
    b += Bytes<float>(i == 2 ? -std::numeric_limits<float>::infinity() : 1.0f, Endian::kBig);
  }
  EXPECT_EQ(ErrorOf(Raw(b, {{3, 2}, SampleType::kFloat32, Endian::kBig})),
            "vol.raw: sample 2 at (2, 0) is infinite");
}

TEST(RawVolume, BadDimensions) {
  EXPECT_EQ(ErrorOf(Raw("", {{5}, SampleType::kUint8})),
            "vol.raw: a raw volume needs 2 to 6 dimensions, got 1");
  EXPECT_EQ(ErrorOf(Raw("", {{1, 1, 1, 1, 1, 1, 1}, SampleType::kUint8})),
            "vol.raw: a raw volume needs 2 to 6 dimensions, got 7");
  EXPECT_EQ(ErrorOf(Raw("", {{4, 0, 4}, SampleType::kUint8})),
            "vol.raw: size 0 of axis 2 is not in [1, 4097]");
  EXPECT_EQ(ErrorOf(Raw("", {{4098, 2}, SampleType::kUint8})),
            "vol.raw: size 4098 of axis 1 is not in [1, 4097]");
  EXPECT_EQ(ErrorOf(Raw("", {{4096, 4096, 4096}, SampleType::kUint8})),
            "vol.raw: a 4096x4096x4096 field has more than the maximum of 268435456 samples");
}

TEST(RawVolume, SpecFromFileName) {
  std::optional<RawVolumeSpec> s = RawVolumeSpecFromName("/x/y/fuel_64x64x64_uint8.raw");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->dims, (std::vector<int64_t>{64, 64, 64}));
  EXPECT_EQ(s->type, SampleType::kUint8);
  s = RawVolumeSpecFromName("big_head_256x256x128_uint16be.raw.gz");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->dims, (std::vector<int64_t>{256, 256, 128}));
  EXPECT_EQ(s->type, SampleType::kUint16);
  EXPECT_EQ(s->endian, Endian::kBig);
  s = RawVolumeSpecFromName("t_9x9x9x9_float32.raw");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->dims.size(), 4u);
  EXPECT_EQ(s->endian, Endian::kLittle);
  EXPECT_FALSE(RawVolumeSpecFromName("fuel.raw"));
  EXPECT_FALSE(RawVolumeSpecFromName("fuel_64x64x64_int8.raw"));
  EXPECT_FALSE(RawVolumeSpecFromName("fuel_64x64x64_uint8.nrrd"));
  EXPECT_FALSE(RawVolumeSpecFromName("fuel_64_uint8.raw"));
  EXPECT_FALSE(RawVolumeSpecFromName("fuel_64x0x64_uint8.raw"));
}

TEST(RawVolume, ParseNames) {
  EXPECT_EQ(ParseSampleType("uint16"), SampleType::kUint16);
  EXPECT_FALSE(ParseSampleType("int16"));
  EXPECT_EQ(ParseEndian("big"), Endian::kBig);
  EXPECT_FALSE(ParseEndian("middle"));
  EXPECT_EQ(SampleTypeName(SampleType::kFloat32), "float32");
}

// ---- NRRD ----

// In-memory files for detached data.
struct Files {
  std::map<std::string, std::string> files;
  int opened = 0;
  OpenDetachedFn Opener() {
    return [this](std::string name) -> absl::StatusOr<std::unique_ptr<std::istream>> {
      ++opened;
      const auto it = files.find(name);
      if (it == files.end()) return absl::NotFoundError("no such file");
      return std::make_unique<std::istringstream>(it->second);
    };
  }
};

absl::StatusOr<ScalarField> Nrrd(const std::string& text, const OpenDetachedFn& open = {}) {
  std::istringstream in(text);
  return ReadNrrd(in, "v.nrrd", open);
}

TEST(Nrrd, AttachedUcharWithCommentsKeysAndIgnoredFields) {
  const std::string text =
      "NRRD0004\n"
      "# a comment\n"
      "type: unsigned char\n"
      "dimension: 3\n"
      "space: left-posterior-superior\n"
      "sizes: 2 3 2\n"
      "spacings: 1 1 2\n"
      "kinds: domain domain domain\n"
      "creator:=me: and: colons\n"
      "encoding: raw\n"
      "\n" +
      Volume232(SampleType::kUint8, Endian::kLittle);
  absl::StatusOr<ScalarField> f = Nrrd(text);
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(ShapeToString(*f), "2x3x2");
  for (int i = 0; i < 12; ++i) EXPECT_EQ(f->values[i], Expected232(SampleType::kUint8, i));
}

TEST(Nrrd, AttachedUshortBigAndFloatGzipCrlf) {
  absl::StatusOr<ScalarField> f =
      Nrrd("NRRD0001\ntype: ushort\ndimension: 3\nsizes: 2 3 2\nendian: big\n"
           "encoding: raw\n\n" + Volume232(SampleType::kUint16, Endian::kBig));
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->values[11], Expected232(SampleType::kUint16, 11));
  f = Nrrd("NRRD0005\r\nType: float\r\nDimension: 3\r\nsizes: 2 3 2\r\nendian: little\r\n"
           "encoding: gzip\r\n\r\n" + Gzip(Volume232(SampleType::kFloat32, Endian::kLittle)));
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->values[7], Expected232(SampleType::kFloat32, 7));
}

TEST(Nrrd, DetachedThroughTheCallback) {
  Files files;
  files.files["vol.raw"] = Volume232(SampleType::kUint16, Endian::kLittle);
  files.files["vol.raw.gz"] = "two\nheader lines\n" +
                              Gzip("12345" + Volume232(SampleType::kFloat32, Endian::kBig));
  absl::StatusOr<ScalarField> f =
      Nrrd("NRRD0004\ntype: uint16\ndimension: 3\nsizes: 2 3 2\nendian: little\n"
           "encoding: raw\ndata file: vol.raw\n", files.Opener());
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(files.opened, 1);
  EXPECT_EQ(f->values[5], Expected232(SampleType::kUint16, 5));
  // line skip before decompression, byte skip after.
  f = Nrrd("NRRD0004\ntype: float\ndimension: 3\nsizes: 2 3 2\nendian: big\n"
           "encoding: gz\ndatafile: vol.raw.gz\nline skip: 2\nbyte skip: 5\n",
           files.Opener());
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->values[11], Expected232(SampleType::kFloat32, 11));
}

std::string NrrdError(const std::string& text, const OpenDetachedFn& open = {}) {
  return ErrorOf(Nrrd(text, open));
}

constexpr char kGood[] = "type: uchar\ndimension: 2\nsizes: 2 2\nencoding: raw\n";

TEST(Nrrd, HeaderErrors) {
  EXPECT_EQ(NrrdError(""), "v.nrrd: empty input: expected a NRRD header");
  EXPECT_EQ(NrrdError("P5 2 2\n"),
            "v.nrrd:1: not a NRRD header: the first line is 'P5 2 2', expected NRRD0001 to "
            "NRRD0005");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: foo\ndimension: 2\nsizes: 2 2\nencoding: raw\n\nabcd"),
            "v.nrrd:2: unknown NRRD type 'foo'");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: short\ndimension: 2\nsizes: 2 2\nencoding: raw\n\nabcd"),
            "v.nrrd:2: NRRD type 'short' is not supported (supported: uchar, ushort, float)");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: double\ndimension: 2\nsizes: 2 2\nencoding: raw\n\nab"),
            "v.nrrd:2: NRRD type 'double' is not supported (supported: uchar, ushort, float)");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: ascii\n\n1"),
            "v.nrrd:5: NRRD encoding 'ascii' is not supported (supported: raw, gzip)");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: bzip2\n\n1"),
            "v.nrrd:5: NRRD encoding 'bzip2' is not supported (supported: raw, gzip)");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: lz4\n\n1"),
            "v.nrrd:5: unknown NRRD encoding 'lz4'");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: ushort\ndimension: 2\nsizes: 2 2\nencoding: raw\n\n1"),
            "v.nrrd: missing NRRD field 'endian', required for type uint16");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: ushort\ndimension: 2\nsizes: 2 2\nencoding: raw\n"
                      "endian: middle\n\n1"),
            "v.nrrd:6: unknown endian 'middle' (expected little or big)");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2\nencoding: raw\n\n1"),
            "v.nrrd:4: sizes has 2 entries, but dimension is 3");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 x\nencoding: raw\n\n1"),
            "v.nrrd:4: sizes entry 'x' is not an integer");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\ndimension: 7\nsizes: 1 1 1 1 1 1 1\n"
                      "encoding: raw\n\n1"),
            "v.nrrd:3: NRRD dimension 7 is not supported: must be in [2, 6]");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\ndimension: 1\nsizes: 4\nencoding: raw\n\n1"),
            "v.nrrd:3: NRRD dimension 1 is not supported: must be in [2, 6]");
  EXPECT_EQ(NrrdError(std::string("NRRD0004\n") + kGood + "block size: 4\nfoo bar: 1\n\nabcd"),
            "v.nrrd:7: unsupported NRRD field 'foo bar'");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\nsizes: 2 2\nencoding: raw\n\nabcd"),
            "v.nrrd: missing NRRD field 'dimension'");
  EXPECT_EQ(NrrdError(std::string("NRRD0004\n") + kGood + "type: uchar\n\nabcd"),
            "v.nrrd:6: NRRD field 'type' repeats line 2");
  EXPECT_EQ(NrrdError(std::string("NRRD0004\n") + kGood + "this line is bad\n\nabcd"),
            "v.nrrd:6: 'this line is bad' is neither 'field: value' nor 'key:=value'");
  EXPECT_EQ(NrrdError(std::string("NRRD0004\n") + kGood + "byte skip: -1\n\nabcd"),
            "v.nrrd:6: byte skip -1 is not supported (must be >= 0)");
  EXPECT_EQ(NrrdError(std::string("NRRD0004\n") + kGood),
            "v.nrrd: the NRRD header has no 'data file' field and no blank line before "
            "attached data");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 0\nencoding: raw\n\n"),
            "v.nrrd: size 0 of axis 2 is not in [1, 4097]");
  EXPECT_EQ(NrrdError("NRRD0004\n" + std::string(2 << 20, 'a')),
            "v.nrrd: the NRRD header is longer than 1048576 bytes (is the blank line after "
            "it missing?)");
}

TEST(Nrrd, DataErrors) {
  const std::string head = std::string("NRRD0004\n") + kGood;
  EXPECT_EQ(NrrdError(head + "\nabc"), "v.nrrd: expected 4 bytes (2x2 uint8), got 3");
  EXPECT_EQ(NrrdError(head + "byte skip: 2\n\nabcd"),
            "v.nrrd: expected 4 bytes (2x2 uint8), got 2 after skipping 2 bytes (byte skip)");
  EXPECT_EQ(NrrdError(head + "byte skip: 9\n\nabcd"),
            "v.nrrd: expected 4 bytes (2x2 uint8), got 0 (the data end within the 9 bytes "
            "of byte skip)");
  EXPECT_EQ(NrrdError("NRRD0004\ntype: uchar\ndimension: 2\nsizes: 2 2\nencoding: gzip\n\nabcd"),
            "v.nrrd: the encoding is gzip but the data do not start with the gzip magic "
            "bytes 1f 8b 08");
  // encoding raw: gzip-looking bytes are taken as they are.
  absl::StatusOr<ScalarField> f = Nrrd(head + "\n\x1f\x8b\x08\x01");
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(f->values[1], 0x8b);
  std::string nan_head =
      "NRRD0004\ntype: float\ndimension: 2\nsizes: 2 2\nendian: little\nencoding: raw\n\n";
  std::string data;
  for (int i = 0; i < 4; ++i) {
    data += Bytes<float>(i == 3 ? std::numeric_limits<float>::infinity() : 0.0f, Endian::kLittle);
  }
  EXPECT_EQ(NrrdError(nan_head + data), "v.nrrd: sample 3 at (1, 1) is infinite");
}

TEST(Nrrd, DetachedErrors) {
  Files files;
  files.files["short.raw"] = "abc";
  const std::string head = std::string("NRRD0004\n") + kGood;
  EXPECT_EQ(NrrdError(head + "data file: short.raw\n", files.Opener()),
            "short.raw (data file of v.nrrd): expected 4 bytes (2x2 uint8), got 3");
  EXPECT_EQ(NrrdError(head + "data file: short.raw\n"),
            "v.nrrd:6: detached data file 'short.raw' but no way to open it was given");
  absl::StatusOr<ScalarField> missing = Nrrd(head + "data file: none.raw\n", files.Opener());
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(missing.status().message(),
            "v.nrrd:6: cannot open data file 'none.raw': no such file");
  EXPECT_EQ(NrrdError(head + "data file: LIST\n", files.Opener()),
            "v.nrrd:6: multi-file 'data file: LIST' is not supported (one data file only)");
  EXPECT_EQ(NrrdError(head + "data file: f%03d.raw 1 10 1\n", files.Opener()),
            "v.nrrd:6: multi-file 'data file: f%03d.raw 1 10 1' is not supported (one data "
            "file only)");
  EXPECT_EQ(NrrdError(head + "data file: short.raw\nline skip: 3\n", files.Opener()),
            "short.raw (data file of v.nrrd): the data end within the 3 lines of 'line skip'");
}

// ---- The real volumes ----

#ifndef DIAMESH_DATA_DIR
#define DIAMESH_DATA_DIR ""
#endif

TEST(RealVolumes, FuelAndTheOthers) {
  const std::string dir = DIAMESH_DATA_DIR;
  const std::string fuel = dir + "/fuel_64x64x64_uint8.raw";
  std::ifstream in(fuel, std::ios::binary);
  if (!in) GTEST_SKIP() << "test volume " << fuel << " not found; skipping";
  const std::optional<RawVolumeSpec> spec = RawVolumeSpecFromName(fuel);
  ASSERT_TRUE(spec);
  absl::StatusOr<ScalarField> f = ReadRawVolume(in, fuel, *spec);
  ASSERT_TRUE(f.ok()) << f.status();
  EXPECT_EQ(ShapeToString(*f), "64x64x64");
  EXPECT_EQ(f->range().min, 0);
  EXPECT_EQ(f->range().max, 255);
  const double zeros =
      std::count(f->values.begin(), f->values.end(), 0.0f) / double(f->values.size());
  EXPECT_NEAR(zeros, 0.948, 0.0005);  // the data README: 94.8 % zeros
  for (const char* name : {"neghip_64x64x64_uint8.raw", "nucleon_41x41x41_uint8.raw",
                           "bucky_32x32x32_uint8.raw", "ironprot_68x68x68_uint8.raw"}) {
    const std::string path = dir + "/" + name;
    std::ifstream other(path, std::ios::binary);
    if (!other) continue;
    absl::StatusOr<ScalarField> g = ReadRawVolume(other, path, *RawVolumeSpecFromName(path));
    ASSERT_TRUE(g.ok()) << g.status();
    EXPECT_EQ(g->SampleCount(), g->size[0] * g->size[0] * g->size[0]) << name;
    EXPECT_GT(g->range().max, 200) << name;
  }
}

}  // namespace
}  // namespace diamesh
