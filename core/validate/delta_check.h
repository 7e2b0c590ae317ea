// A check of one change of a conforming mesh of [0,1]^d, in time linear in
// the change: the simplices `removed` are replaced by `added`, and the rest
// of the mesh stays as it is. diameshd runs it before committing a change,
// so that a wrong delta (an overflow, a lost part) is refused instead of
// being stored.
//
// What it checks, with exact integer arithmetic on the vertex grid:
//   - every simplex of both sets is non-degenerate, and every added one
//     positively oriented (det > 0);
//   - volume balance: the removed simplices' volumes sum to the added ones';
//   - within each set no facet is shared by more than two simplices;
//   - face pairing: the facets that bound the removed set and lie inside
//     the domain are exactly those that bound the added set (the rest of
//     the mesh meets the changed region through them, before and after);
//   - on each of the 2d faces of the domain, the bounding facets of both
//     sets have the same total (d-1)-volume.
// These are necessary for the mesh after the change to be a conforming
// cover of [0,1]^d when it was one before (not sufficient: an inverted
// pair of simplices inside the region can balance).
// Removed volumes are |det| (a store may predate oriented output). Cost: one determinant and
// d+1 facets per simplex, the facets radix-sorted by a 64-bit fingerprint;
// a failure is confirmed exactly (core/validate/delta_check.cc).
#ifndef DIAMESH_CORE_VALIDATE_DELTA_CHECK_H_
#define DIAMESH_CORE_VALIDATE_DELTA_CHECK_H_

#include <cstddef>
#include <cstdint>

#include "absl/status/status.h"

namespace diamesh {

// d! times the signed volume of the simplex with packed vertices v[0..d]
// (PackPoint, any grid up to MaxGridLevel(d)), exact.
__int128 PackedSimplexDet(int d, const uint64_t* v);

// [in] removed, added: d+1 packed points (PackPoint) per simplex, n_removed
// and n_added simplices; grid: the vertex grid level (coordinates in
// [0, 2^grid]). OK, or INTERNAL naming the first invariant that fails.
absl::Status CheckSimplexDelta(int d, int grid, const uint64_t* removed, size_t n_removed,
                               const uint64_t* added, size_t n_added);

// The facet checks alone (face pairing, domain coverage), by one of the two
// methods CheckSimplexDelta combines: exact (a hash map of the facets), or
// by 64-bit fingerprints of them (radix-sorted, several times faster; it
// can only pass a bad change whose facets collide). For tests.
absl::Status CheckDeltaFacets(int d, int grid, const uint64_t* removed, size_t n_removed,
                              const uint64_t* added, size_t n_added, bool exact);

}  // namespace diamesh

#endif  // DIAMESH_CORE_VALIDATE_DELTA_CHECK_H_
