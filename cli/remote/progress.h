// Progress of long uploads and extractions on stderr, only when stderr is a
// terminal: one line, rewritten in place with '\r', cleared at the end.
#ifndef DIAMESH_CLI_REMOTE_PROGRESS_H_
#define DIAMESH_CLI_REMOTE_PROGRESS_H_

#include <chrono>
#include <cstdint>
#include <string>

namespace diamesh::cli {

class Progress {
 public:
  // [in] label: what is counted, e.g. "uploading cubes". [in] enabled: 1
  // on, 0 off, -1 (default) when stderr is a TTY (isatty(2)).
  explicit Progress(std::string label, int enabled = -1);
  ~Progress();  // Done()
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  bool enabled() const { return enabled_; }
  // done of total (total 0: unknown, the count alone is shown). Redraws at
  // most ten times a second, and at every new whole percent.
  void Update(uint64_t done, uint64_t total);
  // Clears the line (once).
  void Done();

 private:
  std::string label_;
  bool enabled_ = false;
  bool drawn_ = false;
  int last_percent_ = -1;
  std::chrono::steady_clock::time_point last_draw_{};
};

}  // namespace diamesh::cli

#endif  // DIAMESH_CLI_REMOTE_PROGRESS_H_
