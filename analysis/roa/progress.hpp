// Internal to analysis/roa: the progress of a running sweep on stderr (common/progress.hpp).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "common/progress.hpp"

namespace vff::roa {

/// Shows a sweep's progress (done/total, samples/s, ETA) from its own thread, 10 times a
/// second, while the workers count `done` up: redrawn on a terminal; as plain lines, one at
/// most per second and per whole percent, elsewhere. finish() writes the last line.
/// Does nothing in the style none.
class ProgressDisplay {
 public:
  /// \param resumed rows already there, \param total samples of the shard, \param done
  /// samples finished by this run (outlives the display).
  ProgressDisplay(ProgressStyle style, std::int64_t resumed, std::int64_t total, const std::atomic<std::int64_t>& done);
  ~ProgressDisplay();
  void finish();

 private:
  std::string line(double& fraction) const;
  void tick();
  Progress progress_;
  std::int64_t resumed_, total_;
  const std::atomic<std::int64_t>& done_;
  std::chrono::steady_clock::time_point t0_;
  std::int64_t last_percent_ = -1;  ///< of the last plain line
  std::mutex mutex_;
  std::condition_variable cv_;
  bool finished_ = false;
  std::thread thread_;
};

}  // namespace vff::roa
