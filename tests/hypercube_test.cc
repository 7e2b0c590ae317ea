#include "core/hypercube.h"
#include <gtest/gtest.h>
namespace diamesh { namespace {
TEST(Morton, RoundTrip) {
  for (int d = kMinDim; d <= kMaxDim; ++d) {
    const int L = MaxLevel(d);
    Point p{};
    for (int k = 0; k < d; ++k) p[k] = ((1u << L) - 1) ^ (k * 0x55u & ((1u << L) - 1));
    EXPECT_EQ(MortonDecode(d, L, MortonEncode(d, L, p)), p);
  }
}
}}
