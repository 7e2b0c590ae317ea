#include "core/hypercube.h"

namespace diamesh {

uint64_t MortonEncode(int d, int level, const Point& pos) {
  uint64_t code = 0;
  for (int b = level - 1; b >= 0; --b) {
    for (int k = d - 1; k >= 0; --k) code = (code << 1) | ((pos[k] >> b) & 1u);
  }
  return code;
}

Point MortonDecode(int d, int level, uint64_t code) {
  Point p{};
  for (int b = 0; b < level; ++b) {
    for (int k = 0; k < d; ++k) {
      p[k] |= static_cast<uint32_t>(code & 1u) << b;
      code >>= 1;
    }
  }
  return p;
}

}  // namespace diamesh
