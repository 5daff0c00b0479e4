// Test helpers for files and child processes: read/write a whole file, a fresh directory per
// test, a skip marker ctest understands, and a child process with a timeout.
#pragma once

#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace vff::test {

namespace fs = std::filesystem;

/// The whole file as bytes ("" if it cannot be read).
inline std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

#ifdef VFF_SOURCE_DIR
/// A file of the source tree (path relative to its root) as bytes; the test fails if it
/// cannot be read.
inline std::string source_text(const std::string& rel) {
  const fs::path p = fs::path(VFF_SOURCE_DIR) / rel;
  REQUIRE(fs::is_regular_file(p));
  return read_file(p);
}

/// source_text(rel) with the first `key` replaced by `with` (the test fails if there is
/// none): a variant of a shipped scenario in one call.
inline std::string source_text_replacing(const std::string& rel, const std::string& key, const std::string& with) {
  std::string text = source_text(rel);
  const auto at = text.find(key);
  REQUIRE(at != std::string::npos);
  return text.replace(at, key.size(), with);
}
#endif

#ifdef VFF_CLI
/// What `vff ARGS` did: its exit status (−1 if it did not exit), stdout and stderr.
struct CliRun {
  int status;
  std::string out, err;
};

/// Runs `vff ARGS` through the shell, its stdout and stderr kept in DIR/stdout<tag>.txt and
/// DIR/stderr<tag>.txt.
inline CliRun run_cli(const std::string& args, const fs::path& dir, const std::string& tag = "") {
  const fs::path out = dir / ("stdout" + tag + ".txt"), err = dir / ("stderr" + tag + ".txt");
  const std::string cmd = std::string(VFF_CLI) + " " + args + " > " + out.string() + " 2> " + err.string();
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, read_file(out), read_file(err)};
}

/// <temp>/<prefix><name>, emptied and created.
inline fs::path fresh_cli_dir(const std::string& prefix, const std::string& name) {
  const fs::path d = fs::temp_directory_path() / (prefix + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}
#endif

/// The message of what `f()` throws; the test fails if it throws nothing.
template <class F> std::string thrown_message(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  FAIL("no exception thrown");
  return {};
}

inline void write_file(const fs::path& p, const std::string& s) {
  std::ofstream f(p, std::ios::binary);
  f << s;
}

/// Occurrences of `needle` in `hay` (not overlapping).
inline std::size_t count(const std::string& hay, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = hay.find(needle); at != std::string::npos; at = hay.find(needle, at + needle.size())) ++n;
  return n;
}

/// Fresh, empty directory `name` under the working directory (the build's tests dir), so
/// that ctest -j can run tests side by side.
inline fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::absolute(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// ctest marks a test that prints this marker as Skipped (SKIP_REGULAR_EXPRESSION in
/// tests/CMakeLists.txt); Catch2 v2 has no SKIP of its own.
inline constexpr const char* kSkipMarker = "VFF_SKIPPED: ";

/// Report the test as skipped (it passes; ctest shows it as Skipped).
inline void skip(const std::string& reason) {
  std::cout << kSkipMarker << reason << std::endl;
  WARN(kSkipMarker << reason);
  SUCCEED();
}

struct ProcResult {
  bool started = false;
  bool timed_out = false;
  int status = -1;    ///< exit status, or 128 + signal
  std::string error;  ///< why it did not start
};

/// Run argv[0] (looked up on PATH) with stdin from /dev/null and stdout/stderr to files, in
/// its own process group, killed (the whole group: Chromium forks helpers) after `timeout_s`.
inline ProcResult run(const std::vector<std::string>& argv, const fs::path& out, const fs::path& err,
                      double timeout_s) {
  ProcResult r;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  std::vector<std::string> args = argv;
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0].c_str(), &fa, &attr, cargs.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) {
    r.error = args[0] + ": " + std::strerror(rc);
    return r;
  }
  r.started = true;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  int status = 0;
  for (;;) {
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (std::chrono::steady_clock::now() > deadline) {
      r.timed_out = true;
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(-pid, SIGKILL);  // helpers of our child that outlived it (ESRCH if none)
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  return r;
}

}  // namespace vff::test
