#include "core/util/machine_memory.h"

#include <unistd.h>

#include <fstream>
#include <string>

#include "absl/strings/numbers.h"

namespace diamesh {
namespace {

// The cgroup v2 limit of this process, 0 when none ("max") or unreadable.
uint64_t CgroupMemoryMax() {
  std::ifstream cg("/proc/self/cgroup");
  std::string line, path;
  while (std::getline(cg, line)) {
    if (line.rfind("0::", 0) == 0) path = line.substr(3);
  }
  if (path.empty()) return 0;
  std::ifstream in("/sys/fs/cgroup" + path + "/memory.max");
  std::string text;
  uint64_t v = 0;
  if (!(in >> text) || !absl::SimpleAtoi(text, &v)) return 0;
  return v;
}

}  // namespace

uint64_t MachineMemoryBytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  uint64_t bytes = pages > 0 && page > 0 ? static_cast<uint64_t>(pages) * page : 0;
  if (const uint64_t cg = CgroupMemoryMax(); cg > 0 && (bytes == 0 || cg < bytes)) bytes = cg;
  return bytes;
}

}  // namespace diamesh
