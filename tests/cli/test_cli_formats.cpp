// --format csv,mat,h5 on the commands that write tables: vff roa sweep (samples.h5 read by
// h5py equals samples.csv), vff tune (tune_history), vff certify (only the formats asked
// for), and a bad format name (exit 2, one line).
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "support/process.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using vff::test::CliRun;

namespace {
const std::string kPaper = std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml";
fs::path fresh(const std::string& name) { return vff::test::fresh_cli_dir("vff_test_cli_formats_", name); }

/// Runs `script` (Python, Debian's python3 with h5py) with argument `dir`; 4 if h5py is missing.
int h5py_check(const fs::path& dir, const std::string& script) {
  vff::test::write_file(dir / "check.py", "import sys, csv, json, math\ntry:\n import h5py\nexcept ImportError:\n sys.exit(4)\n" + script);
  const std::string cmd = "/usr/bin/python3 " + (dir / "check.py").string() + " " + dir.string() + " > " +
                          (dir / "check.txt").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
}  // namespace

TEST_CASE("vff roa sweep --format mat,h5: samples.h5 holds every column of samples.csv, exactly", "[cli][formats]") {
  const fs::path d = fresh("sweep");
  const CliRun r = vff::test::run_cli("roa sweep " + kPaper +
                                          " --axis theta_ee:0:pi/2:3 --axis p_ee_norm:0.5:1.0886:2 --c-star 0.05"
                                          " --progress off --format mat,h5 --out " + (d / "out").string(),
                                      d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  for (const char* f : {"samples.csv", "samples.mat", "samples.h5"}) CHECK(fs::exists(d / "out" / f));
  CHECK(r.out.find("samples.csv, samples.mat") == std::string::npos);  // full paths are listed
  CHECK(r.out.find("/samples.mat, ") != std::string::npos);
  CHECK(vff::test::read_file(d / "out" / "samples.mat").rfind("MATLAB 5.0 MAT-file, written by vff", 0) == 0);
  const int status = h5py_check(d / "out",
                                "d = sys.argv[1]\n"
                                "rows = list(csv.reader(open(d + '/samples.csv')))\n"
                                "f = h5py.File(d + '/samples.h5', 'r')\n"
                                "n = 0\n"
                                "for k, name in enumerate(rows[0]):\n"
                                " ds = f[name]\n"
                                " for r, row in enumerate(rows[1:]):\n"
                                "  x = ds[r]\n"
                                "  if isinstance(x, bytes):\n"
                                "   ok = x.decode() == row[k]\n"
                                "  else:\n"
                                "   y = float(row[k]) if row[k] != '' else float('nan')\n"
                                "   ok = x == y or (math.isnan(x) and math.isnan(y))\n"
                                "  if not ok: print('MISMATCH', name, r, x, row[k]); sys.exit(1)\n"
                                "  n += 1\n"
                                "assert len(f['index']) == len(rows) - 1 == 6\n"
                                "assert json.loads(f.attrs['roa'])['schema'] == 'vff.roa/1'\n"
                                "print('COMPARED', n)\n");
  if (status == 4) return vff::test::skip("python3-h5py is not installed");
  INFO(vff::test::read_file(d / "out" / "check.txt"));
  CHECK(status == 0);
  CHECK(vff::test::read_file(d / "out" / "check.txt").rfind("COMPARED ", 0) == 0);
}

TEST_CASE("vff tune --format h5 writes Ipopt's iterations as tune_history.h5 and no CSV", "[cli][formats]") {
  const fs::path d = fresh("tune");
  vff::test::write_file(d / "tune.yaml", "tuning:\n  free: [k_F]\n  t_end: 0.1\n  tau_max: 0\n  max_iterations: 2\n");
  const CliRun r = vff::test::run_cli(
      "tune " + (d / "tune.yaml").string() + " --no-gradient-check --no-certify --format h5 --out " + (d / "out").string(), d);
  INFO(r.err);
  REQUIRE((r.status == 0 || r.status == 1));
  CHECK(fs::exists(d / "out" / "tune_history.h5"));
  CHECK_FALSE(fs::exists(d / "out" / "tune_history.csv"));
  const json doc = json::parse(vff::test::read_file(d / "out" / "tune.json"));
  vff::test::write_file(d / "out" / "history.json", doc["history"].dump());
  const int status = h5py_check(d / "out",
                                "d = sys.argv[1]\n"
                                "h = json.load(open(d + '/history.json'))\n"
                                "f = h5py.File(d + '/tune_history.h5', 'r')\n"
                                "assert len(h) >= 1 and len(f['iter']) == len(h), (len(h), len(f['iter']))\n"
                                "assert f['gains'].shape == (1, len(h)) and f['gains'].attrs['components'] == 'k_F'\n"
                                "print('ROWS', len(h))\n");
  if (status == 4) return vff::test::skip("python3-h5py is not installed");
  INFO(vff::test::read_file(d / "out" / "check.txt"));
  CHECK(status == 0);
}

TEST_CASE("vff certify --format mat writes trajectory.mat instead of trajectory.csv, and a bad name exits 2", "[cli][formats]") {
  const fs::path d = fresh("certify");
  const CliRun r = vff::test::run_cli("certify " + kPaper + " --t-end 0.35 --format mat --out " + (d / "out").string(), d);
  INFO(r.err);
  CHECK((r.status == 0 || r.status == 1));
  CHECK(fs::exists(d / "out" / "trajectory.mat"));
  CHECK(fs::exists(d / "out" / "certificate.json"));
  CHECK_FALSE(fs::exists(d / "out" / "trajectory.csv"));
  CHECK(r.out.find("/trajectory.mat") != std::string::npos);

  const CliRun bad = vff::test::run_cli("simulate " + kPaper + " --format csv,xlsx --out " + (d / "bad").string(), d, "_bad");
  CHECK(bad.status == 2);
  CHECK(vff::test::count(bad.err, "\n") == 1);
  CHECK(bad.err.find("--format") != std::string::npos);
  CHECK(bad.err.find("xlsx") != std::string::npos);
  CHECK_FALSE(fs::exists(d / "bad" / "trajectory.csv"));
}
