// vff_bench --only cluster: the paper's 41×41 region slice (`vff roa sweep models/paper_fig4.yaml
// --axis theta_ee:-pi:pi:41 --axis p_ee_norm:0:1.5:41`, the level given so that only the sweep
// is timed) on threads only (1, 2) and across MPI ranks (`mpirun -n 2`, `-n 2 --threads 1`):
// the sweep's own wall time (median of `runs`), samples/s, the parallel efficiency against one
// thread, the MPI overhead per sample against the same number of threads without MPI, rank 0's
// cost per request, and the per-sample cost distribution of samples_timing.csv. From these
// numbers a strong-scaling projection of a 200×200 slice on 64 and 1,024 ranks (docs/cluster.md).
#include "bench_cluster.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace vff::bench {

namespace {

namespace fs = std::filesystem;

struct SweepRun {
  double wall_s = NAN;        ///< the sweep's own wall time (its "in X s")
  double serve_us = NAN;      ///< rank 0's time per request (MPI only)
  double serve_s = NAN;       ///< rank 0's time serving in all
  long long requests = 0;
  long long remote = 0;       ///< samples computed by other ranks (timing thread >= 1000)
  std::vector<double> costs;  ///< per-sample wall times (samples_timing.csv)
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

SweepRun sweep_once(const std::string& launcher, const std::string& threads, const fs::path& dir) {
  fs::remove_all(dir);
  const std::string cmd = launcher + VFF_CLI + " roa sweep " + VFF_SOURCE_DIR +
                          "/models/paper_fig4.yaml --axis theta_ee:-pi:pi:41 --axis p_ee_norm:0:1.5:41 --c-star 0.05 "
                          "--progress off --threads " + threads + " --out " + dir.string() + " > " +
                          (dir.string() + ".log") + " 2>&1";
  SweepRun r;
  if (std::system(cmd.c_str()) != 0) return r;
  const std::string log = slurp(dir.string() + ".log");
  std::smatch m;
  if (std::regex_search(log, m, std::regex("computed on [^;]* in ([0-9.eE+-]+) s"))) r.wall_s = std::stod(m[1]);
  if (std::regex_search(log, m, std::regex("served ([0-9]+) requests in ([0-9.eE+-]+) s"))) {
    r.requests = std::stoll(m[1]);
    r.serve_s = std::stod(m[2]);
    r.serve_us = r.requests > 0 ? 1e6 * r.serve_s / static_cast<double>(r.requests) : NAN;
  }
  std::istringstream t(slurp(dir / "samples_timing.csv"));
  std::string line;
  std::getline(t, line);
  while (std::getline(t, line)) {
    const auto a = line.find(','), b = line.find(',', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    r.costs.push_back(std::stod(line.substr(a + 1, b - a - 1)));
    if (std::stol(line.substr(b + 1)) >= 1000) ++r.remote;
  }
  return r;
}

double median_of(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

}  // namespace

void bench_cluster(int runs) {
  const fs::path base = fs::temp_directory_path() / "vff_bench_cluster";
  fs::create_directories(base);
  struct Config {
    const char* name;
    std::string launcher, threads;
    int cores_used;  ///< threads in all
  };
  std::vector<Config> configs = {{"threads 1", "", "1", 1}, {"threads 2", "", "2", 2}};
#ifdef VFF_MPIEXEC
  const std::string mpi = std::string(VFF_MPIEXEC) + " --allow-run-as-root --oversubscribe -n 2 ";
  configs.push_back({"mpirun -n 2 (2 threads each)", mpi, "2", 4});
  configs.push_back({"mpirun -n 2 --threads 1", mpi, "1", 2});
#endif
  std::printf("\n41x41 region slice of paper_fig4 (1681 samples), vff roa sweep, median of %d runs\n", runs);
  std::printf("%-30s %10s %10s %11s %14s\n", "configuration", "wall [s]", "samples/s", "efficiency", "rank 0 [us/req]");
  double wall_1 = NAN, wall_2 = NAN;
  std::vector<double> costs;
  double serve_us = NAN, per_sample_us = NAN;
  long long requests = 0, remote = 0;
  for (const Config& c : configs) {
    std::vector<double> wall, serve, per_sample;
    for (int k = 0; k < runs; ++k) {
      SweepRun r = sweep_once(c.launcher, c.threads, base / "out");
      wall.push_back(r.wall_s);
      serve.push_back(r.serve_us);
      per_sample.push_back(r.remote > 0 ? 1e6 * r.serve_s / static_cast<double>(r.remote) : NAN);
      if (c.launcher.empty() && c.threads == "1" && k == 0) costs = r.costs;
      if (!c.launcher.empty() && c.threads == "1") {
        requests = r.requests;
        remote = r.remote;
      }
    }
    const double w = median_of(wall);
    if (c.launcher.empty() && c.threads == "1") wall_1 = w;
    if (c.launcher.empty() && c.threads == "2") wall_2 = w;
    if (!c.launcher.empty() && c.threads == "1") {
      serve_us = median_of(serve);
      per_sample_us = median_of(per_sample);
    }
    const double eff = wall_1 / (w * std::min(c.cores_used, 2));  // 2 cores on this machine
    std::printf("%-30s %10.3f %10.1f %11.3f %14.3g\n", c.name, w, 1681.0 / w, eff, median_of(serve));
    if (!c.launcher.empty() && c.threads == "1")
      std::printf("  MPI overhead per sample against threads 2: %+.2f %% (%.3g ms)\n", 100 * (w / wall_2 - 1),
                  1e3 * (w - wall_2) / 1681.0);
  }
  if (costs.empty()) return;
  double sum = 0;
  for (double x : costs) sum += x;
  const double mean = sum / static_cast<double>(costs.size()), tmax = quantile(costs, 1.0);
  std::printf("per-sample cost (1 thread, %zu samples): mean %.3g ms, median %.3g, p90 %.3g, p99 %.3g, max %.3g ms "
              "(max/median %.0f)\n",
              costs.size(), 1e3 * mean, 1e3 * quantile(costs, 0.5), 1e3 * quantile(costs, 0.9), 1e3 * quantile(costs, 0.99),
              1e3 * tmax, tmax / quantile(costs, 0.5));
  if (!std::isfinite(per_sample_us)) return;
  std::printf("rank 0: %.3g us per request, %lld requests for the %lld samples of rank 1 (%.2f per request): "
              "%.3g us per sample served\n",
              serve_us, requests, remote, static_cast<double>(remote) / static_cast<double>(std::max(1LL, requests)),
              per_sample_us);
  // Projection: N samples, P ranks of one thread; rank 0 spends c per sample it serves and a
  // rank waits for its last sample: T = max(N·mean/P, N·c) + t_max, efficiency N·mean/(P·T).
  const double N = 200.0 * 200.0, c = 1e-6 * per_sample_us;
  for (int P : {64, 1024}) {
    const double compute = N * mean / P, serve_total = N * c, T = std::max(compute, serve_total) + tmax;
    std::printf("projection 200x200 on %4d ranks: compute %.3g s, rank 0 busy %.3g s (%.0f %%), tail %.3g s: "
                "efficiency %.2f\n",
                P, compute, serve_total, 100 * serve_total / compute, tmax, N * mean / (P * T));
  }
}

}  // namespace vff::bench
