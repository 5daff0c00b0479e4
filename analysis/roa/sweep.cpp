// The sweep engine: resume, a pool of workers appending rows as they finish, the final sort.
#include "roa/sweep.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include "roa/cluster.hpp"
#include "roa/progress.hpp"
#include "roa/samples_io.hpp"

namespace vff::roa {

using namespace io;

namespace {

using Clock = std::chrono::steady_clock;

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
  s << ", " << resumed << " resumed, " << computed << " computed on ";
  if (ranks > 1) s << ranks << " MPI ranks (rank 0: ";
  s << threads << " thread" << (threads == 1 ? "" : "s") << (ranks > 1 ? ")" : "");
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
  if (ranks > 1) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "  MPI: rank 0 served %lld requests in %.3f s (%.3g us each)\n",
                  static_cast<long long>(rank0_requests), rank0_serve_s,
                  rank0_requests > 0 ? 1e6 * rank0_serve_s / static_cast<double>(rank0_requests) : 0.0);
    s << buf;
  }
  for (const std::string& d : departed) s << "  left the sweep: " << d << "\n";
  return s.str();
}

namespace {

/// What a sweep keeps of an existing samples.csv (resume): the rows validated against this
/// grid and shard, sorted; a torn last line is cut off the file.
struct Kept {
  std::vector<CsvRows::Row> rows;
  std::vector<Sample> samples;
  bool file_sorted = true;  ///< the file was already sorted by index, without duplicates
  bool have_file = false;   ///< a samples.csv with this sweep's header exists
};

Kept keep_existing(const SweepOptions& opt, const std::string& header, size_t n_columns) {
  Kept k;
  if (!opt.resume) return k;
  const CsvRows old = read_rows(opt.csv_path, grid_row_check(opt.csv_path, opt.axes, n_columns, &opt.shard));
  if (!old.has_header) return k;
  if (old.header != header)
    throw std::invalid_argument(opt.csv_path + ": cannot resume: its header is \"" + old.header +
                                "\", this sweep writes \"" + header + "\" (use another output or remove it)");
  k.have_file = true;
  if (old.valid_bytes < old.file_bytes) std::filesystem::resize_file(opt.csv_path, old.valid_bytes);
  k.file_sorted = is_sorted_unique(old.rows);
  k.rows = sorted_unique(old.rows);
  for (const auto& r : k.rows)
    k.samples.push_back(parse_sample(split_csv(r.text.substr(0, r.text.size() - 1)), opt.axes, opt.extra_columns));
  return k;
}

/// Rewrites the timing file with the rows of kept samples only (a row may outlive its
/// sample row) and gives those samples their wall times.
void keep_timing(const std::string& timing_path, bool have_file, std::vector<Sample>& samples) {
  std::map<std::int64_t, std::string> timing;
  if (have_file) timing = read_timing(timing_path);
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
  write_atomically(timing_path, text);
}

/// The runner's result for one sample; an exception becomes failed:exception.
SampleResult run_one(const SampleRunner& runner, const std::vector<double>& x, int tid) {
  const auto t0 = Clock::now();
  SampleResult r;
  try {
    r = runner(x, tid);
  } catch (const std::exception& e) {
    r = SampleResult{};
    r.label = failed_label(SampleFailure::exception);
    r.reason = e.what();
  } catch (...) {
    r = SampleResult{};
    r.label = failed_label(SampleFailure::exception);
    r.reason = "unknown exception";
  }
  r.wall_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

/// The samples of `todo` computed by a pool of workers, each row appended to samples.csv
/// and its timing file as it finishes (completion order: a kill loses only what is in flight).
class Workers {
 public:
  Workers(const SweepOptions& opt, const SampleRunner& runner, std::vector<std::int64_t> todo, std::int64_t last_index,
          const std::string& timing_path)
      : opt_(opt), runner_(runner), todo_(std::move(todo)), computed_(todo_.size()), finished_(todo_.size(), 0),
        last_index_(last_index) {
    csv_ = std::fopen(opt.csv_path.c_str(), "ab");
    tcsv_ = std::fopen(timing_path.c_str(), "ab");
    if (!csv_ || !tcsv_) {
      if (csv_) std::fclose(csv_);
      if (tcsv_) std::fclose(tcsv_);
      throw std::runtime_error((csv_ ? timing_path : opt.csv_path) + ": cannot open file for appending");
    }
  }
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;

  /// Runs `threads` workers until `todo` is done, a write fails or opt.stop is set. With
  /// `sweep` >= 0 (rank 0 of several), this thread serves the other ranks meanwhile: they
  /// take samples from the same list, and their rows are appended like this rank's.
  /// \throws std::runtime_error when a row cannot be written
  void run(int threads, const std::function<void()>& on_start, int sweep = -1, const std::string& identity = "") {
    on_start();
    std::vector<std::thread> pool;
    std::atomic<int> running{threads};
    const int first = sweep >= 0 ? 0 : 1;
    for (int t = first; t < threads; ++t)
      pool.emplace_back([this, t, &running] {
        work(t);
        --running;
      });
    if (sweep < 0) {
      work(0);
    } else {
      stats_ = cluster::serve(
          sweep, identity, [this](int n) { return claim(n); }, [this](std::vector<cluster::RemoteRow>&& r) { deliver(std::move(r)); },
          [&running] { return running.load() == 0; });
    }
    for (auto& t : pool) t.join();
  }
  const cluster::ServeStats& serve_stats() const { return stats_; }
  /// Closes the files. \throws std::runtime_error after a failed write or close
  void close() {
    const bool closed = std::fclose(csv_) == 0 && std::fclose(tcsv_) == 0;
    if (io_failed_) throw std::runtime_error(io_error_);
    if (!closed) throw std::runtime_error(opt_.csv_path + ": write failed on close");
  }
  /// The finished samples, in the order of `todo`.
  std::vector<Sample> take_finished() {
    std::vector<Sample> out;
    for (size_t k = 0; k < todo_.size(); ++k)
      if (finished_[k]) out.push_back(std::move(computed_[k]));
    return out;
  }
  const std::atomic<std::int64_t>& done() const { return n_done_; }
  bool appended_in_order() const { return in_order_; }
  double runner_time() const { return runner_time_; }

 private:
  bool stopping() const { return io_failed_.load() || (opt_.stop && opt_.stop->load()); }
  void work(int tid) {
    for (;;) {
      if (stopping()) return;
      const size_t k = next_.fetch_add(1);
      if (k >= todo_.size()) return;
      Sample& s = computed_[k];
      s.index = todo_[k];
      s.x = grid_values(opt_.axes, s.index);
      s.result = run_one(runner_, s.x, tid);
      const std::string row = sample_row(s.index, s.x, s.result, opt_.extra_columns);
      const std::string trow = timing_row(s.index, s.result.wall_time_s, cluster::timing_thread(tid));
      std::lock_guard<std::mutex> lock(write_mutex_);
      if (!append({{k, s.index, s.result.wall_time_s}}, row, trow)) return;
    }
  }
  struct Finished {
    size_t k;
    std::int64_t index;
    double wall;
  };
  /// Appends finished samples' rows, one write each for samples.csv and the timing file
  /// (under write_mutex_); false after a failed write.
  bool append(const std::vector<Finished>& done, const std::string& rows, const std::string& trows) {
    // The sample rows first: a timing row without its sample is dropped on resume.
    const bool ok = std::fputs(rows.c_str(), csv_) >= 0 && std::fflush(csv_) == 0 &&
                    std::fputs(trows.c_str(), tcsv_) >= 0 && std::fflush(tcsv_) == 0;
    if (!ok) {
      io_failed_ = true;
      io_error_ = opt_.csv_path + ": write failed";
      return false;
    }
    for (const Finished& f : done) {
      if (f.index < last_index_) in_order_ = false;
      last_index_ = std::max(last_index_, f.index);
      runner_time_ += f.wall;
      finished_[f.k] = 1;
      ++n_done_;
    }
    return true;
  }
  /// Up to n samples for another rank, as (position, grid index); none once stopping. Near
  /// the end a rank gets no more than its share of what is left (remaining / 2·ranks, at
  /// least one), so that no rank holds a queue while the others have finished.
  std::vector<std::pair<std::int64_t, std::int64_t>> claim(int n) {
    std::vector<std::pair<std::int64_t, std::int64_t>> out;
    if (stopping() || n <= 0) return out;
    const size_t taken = std::min(next_.load(), todo_.size());
    n = static_cast<int>(cluster::grant(n, static_cast<std::int64_t>(todo_.size() - taken)));
    const size_t k0 = next_.fetch_add(static_cast<size_t>(n));
    for (size_t k = k0; k < std::min(todo_.size(), k0 + static_cast<size_t>(n)); ++k)
      out.emplace_back(static_cast<std::int64_t>(k), todo_[k]);
    return out;
  }
  /// Another rank's finished samples: parsed (as a resume reads them) and appended.
  void deliver(std::vector<cluster::RemoteRow>&& rows) {
    std::lock_guard<std::mutex> lock(write_mutex_);
    if (io_failed_) return;
    std::vector<Finished> done;
    std::string text, ttext;
    for (cluster::RemoteRow& r : rows) {
      const auto k = static_cast<size_t>(r.k);
      const auto fields = r.row.empty() ? std::vector<std::string>{} : split_csv(r.row.substr(0, r.row.size() - 1));
      const std::int64_t index = fields.empty() ? -1 : parse_int(fields[0]).value_or(-1);
      if (k >= todo_.size() || finished_[k] || index != todo_[k] ||
          fields.size() != 1 + opt_.axes.size() + kResultColumns.size() + opt_.extra_columns.size()) {
        io_failed_ = true;
        io_error_ = opt_.csv_path + ": a rank sent a row that is not the sample it was given";
        return;
      }
      computed_[k] = parse_sample(fields, opt_.axes, opt_.extra_columns);
      computed_[k].result.wall_time_s = r.wall_time_s;
      done.push_back({k, index, r.wall_time_s});
      text += r.row;
      ttext += r.timing_row;
    }
    if (!done.empty()) append(done, text, ttext);
  }
  const SweepOptions& opt_;
  const SampleRunner& runner_;
  std::vector<std::int64_t> todo_;
  std::vector<Sample> computed_;
  std::vector<char> finished_;
  std::FILE* csv_ = nullptr;
  std::FILE* tcsv_ = nullptr;
  std::atomic<size_t> next_{0};
  std::atomic<std::int64_t> n_done_{0};
  std::atomic<bool> io_failed_{false};
  std::mutex write_mutex_;
  std::int64_t last_index_;
  bool in_order_ = true;
  double runner_time_ = 0;
  std::string io_error_;
  cluster::ServeStats stats_;
};

/// Sorts samples.csv and its timing file by index (temp file + rename: a kill during the
/// sort leaves the unsorted but complete file).
void sort_files(const SweepOptions& opt, const std::string& header, size_t n_columns, const std::string& timing_path) {
  const CsvRows now = read_rows(opt.csv_path, grid_row_check(opt.csv_path, opt.axes, n_columns, &opt.shard));
  write_atomically(opt.csv_path, join_rows(header, sorted_unique(now.rows)));
  const CsvRows tnow = read_rows(timing_path, [](size_t, const std::string&, const std::vector<std::string>&) {});
  write_atomically(timing_path, join_rows(kTimingHeader, sorted_unique(tnow.rows)));
}

}  // namespace

namespace {

std::string sweep_identity(const SweepOptions& opt) {
  std::string id = opt.identity;
  for (const Axis& a : opt.axes) {
    id += ' ';
    id += a.spec();
  }
  return id;
}

/// A rank other than 0: computes the samples rank 0 hands out; writes nothing.
SweepResult work_for_rank0(int sweep, const SweepOptions& opt, const SampleRunner& runner) {
  const auto wall0 = Clock::now();
  SweepResult res;
  res.grid_size = grid_size(opt.axes);
  res.threads = resolve_threads(opt.threads);
  res.ranks = cluster::size();
  res.computed = cluster::work(
      sweep, sweep_identity(opt), res.threads,
      [&](std::int64_t index, int tid) {
        cluster::RemoteRow r;
        const std::vector<double> x = grid_values(opt.axes, index);
        const SampleResult s = run_one(runner, x, tid);
        r.wall_time_s = s.wall_time_s;
        r.row = sample_row(index, x, s, opt.extra_columns);
        r.timing_row = timing_row(index, s.wall_time_s, cluster::timing_thread(tid));
        return r;
      },
      opt.stop);
  res.wall_time_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  return res;
}

}  // namespace

SweepResult run_sweep(const SweepOptions& opt, const SampleRunner& runner) {
  if (auto m = opt.validate(); !m.empty()) throw std::invalid_argument("sweep options: " + m);
  const int sweep = cluster::distributed() ? cluster::next_sweep() : -1;
  if (sweep >= 0 && !cluster::is_master()) return work_for_rank0(sweep, opt, runner);
  const auto wall0 = Clock::now();
  const SweepLock lock(opt.csv_path);
  const std::string header = samples_header(opt.axes, opt.extra_columns);
  const size_t n_columns = 1 + opt.axes.size() + kResultColumns.size() + opt.extra_columns.size();

  SweepResult res;
  res.csv_path = opt.csv_path;
  res.timing_csv_path = opt.timing_csv_path.empty() ? timing_path_for(opt.csv_path) : opt.timing_csv_path;
  res.grid_size = grid_size(opt.axes);
  std::vector<std::int64_t> shard_indices;
  for (std::int64_t i = opt.shard.index; i < res.grid_size; i += opt.shard.count) shard_indices.push_back(i);
  res.shard_size = static_cast<std::int64_t>(shard_indices.size());

  Kept kept = keep_existing(opt, header, n_columns);
  res.resumed = static_cast<std::int64_t>(kept.rows.size());
  std::unordered_set<std::int64_t> done;
  for (const auto& r : kept.rows) done.insert(r.index);
  keep_timing(res.timing_csv_path, kept.have_file, kept.samples);
  if (!kept.have_file) write_atomically(opt.csv_path, header + "\n");

  std::vector<std::int64_t> todo;
  for (std::int64_t i : shard_indices)
    if (!done.count(i)) todo.push_back(i);
  res.threads = std::max(1, std::min<int>(resolve_threads(opt.threads), static_cast<int>(std::max<size_t>(todo.size(), 1))));
  res.ranks = cluster::size();

  Workers workers(opt, runner, todo, kept.rows.empty() ? -1 : kept.rows.back().index, res.timing_csv_path);
  // Progress on stderr (common/progress.hpp): redrawn on a terminal, plain lines elsewhere.
  const ProgressStyle style = progress_style(opt.progress);
  std::unique_ptr<ProgressDisplay> progress;
  workers.run(res.threads, [&] {
    progress = std::make_unique<ProgressDisplay>(style, res.resumed, res.shard_size, workers.done());
  }, sweep, sweep_identity(opt));
  progress->finish();
  workers.close();
  // Sorted by index at the end, unless it already is (one thread, no resume out of order).
  if (!kept.file_sorted || !workers.appended_in_order()) sort_files(opt, header, n_columns, res.timing_csv_path);

  std::vector<Sample> samples = std::move(kept.samples);
  for (Sample& s : workers.take_finished()) samples.push_back(std::move(s));
  std::sort(samples.begin(), samples.end(), [](const Sample& a, const Sample& b) { return a.index < b.index; });
  for (const Sample& s : samples) ++res.labels[s.result.label];
  res.computed = workers.done().load();
  res.runner_time_s = workers.runner_time();
  res.rank0_requests = workers.serve_stats().requests;
  res.rank0_serve_s = workers.serve_stats().busy_s;
  res.departed = workers.serve_stats().departed;
  res.samples = std::move(samples);
  const bool complete = res.resumed + res.computed == res.shard_size;
  res.outcome = complete ? SweepOutcome::completed : SweepOutcome::interrupted;
  if (!complete)
    res.message = "stopped with " + std::to_string(res.shard_size - res.resumed - res.computed) +
                  " samples to go; run again with resume to finish";
  res.wall_time_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  return res;
}

}  // namespace vff::roa
