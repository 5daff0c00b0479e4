// The data files of a run (reports/table.hpp, trajectory_file.hpp): trajectory.mat read back
// with matio and trajectory.h5 with h5py agree with trajectory.csv bit for bit, both are
// byte-deterministic, `--csv-events separate` gives a CSV that pandas indexes by time, and a
// file that cannot be written is absent with a one-line error.
#include <catch2/catch.hpp>

#include <matio.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "closed_loop/simulate.hpp"
#include "common/study.hpp"
#include "output.hpp"
#include "support/process.hpp"
#include "table.hpp"
#include "trajectory_file.hpp"

namespace fs = std::filesystem;
using namespace vff;
using namespace vff::test;

namespace {
struct Run {
  Model m;
  SimulationResult r;
};

const Run& short_run() {  // past the impact at ≈ 0.289 s: two rows at one time
  static const Run run = [] {
    Run x{load_study(std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml").model, {}};
    x.m.sim.t_end = 0.35;
    Integrator integ;
    x.r = simulate(x.m, integ);
    return x;
  }();
  return run;
}

/// A CSV line's fields (no quoting: trajectory.csv has none).
std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cell);
      cell.clear();
    } else {
      cell += c;
    }
  }
  out.push_back(cell);
  return out;
}

/// A CSV file as numbers, column by column (an empty field is NaN).
std::vector<std::vector<double>> csv_columns(const fs::path& p, std::vector<std::string>* header) {
  std::stringstream in(read_file(p));
  std::string line;
  REQUIRE(std::getline(in, line));
  *header = fields(line);
  std::vector<std::vector<double>> cols(header->size());
  while (std::getline(in, line)) {
    const auto f = fields(line);
    REQUIRE(f.size() == header->size());
    for (std::size_t k = 0; k < f.size(); ++k)
      cols[k].push_back(f[k].empty() ? std::numeric_limits<double>::quiet_NaN() : std::strtod(f[k].c_str(), nullptr));
  }
  return cols;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0 || (std::isnan(a) && std::isnan(b)); }

std::string mat_string(matvar_t* v) {
  if (!v || v->class_type != MAT_C_CHAR) return "<not a char array>";
  if (v->nbytes == 0 || !v->data) return "";
  return std::string(static_cast<const char*>(v->data), v->nbytes);
}

struct MatFile {
  explicit MatFile(const fs::path& p) : mat(Mat_Open(p.c_str(), MAT_ACC_RDONLY)) {}
  ~MatFile() {
    if (mat) Mat_Close(mat);
  }
  MatFile(const MatFile&) = delete;
  MatFile& operator=(const MatFile&) = delete;
  mat_t* mat;
};

int python_status(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
}  // namespace

TEST_CASE("data files: trajectory.mat holds every CSV column bit for bit, with units, events and the scenario", "[data]") {
  const Run& run = short_run();
  const fs::path dir = fresh_dir("data_files_mat");
  reports::TrajectoryOutput how;
  how.formats = reports::parse_formats({"csv", "mat"});
  const auto wrote = reports::write_trajectory(dir.string(), run.m, run.r, how);
  REQUIRE(wrote.size() == 2);
  std::vector<std::string> header;
  const auto cols = csv_columns(dir / "trajectory.csv", &header);
  const reports::Table t = reports::trajectory_table(run.m, run.r);
  REQUIRE(cols.front().size() == run.r.diag.size());

  MatFile f(dir / "trajectory.mat");
  REQUIRE(f.mat);
  CHECK(Mat_GetVersion(f.mat) == MAT_FT_MAT5);
  std::size_t column = 0, compared = 0, nan = 0;
  for (const reports::ColumnGroup& g : t.groups) {
    INFO("variable " << g.name);
    matvar_t* v = Mat_VarRead(f.mat, g.name.c_str());
    REQUIRE(v);
    REQUIRE(v->class_type == MAT_C_DOUBLE);
    REQUIRE(v->rank == 2);
    CHECK(v->dims[0] == g.width());  // n × T: one row per component
    REQUIRE(v->dims[1] == run.r.diag.size());
    const double* x = static_cast<const double*>(v->data);
    for (std::size_t k = 0; k < g.width(); ++k, ++column)
      for (std::size_t r = 0; r < v->dims[1]; ++r) {
        const double a = x[k + r * g.width()], b = cols[column][r];
        if (!same_bits(a, b)) FAIL_CHECK(header[column] << " row " << r << ": mat " << a << ", csv " << b);
        ++compared;
        nan += std::isnan(a);
      }
    Mat_VarFree(v);
  }
  CHECK(column == header.size());
  CHECK(compared == header.size() * run.r.diag.size());
  CHECK(nan == 0);  // an evaluated run: every number was computed

  matvar_t* units = Mat_VarRead(f.mat, "units");
  REQUIRE(units);
  CHECK(mat_string(Mat_VarGetStructFieldByName(units, "q", 0)) == "rad");
  CHECK(mat_string(Mat_VarGetStructFieldByName(units, "f_n", 0)) == "N");
  Mat_VarFree(units);
  matvar_t* events = Mat_VarRead(f.mat, "events");
  REQUIRE(events);
  matvar_t* et = Mat_VarGetStructFieldByName(events, "t", 0);
  REQUIRE(et);
  REQUIRE(et->dims[1] == run.r.run.events.size());
  CHECK(static_cast<const double*>(et->data)[0] == run.r.run.events[0].t);
  matvar_t* kind = Mat_VarGetStructFieldByName(events, "kind", 0);
  REQUIRE(kind);
  CHECK(mat_string(Mat_VarGetCell(kind, 0)) == "impact");
  Mat_VarFree(events);
  matvar_t* sc = Mat_VarRead(f.mat, "scenario");
  CHECK(nlohmann::json::parse(mat_string(sc)) == run.m.echo);
  Mat_VarFree(sc);
}

TEST_CASE("data files: trajectory.h5 read by h5py agrees with trajectory.csv bit for bit", "[data]") {
  const Run& run = short_run();
  const fs::path dir = fresh_dir("data_files_h5");
  reports::TrajectoryOutput how;
  how.formats = reports::parse_formats({"csv", "h5"});
  reports::write_trajectory(dir.string(), run.m, run.r, how);
  // Every dataset, in the table's order, against its CSV columns: exact equality (NaN =
  // empty field); the units and scenario attributes; the events group.
  const std::string script =
      "import sys, csv, json, math\n"
      "try:\n import h5py\nexcept ImportError:\n sys.exit(4)\n"
      "d = sys.argv[1]\n"
      "rows = list(csv.reader(open(d + '/trajectory.csv')))\n"
      "head, body = rows[0], rows[1:]\n"
      "f = h5py.File(d + '/trajectory.h5', 'r')\n"
      "col = 0; n = 0\n"
      "for name in json.load(open(d + '/order.json')):\n"
      " ds = f[name]\n"
      " data = ds[()].reshape(1, -1) if ds.ndim == 1 else ds[()]\n"
      " for comp in data:\n"
      "  for r, x in enumerate(comp):\n"
      "   c = body[r][col]\n"
      "   y = float(c) if c != '' else float('nan')\n"
      "   if not (x == y or (math.isnan(x) and math.isnan(y))):\n"
      "    print('MISMATCH', head[col], r, x, y); sys.exit(1)\n"
      "   n += 1\n"
      "  col += 1\n"
      "assert col == len(head), (col, len(head))\n"
      "assert f['q'].attrs['units'] == 'rad' and f['f_n'].attrs['units'] == 'N'\n"
      "assert f['q'].shape == (3, len(body))\n"
      "assert json.loads(f.attrs['scenario'])['name'] == sys.argv[2]\n"
      "assert f['events']['kind'][0].decode() == 'impact'\n"
      "print('COMPARED', n)\n";
  write_file(dir / "check.py", script);
  nlohmann::json order = nlohmann::json::array();
  for (const auto& g : reports::trajectory_table(run.m, run.r).groups) order.push_back(g.name);
  write_file(dir / "order.json", order.dump());
  const int status = python_status("/usr/bin/python3 " + (dir / "check.py").string() + " " + dir.string() + " '" +
                                   run.m.name + "' > " + (dir / "out.txt").string() + " 2>&1");
  if (status == 4) return skip("python3-h5py is not installed");
  INFO(read_file(dir / "out.txt"));
  REQUIRE(status == 0);
  const std::size_t cols = reports::trajectory_columns(run.m).size();
  CHECK(read_file(dir / "out.txt") == "COMPARED " + std::to_string(cols * run.r.diag.size()) + "\n");
}

TEST_CASE("data files: the same run gives the same bytes in every format", "[data]") {
  const Run& run = short_run();
  reports::TrajectoryOutput how;
  how.formats = reports::parse_formats({"csv", "mat", "h5"});
  const fs::path a = fresh_dir("data_files_same_a"), b = fresh_dir("data_files_same_b");
  reports::write_trajectory(a.string(), run.m, run.r, how);
  reports::write_trajectory(b.string(), run.m, run.r, how);
  for (const char* name : {"trajectory.csv", "trajectory.mat", "trajectory.h5"}) {
    INFO(name);
    const std::string x = read_file(a / name);
    CHECK(x.size() > 1000);
    CHECK(x == read_file(b / name));
  }
  // and a run whose data differs in one bit gives other bytes (the comparison can fail)
  Run other = run;
  other.r.diag[1].V = std::nextafter(other.r.diag[1].V, 1.0);
  reports::write_trajectory(b.string(), other.m, other.r, how);
  CHECK(read_file(a / "trajectory.h5") != read_file(b / "trajectory.h5"));
  CHECK(read_file(a / "trajectory.mat") != read_file(b / "trajectory.mat"));
}

TEST_CASE("data files: --csv-events separate gives strictly increasing t and the event rows in events.csv", "[data]") {
  const Run& run = short_run();
  const fs::path dir = fresh_dir("data_files_separate");
  reports::TrajectoryOutput how;
  how.separate_events = true;
  reports::write_trajectory(dir.string(), run.m, run.r, how);
  std::vector<std::string> header, eheader;
  const auto cols = csv_columns(dir / "trajectory.csv", &header);
  const auto ev = csv_columns(dir / "events.csv", &eheader);
  CHECK(eheader == header);
  REQUIRE(cols[0].size() + 1 == run.r.diag.size());  // one impact: its left limit moved out
  for (std::size_t r = 1; r < cols[0].size(); ++r) REQUIRE(cols[0][r] > cols[0][r - 1]);
  REQUIRE(ev[0].size() == 2);
  CHECK(ev[0][0] == run.r.run.events[0].t);
  CHECK(ev[0][1] == ev[0][0]);
  CHECK(ev.back()[0] == -1);  // event_side: before, after
  CHECK(ev.back()[1] == 1);
  const std::size_t qd1 = 1 + static_cast<std::size_t>(run.m.plant.robot.dof());
  CHECK(header[qd1] == "qd1 [rad/s]");
  CHECK(ev[qd1][0] != ev[qd1][1]);  // the impact's jump of q̇
  // pandas, as a researcher loads it
  const int status = python_status(
      "/usr/bin/python3 -c \"import sys\ntry:\n import pandas as pd\nexcept ImportError:\n sys.exit(4)\n"
      "d = pd.read_csv(sys.argv[1]).set_index('t [s]')\n"
      "sys.exit(0 if d.index.is_monotonic_increasing and d.index.is_unique else 1)\" " +
      (dir / "trajectory.csv").string());
  if (status == 4) return skip("python3-pandas is not installed");
  CHECK(status == 0);
  // inline (the default): both rows of the event stay in trajectory.csv
  reports::write_trajectory(dir.string(), run.m, run.r, {});
  CHECK(csv_columns(dir / "trajectory.csv", &header)[0].size() == run.r.diag.size());
}

TEST_CASE("data files: text columns, empty tables, unknown formats and unwritable paths", "[data]") {
  reports::Table t;
  auto& x = t.add_scalar("x", "m", "a length", "x [m]");
  auto& s = t.add_scalar("note", "", "text", "note");
  s.text = true;
  x.values = {1.5, std::numeric_limits<double>::quiet_NaN()};
  s.strings = {"plain", "with, comma and \"quote\""};
  t.rows = 2;
  const fs::path dir = fresh_dir("data_files_text");
  reports::write_table_csv((dir / "t.csv").string(), t);
  CHECK(read_file(dir / "t.csv") == "x [m],note\n1.5,plain\n,\"with, comma and \"\"quote\"\"\"\n");
  reports::DataFile f;
  f.data = t;
  f.tables.emplace_back("empty", reports::Table{});
  f.tables.back().second.add_scalar("t", "s", "time", "t [s]");
  REQUIRE_NOTHROW(reports::write_table_mat((dir / "t.mat").string(), f));
  REQUIRE_NOTHROW(reports::write_table_h5((dir / "t.h5").string(), f));
  {
    MatFile m(dir / "t.mat");
    REQUIRE(m.mat);
    matvar_t* note = Mat_VarRead(m.mat, "note");
    REQUIRE(note);
    CHECK(mat_string(Mat_VarGetCell(note, 1)) == "with, comma and \"quote\"");
    Mat_VarFree(note);
  }
  CHECK(thrown_message([] { reports::parse_formats({"csv", "xlsx"}); }) ==
        "--format: unknown format \"xlsx\" (csv, mat, h5)");
  t.rows = 3;  // a group shorter than the table is a bug, not a file
  CHECK_THROWS_AS(reports::write_table_csv((dir / "bad.csv").string(), t), std::logic_error);
  CHECK_FALSE(fs::exists(dir / "bad.csv"));
  const std::string missing = (dir / "no-such-dir" / "t").string();
  for (const std::string ext : {".mat", ".h5"}) {
    INFO(ext);
    const std::string msg = thrown_message([&] {
      if (ext == ".mat") reports::write_table_mat(missing + ext, f);
      else reports::write_table_h5(missing + ext, f);
    });
    CHECK(msg.rfind(missing + ext, 0) == 0);
    CHECK(msg.find('\n') == std::string::npos);
    CHECK_FALSE(fs::exists(missing + ext));
  }
  // nothing left behind: no temporary file beside the outputs
  for (const auto& e : fs::directory_iterator(dir)) CHECK(e.path().filename().string().rfind(".", 0) != 0);
}
