// The processes of one vff command under MPI (docs/cluster.md, MODEL.md §9).
//
// vff starts MPI only when a launcher started it (mpirun, mpiexec or srun set the launcher's
// environment); otherwise, and in a build without MPI, there is one process and nothing here
// changes what vff does. Under MPI, rank 0 is the master: it alone reads and writes files,
// prints, and serves the sweep's samples to the other ranks (the workers) in blocks on
// request, while its own threads compute too. A worker computes what it is given with its
// threads and sends each row back as it finishes; it writes nothing.
//
// The end of a command. Rank 0 tells every worker its exit status (finish); a worker ends
// with that status (await_finish), so every rank exits with the same code. A worker that
// fails (an exception while preparing a sweep) tells rank 0, which continues without it and
// says so; a worker that rank 0 finishes while it is computing stops with FinishedByMaster.
//
// Waiting. No rank spins: every wait for a message is a probe followed by a sleep that grows
// from 50 µs to 2 ms while nothing arrives.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace vff::roa::cluster {

/// True when vff was built with MPI (VFF_HAVE_MPI).
bool built_with_mpi();

/// MPI for the lifetime of the object when a launcher started this process, else nothing.
class Session {
 public:
  Session(int& argc, char**& argv);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
};

int rank();          ///< 0 without MPI
int size();          ///< 1 without MPI
inline bool distributed() { return size() > 1; }
inline bool is_master() { return rank() == 0; }

/// Rank 0: sends `code` to every worker (once; later calls do nothing). Workers: waits for
/// rank 0's code and returns it. Without MPI: returns `code`.
int finish(int code);

/// Thrown on a worker when rank 0 ended the command while the worker was in a sweep.
struct FinishedByMaster {
  int code;
};

/// A worker that cannot take part in the sweeps (its command failed before or between them):
/// tells rank 0 (which logs `why` and goes on without this rank). Does nothing on rank 0.
void leave(const std::string& why);

/// One finished sample, as a worker sends it to rank 0.
struct RemoteRow {
  std::int64_t k = 0;      ///< position in the master's list of samples to compute
  double wall_time_s = 0;  ///< [s] of the runner call
  std::string row;         ///< the samples.csv row, with '\n'
  std::string timing_row;  ///< the timing row, with '\n'
};

/// Rank 0's side of one sweep. `claim(n)` hands out up to n samples as (k, grid index)
/// pairs (none: no more work); `deliver` takes a worker's finished samples; `local_done`
/// says whether rank 0's own threads have finished. Returns when every worker has sent its
/// last row of this sweep and local_done() is true. Calls all three from this thread.
/// `identity` names what the sweep computes (the origin hash, roa/sweep_dir.hpp): a worker
/// whose sweep has another identity (another scenario, grid or options, e.g. an MPMD launch
/// with two files) gets no work and is reported as departed, so rows of two sweeps never mix.
struct ServeStats {
  std::int64_t requests = 0;  ///< messages from workers handled
  double busy_s = 0;          ///< [s] spent handling them (receive, claim, deliver, reply)
  std::vector<std::string> departed;  ///< "rank K: why" for each worker that left
};
ServeStats serve(int sweep, const std::string& identity, const std::function<std::vector<std::pair<std::int64_t, std::int64_t>>(int)>& claim,
                 const std::function<void(std::vector<RemoteRow>&&)>& deliver, const std::function<bool()>& local_done);

/// A worker's side of one sweep: computes what rank 0 hands out with `threads` threads,
/// `compute(index, thread_id)` giving each sample's RemoteRow (k is filled in here), and
/// returns the number of samples computed. `stop`, if set, ends the work after the samples
/// in flight. \throws FinishedByMaster when rank 0 finished the command meanwhile
std::int64_t work(int sweep, const std::string& identity, int threads, const std::function<RemoteRow(std::int64_t, int)>& compute,
                  const std::atomic<bool>* stop);

/// A parallel map for a command whose ranks all follow the same control flow (vff margins):
/// job(i, thread) for i in [0, n) on every rank's `threads` threads, handed out as a sweep's
/// samples are (rank 0 computing too); every rank gets every result, in the order of i (rank 0
/// sends them to the others), so that all ranks take the same next step. Without MPI, or on
/// one rank, a pool of `threads` threads. `identity` as for serve.
/// \throws FinishedByMaster on a worker when rank 0 finished the command meanwhile
std::vector<std::string> map(std::int64_t n, int threads, const std::string& identity,
                             const std::function<std::string(std::int64_t, int)>& job);

/// The bytes of a message or of a map result: numbers bit for bit, strings with their length.
class ByteWriter {
 public:
  void i64(std::int64_t v) { raw(&v, sizeof v); }
  void f64(double v) { raw(&v, sizeof v); }
  void str(const std::string& s) {
    i64(static_cast<std::int64_t>(s.size()));
    bytes += s;
  }
  std::string bytes;

 private:
  void raw(const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); }
};
class ByteReader {
 public:
  explicit ByteReader(const std::string& b) : b_(b) {}
  std::int64_t i64() { return get<std::int64_t>(); }
  double f64() { return get<double>(); }
  std::string str() {
    const auto n = static_cast<size_t>(i64());
    need(n);
    std::string s = b_.substr(at_, n);
    at_ += n;
    return s;
  }

 private:
  template <class T> T get() {
    need(sizeof(T));
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof v);
    at_ += sizeof v;
    return v;
  }
  void need(size_t n) const {
    if (at_ + n > b_.size()) throw std::runtime_error("cluster: truncated message");
  }
  const std::string& b_;
  size_t at_ = 0;
};

/// How many of `want` samples rank 0 grants a rank when `left` are not yet handed out: near
/// the end no more than a rank's share (left / 2·ranks, at least one), so that no rank holds a
/// queue while the others have finished.
inline std::int64_t grant(std::int64_t want, std::int64_t left) {
  return std::min<std::int64_t>(want, std::max<std::int64_t>(1, left / (2 * static_cast<std::int64_t>(size()))));
}

/// The `thread` column of samples_timing.csv for thread `tid` of this rank: rank × 1000 + tid.
inline int timing_thread(int tid) { return rank() * 1000 + tid; }

/// The number of the next sweep of this command (0, 1, …): every rank runs the same sweeps in
/// the same order, so the numbers match across ranks.
int next_sweep();

}  // namespace vff::roa::cluster
