// MPI for the sweeps (roa/cluster.hpp): the session, rank 0's service loop, a worker's loop.
#include "roa/cluster.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <iterator>
#include <list>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#ifdef VFF_HAVE_MPI
#include <mpi.h>
#endif

namespace vff::roa::cluster {

namespace {

int g_rank = 0, g_size = 1;
int g_sweeps = 0;

}  // namespace

bool built_with_mpi() {
#ifdef VFF_HAVE_MPI
  return true;
#else
  return false;
#endif
}

int rank() { return g_rank; }
int size() { return g_size; }
int next_sweep() { return g_sweeps++; }

namespace {

/// The local part of map: `threads` threads take indices from `next` until n; `serve_others`
/// runs on this thread meanwhile (it may take indices too) and returns once they are done.
void map_here(std::int64_t n, int threads, const std::function<std::string(std::int64_t, int)>& job,
                                  std::atomic<std::int64_t>& next, std::vector<std::string>& out, std::mutex& m,
                                  const std::function<void(const std::atomic<int>&)>& serve_others) {
  std::atomic<int> running{threads};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (std::int64_t i = next++; i < n; i = next++) {
        std::string r = job(i, t);
        std::lock_guard<std::mutex> lock(m);
        out[static_cast<size_t>(i)] = std::move(r);
      }
      --running;
    });
  serve_others(running);
  for (auto& th : pool) th.join();
}

}  // namespace

#ifndef VFF_HAVE_MPI

std::vector<std::string> map(std::int64_t n, int threads, const std::string&,
                             const std::function<std::string(std::int64_t, int)>& job) {
  std::atomic<std::int64_t> next{0};
  std::vector<std::string> out(static_cast<size_t>(n));
  std::mutex m;
  map_here(n, std::max(1, threads), job, next, out, m, [](const std::atomic<int>&) {});
  return out;
}

Session::Session(int&, char**&) {}
Session::~Session() = default;
int finish(int code) { return code; }
void leave(const std::string&) {}
ServeStats serve(int, const std::string&, const std::function<std::vector<std::pair<std::int64_t, std::int64_t>>(int)>&,
                 const std::function<void(std::vector<RemoteRow>&&)>&, const std::function<bool()>&) {
  return {};
}
std::int64_t work(int, const std::string&, int, const std::function<RemoteRow(std::int64_t, int)>&, const std::atomic<bool>*) {
  throw std::logic_error("cluster::work without MPI");
}

#else

namespace {

constexpr int kTagFinish = 1, kTagAssign = 2, kTagLeave = 3, kTagResults = 4, kTagRequestBase = 100;
bool g_mpi = false;
bool g_finish_sent = false;
bool g_finish_received = false;
int g_finish_code = 0;
std::set<int> g_departed;  // rank 0: workers that left

/// Started by a launcher: mpirun/mpiexec (OpenMPI, PMIx) or srun (PMI, PMIx).
bool launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

/// Messages in flight. Every send is non-blocking: a blocking MPI_Send of even a small
/// message waits (spinning) until the receiver's next probe returns the shared-memory
/// fragment, which cost a worker 1.8 ms per request and kept both main threads busy.
/// The buffers live in a list (stable addresses) until their request completes.
struct InFlight {
  MPI_Request req = MPI_REQUEST_NULL;
  std::string bytes;
  std::vector<std::int64_t> ints;
  int code = 0;
};
std::list<InFlight> g_in_flight;

/// Forgets the sends that have completed.
void reap() {
  for (auto it = g_in_flight.begin(); it != g_in_flight.end();) {
    int done = 0;
    MPI_Test(&it->req, &done, MPI_STATUS_IGNORE);
    it = done ? g_in_flight.erase(it) : std::next(it);
  }
}

/// Sleeps between probes: 50 µs after a message, doubling to 2 ms while none arrives.
class Backoff {
 public:
  void reset() { us_ = 50; }
  void wait() {
    reap();
    std::this_thread::sleep_for(std::chrono::microseconds(us_));
    us_ = std::min(us_ * 2, 2000);
  }

 private:
  int us_ = 50;
};

/// A worker's message: its sweep's identity, want, final, the rows.
struct Request {
  std::string identity;
  std::int64_t want = 0;
  bool final = false;
  std::vector<RemoteRow> rows;
};

std::string encode(const Request& r) {
  ByteWriter w;
  w.str(r.identity);
  w.i64(r.want);
  w.i64(r.final ? 1 : 0);
  w.i64(static_cast<std::int64_t>(r.rows.size()));
  for (const RemoteRow& x : r.rows) {
    w.i64(x.k);
    w.f64(x.wall_time_s);
    w.str(x.row);
    w.str(x.timing_row);
  }
  return std::move(w.bytes);
}

Request decode(const std::string& b) {
  ByteReader in(b);
  Request r;
  r.identity = in.str();
  r.want = in.i64();
  r.final = in.i64() != 0;
  const std::int64_t n = in.i64();
  for (std::int64_t i = 0; i < n; ++i) {
    RemoteRow x;
    x.k = in.i64();
    x.wall_time_s = in.f64();
    x.row = in.str();
    x.timing_row = in.str();
    r.rows.push_back(std::move(x));
  }
  return r;
}

/// Receives a message of bytes matched by a probe.
std::string receive_bytes(MPI_Message& msg, MPI_Status& st) {
  int n = 0;
  MPI_Get_count(&st, MPI_BYTE, &n);
  std::string b(static_cast<size_t>(n), '\0');
  MPI_Mrecv(b.data(), n, MPI_BYTE, &msg, MPI_STATUS_IGNORE);
  return b;
}

void send_bytes(std::string b, int to, int tag) {
  InFlight& f = g_in_flight.emplace_back();
  f.bytes = std::move(b);
  MPI_Isend(f.bytes.data(), static_cast<int>(f.bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD, &f.req);
}

void send_ints(std::vector<std::int64_t> v, int to, int tag) {
  InFlight& f = g_in_flight.emplace_back();
  f.ints = std::move(v);
  MPI_Isend(f.ints.data(), static_cast<int>(f.ints.size()), MPI_INT64_T, to, tag, MPI_COMM_WORLD, &f.req);
}

void send_code(int code, int to) {
  InFlight& f = g_in_flight.emplace_back();
  f.code = code;
  MPI_Isend(&f.code, 1, MPI_INT, to, kTagFinish, MPI_COMM_WORLD, &f.req);
}

/// A worker: true (and the code recorded) if rank 0 has sent the end of the command.
bool finish_arrived() {
  if (g_finish_received) return true;
  int flag = 0;
  MPI_Iprobe(0, kTagFinish, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
  if (!flag) return false;
  MPI_Recv(&g_finish_code, 1, MPI_INT, 0, kTagFinish, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  g_finish_received = true;
  return true;
}

/// Rank 0: records the workers that left.
bool take_departures(ServeStats& stats) {
  bool any = false;
  for (;;) {
    int flag = 0;
    MPI_Message msg;
    MPI_Status st;
    MPI_Improbe(MPI_ANY_SOURCE, kTagLeave, MPI_COMM_WORLD, &flag, &msg, &st);
    if (!flag) return any;
    const std::string why = receive_bytes(msg, st);
    g_departed.insert(st.MPI_SOURCE);
    stats.departed.push_back("rank " + std::to_string(st.MPI_SOURCE) + ": " + why);
    any = true;
  }
}

}  // namespace

// MPI_Comm_rank and MPI_Finalize are called by their profiling names (PMPI_, the same
// functions by the MPI standard): Ipopt's MUMPS (libdmumps_seq) exports sequential stubs
// of MPI_Init, MPI_Comm_rank, MPI_Finalize and MPI_Wtime, which come first in the link and
// would answer rank 0 on every rank and never finalise.
Session::Session(int& argc, char**& argv) {
  if (!launched()) return;
  int provided = 0;
  MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  g_mpi = true;
  PMPI_Comm_rank(MPI_COMM_WORLD, &g_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_size);
}

Session::~Session() {
  if (!g_mpi) return;
  // The last messages (the end of the command, a worker's last rows) complete once their
  // receivers probe again, which they all do before MPI_Finalize; 10 s at most.
  for (int k = 0; k < 5000 && !g_in_flight.empty(); ++k) {
    reap();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  PMPI_Finalize();
}

int finish(int code) {
  if (g_size <= 1) return code;
  if (g_rank == 0) {
    if (!g_finish_sent)
      for (int r = 1; r < g_size; ++r) send_code(code, r);
    g_finish_sent = true;
    return code;
  }
  Backoff wait;
  while (!finish_arrived()) wait.wait();
  return g_finish_code;
}

void leave(const std::string& why) {
  if (g_size <= 1 || g_rank == 0) return;
  send_bytes(why.substr(0, 1000), 0, kTagLeave);
}

ServeStats serve(int sweep, const std::string& identity, const std::function<std::vector<std::pair<std::int64_t, std::int64_t>>(int)>& claim,
                 const std::function<void(std::vector<RemoteRow>&&)>& deliver, const std::function<bool()>& local_done) {
  ServeStats stats;
  std::set<int> finals;
  Backoff wait;
  const auto all_final = [&] {
    for (int r = 1; r < g_size; ++r)
      if (!finals.count(r) && !g_departed.count(r)) return false;
    return true;
  };
  while (!(all_final() && local_done())) {
    bool any = take_departures(stats);
    int flag = 0;
    MPI_Message msg;
    MPI_Status st;
    MPI_Improbe(MPI_ANY_SOURCE, kTagRequestBase + sweep, MPI_COMM_WORLD, &flag, &msg, &st);
    if (flag) {
      const auto t0 = std::chrono::steady_clock::now();
      Request q = decode(receive_bytes(msg, st));
      const int from = st.MPI_SOURCE;
      const bool foreign = q.identity != identity;
      if (foreign && !g_departed.count(from)) {
        g_departed.insert(from);
        stats.departed.push_back("rank " + std::to_string(from) + ": runs another sweep (" + q.identity +
                                 ", this one is " + identity + "); none of its samples is used");
      }
      if (!foreign)
        deliver(std::move(q.rows));
      if (foreign && q.want > 0) {
        send_ints({}, from, kTagAssign);  // no work: it ends its sweep
      } else if (q.want > 0) {
        std::vector<std::int64_t> flat;
        for (const auto& [k, index] : claim(static_cast<int>(q.want))) {
          flat.push_back(k);
          flat.push_back(index);
        }
        send_ints(std::move(flat), from, kTagAssign);
      }
      if (q.final) finals.insert(from);
      ++stats.requests;
      stats.busy_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      any = true;
    }
    if (any) wait.reset();
    else wait.wait();
  }
  return stats;
}

std::int64_t work(int sweep, const std::string& identity, int threads, const std::function<RemoteRow(std::int64_t, int)>& compute,
                  const std::atomic<bool>* stop) {
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::pair<std::int64_t, std::int64_t>> queue;  // (k, index)
  std::vector<RemoteRow> outbox;
  bool no_more = false, halt = false;
  int busy = 0;
  std::int64_t computed = 0;
  const auto stopping = [&] { return halt || (stop && stop->load()); };

  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (;;) {
        std::unique_lock<std::mutex> lock(m);
        cv.wait(lock, [&] { return !queue.empty() || no_more || stopping(); });
        if (stopping() || queue.empty()) return;
        const auto [k, index] = queue.front();
        queue.pop_front();
        ++busy;
        lock.unlock();
        RemoteRow row = compute(index, t);
        row.k = k;
        lock.lock();
        outbox.push_back(std::move(row));
        --busy;
        ++computed;
      }
    });
  const auto join = [&] {
    {
      std::lock_guard<std::mutex> lock(m);
      no_more = true;
    }
    cv.notify_all();
    for (auto& th : pool) th.join();
  };

  Backoff wait;
  using clock = std::chrono::steady_clock;
  auto last_send = clock::now();
  bool outstanding = false;  // a request waits for rank 0's answer
  for (;;) {
    bool any = false;
    if (finish_arrived()) {
      {
        std::lock_guard<std::mutex> lock(m);
        halt = true;
      }
      join();
      throw FinishedByMaster{g_finish_code};
    }
    if (outstanding) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(0, kTagAssign, MPI_COMM_WORLD, &flag, &st);
      if (flag) {
        int n = 0;
        MPI_Get_count(&st, MPI_INT64_T, &n);
        std::vector<std::int64_t> flat(static_cast<size_t>(n));
        MPI_Recv(flat.data(), n, MPI_INT64_T, 0, kTagAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        {
          std::lock_guard<std::mutex> lock(m);
          if (flat.empty()) no_more = true;
          for (size_t i = 0; i + 1 < flat.size(); i += 2) queue.emplace_back(flat[i], flat[i + 1]);
        }
        cv.notify_all();
        outstanding = false;
        any = true;
      }
    }
    if (!outstanding) {
      Request q;
      q.identity = identity;
      bool send = false;
      {
        std::lock_guard<std::mutex> lock(m);
        const bool ending = no_more || stopping();
        if (stopping()) queue.clear();
        // Ask when fewer than one sample per thread is queued, for up to four per thread: a
        // thread never waits for rank 0, and rank 0 answers one message per 3 samples or so.
        const auto held = static_cast<std::int64_t>(queue.size()) + busy;
        if (!ending && static_cast<std::int64_t>(queue.size()) < threads) q.want = std::max<std::int64_t>(0, 4 * threads - held);
        q.final = ending && queue.empty() && busy == 0;
        // Rows go with a request, at the end, or after 100 ms (a kill loses little).
        const bool due = !outbox.empty() && (ending || clock::now() - last_send > std::chrono::milliseconds(100));
        send = q.final || q.want > 0 || due;
        if (send) q.rows.swap(outbox);
      }
      if (send) {
        send_bytes(encode(q), 0, kTagRequestBase + sweep);
        last_send = clock::now();
        outstanding = q.want > 0;
        any = true;
        if (q.final) break;
      }
    }
    if (any) wait.reset();
    else wait.wait();
  }
  join();
  return computed;
}

std::vector<std::string> map(std::int64_t n, int threads, const std::string& identity,
                             const std::function<std::string(std::int64_t, int)>& job) {
  std::atomic<std::int64_t> next{0};
  std::vector<std::string> out(static_cast<size_t>(n));
  std::mutex m;
  threads = std::max(1, threads);
  if (g_size <= 1) {
    map_here(n, threads, job, next, out, m, [](const std::atomic<int>&) {});
    return out;
  }
  const int seq = next_sweep();
  if (g_rank != 0) {
    work(seq, identity, threads, [&](std::int64_t i, int t) {
      RemoteRow r;
      r.row = job(i, t);
      return r;
    }, nullptr);
    // Every result, from rank 0: [count, then each length and bytes].
    Backoff wait;
    for (;;) {
      if (finish_arrived()) throw FinishedByMaster{g_finish_code};
      int flag = 0;
      MPI_Message msg;
      MPI_Status st;
      MPI_Improbe(0, kTagResults, MPI_COMM_WORLD, &flag, &msg, &st);
      if (flag) {
        const std::string b = receive_bytes(msg, st);
        ByteReader in(b);
        const std::int64_t count = in.i64();
        for (std::int64_t i = 0; i < count && i < n; ++i) out[static_cast<size_t>(i)] = in.str();
        return out;
      }
      wait.wait();
    }
  }
  map_here(n, threads, job, next, out, m, [&](const std::atomic<int>& running) {
    serve(
        seq, identity,
        [&](int want) {
          std::vector<std::pair<std::int64_t, std::int64_t>> given;
          const std::int64_t left = std::max<std::int64_t>(0, n - next.load());
          const std::int64_t g = grant(want, left);
          const std::int64_t k0 = next.fetch_add(g);
          for (std::int64_t k = k0; k < std::min(n, k0 + g); ++k) given.emplace_back(k, k);
          return given;
        },
        [&](std::vector<RemoteRow>&& rows) {
          std::lock_guard<std::mutex> lock(m);
          for (RemoteRow& r : rows)
            if (r.k >= 0 && r.k < n) out[static_cast<size_t>(r.k)] = std::move(r.row);
        },
        [&] { return running.load() == 0; });
  });
  ByteWriter all;
  all.i64(n);
  for (const std::string& r : out) all.str(r);
  for (int r = 1; r < g_size; ++r)
    if (!g_departed.count(r)) send_bytes(all.bytes, r, kTagResults);
  return out;
}

#endif

}  // namespace vff::roa::cluster
