#include "bench_output.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "closed_loop/simulate.hpp"
#include "table.hpp"
#include "trajectory_file.hpp"

namespace vff::bench {

void bench_output(const Model& m, int runs) {
  namespace fs = std::filesystem;
  Integrator integ;
  const SimulationResult r = simulate(m, integ);
  const fs::path dir = fs::temp_directory_path() / "vff_bench_output";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::printf("\ntrajectory files of %s: %zu rows (median of %d writes; table built once)\n", m.name.c_str(),
              r.diag.size(), runs);
  std::printf("%-22s %12s %12s\n", "format", "size [kB]", "write [ms]");
  const auto time = [&](const char* name, const std::string& path, const std::function<void()>& write) {
    std::vector<double> t;
    for (int k = 0; k < runs; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      write();
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(t.begin(), t.end());
    std::printf("%-22s %12.1f %12.2f\n", name, static_cast<double>(fs::file_size(path)) / 1024.0, 1e3 * t[t.size() / 2]);
  };
  const auto t0 = std::chrono::steady_clock::now();
  const reports::DataFile f = reports::trajectory_data(m, r);
  const double build = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  time("csv", (dir / "t.csv").string(), [&] { reports::write_table_csv((dir / "t.csv").string(), f.data); });
  time("mat (MATLAB 5, zlib)", (dir / "t.mat").string(), [&] { reports::write_table_mat((dir / "t.mat").string(), f); });
  time("h5 (HDF5, deflate 6)", (dir / "t.h5").string(), [&] { reports::write_table_h5((dir / "t.h5").string(), f); });
  std::printf("(building the table from the diagnostics: %.2f ms)\n", 1e3 * build);
  fs::remove_all(dir);
}

}  // namespace vff::bench
