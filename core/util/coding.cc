#include "core/util/coding.h"

#include <zlib.h>

#include <algorithm>

namespace diamesh {

uint32_t Crc32(std::string_view bytes) {
  uLong crc = crc32(0L, Z_NULL, 0);
  // zlib takes uInt lengths: feed large inputs in pieces.
  const char* p = bytes.data();
  size_t n = bytes.size();
  while (n > 0) {
    const size_t step = std::min<size_t>(n, size_t{1} << 30);
    crc = crc32(crc, reinterpret_cast<const Bytef*>(p), static_cast<uInt>(step));
    p += step;
    n -= step;
  }
  return static_cast<uint32_t>(crc);
}

}  // namespace diamesh
