#include "cli/progress.h"

#include <unistd.h>

#include <cstdio>
#include <utility>

namespace diamesh::cli {

namespace {
// The one StageProgress a command runs, for ClearProgressLine (commands
// run on the main thread, as do ReportError and Done).
StageProgress* active_stage_progress = nullptr;
}  // namespace


Progress::Progress(std::string label, int enabled)
    : label_(std::move(label)),
      enabled_(enabled < 0 ? isatty(STDERR_FILENO) == 1 : enabled != 0) {}

Progress::~Progress() { Done(); }

void Progress::Update(uint64_t done, uint64_t total) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const int percent =
      total ? static_cast<int>(100.0 * static_cast<double>(done) / static_cast<double>(total))
            : -1;
  const bool new_percent = total && percent != last_percent_;
  if (drawn_ && !new_percent && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  last_percent_ = percent;
  if (total) {
    std::fprintf(stderr, "\r%s: %3d%% (%llu of %llu)\033[K", label_.c_str(), percent,
                 static_cast<unsigned long long>(done), static_cast<unsigned long long>(total));
  } else {
    std::fprintf(stderr, "\r%s: %llu\033[K", label_.c_str(),
                 static_cast<unsigned long long>(done));
  }
  std::fflush(stderr);
  drawn_ = true;
}

void Progress::Done() {
  if (!drawn_) return;
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
  drawn_ = false;
}

StageProgress::StageProgress(std::string command, int enabled,
                             std::chrono::milliseconds delay)
    : command_(std::move(command)),
      enabled_(enabled < 0 ? isatty(STDERR_FILENO) == 1 : enabled != 0),
      start_(std::chrono::steady_clock::now()) {
  if (!enabled_) return;
  active_stage_progress = this;
  thread_ = std::thread([this, delay] {
    std::unique_lock<std::mutex> lock(mu_);
    if (cv_.wait_for(lock, delay, [this] { return stop_; })) return;
    while (!stop_) {
      Draw();
      cv_.wait_for(lock, std::chrono::milliseconds(200), [this] { return stop_; });
    }
  });
}

void ClearProgressLine() {
  if (active_stage_progress != nullptr) active_stage_progress->Done();
}

StageProgress::~StageProgress() { Done(); }

void StageProgress::Stage(std::string what) {
  std::lock_guard<std::mutex> lock(mu_);
  stage_ = std::move(what);
}

// With mu_ held.
void StageProgress::Draw() {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::fprintf(stderr, "\r%s: %s, %.1f s\033[K", command_.c_str(), stage_.c_str(), seconds);
  std::fflush(stderr);
  drawn_ = true;
}

void StageProgress::Done() {
  if (active_stage_progress == this) active_stage_progress = nullptr;
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
  if (drawn_) {
    std::fputs("\r\033[K", stderr);
    std::fflush(stderr);
  }
}

}  // namespace diamesh::cli
