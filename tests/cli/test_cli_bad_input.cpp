// Bad command lines, one class per `vff` row of models/README.md's "Bad input" table, and
// the output files: --out checked before any work, files complete or absent, an I/O
// failure with its own exit status (4).
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <sys/wait.h>

#include "output.hpp"
#include "scenario/bad_input_table.hpp"

namespace fs = std::filesystem;

namespace {

struct Run {
  int status;
  std::string err;
};

/// `sh -c SCRIPT` where SCRIPT runs vff with `args` (stdout discarded, stderr captured).
Run sh(const std::string& prefix, const std::string& args, const std::string& tag) {
  const std::string err_file = "cli_bad_" + tag + ".stderr";
  const std::string script = prefix + "exec timeout 120 " + std::string(VFF_CLI) + " " + args + " > /dev/null 2> " + err_file;
  const std::string cmd = "sh -c '" + script + "'";
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, vff::test::read_file(err_file)};
}

/// The row's command line with models/ made absolute and an --out of its own.
std::string args_of(const std::string& input, int i) {
  std::string args = input.substr(4), out;
  for (std::size_t at = 0; (at = args.find("models/", at)) != std::string::npos; at += 7) {
    if (at > 0 && args[at - 1] != ' ') continue;
    args.insert(at, std::string(VFF_SOURCE_DIR) + "/");
    at += std::string(VFF_SOURCE_DIR).size() + 1;
  }
  if (args.find("--out") == std::string::npos) args += " --out cli_bad_out_" + std::to_string(i);
  return args;
}

std::size_t lines(const std::string& s) {
  std::size_t n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace

TEST_CASE("bad input: every command-line row of the models/README.md table gives its status and message",
          "[cli][bad_input]") {
  int rows = 0;
  for (const vff::test::BadInputRow& row : vff::test::bad_input_rows()) {
    if (row.input.rfind("vff ", 0) != 0) continue;
    INFO(row.klass << ": " << row.input);
    const Run r = sh("", args_of(row.input, rows), "row" + std::to_string(rows));
    ++rows;
    INFO(r.err);
    CHECK(r.status == (row.outcome == "I/O error" ? 4 : 2));
    CHECK(lines(r.err) == 1);
    CHECK(r.err.find(row.message) != std::string::npos);
    CHECK(r.err.size() < 400);
  }
  CHECK(rows >= 10);  // guards the parse of the table
}

TEST_CASE("bad input: an unwritable --out is refused before the run", "[cli][bad_input]") {
  vff::test::write_file("cli_out_is_a_file", "x");
  const Run s = sh("", "simulate " + std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml --out cli_out_is_a_file",
                   "outfile2");
  CHECK(s.status == 4);
  CHECK(lines(s.err) == 1);
  CHECK(s.err.find("vff: cannot write output: cli_out_is_a_file: cannot create directory") == 0);
}

TEST_CASE("bad input: a full disk leaves no file under the final name and exits 4", "[cli][bad_input]") {
  // A file size limit of 64 kB (SIGXFSZ ignored, so a write beyond it fails with EFBIG) is a
  // disk that fills up while trajectory.csv (about 3.6 MB) is written.
  const fs::path dir = vff::test::fresh_dir("cli_full_disk");
  const Run r = sh("trap \"\" XFSZ; ulimit -f 64; ",
                   "simulate " + std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml --out cli_full_disk", "full");
  INFO(r.err);
  CHECK(r.status == 4);
  CHECK(lines(r.err) == 1);
  CHECK(r.err.find("vff: cannot write output: cli_full_disk/trajectory.csv: write failed: File too large") == 0);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    INFO(e.path());
    ++files;
  }
  CHECK(files == 0);  // neither trajectory.csv nor its temporary file
}

TEST_CASE("write_file: a file is complete or absent, an old file survives a failed write", "[cli][bad_input]") {
  const fs::path dir = vff::test::fresh_dir("cli_write_file");
  const std::string path = (dir / "out.txt").string();
  vff::reports::write_file(path, "old\n");
  CHECK(vff::test::read_file(path) == "old\n");
  // the fill fails half-way: the old content stays, no temporary file is left
  CHECK_THROWS_AS(vff::reports::write_file(path,
                                           [](std::FILE* f) {
                                             std::fputs("half", f);
                                             throw std::runtime_error("failed");
                                           }),
                  std::runtime_error);
  CHECK(vff::test::read_file(path) == "old\n");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  CHECK(files == 1);
  // a stream whose open succeeds and whose every write fails: /dev/full
  std::FILE* full = std::fopen("/dev/full", "w");
  if (!full) {
    vff::test::skip("/dev/full cannot be opened");
    return;
  }
  try {
    vff::reports::detail::fill_and_close(full, [](std::FILE* f) { std::fputs(std::string(1 << 16, 'x').c_str(), f); },
                                         "full.txt");
    FAIL("no error on /dev/full");
  } catch (const vff::reports::OutputError& e) {
    CHECK(std::string(e.what()) == "full.txt: write failed: No space left on device");
  }
}
