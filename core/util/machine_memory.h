// How much memory this process can have, for the defaults of memory
// budgets (the CLI's --max-cells, diameshd's --cache_bytes and --max_cells).
#ifndef DIAMESH_CORE_UTIL_MACHINE_MEMORY_H_
#define DIAMESH_CORE_UTIL_MACHINE_MEMORY_H_

#include <cstdint>

namespace diamesh {

// The machine's physical memory, or the cgroup v2 memory.max of this
// process when that is lower (a container's limit). 0 when neither can be
// read.
uint64_t MachineMemoryBytes();

}  // namespace diamesh

#endif  // DIAMESH_CORE_UTIL_MACHINE_MEMORY_H_
