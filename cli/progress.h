// Progress of long commands on stderr, only when stderr is a terminal: one
// line, rewritten in place with '\r', cleared at the end. Nothing is
// printed when stderr is a pipe or a file.
#ifndef DIAMESH_CLI_PROGRESS_H_
#define DIAMESH_CLI_PROGRESS_H_

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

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

// The stage a command is in and the seconds it has taken, for the offline
// commands whose work has no count to show ("triangulate: balancing, 3.1
// s"). A thread redraws it five times a second, from one second after the
// start (so that quick runs print nothing), until Done() or destruction.
class StageProgress {
 public:
  // [in] command: the line's prefix. [in] enabled: as Progress. [in] delay:
  // how long after the start the first draw comes.
  explicit StageProgress(std::string command, int enabled = -1,
                         std::chrono::milliseconds delay = std::chrono::seconds(1));
  ~StageProgress();  // Done()
  StageProgress(const StageProgress&) = delete;
  StageProgress& operator=(const StageProgress&) = delete;

  void Stage(std::string what);
  // Stops the thread and clears the line (once).
  void Done();

 private:
  void Draw();
  std::string command_;
  bool enabled_ = false;
  std::chrono::steady_clock::time_point start_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::string stage_;  // guarded by mu_
  bool stop_ = false;  // guarded by mu_
  bool drawn_ = false;
  std::thread thread_;
};

// Stops the StageProgress that is drawing, if any, and clears its line:
// for a message about to be printed (ReportError calls it).
void ClearProgressLine();

}  // namespace diamesh::cli

#endif  // DIAMESH_CLI_PROGRESS_H_
