// A fresh directory under the system temp dir for one test (removed at its end), and whole-file
// reads and writes, for the sweep tests.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace vff::test {

struct TempDir {
  std::filesystem::path path;
  /// <temp>/<prefix><name>_<pid>, emptied first.
  TempDir(const std::string& prefix, const std::string& name) {
    path = std::filesystem::temp_directory_path() / (prefix + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string operator/(const std::string& f) const { return (path / f).string(); }
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace vff::test
