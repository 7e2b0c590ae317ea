// Byte coding shared by every binary format (docs/formats.md): fixed-width
// integers in little-endian (file and value bodies) and big-endian order
// (storage keys, whose byte order must be their numeric order), LEB128
// varints, and CRC-32 with zlib's polynomial.
#ifndef DIAMESH_CORE_UTIL_CODING_H_
#define DIAMESH_CORE_UTIL_CODING_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>

namespace diamesh {

// Appends v's sizeof(T) bytes, least significant first.
template <typename T>
void PutFixedLE(std::string& s, T v) {
  static_assert(std::is_unsigned_v<T>);
  for (size_t i = 0; i < sizeof(T); ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
// Reads what PutFixedLE wrote; p has sizeof(T) bytes.
template <typename T>
T GetFixedLE(const char* p) {
  static_assert(std::is_unsigned_v<T>);
  T v = 0;
  for (size_t i = 0; i < sizeof(T); ++i) v |= static_cast<T>(static_cast<uint8_t>(p[i])) << (8 * i);
  return v;
}
// Appends v's sizeof(T) bytes, most significant first.
template <typename T>
void PutFixedBE(std::string& s, T v) {
  static_assert(std::is_unsigned_v<T>);
  for (size_t i = sizeof(T); i-- > 0;) s.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
template <typename T>
T GetFixedBE(const char* p) {
  static_assert(std::is_unsigned_v<T>);
  T v = 0;
  for (size_t i = 0; i < sizeof(T); ++i) v = static_cast<T>((v << 8) | static_cast<uint8_t>(p[i]));
  return v;
}

// LEB128: 7 bits per byte, least significant group first, the high bit set
// on every byte but the last; 1 to 10 bytes for a uint64_t.
inline void PutVarint64(std::string& s, uint64_t v) {
  while (v >= 0x80) {
    s.push_back(static_cast<char>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  s.push_back(static_cast<char>(v));
}

// The bytes PutVarint64 takes for v.
inline int VarintLength(uint64_t v) {
  int n = 1;
  for (; v >= 0x80; v >>= 7) ++n;
  return n;
}

enum class VarintResult {
  kOk,
  kTruncated,  // the bytes end inside the number
  kTooLong,    // the number has more than 64 bits
};
// Reads one varint at p (< end) into v and advances p past it. On an error
// v and p are unspecified.
inline VarintResult GetVarint64(const uint8_t*& p, const uint8_t* end, uint64_t& v) {
  v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (p == end) return VarintResult::kTruncated;
    const uint8_t b = *p++;
    v |= uint64_t{b & 0x7fu} << shift;
    if (b < 0x80) return shift < 63 || b <= 1 ? VarintResult::kOk : VarintResult::kTooLong;
  }
  return VarintResult::kTooLong;
}

// CRC-32 (zlib's crc32, the ISO-HDLC polynomial) of any number of bytes.
uint32_t Crc32(std::string_view bytes);

}  // namespace diamesh

#endif  // DIAMESH_CORE_UTIL_CODING_H_
