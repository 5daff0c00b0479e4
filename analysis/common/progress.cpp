// Progress on stderr: the mode, the terminal test, the rate limits, the bar (progress.hpp).
#include "common/progress.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vff {

namespace {
/// Least time between two redraws of the bar: at most 10 a second.
constexpr double kBarInterval = 0.1;
}  // namespace

std::optional<ProgressMode> parse_progress_mode(const std::string& s) {
  if (s == "auto") return ProgressMode::automatic;
  if (s == "on") return ProgressMode::on;
  if (s == "off") return ProgressMode::off;
  return std::nullopt;
}

ProgressStyle progress_style(ProgressMode m) {
  if (m == ProgressMode::off) return ProgressStyle::none;
  return ::isatty(STDERR_FILENO) ? ProgressStyle::bar : ProgressStyle::lines;
}

namespace progress_text {

std::string bar(double fraction, int width) {
  const double f = std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
  const int filled = std::clamp(static_cast<int>(f * width), 0, width);
  std::string s = "[";  // appended, not concatenated: GCC 12 warns (-Wrestrict) on the temporaries
  s.append(static_cast<size_t>(filled), '#').append(static_cast<size_t>(width - filled), '.').push_back(']');
  return s;
}

std::string duration(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "--";
  if (s < 10) std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 60) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 3600) std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  else std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  return buf;
}

std::string count(std::int64_t done, std::int64_t total, double rate, const std::string& unit) {
  const double frac = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
  const double eta = rate > 0 ? static_cast<double>(total - done) / rate : std::numeric_limits<double>::quiet_NaN();
  char buf[200];
  std::snprintf(buf, sizeof buf, "%lld/%lld %5.1f%%  %.1f %s/s  ETA %s", static_cast<long long>(done),
                static_cast<long long>(total), 100.0 * frac, rate, unit.c_str(), duration(eta).c_str());
  return buf;
}

std::string number(double x) {
  if (std::isnan(x)) return "-";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  return buf;
}

}  // namespace progress_text

Progress::Progress(ProgressStyle style, std::string prefix, double line_interval_s, std::FILE* out)
    : style_(out ? style : ProgressStyle::none), prefix_(std::move(prefix)), line_interval_s_(line_interval_s), out_(out) {
  if (style_ != ProgressStyle::bar) return;
  winsize ws{};
  if (::ioctl(::fileno(out_), TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0) columns_ = ws.ws_col;
}

Progress::~Progress() { finish(); }

bool Progress::due_locked(Clock::time_point now) const {
  if (style_ == ProgressStyle::none) return false;
  if (!updated_) return true;
  const double since = std::chrono::duration<double>(now - last_).count();
  return since >= (style_ == ProgressStyle::bar ? kBarInterval : line_interval_s_);
}

bool Progress::due() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return due_locked(Clock::now());
}

void Progress::write_locked(const std::string& text, double fraction, bool end_line) {
  std::string line = prefix_;
  if (style_ == ProgressStyle::bar && fraction >= 0) {
    line += progress_text::bar(fraction);
    line += ' ';
  }
  line += text;
  if (style_ == ProgressStyle::bar) {
    // Redrawn in place: never wider than the terminal (a wrapped line cannot be redrawn).
    if (columns_ > 1 && line.size() >= static_cast<size_t>(columns_)) line.resize(static_cast<size_t>(columns_ - 1));
    std::fprintf(out_, "\r%s\x1b[K%s", line.c_str(), end_line ? "\n" : "");
    open_ = !end_line;
  } else {
    std::fprintf(out_, "%s\n", line.c_str());
  }
  std::fflush(out_);
}

void Progress::note(const std::string& text, double fraction) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (style_ == ProgressStyle::none) return;
  write_locked(text, fraction, true);
  updated_ = false;  // the first update after a note (of a new phase) is shown at once
}

void Progress::update(const std::string& text, double fraction) {
  std::lock_guard<std::mutex> lock(mutex_);
  const Clock::time_point now = Clock::now();
  if (!due_locked(now)) return;
  write_locked(text, fraction, false);
  updated_ = true;
  last_ = now;
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!open_) return;
  std::fputc('\n', out_);
  std::fflush(out_);
  open_ = false;
}

}  // namespace vff
