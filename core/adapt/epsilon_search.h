// The threshold epsilon that gives an adaptive cube mesh C of a wanted
// size. The paper's Table 1 does not state its thresholds, so the table1
// report searches for the one that gives |C| near the paper's; the
// pipeline benchmark uses it to keep |C| proportional to the samples.
#ifndef DIAMESH_CORE_ADAPT_EPSILON_SEARCH_H_
#define DIAMESH_CORE_ADAPT_EPSILON_SEARCH_H_

#include <cstdint>
#include <string>

#include "core/field/scalar_field.h"

namespace diamesh {

struct EpsilonSearch {
  double epsilon = 0;   // the best threshold found (absolute units)
  int64_t cubes = 0;    // |C| after edge balancing at that threshold
  int evaluations = 0;  // meshes built
  bool within = false;  // |cubes - target| <= 1% of target
  std::string note;     // why not within, when not
};

// |C| (RefineCubesByError, then edge balancing) at [in] epsilon; -1 when
// field is not on the (2^N + 1)^d grid.
int64_t BalancedCubeCount(const ScalarField& field, int N, double epsilon);

// Bisection on log(epsilon) for |C| within 1% of [in] target (>= 1), with
// at most [in] max_evaluations (>= 3) meshes built. |C| does not increase
// with epsilon (a cube split at one threshold is split at any smaller one,
// and balancing is monotone), so the search closes in on the jump of |C|
// across the target; when no threshold is within 1% (|C| jumps over it),
// the closest is returned with a note.
EpsilonSearch SearchEpsilonForCubes(const ScalarField& field, int N, int64_t target,
                                    int max_evaluations);

}  // namespace diamesh

#endif  // DIAMESH_CORE_ADAPT_EPSILON_SEARCH_H_
