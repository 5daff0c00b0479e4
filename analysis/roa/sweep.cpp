#include "roa/sweep.hpp"
#include "scenario/number.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <numbers>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <unordered_set>

namespace vff::roa {
namespace {

using Clock = std::chrono::steady_clock;
constexpr int kMaxCount = 1000000;                  ///< samples per axis
constexpr std::int64_t kMaxGrid = 100000000;        ///< samples per grid
constexpr const char* kTimingHeader = "index,wall_time_s,thread";
const std::vector<std::string> kResultColumns = {"label", "reason", "t_converge_s", "V0", "E_ee0", "max_eR", "events"};

std::string dquote(const std::string& s) { return "\"" + s + "\""; }

bool valid_name(const std::string& s) {
  static const std::regex kName("^[A-Za-z_][A-Za-z0-9_.]*$");
  return std::regex_match(s, kName);
}

bool is_reserved(const std::string& s) {
  return s == "index" || std::find(kResultColumns.begin(), kResultColumns.end(), s) != kResultColumns.end();
}

/// A whole-string decimal, or std::nullopt.
std::optional<double> parse_decimal(const std::string& s) {
  if (s.empty()) return std::nullopt;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (*b == '+') ++b;
  double v = 0;
  const auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p != e) return std::nullopt;
  return v;
}

/// Decimals or [-][a*]pi[/b], as scenario files write numbers (scenario/number.hpp).
std::optional<double> parse_real(const std::string& s) { return parse_number(s); }

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t b = 0;
  for (;;) {
    const size_t e = s.find(sep, b);
    out.push_back(s.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) return out;
    b = e + 1;
  }
}

/// Fields of one CSV line (RFC 4180 quotes; no line breaks inside fields).
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool in_quotes = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_quotes) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') { cur += '"'; ++i; }
      else if (c == '"') in_quotes = false;
      else cur += c;
    } else if (c == '"') {
      in_quotes = true;
    } else if (c == ',') {
      out.push_back(std::move(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(std::move(cur));
  return out;
}

std::optional<std::int64_t> parse_int(const std::string& s) {
  std::int64_t v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

double parse_number_field(const std::string& s) {
  if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
  if (s == "inf") return std::numeric_limits<double>::infinity();
  if (s == "-inf") return -std::numeric_limits<double>::infinity();
  const auto v = parse_decimal(s);
  if (!v) throw std::invalid_argument("not a number: \"" + s + "\"");
  return *v;
}

std::string sample_row(std::int64_t index, const std::vector<double>& x, const SampleResult& r,
                       const std::vector<std::string>& extra_columns) {
  std::string row = std::to_string(index);
  for (double v : x) row += "," + detail::format_number(v);
  row += "," + detail::csv_field(r.label) + "," + detail::csv_field(r.reason);
  for (double v : {r.t_converge, r.V0, r.E_ee0, r.max_eR}) row += "," + detail::format_number(v);
  row += "," + std::to_string(r.events);
  for (const auto& name : extra_columns) {
    const auto it = r.extra.find(name);
    row += "," + detail::format_number(it == r.extra.end() ? std::numeric_limits<double>::quiet_NaN() : it->second);
  }
  row += '\n';
  return row;
}

std::string timing_row(std::int64_t index, double wall, int thread) {
  return std::to_string(index) + "," + detail::format_number(wall) + "," + std::to_string(thread) + "\n";
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open file for reading");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Writes `text` to `path` atomically: a temporary file in the same directory, then rename.
void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error(tmp + ": cannot open file for writing");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size() && std::fflush(f) == 0 &&
                  ::fsync(fileno(f)) == 0;
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(tmp + ": write failed");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw std::runtime_error(path + ": cannot replace file: " + ec.message());
}

/// The rows of a CSV file: complete lines only (a torn last line, without its '\n', is
/// dropped), keyed by the integer of the first field.
struct CsvRows {
  bool exists = false;
  bool has_header = false;   ///< a complete first line
  std::string header;        ///< without '\n'
  struct Row { std::int64_t index; std::string text; };  ///< text with '\n'
  std::vector<Row> rows;     ///< in file order
  size_t valid_bytes = 0;    ///< bytes up to the end of the last complete line
  size_t file_bytes = 0;
};

/// `check(line_number, fields)` validates each complete row (throws to reject).
CsvRows read_rows(const std::string& path,
                  const std::function<void(size_t, const std::string&, const std::vector<std::string>&)>& check) {
  CsvRows r;
  if (!std::filesystem::exists(path)) return r;
  r.exists = true;
  const std::string text = read_file(path);
  r.file_bytes = text.size();
  size_t b = 0, line_no = 0;
  while (b < text.size()) {
    const size_t e = text.find('\n', b);
    if (e == std::string::npos) break;  // torn last line
    ++line_no;
    const std::string line = text.substr(b, e - b);
    if (line_no == 1) {
      r.has_header = true;
      r.header = line;
    } else {
      const auto fields = split_csv(line);
      const auto idx = parse_int(fields[0]);
      if (!idx) throw std::invalid_argument(path + ": line " + std::to_string(line_no) + ": index must be an integer, got \"" + fields[0] + "\"");
      check(line_no, line, fields);
      r.rows.push_back({*idx, line + "\n"});
    }
    b = e + 1;
    r.valid_bytes = b;
  }
  return r;
}

/// Sorted by index, first occurrence kept.
std::vector<CsvRows::Row> sorted_unique(std::vector<CsvRows::Row> rows) {
  std::stable_sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.index < b.index; });
  rows.erase(std::unique(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.index == b.index; }),
             rows.end());
  return rows;
}

bool is_sorted_unique(const std::vector<CsvRows::Row>& rows) {
  for (size_t i = 1; i < rows.size(); ++i)
    if (rows[i].index <= rows[i - 1].index) return false;
  return true;
}

std::string join_rows(const std::string& header, const std::vector<CsvRows::Row>& rows) {
  std::string out = header + "\n";
  for (const auto& r : rows) out += r.text;
  return out;
}

/// A validator of samples.csv rows against the grid: column count, index in range (and in
/// the shard), axis values exactly as the grid writes them, numbers that parse.
auto grid_row_check(const std::string& path, const std::vector<Axis>& axes, size_t n_columns, const Shard* shard) {
  return [&path, &axes, n_columns, shard](size_t line_no, const std::string&, const std::vector<std::string>& f) {
    auto bad = [&](const std::string& what) {
      throw std::invalid_argument(path + ": line " + std::to_string(line_no) + ": " + what +
                                  " (a file of another sweep? use another output or remove it)");
    };
    if (f.size() != n_columns)
      bad("expected " + std::to_string(n_columns) + " fields, got " + std::to_string(f.size()));
    const std::int64_t idx = *parse_int(f[0]);
    if (idx < 0 || idx >= grid_size(axes)) bad("index " + f[0] + " is not on the grid");
    if (shard && !shard->contains(idx))
      bad("index " + f[0] + " is not in shard " + std::to_string(shard->index) + "/" + std::to_string(shard->count));
    const auto x = grid_values(axes, idx);
    for (size_t a = 0; a < axes.size(); ++a)
      if (f[1 + a] != detail::format_number(x[a]))
        bad(axes[a].name + " = " + f[1 + a] + " is not the grid's value " + detail::format_number(x[a]) + " at index " + f[0]);
  };
}

Sample parse_sample(const std::vector<std::string>& f, const std::vector<Axis>& axes,
                    const std::vector<std::string>& extra_columns) {
  Sample s;
  s.index = *parse_int(f[0]);
  const size_t na = axes.size();
  for (size_t a = 0; a < na; ++a) s.x.push_back(parse_number_field(f[1 + a]));
  SampleResult& r = s.result;
  r.label = f[na + 1];
  r.reason = f[na + 2];
  r.t_converge = parse_number_field(f[na + 3]);
  r.V0 = parse_number_field(f[na + 4]);
  r.E_ee0 = parse_number_field(f[na + 5]);
  r.max_eR = parse_number_field(f[na + 6]);
  r.events = static_cast<int>(parse_int(f[na + 7]).value_or(0));
  for (size_t k = 0; k < extra_columns.size(); ++k) r.extra[extra_columns[k]] = parse_number_field(f[na + 8 + k]);
  return s;
}

/// Timing rows keyed by index (first occurrence), complete and well-formed lines only.
std::map<std::int64_t, std::string> read_timing(const std::string& path) {
  std::map<std::int64_t, std::string> out;
  if (!std::filesystem::exists(path)) return out;
  const CsvRows t = read_rows(path, [](size_t, const std::string&, const std::vector<std::string>&) {});
  if (!t.has_header || t.header != kTimingHeader) return out;  // not ours: it is only timing
  for (const auto& r : t.rows) out.emplace(r.index, r.text);
  return out;
}

std::string format_duration(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "--";
  if (s < 10) std::snprintf(buf, sizeof buf, "%.1f s", s);
  else if (s < 60) std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 3600) std::snprintf(buf, sizeof buf, "%dm%02ds", static_cast<int>(s / 60), static_cast<int>(s) % 60);
  else std::snprintf(buf, sizeof buf, "%dh%02dm", static_cast<int>(s / 3600), static_cast<int>(s / 60) % 60);
  return buf;
}

/// Exclusive use of a sweep's files by one process: flock on "<csv>.lock", released by the
/// kernel however the process ends (so a SIGKILL leaves no stale lock), removed on exit.
class SweepLock {
 public:
  explicit SweepLock(const std::string& csv_path) : path_(csv_path + ".lock") {
    fd_ = ::open(path_.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::runtime_error(path_ + ": cannot create the lock file");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd_);
      throw std::runtime_error(csv_path + ": in use by another sweep (" + path_ + " is locked)");
    }
  }
  ~SweepLock() {
    ::unlink(path_.c_str());
    ::close(fd_);
  }
  SweepLock(const SweepLock&) = delete;
  SweepLock& operator=(const SweepLock&) = delete;

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace

// ---- axes, grid, shards ----------------------------------------------------------------

double Axis::value(int i) const {
  if (i == count - 1) return max;
  return min + static_cast<double>(i) * spacing();
}

double Axis::spacing() const { return (max - min) / static_cast<double>(count - 1); }

std::string Axis::spec() const {
  return name + ":" + detail::format_number(min) + ":" + detail::format_number(max) + ":" + std::to_string(count);
}

Axis parse_axis(const std::string& spec) {
  const std::string head = "axis " + dquote(spec) + ": ";
  const auto parts = split(spec, ':');
  if (parts.size() != 4) throw std::invalid_argument(head + "expected NAME:MIN:MAX:COUNT, e.g. theta_ee:-pi/2:pi/2:41");
  Axis a;
  a.name = parts[0];
  if (!valid_name(a.name))
    throw std::invalid_argument(head + "NAME must start with a letter or '_' and hold only letters, digits, '_' and '.', got " +
                                dquote(a.name));
  if (is_reserved(a.name)) throw std::invalid_argument(head + "NAME " + dquote(a.name) + " is a column of samples.csv");
  const auto lo = parse_real(parts[1]), hi = parse_real(parts[2]);
  if (!lo) throw std::invalid_argument(head + "MIN must be a finite number (or [-][a*]pi[/b]), got " + dquote(parts[1]));
  if (!hi) throw std::invalid_argument(head + "MAX must be a finite number (or [-][a*]pi[/b]), got " + dquote(parts[2]));
  if (!(*hi > *lo)) throw std::invalid_argument(head + "MAX must be > MIN, got MIN = " + parts[1] + ", MAX = " + parts[2]);
  const auto n = parse_int(parts[3]);
  if (!n || *n < 2) throw std::invalid_argument(head + "COUNT must be an integer >= 2, got " + dquote(parts[3]));
  if (*n > kMaxCount)
    throw std::invalid_argument(head + "COUNT must be <= " + std::to_string(kMaxCount) + ", got " + parts[3]);
  a.min = *lo;
  a.max = *hi;
  a.count = static_cast<int>(*n);
  return a;
}

std::string validate_axes(const std::vector<Axis>& axes) {
  if (axes.empty() || axes.size() > 3) return "a sweep needs 1 to 3 axes, got " + std::to_string(axes.size());
  std::set<std::string> seen;
  double n = 1;
  for (const Axis& a : axes) {
    const std::string head = "axis " + dquote(a.name) + ": ";
    if (!valid_name(a.name)) return head + "the name must start with a letter or '_' and hold only letters, digits, '_' and '.'";
    if (is_reserved(a.name)) return head + "the name is a column of samples.csv";
    if (!seen.insert(a.name).second) return head + "appears twice";
    if (!std::isfinite(a.min) || !std::isfinite(a.max) || !(a.max > a.min))
      return head + "needs finite MIN < MAX, got MIN = " + detail::format_number(a.min) + ", MAX = " + detail::format_number(a.max);
    if (a.count < 2 || a.count > kMaxCount)
      return head + "COUNT must be in [2, " + std::to_string(kMaxCount) + "], got " + std::to_string(a.count);
    n *= a.count;
  }
  if (n > static_cast<double>(kMaxGrid))
    return "the grid has " + detail::format_number(n) + " samples, more than the limit " + std::to_string(kMaxGrid);
  return "";
}

std::int64_t grid_size(const std::vector<Axis>& axes) {
  std::int64_t n = 1;
  for (const Axis& a : axes) n *= a.count;
  return n;
}

std::vector<int> grid_indices(const std::vector<Axis>& axes, std::int64_t index) {
  std::vector<int> ij(axes.size());
  for (size_t a = axes.size(); a-- > 0;) {
    ij[a] = static_cast<int>(index % axes[a].count);
    index /= axes[a].count;
  }
  return ij;
}

std::vector<double> grid_values(const std::vector<Axis>& axes, std::int64_t index) {
  const auto ij = grid_indices(axes, index);
  std::vector<double> x(axes.size());
  for (size_t a = 0; a < axes.size(); ++a) x[a] = axes[a].value(ij[a]);
  return x;
}

Shard parse_shard(const std::string& spec) {
  const std::string head = "shard " + dquote(spec) + ": ";
  const auto parts = split(spec, '/');
  const auto i = parts.size() == 2 ? parse_int(parts[0]) : std::nullopt;
  const auto n = parts.size() == 2 ? parse_int(parts[1]) : std::nullopt;
  if (!i || !n) throw std::invalid_argument(head + "expected I/N with integers 0 <= I < N, e.g. 0/4");
  if (*n < 1 || *n > kMaxGrid) throw std::invalid_argument(head + "N must be >= 1, got " + parts[1]);
  if (*i < 0 || *i >= *n) throw std::invalid_argument(head + "I must be in [0, N), got I = " + parts[0] + ", N = " + parts[1]);
  return Shard{static_cast<int>(*i), static_cast<int>(*n)};
}

// ---- CSV -------------------------------------------------------------------------------

namespace detail {

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 17);
  return std::string(buf, ec == std::errc() ? p : buf);
}

std::string csv_field(const std::string& s) {
  std::string t = s;
  for (char& c : t)
    if (c == '\n' || c == '\r') c = ' ';
  if (t.find_first_of(",\"") == std::string::npos) return t;
  std::string q = "\"";
  for (char c : t) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

std::string progress_line(std::int64_t done, std::int64_t total, double rate, int width) {
  const double frac = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
  const int filled = std::clamp(static_cast<int>(frac * width), 0, width);
  std::string bar = "[" + std::string(filled, '#') + std::string(width - filled, '.') + "]";
  char buf[160];
  const double eta = rate > 0 ? static_cast<double>(total - done) / rate : std::numeric_limits<double>::quiet_NaN();
  std::snprintf(buf, sizeof buf, " %lld/%lld %5.1f%%  %.1f samples/s  ETA %s", static_cast<long long>(done),
                static_cast<long long>(total), 100.0 * frac, rate, format_duration(eta).c_str());
  return bar + buf;
}

}  // namespace detail

std::string samples_header(const std::vector<Axis>& axes, const std::vector<std::string>& extra_columns) {
  std::string h = "index";
  for (const Axis& a : axes) h += "," + a.name;
  for (const auto& c : kResultColumns) h += "," + c;
  for (const auto& c : extra_columns) h += "," + c;
  return h;
}

std::string timing_path_for(const std::string& csv_path) {
  std::filesystem::path p(csv_path);
  const std::string stem = p.extension() == ".csv" ? p.stem().string() : p.filename().string();
  return (p.parent_path() / (stem + "_timing.csv")).string();
}

int resolve_threads(int requested) {
  if (requested > 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

std::string SweepOptions::validate() const {
  if (auto m = validate_axes(axes); !m.empty()) return m;
  if (threads < 0) return "threads must be >= 0 (0: all cores), got " + std::to_string(threads);
  if (shard.count < 1 || shard.index < 0 || shard.index >= shard.count)
    return "shard must be I/N with 0 <= I < N, got " + std::to_string(shard.index) + "/" + std::to_string(shard.count);
  if (csv_path.empty()) return "csv_path is empty";
  std::set<std::string> names;
  for (const Axis& a : axes) names.insert(a.name);
  for (const auto& c : extra_columns) {
    if (!valid_name(c) || is_reserved(c) || !names.insert(c).second)
      return "extra column " + dquote(c) + ": needs a distinct name of letters, digits, '_' and '.', not a result column";
  }
  const std::string timing = timing_csv_path.empty() ? timing_path_for(csv_path) : timing_csv_path;
  if (timing == csv_path) return "timing_csv_path equals csv_path";
  return "";
}

// ---- the sweep -------------------------------------------------------------------------

std::string SweepResult::brief() const {
  std::ostringstream s;
  s << "sweep " << (outcome == SweepOutcome::completed ? "completed" : "interrupted") << ": "
    << (resumed + computed) << "/" << shard_size << " samples";
  if (shard_size != grid_size) s << " (shard of a " << grid_size << "-sample grid)";
  s << ", " << resumed << " resumed, " << computed << " computed on " << threads << " thread"
    << (threads == 1 ? "" : "s");
  char buf[32];
  std::snprintf(buf, sizeof buf, " in %.3g s", wall_time_s);
  s << buf;
  if (!labels.empty()) {
    s << ";";
    bool first = true;
    for (const auto& [label, n] : labels) {
      s << (first ? " " : ", ") << label << " " << n;
      first = false;
    }
  }
  return s.str();
}

std::string SweepResult::full() const {
  std::ostringstream s;
  s << brief() << "\n";
  if (!message.empty()) s << "  " << message << "\n";
  s << "  samples: " << csv_path << "\n  timing:  " << timing_csv_path << "\n";
  if (computed > 0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "  runner time %.3f s (%.3g ms/sample), wall %.3f s, %.3g samples/s\n", runner_time_s,
                  1e3 * runner_time_s / static_cast<double>(computed), wall_time_s,
                  wall_time_s > 0 ? static_cast<double>(computed) / wall_time_s : 0.0);
    s << buf;
  }
  return s.str();
}

SweepResult run_sweep(const SweepOptions& opt, const SampleRunner& runner) {
  if (auto m = opt.validate(); !m.empty()) throw std::invalid_argument("sweep options: " + m);
  const auto wall0 = Clock::now();
  const SweepLock lock(opt.csv_path);
  const std::vector<Axis>& axes = opt.axes;
  const std::string header = samples_header(axes, opt.extra_columns);
  const size_t n_columns = 1 + axes.size() + kResultColumns.size() + opt.extra_columns.size();

  SweepResult res;
  res.csv_path = opt.csv_path;
  res.timing_csv_path = opt.timing_csv_path.empty() ? timing_path_for(opt.csv_path) : opt.timing_csv_path;
  res.grid_size = grid_size(axes);
  std::vector<std::int64_t> shard_indices;
  for (std::int64_t i = opt.shard.index; i < res.grid_size; i += opt.shard.count) shard_indices.push_back(i);
  res.shard_size = static_cast<std::int64_t>(shard_indices.size());

  // Existing rows (resume): validated against this grid and shard; a torn last line is cut off.
  std::vector<CsvRows::Row> kept;
  std::vector<Sample> samples;
  bool file_sorted = true;
  bool have_file = false;
  if (opt.resume) {
    const CsvRows old = read_rows(opt.csv_path, grid_row_check(opt.csv_path, axes, n_columns, &opt.shard));
    if (old.has_header) {
      if (old.header != header)
        throw std::invalid_argument(opt.csv_path + ": cannot resume: its header is \"" + old.header +
                                    "\", this sweep writes \"" + header + "\" (use another output or remove it)");
      have_file = true;
      if (old.valid_bytes < old.file_bytes) std::filesystem::resize_file(opt.csv_path, old.valid_bytes);
      file_sorted = is_sorted_unique(old.rows);
      kept = sorted_unique(old.rows);
      for (const auto& r : kept) samples.push_back(parse_sample(split_csv(r.text.substr(0, r.text.size() - 1)), axes, opt.extra_columns));
    }
  }
  res.resumed = static_cast<std::int64_t>(kept.size());
  std::unordered_set<std::int64_t> done;
  for (const auto& r : kept) done.insert(r.index);
  std::int64_t last_index = kept.empty() ? -1 : kept.back().index;

  // The timing file keeps the rows of kept samples only (a row may outlive its sample row).
  {
    std::map<std::int64_t, std::string> timing;
    if (have_file) timing = read_timing(res.timing_csv_path);
    std::string text = std::string(kTimingHeader) + "\n";
    std::unordered_map<std::int64_t, size_t> pos;
    for (size_t k = 0; k < samples.size(); ++k) pos[samples[k].index] = k;
    for (const auto& [idx, line] : timing) {
      const auto it = pos.find(idx);
      if (it == pos.end()) continue;
      text += line;
      const auto f = split_csv(line.substr(0, line.size() - 1));
      if (f.size() >= 2) samples[it->second].result.wall_time_s = parse_number_field(f[1]);
    }
    write_atomically(res.timing_csv_path, text);
  }
  if (!have_file) write_atomically(opt.csv_path, header + "\n");

  std::vector<std::int64_t> todo;
  for (std::int64_t i : shard_indices)
    if (!done.count(i)) todo.push_back(i);
  const int n_threads = std::max(1, std::min<int>(resolve_threads(opt.threads), static_cast<int>(std::max<size_t>(todo.size(), 1))));
  res.threads = n_threads;

  std::FILE* csv = std::fopen(opt.csv_path.c_str(), "ab");
  std::FILE* tcsv = std::fopen(res.timing_csv_path.c_str(), "ab");
  if (!csv || !tcsv) {
    if (csv) std::fclose(csv);
    if (tcsv) std::fclose(tcsv);
    throw std::runtime_error((csv ? res.timing_csv_path : opt.csv_path) + ": cannot open file for appending");
  }

  std::vector<Sample> computed(todo.size());
  std::vector<char> finished(todo.size(), 0);
  std::atomic<size_t> next{0};
  std::atomic<std::int64_t> n_done{0};
  std::atomic<bool> io_failed{false};
  std::mutex write_mutex;
  bool appended_in_order = true;
  double runner_time = 0;
  std::string io_error;

  auto worker = [&](int tid) {
    for (;;) {
      if (io_failed.load() || (opt.stop && opt.stop->load())) return;
      const size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      Sample& s = computed[k];
      s.index = todo[k];
      s.x = grid_values(axes, s.index);
      const auto t0 = Clock::now();
      try {
        s.result = runner(s.x, tid);
      } catch (const std::exception& e) {
        s.result = SampleResult{};
        s.result.label = "failed:exception";
        s.result.reason = e.what();
      } catch (...) {
        s.result = SampleResult{};
        s.result.label = "failed:exception";
        s.result.reason = "unknown exception";
      }
      s.result.wall_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
      const std::string row = sample_row(s.index, s.x, s.result, opt.extra_columns);
      const std::string trow = timing_row(s.index, s.result.wall_time_s, tid);
      std::lock_guard<std::mutex> lock(write_mutex);
      // The sample row first: a timing row without its sample is dropped on resume.
      const bool ok = std::fputs(row.c_str(), csv) >= 0 && std::fflush(csv) == 0 && std::fputs(trow.c_str(), tcsv) >= 0 &&
                      std::fflush(tcsv) == 0;
      if (!ok) {
        io_failed = true;
        io_error = opt.csv_path + ": write failed";
        return;
      }
      if (s.index < last_index) appended_in_order = false;
      last_index = std::max(last_index, s.index);
      runner_time += s.result.wall_time_s;
      finished[k] = 1;
      ++n_done;
    }
  };

  // Progress on stderr, at most 10 times a second, only when asked or on a terminal.
  const bool show_progress =
      opt.progress == ProgressMode::on || (opt.progress == ProgressMode::automatic && ::isatty(STDERR_FILENO));
  std::mutex progress_mutex;
  std::condition_variable progress_cv;
  bool workers_done = false;
  std::thread progress;
  const auto run0 = Clock::now();
  auto print_progress = [&] {
    const double el = std::chrono::duration<double>(Clock::now() - run0).count();
    const auto d = n_done.load();
    std::fprintf(stderr, "\r%s\x1b[K", detail::progress_line(res.resumed + d, res.shard_size, el > 0 ? static_cast<double>(d) / el : 0).c_str());
    std::fflush(stderr);
  };
  if (show_progress) {
    progress = std::thread([&] {
      std::unique_lock<std::mutex> lock(progress_mutex);
      while (!progress_cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return workers_done; })) print_progress();
    });
  }

  std::vector<std::thread> pool;
  for (int t = 1; t < n_threads; ++t) pool.emplace_back(worker, t);
  worker(0);
  for (auto& t : pool) t.join();
  if (show_progress) {
    {
      std::lock_guard<std::mutex> lock(progress_mutex);
      workers_done = true;
    }
    progress_cv.notify_all();
    progress.join();
    print_progress();
    std::fputc('\n', stderr);
  }
  const bool closed = std::fclose(csv) == 0 && std::fclose(tcsv) == 0;
  if (io_failed) throw std::runtime_error(io_error);
  if (!closed) throw std::runtime_error(opt.csv_path + ": write failed on close");

  // Sorted by index at the end, unless it already is (one thread, no resume out of order).
  if (!file_sorted || !appended_in_order) {
    const CsvRows now = read_rows(opt.csv_path, grid_row_check(opt.csv_path, axes, n_columns, &opt.shard));
    write_atomically(opt.csv_path, join_rows(header, sorted_unique(now.rows)));
    const CsvRows tnow = read_rows(res.timing_csv_path, [](size_t, const std::string&, const std::vector<std::string>&) {});
    write_atomically(res.timing_csv_path, join_rows(kTimingHeader, sorted_unique(tnow.rows)));
  }

  for (size_t k = 0; k < todo.size(); ++k)
    if (finished[k]) samples.push_back(std::move(computed[k]));
  std::sort(samples.begin(), samples.end(), [](const Sample& a, const Sample& b) { return a.index < b.index; });
  for (const Sample& s : samples) ++res.labels[s.result.label];
  res.computed = n_done.load();
  res.runner_time_s = runner_time;
  res.samples = std::move(samples);
  const bool complete = res.resumed + res.computed == res.shard_size;
  res.outcome = complete ? SweepOutcome::completed : SweepOutcome::interrupted;
  if (!complete)
    res.message = "stopped with " + std::to_string(res.shard_size - res.resumed - res.computed) +
                  " samples to go; run again with resume to finish";
  res.wall_time_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  return res;
}

std::vector<Sample> read_samples(const std::string& csv_path, const std::vector<Axis>& axes,
                                 const std::vector<std::string>& extra_columns) {
  if (auto m = validate_axes(axes); !m.empty()) throw std::invalid_argument(csv_path + ": " + m);
  const std::string header = samples_header(axes, extra_columns);
  const size_t n_columns = 1 + axes.size() + kResultColumns.size() + extra_columns.size();
  const CsvRows rows = read_rows(csv_path, grid_row_check(csv_path, axes, n_columns, nullptr));
  if (!rows.exists) throw std::invalid_argument(csv_path + ": cannot open file");
  if (!rows.has_header || rows.header != header)
    throw std::invalid_argument(csv_path + ": header is \"" + rows.header + "\", expected \"" + header + "\"");
  std::vector<Sample> out;
  for (const auto& r : sorted_unique(rows.rows))
    out.push_back(parse_sample(split_csv(r.text.substr(0, r.text.size() - 1)), axes, extra_columns));
  const auto timing = read_timing(timing_path_for(csv_path));
  for (Sample& s : out) {
    const auto it = timing.find(s.index);
    if (it == timing.end()) continue;
    const auto f = split_csv(it->second.substr(0, it->second.size() - 1));
    if (f.size() >= 2) s.result.wall_time_s = parse_number_field(f[1]);
  }
  return out;
}

MergeResult merge_shards(const std::vector<std::string>& csvs, const std::string& out_csv, const std::vector<Axis>& axes) {
  if (csvs.empty()) throw std::invalid_argument("merge: no input files");
  if (!axes.empty())
    if (auto m = validate_axes(axes); !m.empty()) throw std::invalid_argument("merge: " + m);
  const std::string axes_header = axes.empty() ? "" : samples_header(axes);
  std::string header;
  std::map<std::int64_t, std::string> rows;
  std::map<std::int64_t, std::string> timing;
  bool any_timing = false;
  MergeResult res;
  for (const std::string& path : csvs) {
    // Header first (the row check needs the column count), then the rows.
    std::string first;
    {
      std::ifstream in(path, std::ios::binary);
      if (!in) throw std::invalid_argument("merge: " + path + ": cannot open file");
      std::getline(in, first);
    }
    if (header.empty()) {
      header = first;
      if (!axes.empty() && header != axes_header && header.rfind(axes_header + ",", 0) != 0)
        throw std::invalid_argument("merge: " + path + ": header \"" + header + "\" is not that of a sweep over these axes (\"" +
                                    axes_header + "\")");
    } else if (first != header) {
      throw std::invalid_argument("merge: " + path + ": header \"" + first + "\" differs from \"" + header + "\" of " + csvs[0]);
    }
    const size_t n_columns = split_csv(header).size();
    const CsvRows in = axes.empty()
        ? read_rows(path,
                    [&](size_t line_no, const std::string&, const std::vector<std::string>& f) {
                      if (f.size() != n_columns)
                        throw std::invalid_argument("merge: " + path + ": line " + std::to_string(line_no) + ": expected " +
                                                    std::to_string(n_columns) + " fields, got " + std::to_string(f.size()));
                    })
        : read_rows(path, grid_row_check(path, axes, n_columns, nullptr));
    for (const auto& r : in.rows) {
      const auto [it, inserted] = rows.emplace(r.index, r.text);
      if (inserted) continue;
      if (it->second != r.text)
        throw std::invalid_argument("merge: " + path + ": sample " + std::to_string(r.index) +
                                    " differs from an earlier input's row (inputs of different sweeps?)");
      ++res.duplicates;
    }
    const std::string tpath = timing_path_for(path);
    if (std::filesystem::exists(tpath)) {
      any_timing = true;
      for (auto& [idx, line] : read_timing(tpath)) timing.emplace(idx, line);
    }
  }
  std::string text = header + "\n";
  for (const auto& [idx, line] : rows) text += line;
  write_atomically(out_csv, text);
  if (any_timing) {
    std::string t = std::string(kTimingHeader) + "\n";
    for (const auto& [idx, line] : timing)
      if (rows.count(idx)) t += line;
    write_atomically(timing_path_for(out_csv), t);
  }
  res.rows = static_cast<std::int64_t>(rows.size());
  if (!axes.empty()) res.missing = grid_size(axes) - res.rows;
  res.message = "merged " + std::to_string(csvs.size()) + " files into " + out_csv + ": " + std::to_string(res.rows) + " rows" +
                (res.duplicates ? ", " + std::to_string(res.duplicates) + " duplicates dropped" : "") +
                (res.missing > 0 ? ", " + std::to_string(res.missing) + " samples missing" : "");
  return res;
}

}  // namespace vff::roa
