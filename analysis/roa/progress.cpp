// The progress line of a sweep on stderr.
#include "roa/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "roa/sweep.hpp"

namespace vff::roa {
namespace {

std::string format_duration(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "--";
  if (s < 10) std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 60) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 3600) std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  else std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  return buf;
}


}  // namespace

namespace detail {

std::string progress_line(std::int64_t done, std::int64_t total, double rate, int width) {
  const double frac = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
  const int filled = std::clamp(static_cast<int>(frac * width), 0, width);
  std::string bar = "[";  // appended, not concatenated: GCC 12 warns (-Wrestrict) on the temporaries
  bar.append(static_cast<size_t>(filled), '#').append(static_cast<size_t>(width - filled), '.').push_back(']');
  char buf[160];
  const double eta = rate > 0 ? static_cast<double>(total - done) / rate : std::numeric_limits<double>::quiet_NaN();
  std::snprintf(buf, sizeof buf, " %lld/%lld %5.1f%%  %.1f samples/s  ETA %s", static_cast<long long>(done),
                static_cast<long long>(total), 100.0 * frac, rate, format_duration(eta).c_str());
  return bar + buf;
}

}  // namespace detail

ProgressDisplay::ProgressDisplay(bool enabled, std::int64_t resumed, std::int64_t total,
                                 const std::atomic<std::int64_t>& done)
    : enabled_(enabled), resumed_(resumed), total_(total), done_(done), t0_(std::chrono::steady_clock::now()) {
  if (!enabled_) return;
  thread_ = std::thread([this] {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!cv_.wait_for(lock, std::chrono::milliseconds(100), [this] { return finished_; })) draw();
  });
}

ProgressDisplay::~ProgressDisplay() { finish(); }

void ProgressDisplay::draw() const {
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  const auto d = done_.load();
  std::fprintf(stderr, "\r%s\x1b[K",
               detail::progress_line(resumed_ + d, total_, el > 0 ? static_cast<double>(d) / el : 0).c_str());
  std::fflush(stderr);
}

void ProgressDisplay::finish() {
  if (!enabled_ || !thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    finished_ = true;
  }
  cv_.notify_all();
  thread_.join();
  draw();
  std::fputc('\n', stderr);
}

}  // namespace vff::roa
