// freefloat-summary-bench: the paper scenario's one-process run on the virtual CAN bus (or the
// direct port), summary-only side by side with the full-log run, both input modes.
//
//   freefloat-summary-bench [--scenario FILE] [--reps R] [--bus virtual|direct] [--out DIR] [--only NAME]
//
// Each repetition runs, in this order, for torque then velocity (ideal drive): the summary-only
// run (RunOptions::out_dir empty: no file at all, as a Monte Carlo campaign runs it) and the
// full-log run (log.csv, skeleton.csv, candump.log, the telemetry and summary.json into DIR,
// default a fresh directory under /tmp). The configurations alternate so that a change of machine
// load falls on all of them alike. Prints every run's wall time (the whole run_scenario() call,
// building the firmware and the plant included) and CPU time (the thread's: on a shared machine the
// wall time also holds what other tenants took), then per configuration the medians and the
// real-time factors (simulated time / median time) of both. --only runs one configuration (e.g.
// torque-summary, for a profiler).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <time.h>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/runner.hpp"

namespace {

struct Config {
  const char* name;
  ff::description::Mode mode;
  bool summary_only;
  std::vector<double> wall, cpu;
};

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// One run; its wall time in seconds (and its CPU time into cpu), or a negative number if it failed.
double run_once(const ff::description::Scenario& scenario, const Config& c, ff::tools::Bus bus,
                const std::string& out_dir, double& cpu) {
  ff::tools::RunOptions o;
  o.bus = bus;
  o.mode = c.mode;
  o.velocity_drive = ff::description::VelocityDrive::kIdeal;
  o.force = true;
  if (!c.summary_only) o.out_dir = out_dir + "/" + c.name;
  const double c0 = thread_cpu_s();
  const auto t0 = std::chrono::steady_clock::now();
  const ff::tools::RunResult r = ff::tools::run_scenario(scenario, o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  cpu = thread_cpu_s() - c0;
  if (!r.ok) {
    std::fprintf(stderr, "freefloat-summary-bench: %s: %s\n", c.name, r.error.c_str());
    return -1.0;
  }
  return s;
}

// Per configuration: the median, fastest and slowest wall time, and the medians' real-time factors.
void print_table(const std::vector<Config>& configs, double duration) {
  std::printf("\n%-18s %10s %10s %10s %12s %10s %12s\n", "configuration", "median s", "min s", "max s", "real time x",
              "cpu med s", "cpu real x");
  for (const Config& c : configs) {
    const double m = median(c.wall);
    const double mc = median(c.cpu);
    std::printf("%-18s %10.4f %10.4f %10.4f %12.0f %10.4f %12.0f\n", c.name, m,
                *std::min_element(c.wall.begin(), c.wall.end()), *std::max_element(c.wall.begin(), c.wall.end()),
                duration / m, mc, duration / mc);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_path = std::string(FF_SOURCE_DIR) + "/sim/scenarios/paper.yaml";
  std::string out_dir, bus_name = "virtual", only;
  int reps = 9;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--scenario") scenario_path = argv[i + 1];
    else if (a == "--reps") reps = std::max(1, std::atoi(argv[i + 1]));
    else if (a == "--bus") bus_name = argv[i + 1];
    else if (a == "--out") out_dir = argv[i + 1];
    else if (a == "--only") only = argv[i + 1];
    else {
      std::fprintf(stderr, "usage: freefloat-summary-bench [--scenario FILE] [--reps R] [--bus virtual|direct] [--out DIR] "
                           "[--only NAME]\n");
      return 2;
    }
  }
  if (out_dir.empty()) out_dir = (std::filesystem::temp_directory_path() / "freefloat-summary-bench").string();
  const ff::tools::Bus bus = bus_name == "direct" ? ff::tools::Bus::kDirect : ff::tools::Bus::kVirtual;
  ff::description::Scenario scenario;
  std::string error;
  if (!ff::description::load_scenario(scenario_path, scenario, error)) {
    std::fprintf(stderr, "freefloat-summary-bench: %s\n", error.c_str());
    return 2;
  }
  std::vector<Config> configs = {{"torque-summary", ff::description::Mode::kTorque, true, {}, {}},
                                 {"torque-full", ff::description::Mode::kTorque, false, {}, {}},
                                 {"velocity-summary", ff::description::Mode::kVelocity, true, {}, {}},
                                 {"velocity-full", ff::description::Mode::kVelocity, false, {}, {}}};
  if (!only.empty()) {
    std::erase_if(configs, [&](const Config& c) { return only != c.name; });
    if (configs.empty()) {
      std::fprintf(stderr, "freefloat-summary-bench: --only %s: no such configuration\n", only.c_str());
      return 2;
    }
  }
  std::printf("%s, %.1f s simulated, %s bus, %d repetitions\n", scenario.name.c_str(), scenario.duration,
              bus_name.c_str(), reps);
  for (int r = 0; r < reps; ++r) {
    std::printf("rep %2d:", r + 1);
    for (Config& c : configs) {
      double cpu = 0.0;
      const double s = run_once(scenario, c, bus, out_dir, cpu);
      if (s < 0) return 1;
      c.wall.push_back(s);
      c.cpu.push_back(cpu);
      std::printf("  %s %.4f s (cpu %.4f)", c.name, s, cpu);
    }
    std::printf("\n");
  }
  print_table(configs, scenario.duration);
  return 0;
}
