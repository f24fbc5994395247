// `freefloat campaign` end to end on a small campaign (tests/data/campaign/small.yaml: 3 s of the
// paper run, both modes, a dispersed plant, sensor noise, bus jitter, a fault per run): shards
// give the same rows as one shard, a killed shard resumes with nothing lost or repeated, a rerun
// equals its row exactly, bad input is refused by name, the report and the Slurm scripts are
// written.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "../support/run_program.hpp"

namespace {

namespace fs = std::filesystem;

using Outcome = ff::test::ProgramOutcome;

Outcome freefloat(const std::string& args) { return ff::test::run_program(std::string(FF_FREEFLOAT_EXE) + " " + args); }

std::string source(const std::string& rel) { return std::string(FF_SOURCE_DIR) + "/" + rel; }

std::vector<std::string> lines(const fs::path& p) {
  std::ifstream f(p);
  std::vector<std::string> out;
  for (std::string l; std::getline(f, l);) out.push_back(l);
  return out;
}

// results.csv's rows (without the header), sorted.
std::vector<std::string> sorted_rows(const fs::path& dir) {
  std::vector<std::string> rows = lines(dir / "results.csv");
  if (!rows.empty()) rows.erase(rows.begin());
  std::sort(rows.begin(), rows.end());
  return rows;
}

class Campaign : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("ff_campaign_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string plan(const std::string& name, int runs, int seed = 7) {
    const std::string dir = (root_ / name).string();
    const Outcome o = freefloat("campaign plan " + source("tests/data/campaign/small.yaml") + " --runs " +
                                std::to_string(runs) + " --seed " + std::to_string(seed) + " --out " + dir);
    EXPECT_EQ(o.exit_code, 0) << o.output;
    return dir;
  }
  fs::path root_;
};

TEST_F(Campaign, ShardsGiveTheRowsOfOneShard) {
  const std::string one = plan("one", 10), two = plan("two", 10);
  EXPECT_EQ(lines(fs::path(one) / "runs.csv"), lines(fs::path(two) / "runs.csv"));  // same seed, same draws
  Outcome o = freefloat("campaign run " + one + " --jobs 2");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("20 runs, 0 done before, 20 run now"), std::string::npos) << o.output;
  for (const char* shard : {"1/3", "0/3", "2/3"}) {
    o = freefloat("campaign run " + two + " --shard " + shard + " --jobs 1");
    ASSERT_EQ(o.exit_code, 0) << o.output;
  }
  const std::vector<std::string> rows = sorted_rows(one);
  ASSERT_EQ(rows.size(), 20u);
  EXPECT_EQ(rows, sorted_rows(two));
  std::set<std::string> keys;
  int ok = 0, faults_detected = 0;
  for (const std::string& r : rows) {
    keys.insert(r.substr(0, r.find(',', r.find(',') + 1)));
    ok += r.find(",ok,") != std::string::npos ? 1 : 0;
    faults_detected += r.find("drive_fault,emcy,") != std::string::npos ? 1 : 0;
  }
  EXPECT_EQ(keys.size(), 20u);
  EXPECT_EQ(ok, 20);
  EXPECT_GT(faults_detected, 0);
  // Every timing row is there too, one per run.
  EXPECT_EQ(lines(fs::path(one) / "timing.csv").size(), 21u);
  // Running a finished shard again repeats nothing.
  o = freefloat("campaign run " + one + " --jobs 2");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("20 done before, 0 run now"), std::string::npos) << o.output;
  EXPECT_EQ(sorted_rows(one), rows);
}

TEST_F(Campaign, AKilledShardResumesWithNothingLostOrRepeated) {
  const std::string ref = plan("ref", 12), dir = plan("killed", 12);
  ASSERT_EQ(freefloat("campaign run " + ref + " --jobs 2").exit_code, 0);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl(FF_FREEFLOAT_EXE, FF_FREEFLOAT_EXE, "campaign", "run", dir.c_str(), "--jobs", "2", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Kill the shard (the parent and its workers) once some rows are in.
  const auto t0 = std::chrono::steady_clock::now();
  while (lines(fs::path(dir) / "results.csv").size() < 6 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // orphaned workers finish their row or not
  const std::size_t before = lines(fs::path(dir) / "results.csv").size() - 1;
  ASSERT_GE(before, 5u);
  ASSERT_LT(before, 24u) << "the shard finished before it was killed: nothing tested";
  const Outcome o = freefloat("campaign run " + dir + " --jobs 2");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find(std::to_string(before) + " done before, " + std::to_string(24 - before) + " run now"),
            std::string::npos)
      << o.output;
  EXPECT_EQ(sorted_rows(dir), sorted_rows(ref));
}

TEST_F(Campaign, AStoppedShardSaysSoAndFinishesOnRestart) {
  const std::string dir = plan("stopped", 12);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl(FF_FREEFLOAT_EXE, FF_FREEFLOAT_EXE, "campaign", "run", dir.c_str(), "--jobs", "1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  while (lines(fs::path(dir) / "results.csv").size() < 3) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);  // interrupted: not a finished shard
  ASSERT_EQ(freefloat("campaign run " + dir + " --jobs 2").exit_code, 0);
  EXPECT_EQ(sorted_rows(dir).size(), 24u);
}

TEST_F(Campaign, ARunOverItsTimeoutLeavesATimeoutRowAndTheShardGoesOn) {
  const std::string dir = (root_ / "timeout").string();
  ASSERT_EQ(freefloat("campaign plan " + source("tests/data/campaign/long.yaml") + " --runs 3 --seed 1 --out " + dir).exit_code, 0);
  const Outcome o = freefloat("campaign run " + dir + " --jobs 2 --timeout 1");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("3 lost (crashed or timeout rows)"), std::string::npos) << o.output;
  const std::vector<std::string> rows = sorted_rows(dir);
  ASSERT_EQ(rows.size(), 3u);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].rfind(std::to_string(i) + ",torque,timeout,,1,", 0), 0u) << rows[i];
    EXPECT_NE(rows[i].find("Alarm clock"), std::string::npos) << rows[i];
  }
}

TEST_F(Campaign, ARerunEqualsItsRowAndWritesTheFullLog) {
  const std::string dir = plan("rerun", 6);
  ASSERT_EQ(freefloat("campaign run " + dir + " --jobs 2").exit_code, 0);
  const std::string out = (root_ / "rerun4").string();
  const Outcome o = freefloat("campaign rerun " + dir + " 4 --out " + out);
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("equals its rows"), std::string::npos) << o.output;
  const std::vector<std::string> again = lines(fs::path(out) / "result.csv");
  ASSERT_EQ(again.size(), 3u);
  for (std::size_t i = 1; i < again.size(); ++i) {
    const std::vector<std::string> rows = sorted_rows(dir);
    EXPECT_NE(std::find(rows.begin(), rows.end(), again[i]), rows.end()) << again[i];
  }
  for (const char* mode : {"torque", "velocity"}) {
    EXPECT_TRUE(fs::exists(fs::path(out) / mode / "log.csv")) << mode;
    EXPECT_TRUE(fs::exists(fs::path(out) / mode / "candump.log")) << mode;
  }
  // A changed row is found out, column by column.
  std::vector<std::string> all = lines(fs::path(dir) / "results.csv");
  std::ofstream f(fs::path(dir) / "results.csv");
  for (std::string& l : all) {
    if (l.rfind("4,torque,ok,torque,", 0) == 0) l.replace(l.find(",ok,torque,") + 11, 1, "7");
    f << l << "\n";
  }
  f.close();
  const Outcome d = freefloat("campaign rerun " + dir + " 4 --out " + out + " --force");
  EXPECT_EQ(d.exit_code, 1) << d.output;
  EXPECT_NE(d.output.find("exit_code: recorded 7"), std::string::npos) << d.output;
}

TEST_F(Campaign, BadInputIsRefusedByName) {
  const std::string dir = plan("bad", 4);
  Outcome o = freefloat("campaign run " + dir + " --shard 3/3");
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.output.find("--shard 3/3: must be i/k"), std::string::npos) << o.output;
  o = freefloat("campaign run " + (root_ / "nothing").string());
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.output.find("not a campaign directory"), std::string::npos) << o.output;
  o = freefloat("campaign plan " + source("tests/data/campaign/small.yaml") + " --runs 4 --seed 1 --out " + dir);
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.output.find("holds a planned campaign already"), std::string::npos) << o.output;
  o = freefloat("campaign rerun " + dir + " 99 --out " + (root_ / "x").string());
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.output.find("has runs 0..3, not 99"), std::string::npos) << o.output;
}

TEST_F(Campaign, TheReportChecksEveryRunAndTheSlurmScriptsNameTheShards) {
  const std::string dir = plan("report", 8);
  ASSERT_EQ(freefloat("campaign run " + dir + " --jobs 2").exit_code, 0);
  const Outcome o = freefloat("campaign report " + dir);
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const std::vector<std::string> report = lines(fs::path(dir) / "report.csv");
  ASSERT_EQ(report.size(), 17u);
  // A run with the drive fault ends disabled as its kind requires: it passes.
  const std::vector<std::string> rows = sorted_rows(dir);
  for (const std::string& r : rows) {
    if (r.find(",drive_fault,") == std::string::npos) continue;
    const std::string key = r.substr(0, r.find(',', r.find(',') + 1)) + ",pass";
    EXPECT_NE(std::find_if(report.begin(), report.end(), [&](const std::string& l) { return l.rfind(key, 0) == 0; }),
              report.end())
        << r;
  }
  std::ifstream md(fs::path(dir) / "report.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("## Percentiles"), std::string::npos);
  EXPECT_NE(text.find("## Velocity input against torque input, run by run"), std::string::npos);
  EXPECT_NE(text.find("## Fault kinds"), std::string::npos);
  EXPECT_TRUE(fs::exists(fs::path(dir) / "figures" / "histograms.png"));
  EXPECT_EQ(text.find(dir), std::string::npos) << "report.md names its directory: it would differ between copies";
  const Outcome s = freefloat("campaign slurm " + dir + " --shards 4 --partition ff --jobs 2");
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const std::vector<std::string> array = lines(fs::path(dir) / "slurm" / "array.sbatch");
  std::string all;
  for (const std::string& l : array) all += l + "\n";
  EXPECT_NE(all.find("#SBATCH --array=0-3"), std::string::npos) << all;
  EXPECT_NE(all.find("#SBATCH --partition=ff"), std::string::npos) << all;
  EXPECT_NE(all.find("#SBATCH --cpus-per-task=2"), std::string::npos) << all;
  EXPECT_NE(all.find("--shard \"${SLURM_ARRAY_TASK_ID}/4\" --jobs 2"), std::string::npos) << all;
  EXPECT_TRUE(fs::exists(fs::path(dir) / "slurm" / "report.sbatch"));
}

}  // namespace
