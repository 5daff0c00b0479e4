// vff roa sweep across MPI ranks and Slurm array tasks (roa/cluster.hpp, docs/cluster.md):
// the same samples.csv as the threaded run byte for byte, a killed rank resumed with nothing
// lost, a rank of another sweep given no work, one process for the other commands, and
// `--shard auto` from the job array's environment.
#include <catch2/catch.hpp>

#include <dirent.h>
#include <signal.h>

#include <atomic>
#include <string>
#include <thread>

#include "support/process.hpp"

namespace fs = std::filesystem;
using vff::test::CliRun;
using vff::test::read_file;

namespace {

const std::string kPaper = std::string(VFF_SOURCE_DIR) + "/models/paper_fig4.yaml";
// 231 samples: most end early (a singularity), a few converge (tens of ms each).
const std::string kGrid = " --axis theta_ee:-1.2:1.2:21 --axis p_ee_norm:0:0.3:11 --c-star 0.05";
const std::string kAxes = kGrid + " --progress off";

fs::path fresh(const std::string& name) { return vff::test::fresh_cli_dir("vff_test_cluster_", name); }

#ifdef VFF_MPIEXEC
/// `mpirun -n N vff ARGS` (OpenMPI: as root too, more ranks than cores allowed).
CliRun mpirun(int n, const std::string& args, const fs::path& dir, const std::string& tag = "") {
  const fs::path out = dir / ("stdout" + tag + ".txt"), err = dir / ("stderr" + tag + ".txt");
  const std::string cmd = std::string(VFF_MPIEXEC) + " --allow-run-as-root --oversubscribe -n " + std::to_string(n) + " " +
                          VFF_CLI + " " + args + " > " + out.string() + " 2> " + err.string();
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, read_file(out), read_file(err)};
}

/// The PID of the vff process of MPI rank `rank` whose command line mentions `marker`.
pid_t rank_pid(int rank, const std::string& marker) {
  DIR* d = ::opendir("/proc");
  pid_t found = 0;
  for (dirent* e; d && (e = ::readdir(d)) != nullptr && !found;) {
    const std::string name = e->d_name;
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string cmdline = read_file(fs::path("/proc") / name / "cmdline");
    const std::string env = read_file(fs::path("/proc") / name / "environ");
    if (cmdline.find(marker) != std::string::npos && cmdline.find("mpirun") == std::string::npos &&
        cmdline.find("mpiexec") == std::string::npos &&
        env.find(std::string("OMPI_COMM_WORLD_RANK=") + std::to_string(rank) + '\0') != std::string::npos)
      found = static_cast<pid_t>(std::stol(name));
  }
  if (d) ::closedir(d);
  return found;
}

size_t lines(const std::string& s) { return static_cast<size_t>(std::count(s.begin(), s.end(), '\n')); }
#endif

/// The threaded reference run of the test grid (2 threads).
std::string threaded_samples(const fs::path& d) {
  const CliRun r = vff::test::run_cli("roa sweep " + kPaper + kAxes + " --threads 2 --out " + (d / "thr").string(), d, "_thr");
  REQUIRE(r.status == 0);
  return read_file(d / "thr" / "samples.csv");
}

}  // namespace

#ifdef VFF_MPIEXEC

TEST_CASE("mpirun -n 3: samples.csv byte-identical to the threaded run, one writer, every rank exits 0", "[cluster][mpi]") {
  const fs::path d = fresh("identical");
  const std::string ref = threaded_samples(d);
  REQUIRE(lines(ref) == 232);
  const CliRun r = mpirun(3, "roa sweep " + kPaper + kAxes + " --threads 1 --out " + (d / "mpi").string(), d);
  INFO(r.err);
  REQUIRE(r.status == 0);
  CHECK(read_file(d / "mpi" / "samples.csv") == ref);
  CHECK(r.out.find("on 3 MPI ranks") != std::string::npos);
  // Rank 0 wrote the one report; the other ranks printed nothing (one "sweep completed" line).
  CHECK(vff::test::count(r.out, "sweep completed") == 1);
  CHECK(r.err.empty());
  CHECK(fs::exists(d / "mpi" / "roa.json"));
  // Every rank computed: the timing file's thread column is rank × 1000 + thread.
  const std::string timing = read_file(d / "mpi" / "samples_timing.csv");
  CHECK(timing.find(",1000\n") != std::string::npos);
  CHECK(timing.find(",2000\n") != std::string::npos);
  // And two threads in each of two ranks agree as well.
  const CliRun r2 = mpirun(2, "roa sweep " + kPaper + kAxes + " --threads 2 --out " + (d / "mpi2").string(), d, "2");
  REQUIRE(r2.status == 0);
  CHECK(read_file(d / "mpi2" / "samples.csv") == ref);
}

TEST_CASE("mpirun: a rank killed mid-run, then the same command resumes and loses nothing", "[cluster][mpi][resume]") {
  const fs::path d = fresh("killed");
  const std::string ref = threaded_samples(d);
  const fs::path out = d / "killed_run";
  const std::string args = "roa sweep " + kPaper + kAxes + " --threads 1 --out " + out.string();
  std::atomic<int> status{-2};
  std::thread job([&] { status = mpirun(3, args, d, "_1").status; });
  // Kill rank 1 by its own PID once rank 0 has written some rows.
  pid_t victim = 0;
  for (int i = 0; i < 3000 && status == -2; ++i) {
    if (lines(read_file(out / "samples.csv")) > 30 && (victim = rank_pid(1, out.string())) != 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  REQUIRE(victim != 0);
  ::kill(victim, SIGKILL);
  job.join();
  CHECK(status != 0);  // mpirun reports the killed rank
  const size_t kept = lines(read_file(out / "samples.csv"));
  CHECK(kept < lines(ref));  // killed before the end
  const CliRun again = mpirun(3, args, d, "_2");
  INFO(again.err);
  REQUIRE(again.status == 0);
  CHECK(again.out.find(" resumed, ") != std::string::npos);
  CHECK(again.out.find(", 0 resumed, ") == std::string::npos);
  CHECK(read_file(out / "samples.csv") == ref);
}

TEST_CASE("mpirun: ranks of another sweep or a failed start get no work, and rank 0 says so", "[cluster][mpi]") {
  const fs::path d = fresh("foreign");
  const std::string ref = threaded_samples(d);
  const fs::path out = d / "mpmd";
  // MPMD: rank 1 sweeps another (valid) scenario, rank 2 a file that does not exist.
  const std::string other = std::string(VFF_SOURCE_DIR) + "/models/paper_text_estimate.yaml";
  const std::string a = " roa sweep " + kPaper + kAxes + " --threads 1 --out " + out.string();
  const std::string b = " roa sweep " + other + kAxes + " --threads 1 --out " + out.string();
  const std::string c = " roa sweep " + (d / "missing.yaml").string() + kAxes + " --out " + out.string();
  const std::string cmd = std::string(VFF_MPIEXEC) + " --allow-run-as-root --oversubscribe -n 1 " + VFF_CLI + a + " : -n 1 " +
                          VFF_CLI + b + " : -n 1 " + VFF_CLI + c + " > " + (d / "out.txt").string() + " 2> " +
                          (d / "err.txt").string();
  const int rc = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(rc));
  CHECK(WEXITSTATUS(rc) == 0);
  const std::string log = read_file(d / "out.txt");
  CHECK(log.find("left the sweep: rank 1: runs another sweep") != std::string::npos);
  CHECK(log.find("left the sweep: rank 2: ") != std::string::npos);
  CHECK(log.find("missing.yaml") != std::string::npos);
  CHECK(read_file(out / "samples.csv") == ref);  // rank 0 alone: none of rank 1's rows
}

TEST_CASE("mpirun: the other commands refuse more than one rank, once, with exit 2 from every rank", "[cluster][mpi]") {
  const fs::path d = fresh("refuse");
  const CliRun r = mpirun(2, "simulate " + kPaper + " --out " + (d / "sim").string(), d);
  CHECK(r.status == 2);
  CHECK(vff::test::count(r.err, "vff simulate: runs on one process") == 1);
  CHECK(r.err.find("only `vff roa sweep` and `vff margins` run across MPI ranks") != std::string::npos);
  CHECK_FALSE(fs::exists(d / "sim" / "run.json"));
  // Bad input under mpirun: one line from rank 0, exit 2, no hang.
  const CliRun bad = mpirun(2, "roa sweep " + kPaper + " --axis theta_xx:0:1:3 --axis p_ee_norm:0:1:2 --out " + (d / "b").string(), d, "b");
  CHECK(bad.status == 2);
  CHECK(vff::test::count(bad.err, "--axis") == 1);
}

TEST_CASE("mpirun -n 2 vff margins: the same margins as the threaded run, written once", "[cluster][mpi][margins]") {
  const fs::path d = fresh("margins");
  const std::string args = "margins " + kPaper + " --param contact.restitution --param simulation.t_end --range 3:0.1 "
                           "--criterion contact --scan 4 --bisections 3 --out ";
  const CliRun thr = vff::test::run_cli(args + (d / "thr").string() + " --threads 2", d, "_thr");
  REQUIRE(thr.status == 0);
  const CliRun mpi = mpirun(2, args + (d / "mpi").string() + " --threads 1 --progress on", d, "_mpi");
  INFO(mpi.err);
  REQUIRE(mpi.status == 0);
  CHECK(vff::test::count(mpi.out, "wrote ") == 1);
  // Progress from rank 0 only: each bracket line once.
  CHECK(vff::test::count(mpi.err, "vff margins: scan: 4 values of each of 2 parameters") == 1);
  CHECK(vff::test::count(mpi.err, "vff margins: bisection 3/3: ") == 1);
  // Byte for byte but the timing record (wall time, threads).
  const auto untimed = [](std::string j) {
    const auto at = j.find("\"timing\"");
    return at == std::string::npos ? j : j.substr(0, at);
  };
  const std::string a = read_file(d / "thr" / "margins.json"), b = read_file(d / "mpi" / "margins.json");
  REQUIRE(a.find("\"timing\"") != std::string::npos);
  CHECK(untimed(a) == untimed(b));
  CHECK(a.find("bracketed") != std::string::npos);
}

#else

TEST_CASE("mpirun tests", "[cluster][mpi]") { vff::test::skip("vff was built without MPI (VFF_WITH_MPI=OFF or no OpenMPI)"); }

#endif

TEST_CASE("roa sweep --shard auto: I and N from the Slurm job array, and shards merged equal the threaded run", "[cluster][slurm]") {
  const fs::path d = fresh("slurm");
  const std::string ref = threaded_samples(d);
  // An array --array=4-10:3 has tasks 4, 7, 10: task 7 is shard 1/3.
  std::string shards;
  for (int task : {4, 7, 10}) {
    std::string env = "SLURM_ARRAY_TASK_ID=";
    env += std::to_string(task);
    env += " SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_MIN=4 SLURM_ARRAY_TASK_STEP=3 ";
    const fs::path o = d / ("task" + std::to_string(task));
    const std::string cmd = env + VFF_CLI + " roa sweep " + kPaper + kAxes + " --threads 2 --shard auto --out " + o.string() +
                            " > " + (d / "s.txt").string() + " 2>&1";
    REQUIRE(std::system(cmd.c_str()) == 0);
    std::string shard = "\"shard\": \"";
    shard += std::to_string((task - 4) / 3);
    shard += "/3\"";
    CHECK(read_file(o / "samples_origin.json").find(shard) != std::string::npos);
    shards += ' ';
    shards += (o / "samples.csv").string();
  }
  const CliRun m = vff::test::run_cli("roa merge " + kPaper + kGrid + " --out " + (d / "merged").string() + shards, d, "_m");
  INFO(m.err);
  REQUIRE(m.status == 0);
  CHECK(read_file(d / "merged" / "samples.csv") == ref);
  // The same shard twice (overlap) and a missing one are refused by the merge.
  const CliRun twice = vff::test::run_cli("roa merge " + kPaper + kGrid + " --out " + (d / "m2").string() + " " +
                                              (d / "task4" / "samples.csv").string() + " " + (d / "task4" / "samples.csv").string() +
                                              " " + (d / "task7" / "samples.csv").string(),
                                          d, "_m2");
  CHECK(twice.status == 2);
  CHECK(twice.err.find("both shard 0/3") != std::string::npos);

  // Outside a job array, or a task the array does not have: one line, exit 2.
  const int rc0 = std::system(("env -u SLURM_ARRAY_TASK_ID -u SLURM_ARRAY_TASK_COUNT " + std::string(VFF_CLI) + " roa sweep " +
                               kPaper + kAxes + " --shard auto --out " + (d / "x").string() + " > /dev/null 2> " +
                               (d / "x.txt").string())
                                  .c_str());
  CHECK(WEXITSTATUS(rc0) == 2);
  CHECK(read_file(d / "x.txt") == "--shard auto: SLURM_ARRAY_TASK_ID is not set (not a task of a Slurm job array: sbatch --array=0-N; or give "
                    "--shard I/N)\n");
  const std::string gap = "SLURM_ARRAY_TASK_ID=5 SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_MIN=4 SLURM_ARRAY_TASK_STEP=3 ";
  const int rc = std::system((gap + VFF_CLI + " roa sweep " + kPaper + kAxes + " --shard auto --out " + (d / "y").string() +
                              " > " + (d / "y.txt").string() + " 2>&1")
                                 .c_str());
  CHECK(WEXITSTATUS(rc) == 2);
  CHECK(read_file(d / "y.txt").find("--shard auto: task 5 is not one of the 3 tasks 4, 7, ") == 0);
}
