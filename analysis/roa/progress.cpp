// The progress of a sweep on stderr (roa/progress.hpp).
#include "roa/progress.hpp"

namespace vff::roa {

ProgressDisplay::ProgressDisplay(ProgressStyle style, std::int64_t resumed, std::int64_t total,
                                 const std::atomic<std::int64_t>& done)
    : progress_(style, "vff roa sweep: "), resumed_(resumed), total_(total), done_(done),
      t0_(std::chrono::steady_clock::now()) {
  if (!progress_.enabled()) return;
  thread_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!cv_.wait_for(lock, std::chrono::milliseconds(100), [this] { return finished_; })) tick();
  });
}

ProgressDisplay::~ProgressDisplay() { finish(); }

std::string ProgressDisplay::line(double& fraction) const {
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  const auto d = done_.load();
  const std::int64_t n = resumed_ + d;
  fraction = total_ > 0 ? static_cast<double>(n) / static_cast<double>(total_) : 1.0;
  return progress_text::count(n, total_, el > 0 ? static_cast<double>(d) / el : 0, "samples");
}

void ProgressDisplay::tick() {
  double fraction = 0;
  const std::string text = line(fraction);
  // Plain lines (a log): one per whole percent at most, besides the rate limit.
  if (progress_.style() == ProgressStyle::lines) {
    const auto percent = static_cast<std::int64_t>(100 * fraction);
    if (percent == last_percent_ || !progress_.due()) return;
    last_percent_ = percent;
  }
  progress_.update(text, fraction);
}

void ProgressDisplay::finish() {
  if (!progress_.enabled() || !thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
  }
  cv_.notify_all();
  thread_.join();
  double fraction = 0;
  const std::string text = line(fraction);
  progress_.note(text, fraction);
}

}  // namespace vff::roa
