// Internal to analysis/roa: the progress line of a running sweep on stderr.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>

namespace vff::roa {

/// Redraws the progress line (detail::progress_line) on stderr at most 10 times a second
/// from its own thread, while the workers count `done` up; finish() draws the last line.
/// Does nothing when not `enabled`.
class ProgressDisplay {
 public:
  /// \param resumed rows already there, \param total samples of the shard, \param done
  /// samples finished by this run (outlives the display).
  ProgressDisplay(bool enabled, std::int64_t resumed, std::int64_t total, const std::atomic<std::int64_t>& done);
  ~ProgressDisplay();
  void finish();

 private:
  void draw() const;
  bool enabled_;
  std::int64_t resumed_, total_;
  const std::atomic<std::int64_t>& done_;
  std::chrono::steady_clock::time_point t0_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool finished_ = false;
  std::thread thread_;
};

}  // namespace vff::roa
