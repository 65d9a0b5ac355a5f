// The program under mpirun (docs/mpi.md): views and one image's tiles across 2 and 3
// ranks, bit for bit the single-process images at the same seed; a rank killed mid-run
// ends the job with the rank and its stage named and no half-written file; --resume
// renders the rest. Built when the binary is (RADRAY_MPI with MPI found).
#ifdef RADRAY_MPIEXEC
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <thread>

#include "cli_runner.h"
#include "radray/image.h"

namespace fs = std::filesystem;

namespace {

using radray::test::CliRun;
using radray::test::freshDir;
using radray::test::runCli;

std::string data(const std::string& f) { return std::string(RADRAY_SOURCE_DIR) + "/tests/data/cli/" + f; }

/// mpirun's flags for N ranks on this one machine (as root it needs to be told).
std::string mpirunPrefix(int ranks) {
  std::string s = std::string(RADRAY_MPIEXEC) + " --oversubscribe -np " + std::to_string(ranks) + " ";
  if (geteuid() == 0) s += "--allow-run-as-root ";
  return s;
}

/// `mpirun -np N radray ARGS`, waited for.
CliRun runMpi(int ranks, const std::string& args) {
  return radray::test::runCommand(mpirunPrefix(ranks) + RADRAY_CLI + " " + args);
}

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

/// Pixels (every channel) equal bit for bit.
void expectSamePixels(const fs::path& a, const fs::path& b) {
  const radray::Image x = radray::readImage(a.string()), y = radray::readImage(b.string());
  ASSERT_EQ(x.width(), y.width()) << a << " " << b;
  ASSERT_EQ(x.height(), y.height());
  ASSERT_EQ(x.channels(), y.channels());
  EXPECT_EQ(0, std::memcmp(x.data().data(), y.data().data(), x.data().size() * sizeof(float)))
      << a << " and " << b << " differ";
}

/// Files in `d` whose names start with '.' (an atomic write's temporaries).
int hiddenFiles(const fs::path& d) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(d)) n += e.path().filename().string()[0] == '.';
  return n;
}

/// Files in `d` whose names start with `prefix`.
int viewFiles(const fs::path& d, const std::string& prefix) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(d)) n += e.path().filename().string().rfind(prefix, 0) == 0;
  return n;
}

/// The views file of these tests: `count` cameras along a path through the room.
fs::path writeViews(const fs::path& d, int count) {
  const fs::path p = d / "views.json";
  std::ofstream(p) << R"({"path": {"eyes": [[-1, 1.2, 2.5], [0, 1.0, 2.6], [1, 0.8, 2.5]],
                        "target": [0, 0.8, 0], "up": [0, 1, 0], "count": )"
                   << count << "}}\n";
  return p;
}

/// The job's stats (--stats, written by rank 0): the seconds each rank spent in set-up
/// stage `stage` (the series "mpi.seconds_by_rank.<stage>", 0 where a rank did not run
/// it), or an empty list when no rank ran it.
std::vector<double> secondsByRank(const fs::path& stats, const std::string& stage) {
  std::ifstream in(stats);
  const nlohmann::json j = nlohmann::json::parse(in);
  const auto& series = j.at("series");
  const std::string name = "mpi.seconds_by_rank." + stage;
  return series.contains(name) ? series.at(name).get<std::vector<double>>() : std::vector<double>{};
}

/// Rank 0 alone ran `stage` (e.g. "vertex gather"), every other rank `elsewhere` (e.g.
/// "receive vertex gather") instead, on a job of `ranks` ranks.
void expectOnRankZeroOnly(const fs::path& stats, int ranks, const std::string& stage,
                          const std::string& elsewhere) {
  const std::vector<double> here = secondsByRank(stats, stage), there = secondsByRank(stats, elsewhere);
  ASSERT_EQ(here.size(), static_cast<size_t>(ranks)) << stage;
  ASSERT_EQ(there.size(), static_cast<size_t>(ranks)) << elsewhere;
  EXPECT_GT(here[0], 0.0) << stage << " on rank 0";
  EXPECT_EQ(there[0], 0.0) << elsewhere << " on rank 0";
  for (int r = 1; r < ranks; ++r) {
    EXPECT_EQ(here[static_cast<size_t>(r)], 0.0) << stage << " on rank " << r;
    EXPECT_GT(there[static_cast<size_t>(r)], 0.0) << elsewhere << " on rank " << r;
  }
}

// Small and quick: the room at 200 elements with a light vertex gather (which rank 0
// alone runs, and broadcasts in its file format with the solution).
const std::string kRoom = data("room.json") + " --elements 200 --vertex-gather 32 --seed 7 --threads 1";

TEST(Mpi, TilesOfOneImageOnTwoAndThreeRanksAreTheSingleProcessImage) {
  const fs::path d = freshDir("mpi_tiles");
  // 70 x 50 in tiles of 16 (and 24): partial tiles at the right and bottom edges;
  // adaptive sampling on (the default), whose second pass reads the tiles' neighbours.
  const std::string args = kRoom + " --width 70 --height 50 --spp 4";
  const CliRun one = runCli("render " + args + " -q -o " + (d / "one.exr").string());
  ASSERT_EQ(one.exitCode, 0) << one.out;
  const CliRun two = runMpi(2, "render " + args + " --mpi-tile 16 --stats " + (d / "two.json").string() +
                                   " -o " + (d / "two.exr").string());
  ASSERT_EQ(two.exitCode, 0) << two.out;
  const CliRun three = runMpi(3, "render " + args + " --mpi-tile 24 -o " + (d / "three.exr").string());
  ASSERT_EQ(three.exitCode, 0) << three.out;
  expectSamePixels(d / "one.exr", d / "two.exr");
  expectSamePixels(d / "one.exr", d / "three.exr");
  // One solve, broadcast; rank 0 alone reports: the tiles' progress once, one summary.
  EXPECT_NE(two.out.find("tiles                  20\n"), std::string::npos) << two.out;     // 5 x 4
  EXPECT_NE(three.out.find("tiles                  9\n"), std::string::npos) << three.out;  // 3 x 3
  EXPECT_NE(three.out.find("mpi.ranks              3\n"), std::string::npos) << three.out;
  EXPECT_EQ(count(three.out, "render tiles: 0%"), 1u) << three.out;
  EXPECT_EQ(count(three.out, "\n  radiosity    "), 1u) << three.out;
  EXPECT_EQ(count(three.out, "radray: hybrid 70x50"), 1u) << three.out;
  // One vertex gather, on rank 0; rank 1 took its bytes (and solved nothing).
  expectOnRankZeroOnly(d / "two.json", 2, "vertex gather", "receive vertex gather");
  expectOnRankZeroOnly(d / "two.json", 2, "radiosity", "receive solution");
  fs::remove(d / "two.json");
  EXPECT_EQ(hiddenFiles(d), 0);
}

TEST(Mpi, ViewsOnTwoAndThreeRanksAreTheSingleProcessViews) {
  const fs::path d = freshDir("mpi_views");
  const fs::path views = writeViews(d, 7);
  const std::string args = kRoom + " --width 40 --height 30 --views " + views.string();
  ASSERT_EQ(runCli("render " + args + " -q -o " + (d / "one_{i}.exr").string()).exitCode, 0);
  const CliRun two = runMpi(2, "render " + args + " -o " + (d / "two_{i}.exr").string());
  ASSERT_EQ(two.exitCode, 0) << two.out;
  const CliRun three = runMpi(3, "render " + args + " --stats " + (d / "three.json").string() + " -o " +
                                     (d / "three_{i}.exr").string());
  ASSERT_EQ(three.exitCode, 0) << three.out;
  // The vertex gather ran once, on rank 0: the job's stats have it there only, ranks 1
  // and 2 received it; and its rays are counted once.
  expectOnRankZeroOnly(d / "three.json", 3, "vertex gather", "receive vertex gather");
  EXPECT_EQ(count(three.out, "\n  vertex gather    "), 1u) << three.out;
  EXPECT_NE(three.out.find("mpi.vertex_gather_bytes"), std::string::npos) << three.out;
  for (int i = 0; i < 7; ++i) {
    const std::string n = "_" + std::to_string(i) + ".exr";
    expectSamePixels(d / ("one" + n), d / ("two" + n));
    expectSamePixels(d / ("one" + n), d / ("three" + n));
    EXPECT_EQ(count(three.out, "  wrote " + (d / ("three" + n)).string() + "\n"), 1u) << three.out;
  }
  EXPECT_NE(three.out.find("views                  7\n"), std::string::npos) << three.out;
  // Every view went to some rank, each counted once.
  const std::regex perRank(R"(mpi\.rank_(\d)\.views +(\d+))");
  int total = 0;
  for (auto it = std::sregex_iterator(three.out.begin(), three.out.end(), perRank);
       it != std::sregex_iterator(); ++it)
    total += std::stoi((*it)[2]);
  EXPECT_EQ(total, 7) << three.out;
  EXPECT_EQ(count(three.out, "render views: 0%"), 1u) << three.out;
  EXPECT_EQ(hiddenFiles(d), 0);
}

TEST(Mpi, ASolutionFileIsReadByRankZeroAndBroadcast) {
  const fs::path d = freshDir("mpi_solution");
  const CliRun solve =
      runCli("solve " + data("room.json") + " --elements 200 --seed 7 -o " + (d / "room.sol").string());
  ASSERT_EQ(solve.exitCode, 0) << solve.out;
  const fs::path views = writeViews(d, 3);
  const std::string args = kRoom + " --width 24 --height 18 --solution " + (d / "room.sol").string() +
                           " --views " + views.string();
  ASSERT_EQ(runCli("render " + args + " -q -o " + (d / "one_{i}.exr").string()).exitCode, 0);
  const CliRun two = runMpi(2, "render " + args + " -o " + (d / "two_{i}.exr").string());
  ASSERT_EQ(two.exitCode, 0) << two.out;
  for (int i = 0; i < 3; ++i)
    expectSamePixels(d / ("one_" + std::to_string(i) + ".exr"), d / ("two_" + std::to_string(i) + ".exr"));
  EXPECT_EQ(count(two.out, "\n  load solution "), 1u) << two.out;
  EXPECT_EQ(two.out.find("\n  radiosity    "), std::string::npos) << "no solve when the solution is given\n"
                                                                  << two.out;
  // A solution for another scene: rank 0's error, once, and nothing written.
  const CliRun other = runMpi(2, "render " + data("lamp_plane.json") + " --solution " +
                                     (d / "room.sol").string() + " -o " + (d / "other.exr").string());
  EXPECT_NE(other.exitCode, 0);
  EXPECT_EQ(count(other.out, "was made for another scene"), 1u) << other.out;
  EXPECT_FALSE(fs::exists(d / "other.exr"));
}

TEST(Mpi, AVertexGatherFileIsReadByRankZeroAndBroadcast) {
  const fs::path d = freshDir("mpi_gather_file");
  const CliRun solve =
      runCli("solve " + data("room.json") + " --elements 200 --seed 7 --vertex-gather 32 -o " +
             (d / "room.sol").string() + " --vertex-gather-out " + (d / "room.vg").string());
  ASSERT_EQ(solve.exitCode, 0) << solve.out;
  const fs::path views = writeViews(d, 3);
  const std::string args = kRoom + " --width 24 --height 18 --solution " + (d / "room.sol").string() +
                           " --vertex-gather-file " + (d / "room.vg").string() + " --views " + views.string();
  ASSERT_EQ(runCli("render " + args + " -q -o " + (d / "one_{i}.exr").string()).exitCode, 0);
  const CliRun two = runMpi(
      2, "render " + args + " --stats " + (d / "two.json").string() + " -o " + (d / "two_{i}.exr").string());
  ASSERT_EQ(two.exitCode, 0) << two.out;
  for (int i = 0; i < 3; ++i)
    expectSamePixels(d / ("one_" + std::to_string(i) + ".exr"), d / ("two_" + std::to_string(i) + ".exr"));
  // Rank 0 read the file; rank 1 took its bytes; nobody gathered.
  expectOnRankZeroOnly(d / "two.json", 2, "load vertex gather", "receive vertex gather");
  EXPECT_TRUE(secondsByRank(d / "two.json", "vertex gather").empty());
  // A gather over another solution: rank 0's error, once, and nothing written.
  const CliRun other =
      runCli("solve " + data("room.json") + " --elements 120 --seed 7 --vertex-gather 32 -o " +
             (d / "other.sol").string() + " --vertex-gather-out " + (d / "other.vg").string());
  ASSERT_EQ(other.exitCode, 0) << other.out;
  const CliRun bad =
      runMpi(2, "render " + kRoom + " --solution " + (d / "room.sol").string() + " --vertex-gather-file " +
                    (d / "other.vg").string() + " -o " + (d / "bad.exr").string());
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_EQ(count(bad.out, "was gathered over another radiosity solution"), 1u) << bad.out;
  EXPECT_FALSE(fs::exists(d / "bad.exr"));
}

TEST(Mpi, OneRankIsTheSingleProcessRun) {
  const fs::path d = freshDir("mpi_one");
  const std::string args = kRoom + " --width 24 --height 18";
  const CliRun plain = runCli("render " + args + " -o " + (d / "plain.exr").string());
  const CliRun one = runMpi(1, "render " + args + " -o " + (d / "one.exr").string());
  ASSERT_EQ(plain.exitCode, 0) << plain.out;
  ASSERT_EQ(one.exitCode, 0) << one.out;
  expectSamePixels(d / "plain.exr", d / "one.exr");
  EXPECT_EQ(one.out.find("mpi."), std::string::npos) << "one rank takes the single-process path\n" << one.out;
  EXPECT_EQ(one.out.find("tiles "), std::string::npos) << one.out;
}

TEST(Mpi, RefusalsAreReportedOnceWithNothingWritten) {
  const fs::path d = freshDir("mpi_refuse");
  // A wall-clock budget cannot give one image from tiles that each stop at their own clock.
  const CliRun budget = runMpi(2, "render " + kRoom + " --time-budget 1 -o " + (d / "b.exr").string());
  EXPECT_NE(budget.exitCode, 0);
  EXPECT_EQ(count(budget.out, "radray: error: --time-budget cannot split one image across MPI ranks"), 1u)
      << budget.out;
  // A bad scene: rank 0's error, once, as one process words it.
  const CliRun bad = runMpi(3, "render " + data("no_such_scene.json") + " -o " + (d / "s.exr").string());
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_EQ(count(bad.out, "error: cannot read scene file"), 1u) << bad.out;
  // Commands other than render run as one process.
  const CliRun solve =
      runMpi(2, "solve " + data("room.json") + " --elements 200 -o " + (d / "s.sol").string());
  EXPECT_NE(solve.exitCode, 0);
  EXPECT_EQ(count(solve.out, "radray: error: under mpirun only `radray render` works across ranks"), 1u)
      << solve.out;
  EXPECT_TRUE(fs::is_empty(d));
}

TEST(Mpi, AnErrorAfterTheSolveNamesTheRankAndItsStage) {
  // The views cannot be written (their folder is a file): the first rank to find it says
  // which rank, doing what, and the job stops with nothing written.
  const fs::path d = freshDir("mpi_rank_error");
  std::ofstream(d / "blocker") << "a file, not a folder";
  const CliRun r = runMpi(2, "render " + kRoom + " --width 16 --height 12 --views " +
                                 writeViews(d, 4).string() + " -o " + (d / "blocker" / "v_{i}.exr").string());
  EXPECT_NE(r.exitCode, 0);
  EXPECT_TRUE(std::regex_search(
      r.out, std::regex(R"(radray: rank [01] of 2 failed while rendering view \d: cannot write image)")))
      << r.out;
  EXPECT_EQ(viewFiles(d, "v_"), 0);
}

/// The pid of rank `rank` among mpirun's children (one machine: mpirun starts them).
pid_t rankPid(pid_t mpirun, int rank) {
  const std::string want = "OMPI_COMM_WORLD_RANK=" + std::to_string(rank);
  for (const auto& task : fs::directory_iterator("/proc/" + std::to_string(mpirun) + "/task")) {
    std::ifstream children(task.path() / "children");
    for (pid_t child; children >> child;) {
      std::ifstream env("/proc/" + std::to_string(child) + "/environ", std::ios::binary);
      const std::string e((std::istreambuf_iterator<char>(env)), std::istreambuf_iterator<char>());
      for (size_t at = 0; at < e.size(); at = e.find('\0', at) + 1) {
        if (e.compare(at, want.size() + 1, want + '\0') == 0) return child;
        if (e.find('\0', at) == std::string::npos) break;
      }
    }
  }
  return -1;
}

TEST(Mpi, AKilledRankEndsTheJobNamingItsStageAndResumeFinishesTheRest) {
  const fs::path d = freshDir("mpi_kill");
  const int kViews = 8;
  const fs::path views = writeViews(d, kViews);
  const std::string args = kRoom + " --width 80 --height 80 --spp 24 --views " + views.string();
  const CliRun ref = runCli("render " + args + " -q -o " + (d / "ref_{i}.exr").string());
  ASSERT_EQ(ref.exitCode, 0) << ref.out;

  // Three ranks; once the first view is written, rank 1 is killed mid-view.
  const fs::path log = d / "killed.log";
  const std::string cmd = mpirunPrefix(3) + RADRAY_CLI + " render " + args + " -q -o " +
                          (d / "v_{i}.exr").string() + " > " + log.string() + " 2>&1";
  const pid_t shell = fork();
  ASSERT_GE(shell, 0);
  if (shell == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  pid_t victim = -1;
  for (int t = 0; t < 3000 && victim < 0; ++t) {  // up to 30 s
    if (viewFiles(d, "v_") > 0)
      victim = rankPid(shell, 1);
    else
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_GT(victim, 0) << "no view was written, or rank 1 was not found";
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(shell, &status, 0), shell);
  std::ifstream in(log);
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << out;
  // mpirun names the rank; rank 0's record names what it was doing.
  EXPECT_NE(out.find("process rank 1"), std::string::npos) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex(R"(\n  rank 1: rendering view \d\n)"))) << out;
  EXPECT_NE(out.find("`--resume` renders only the views not written yet"), std::string::npos) << out;
  const int written = viewFiles(d, "v_");
  EXPECT_GE(written, 1);
  EXPECT_LT(written, kViews) << "the job ended before the rest was rendered";
  // What exists under a final name is whole: the single-process view bit for bit.
  for (int i = 0; i < kViews; ++i) {
    const fs::path v = d / ("v_" + std::to_string(i) + ".exr");
    if (fs::exists(v)) expectSamePixels(d / ("ref_" + std::to_string(i) + ".exr"), v);
  }

  // --resume on two ranks renders only the rest, and clears a killed write's temporary.
  const CliRun resumed = runMpi(2, "render " + args + " --resume -o " + (d / "v_{i}.exr").string());
  ASSERT_EQ(resumed.exitCode, 0) << resumed.out;
  EXPECT_NE(resumed.out.find("  skipped " + std::to_string(written) + " view(s) already written (--resume)"),
            std::string::npos)
      << resumed.out;
  EXPECT_NE(resumed.out.find("views                  " + std::to_string(kViews - written) + "\n"),
            std::string::npos)
      << resumed.out;
  for (int i = 0; i < kViews; ++i)
    expectSamePixels(d / ("ref_" + std::to_string(i) + ".exr"), d / ("v_" + std::to_string(i) + ".exr"));
  EXPECT_EQ(hiddenFiles(d), 0);
}

}  // namespace
#endif
