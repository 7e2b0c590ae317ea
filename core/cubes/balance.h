// 2:1 balancing of nested hypercubic meshes.
//
// Two cubes are k-neighbours when they share a k-dimensional piece of
// boundary. The mesh is balanced for a connectivity when neighbours of that
// kind differ by at most one level: kFace (k = d-1), kEdge (k >= 1, the one
// Algorithm 2 of Weiss & De Floriani needs) or kVertex (k >= 0).
//
// Balance() computes the unique coarsest balanced refinement. It works on
// the set of split (interior) tree nodes, which must be closed under
//   P split at level l  =>  every level-(l-1) node that is a neighbour of P
//                           is split,
// and it closes that set level by level from the finest, so every node is
// visited once: O(n 2^d) plus a sort per level.
#ifndef DIAMESH_CORE_CUBES_BALANCE_H_
#define DIAMESH_CORE_CUBES_BALANCE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/cubes/size_estimate.h"
#include "core/grid/cube_mesh.h"
#include "core/util/huge_page_vector.h"
#include "core/util/recent_keys.h"

namespace diamesh {

enum class Connectivity { kFace, kEdge, kVertex };

std::string_view ConnectivityName(Connectivity c);
std::optional<Connectivity> ParseConnectivity(std::string_view name);

// [in] mesh: a valid mesh (ValidateCubeMesh). Returns the coarsest balanced
// refinement, in Morton order. The result refines every cube of the input.
CubeMesh Balance(const CubeMesh& mesh, Connectivity connect);

// Balance with its working sets, and the caller's output, kept between
// calls: a pipeline or a server that balances many meshes then reuses
// memory it has touched instead of getting fresh pages from the kernel
// each time (at 10^7 cubes clearing them is a fifth of the time). Not
// thread-safe; use one per thread.
class Balancer {
 public:
  // As Balance, stopped as soon as the result is known to hold more than
  // max_cubes cubes. Returns out's size (kExact), or, when stopped, a count
  // above max_cubes that the result has at least (kAtLeast) with `out`
  // left empty. Either way the working sets hold one code per split node
  // counted, 8 / (2^d - 1) bytes per cube: a limit is checked without
  // building what it refuses. [in] mesh: not `out`. [out] out: replaced,
  // its capacity reused.
  CountEstimate Run(const CubeMesh& mesh, Connectivity connect, CubeMesh& out,
                    uint64_t max_cubes = UINT64_MAX);

 private:
  std::vector<std::vector<uint64_t>> split_;  // per level, the split nodes
  std::vector<uint64_t> spare_;
  HugeBuffer<uint64_t> scratch_;
  RecentKeys<uint64_t> recent_;
};

// [in] mesh: a valid mesh. Returns nullopt when balanced; otherwise a message
// naming two neighbouring cubes whose levels differ by two or more.
std::optional<std::string> FindUnbalancedPair(const CubeMesh& mesh,
                                              Connectivity connect);

inline bool IsBalanced(const CubeMesh& mesh, Connectivity connect) {
  return !FindUnbalancedPair(mesh, connect).has_value();
}

// The dimension of the shared boundary of two cubes, or -1 when they are
// disjoint. Interiors are assumed disjoint.
int ContactDimension(int d, const Cube& a, const Cube& b);

// The smallest contact dimension that counts as a neighbour.
inline int MinContactDimension(int d, Connectivity c) {
  return c == Connectivity::kFace ? d - 1 : c == Connectivity::kEdge ? 1 : 0;
}

}  // namespace diamesh

#endif  // DIAMESH_CORE_CUBES_BALANCE_H_
