#include "core/encoding/diamond_file.h"

#include <cstring>
#include <iterator>

#include "absl/strings/str_cat.h"
#include "core/util/coding.h"

namespace diamesh {
namespace {

constexpr char kMagic[8] = {'D', 'I', 'A', 'M', 'O', 'N', 'D', 'S'};
constexpr uint16_t kVersion = 1;
constexpr size_t kHeaderBytes = 32;

}  // namespace

std::string SerializeDiamonds(const DiamondFile& file, uint32_t block_records) {
  const DiamondRecords& r = file.records;
  const int mask_bytes = MaskBytes(r.dim);
  const uint64_t n = r.size();
  const uint32_t blocks = static_cast<uint32_t>((n + block_records - 1) / block_records);
  std::string data;
  std::string index;
  for (uint32_t b = 0; b < blocks; ++b) {
    const size_t lo = size_t{b} * block_records;
    const size_t hi = std::min<size_t>(n, lo + block_records);
    PutFixedLE<uint64_t>(index, r.keys[lo]);
    PutFixedLE<uint64_t>(index, data.size());
    for (size_t i = lo + 1; i < hi; ++i) PutVarint64(data, r.keys[i] - r.keys[i - 1]);
    data.append(reinterpret_cast<const char*>(&r.masks[lo * mask_bytes]), (hi - lo) * mask_bytes);
  }
  std::string out(kMagic, sizeof(kMagic));
  PutFixedLE<uint16_t>(out, kVersion);
  PutFixedLE<uint8_t>(out, static_cast<uint8_t>(r.dim));
  PutFixedLE<uint8_t>(out, static_cast<uint8_t>(r.grid));
  PutFixedLE<uint8_t>(out, static_cast<uint8_t>(file.family));
  out.append(3, '\0');
  PutFixedLE<uint64_t>(out, n);
  PutFixedLE<uint32_t>(out, block_records);
  PutFixedLE<uint32_t>(out, blocks);
  out += index;
  out += data;
  PutFixedLE<uint32_t>(out, Crc32(out));
  return out;
}

void WriteDiamonds(const DiamondFile& file, std::ostream& out) {
  const std::string bytes = SerializeDiamonds(file);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

absl::StatusOr<DiamondFile> ParseDiamonds(std::string_view s, std::string_view source) {
  auto bad = [&](auto&&... what) {
    return absl::InvalidArgumentError(absl::StrCat(std::string(source), ": ", what...));
  };
  if (s.size() < sizeof(kMagic) || std::memcmp(s.data(), kMagic, sizeof(kMagic)) != 0) {
    return bad("not a .diamonds file (the magic number 'DIAMONDS' is missing)");
  }
  if (s.size() < kHeaderBytes + 4) {
    return bad("truncated: ", s.size(), " bytes is shorter than the header");
  }
  const uint32_t stored_crc = GetFixedLE<uint32_t>(s.data() + s.size() - 4);
  if (Crc32(s.substr(0, s.size() - 4)) != stored_crc) {
    return bad("checksum mismatch: the file is truncated or corrupted");
  }
  const uint16_t version = GetFixedLE<uint16_t>(s.data() + 8);
  if (version != kVersion) return bad("version ", version, " is not supported (expected ", kVersion, ")");
  DiamondFile file;
  DiamondRecords& r = file.records;
  r.dim = GetFixedLE<uint8_t>(s.data() + 10);
  r.grid = GetFixedLE<uint8_t>(s.data() + 11);
  const uint8_t family = GetFixedLE<uint8_t>(s.data() + 12);
  if (!IsSupportedDim(r.dim)) {
    return bad("dim ", r.dim, " is outside the supported range [", kMinDim, ", ", kMaxDim, "]");
  }
  if (r.grid < 1 || r.grid > MaxGridLevel(r.dim)) {
    return bad("grid level ", r.grid, " is outside [1, ", MaxGridLevel(r.dim), "] for dim ", r.dim);
  }
  if (family > 1) return bad("unknown mesh family ", int{family});
  file.family = static_cast<MeshFamily>(family);
  if (s[13] != 0 || s[14] != 0 || s[15] != 0) return bad("reserved header bytes are not zero");
  const uint64_t n = GetFixedLE<uint64_t>(s.data() + 16);
  const uint32_t per_block = GetFixedLE<uint32_t>(s.data() + 24);
  const uint32_t blocks = GetFixedLE<uint32_t>(s.data() + 28);
  if (per_block == 0) return bad("zero records per block");
  if (blocks != (n + per_block - 1) / per_block) {
    return bad("block count ", blocks, " does not match ", n, " records of ", per_block, " per block");
  }
  const int mask_bytes = MaskBytes(r.dim);
  const size_t body_end = s.size() - 4;
  const size_t data_begin = kHeaderBytes + size_t{blocks} * 16;
  // Each record needs at least its mask; a key delta at least one byte.
  if (data_begin > body_end || n > (body_end - data_begin) / mask_bytes) {
    return bad("truncated: ", s.size(), " bytes cannot hold ", n, " records");
  }
  r.keys.reserve(n);
  r.masks.reserve(n * mask_bytes);
  for (uint32_t b = 0; b < blocks; ++b) {
    const uint64_t first = GetFixedLE<uint64_t>(s.data() + kHeaderBytes + size_t{b} * 16);
    const uint64_t off = GetFixedLE<uint64_t>(s.data() + kHeaderBytes + size_t{b} * 16 + 8);
    const uint64_t end = b + 1 < blocks ? GetFixedLE<uint64_t>(s.data() + kHeaderBytes + size_t{b + 1} * 16 + 8)
                                        : body_end - data_begin;
    if (off > end || end > body_end - data_begin) return bad("block ", b, ": offsets out of range");
    const size_t count = std::min<uint64_t>(per_block, n - uint64_t{b} * per_block);
    size_t at = data_begin + off;
    const size_t stop = data_begin + end;
    if (!r.keys.empty() && first <= r.keys.back()) return bad("block ", b, ": keys are not increasing");
    r.keys.push_back(first);
    for (size_t i = 1; i < count; ++i) {
      uint64_t delta = 0;
      const auto* p = reinterpret_cast<const uint8_t*>(s.data() + at);
      switch (GetVarint64(p, reinterpret_cast<const uint8_t*>(s.data() + stop), delta)) {
        case VarintResult::kOk: break;
        case VarintResult::kTruncated: return bad("block ", b, ": truncated key deltas");
        case VarintResult::kTooLong: return bad("block ", b, ": key delta overflows");
      }
      at = static_cast<size_t>(reinterpret_cast<const char*>(p) - s.data());
      if (delta == 0 || delta > ~r.keys.back()) return bad("block ", b, ": bad key delta");
      r.keys.push_back(r.keys.back() + delta);
    }
    if (stop - at != count * mask_bytes) {
      return bad("block ", b, ": ", stop - at, " bytes of masks, expected ", count * mask_bytes);
    }
    r.masks.insert(r.masks.end(), s.begin() + at, s.begin() + stop);
  }
  if (absl::Status st = ValidateRecords(r); !st.ok()) {
    return bad(st.message());
  }
  return file;
}

absl::StatusOr<DiamondFile> ReadDiamonds(std::istream& in, std::string_view source) {
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    return absl::InvalidArgumentError(absl::StrCat(std::string(source), ": read error"));
  }
  return ParseDiamonds(bytes, source);
}

}  // namespace diamesh
