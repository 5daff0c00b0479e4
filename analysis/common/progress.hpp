// Progress of a long command on stderr (`--progress auto|on|off`: vff roa sweep, vff tune,
// vff roa estimator, vff margins; docs/usage.md "Progress"). One implementation for every
// command: the mode, the terminal test, the rate limits and the bar.
//
// On a terminal a line is redrawn in place ("\r…", at most 10 times a second); elsewhere (a
// pipe, a file, a batch log) plain lines are written, updates at most once a second, so that
// a log stays short. Progress only reads what the computation reports: it never changes a
// number, and it writes to stderr only (stdout and the output files are the same bytes with
// and without it). Under MPI only rank 0 shows it (the commands pass `off` elsewhere).
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>

namespace vff {

enum class ProgressMode { automatic, on, off };  ///< automatic and on: shown; off: nothing
/// "auto", "on", "off"; nothing for another string.
std::optional<ProgressMode> parse_progress_mode(const std::string& s);

/// How progress is shown: not at all, a line redrawn in place, or plain lines.
enum class ProgressStyle { none, bar, lines };
/// off: none; automatic and on: bar if stderr is a terminal, else lines.
ProgressStyle progress_style(ProgressMode m);

namespace progress_text {
/// "[#####...............]": `fraction` (clamped to [0, 1]) of `width` cells filled.
std::string bar(double fraction, int width = 20);
/// A duration for an ETA: "4.1 s", "42 s", "1m30s", "2h00m"; "--" if not finite or negative.
std::string duration(double s);
/// "25/100  25.0%  5.0 samples/s  ETA 15 s" (`unit`: what is counted, plural).
std::string count(std::int64_t done, std::int64_t total, double rate_per_s, const std::string& unit);
/// A number for a progress line: 6 significant digits ("0.0123457", "1.23457e+06"), "-" if NaN.
std::string number(double x);
}  // namespace progress_text

/// The progress of one command on a stream. Thread-safe (every call takes a lock).
class Progress {
 public:
  /// `prefix` starts every line ("vff tune: "); `line_interval_s`: the least time between two
  /// update() lines in the lines style (note() lines are always written).
  Progress(ProgressStyle style, std::string prefix, double line_interval_s = 1.0, std::FILE* out = stderr);
  Progress(ProgressMode mode, std::string prefix) : Progress(progress_style(mode), std::move(prefix)) {}
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  ProgressStyle style() const { return style_; }
  bool enabled() const { return style_ != ProgressStyle::none; }
  /// A line always written: a phase starting or ending, a bracket, a result. In the bar style
  /// it replaces the line being redrawn and ends it. `fraction` ≥ 0: the bar before the text
  /// (bar style only).
  void note(const std::string& text, double fraction = -1);
  /// The state within a phase, rate-limited: bar style redrawn in place at most every 0.1 s,
  /// lines style a line at most every line_interval_s; the first update after a note is
  /// written at once. Dropped updates are not queued.
  void update(const std::string& text, double fraction = -1);
  /// Whether update() would write now (a caller may skip building its text when not).
  bool due() const;
  /// Ends a line being redrawn (a newline), so that whatever follows on the stream starts a line.
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  bool due_locked(Clock::time_point now) const;
  void write_locked(const std::string& text, double fraction, bool end_line);
  ProgressStyle style_;
  std::string prefix_;
  double line_interval_s_;
  std::FILE* out_;
  int columns_ = 0;  ///< of the terminal (bar style): a redrawn line longer than this would wrap
  mutable std::mutex mutex_;
  bool open_ = false;  ///< a redrawn line is on the stream without its newline
  bool updated_ = false;  ///< an update was written since the last note (last_: when)
  Clock::time_point last_;
};

}  // namespace vff
