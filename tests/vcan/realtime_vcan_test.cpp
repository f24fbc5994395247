// `freefloat-fw --realtime` over vcan0 against freefloat-sim, briefly (1 s of the paper scenario):
// the firmware runs on the hal::rt runtime (SYNC at absolute 1 ms deadlines), the run completes
// with the expected number of frames, and both summaries are written: the firmware's timing
// summary.json (policy, cycles, slips and their causes, wake-up latency) and the simulator's
// run summary.json. If SCHED_FIFO is refused (as it may be inside user-mode Linux), the named
// warning is printed and recorded and the run goes on: whichever path runs is asserted. Nothing
// about the timing is asserted.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "vcan_support.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

using ff::vcan_test::slurp;

// A JSON file's object; null (and a test failure) if it is not one.
nlohmann::json parse_object(const std::string& text, const fs::path& path) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) {
    ADD_FAILURE() << path << " is not a JSON object:\n" << text;
    return nullptr;
  }
  return j;
}

// The integer value of a top-level key; -1 if absent (or not an integer).
long long json_int(const nlohmann::json& j, const std::string& key) {
  return j.is_object() && j.contains(key) && j[key].is_number_integer() ? j[key].get<long long>() : -1;
}

struct Sim {
  pid_t pid = -1;
  int out_fd = -1;  // its stdout and stderr
};

// Starts freefloat-sim on vcan0 and waits until it listens.
bool start_sim(const std::string& mode, const fs::path& out, Sim& sim, std::string& error) {
  int ready[2], output[2];
  if (pipe(ready) != 0 || pipe(output) != 0) {
    error = "pipe failed";
    return false;
  }
  const std::string scenario = std::string(FF_SOURCE_DIR) + "/sim/scenarios/paper.yaml";
  const pid_t pid = fork();
  if (pid == 0) {
    close(ready[0]);
    close(output[0]);
    dup2(output[1], 1);
    dup2(output[1], 2);
    const std::string fd = std::to_string(ready[1]);
    // The simulator stands in for hardware drives, which the firmware never starves: SCHED_FIFO 90,
    // above the firmware's 80, when allowed. Inside user-mode Linux (one slow CPU, a simulator
    // step of ~2 ms there) it would otherwise fall behind the 1 kHz SYNCs, its socket queue would
    // overflow and drop frames (the NMT stop among them).
    sched_param p{};
    p.sched_priority = 90;
    sched_setscheduler(0, SCHED_FIFO, &p);
    execl(FF_SIM_EXE, "freefloat-sim", scenario.c_str(), "--mode", mode.c_str(), "--bus", "vcan0", "--out",
          out.c_str(), "--timeout", "30", "--ready-fd", fd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  close(ready[1]);
  close(output[1]);
  sim.pid = pid;
  sim.out_fd = output[0];
  char buf[16] = {};
  pollfd p{ready[0], POLLIN, 0};
  const bool up = poll(&p, 1, 30'000) == 1 && read(ready[0], buf, sizeof buf) > 0;
  close(ready[0]);
  if (!up) {
    kill(pid, SIGTERM);
    error = "freefloat-sim did not come up on vcan0";
    return false;
  }
  return true;
}

int finish_sim(Sim& sim, std::string& output) {
  int status = 0;
  waitpid(sim.pid, &status, 0);
  char buf[512];
  ssize_t n = 0;
  while ((n = read(sim.out_fd, buf, sizeof buf)) > 0) output.append(buf, static_cast<std::size_t>(n));
  close(sim.out_fd);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int run_fw(const std::string& args, std::string& output) {
  return ff::vcan_test::run_program(FF_FW_EXE, args, output);
}

void realtime_run(const std::string& mode) {
  const fs::path out = fs::path(FF_VCAN_OUTPUT) / ("realtime_" + mode);
  fs::remove_all(out);
  fs::create_directories(out);
  Sim sim;
  std::string error;
  ASSERT_TRUE(start_sim(mode, out / "sim", sim, error)) << error;
  std::string fw_out, sim_out;
  const std::string scenario = std::string(FF_SOURCE_DIR) + "/sim/scenarios/paper.yaml";
  const int fw_code = run_fw(scenario + " --mode " + mode + " --bus vcan0 --realtime --priority 80 --duration 1 " +
                                 "--timeout 30 --out " + (out / "fw").string(),
                             fw_out);
  // Exit 3: the run went to its end, but its fault protection stopped the arm (the NMT stop still
  // ends the simulator).
  const bool ended = fw_code == 0 || fw_code == 3;
  if (!ended) kill(sim.pid, SIGTERM);
  const int sim_code = finish_sim(sim, sim_out);
  std::printf("freefloat-fw:\n%sfreefloat-sim:\n%s", fw_out.c_str(), sim_out.c_str());
  ASSERT_TRUE(ended) << "exit " << fw_code << "\n" << fw_out;
  ASSERT_EQ(sim_code, 0) << sim_out;
  // Under user-mode Linux the 1 ms deadlines are not kept (the guest's timer is a host process's):
  // the loop may slip and the fault protection then ends the run in safe hold or disabled. That is
  // the only stop this run may make: the first fault must be a timing one, and the run says so.
  if (fw_code == 3) {
    const std::size_t at = fw_out.find("first fault ");
    ASSERT_NE(at, std::string::npos) << fw_out;
    const std::string fault = fw_out.substr(at + 12, fw_out.find(' ', at + 12) - (at + 12));
    EXPECT_TRUE(fault == "slip_run" || fault == "tpdo_missing" || fault == "nav_missing") << fault << "\n" << fw_out;
    std::printf("the real-time run ended in protection, first fault %s (deadlines under user-mode Linux)\n",
                fault.c_str());
  }

  // The run: 1 s of 1 ms frames, in real time.
  EXPECT_NE(fw_out.find("freefloat-fw: 1000 cycles on vcan0 (real time)"), std::string::npos) << fw_out;

  // The firmware's timing summary.
  const std::string fw_text = slurp(out / "fw/summary.json");
  ASSERT_FALSE(fw_text.empty()) << "no " << (out / "fw/summary.json");
  const nlohmann::json fw_json = parse_object(fw_text, out / "fw/summary.json");
  ASSERT_TRUE(fw_json.is_object());
  EXPECT_EQ(json_int(fw_json, "frames"), 1000);
  EXPECT_EQ(json_int(fw_json, "period_ns"), 1'000'000);
  const long long cycles = json_int(fw_json, "cycles");
  EXPECT_GT(cycles, 1000);  // warm-up cycles at rest come first (until the SYNC counter wraps)
  EXPECT_LT(cycles, 1000 + 10 * 10 + 2);
  EXPECT_EQ(json_int(fw_json, "slips"), json_int(fw_json, "slips_own_compute") + json_int(fw_json, "slips_latency"));
  EXPECT_EQ(fw_json.value("status", ""), "stopped") << fw_text;  // the body ended the run
  ASSERT_TRUE(fw_json.contains("metrics_ns") && fw_json["metrics_ns"].contains("wake_latency")) << fw_text;
  EXPECT_EQ(json_int(fw_json["metrics_ns"]["wake_latency"], "count"), cycles);  // one wake-up latency per cycle
  // SCHED_FIFO obtained, or refused with the named warning (printed and recorded) and the run went on.
  const bool fifo = fw_json.value("sched_fifo", false);
  const std::vector<std::string> warnings = fw_json.value("warnings", std::vector<std::string>{});
  const bool refusal_recorded = std::any_of(warnings.begin(), warnings.end(), [](const std::string& w) {
    return w.find("SCHED_FIFO priority 80 refused (") != std::string::npos;
  });
  if (fifo) {
    EXPECT_EQ(fw_json.value("policy", ""), "SCHED_FIFO priority 80") << fw_text;
    EXPECT_EQ(fw_out.find("SCHED_FIFO priority 80 refused"), std::string::npos) << fw_out;
    std::printf("SCHED_FIFO priority 80 was granted\n");
  } else {
    EXPECT_NE(fw_out.find("warning: SCHED_FIFO priority 80 refused ("), std::string::npos) << fw_out;
    EXPECT_TRUE(refusal_recorded) << fw_text;
    EXPECT_EQ(fw_json.value("policy", ""), "SCHED_OTHER") << fw_text;
    std::printf("SCHED_FIFO priority 80 was refused: the warning path ran\n");
  }

  // The simulator's run summary: the frames it saw (from the first RPDO1 to the NMT stop).
  const std::string sim_text = slurp(out / "sim/summary.json");
  ASSERT_FALSE(sim_text.empty()) << "no " << (out / "sim/summary.json");
  const nlohmann::json sim_json = parse_object(sim_text, out / "sim/summary.json");
  const long long sim_frames = json_int(sim_json, "frames");
  EXPECT_GE(sim_frames, 999) << sim_text;
  EXPECT_LE(sim_frames, 1001) << sim_text;
  EXPECT_GT(fs::file_size(out / "sim/log.csv"), 10000u);
}

TEST(RealtimeOverVcan, TorqueInputRunsOneSecondAndWritesBothSummaries) { realtime_run("torque"); }
TEST(RealtimeOverVcan, VelocityInputRunsOneSecondAndWritesBothSummaries) { realtime_run("velocity"); }

}  // namespace
