// A cube page: the leaves of a CUBES mesh whose anchor keys (AnchorKey on
// the level-N grid, N = max_level) fall in one aligned Morton block of
// 2^(d*p) keys, p = CubePageLevels(d, N), kept in one value of the "cubes"
// CF under that block's first key, the page key. The block is the key
// range of one cube of level N - p, the page's root.
//
// The leaves of a mesh tile [0,1]^d, so the leaves of a page are either
//   - one leaf of level r < N - p anchored at the page key (it covers the
//     page and more; the pages it also covers hold no anchor and are not
//     stored), or
//   - a tiling of the page's root cube, stored as that subtree: one bit for
//     each node of level < N in depth-first order, children in Morton
//     order, 1 = split (its 2^d children follow), 0 = leaf; a node of
//     level N is a leaf and has no bit.
// value: u8 format (kCubePageFormat) | u8 root level r | when r = N - p
//        and r < N: the bits, least significant first in each byte, in
//        ceil(bits / 8) bytes whose unused bits are 0.
// About 2^d / (2^d - 1) bits per leaf (1.14 in 3D), and nothing else.
//
// Contract: EncodeCubePage accepts only those two shapes; DecodeCubePage
// gives back exactly the encoded leaves, or DATA_LOSS naming the page for
// any value that no encoding gives (another format byte, a root level past
// N - p or not aligned with the page key, bits missing, bits or bytes left
// over, a page key off the block grid). It never reads past the value and
// never yields more than 2^(d*p) leaves.
#ifndef DIAMESH_STORE_CUBE_PAGE_H_
#define DIAMESH_STORE_CUBE_PAGE_H_

#include <algorithm>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/grid/hypercube.h"

namespace diamesh::server {

inline constexpr uint8_t kCubePageFormat = 3;

// Tree levels a page spans: a block of about 2^15 finest cells (32^3 in
// 3D), the whole mesh when N is smaller.
inline constexpr int CubePageLevels(int d, int N) { return std::min(N, std::max(1, 15 / d)); }
// The page key of an anchor key, for pages of p levels.
inline constexpr uint64_t CubePageOf(int d, int p, uint64_t anchor) {
  return d * p >= 64 ? 0 : anchor & ~((uint64_t{1} << (d * p)) - 1);
}

// [in] cubes: the page's leaves in Morton (anchor key) order, levels <= N,
// every anchor in the page; 1 <= p <= N, d*N < 64. INVALID_ARGUMENT unless
// they have one of the two shapes of the file comment.
absl::StatusOr<std::string> EncodeCubePage(int d, int N, int p, uint64_t page,
                                           std::span<const Cube> cubes);
// Appends the page's leaves, in Morton order, to out. DATA_LOSS naming the
// page for a malformed value (see the file comment); out may have been
// appended to then.
absl::Status DecodeCubePage(int d, int N, int p, uint64_t page, std::string_view value,
                            std::vector<Cube>& out);

}  // namespace diamesh::server

#endif  // DIAMESH_STORE_CUBE_PAGE_H_
