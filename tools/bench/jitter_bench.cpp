// freefloat-jitter: the firmware loop's wake-up latency at 1 kHz beside cyclictest's, in one run.
//
//   freefloat-jitter [--duration S] [--segments K] [--priority P] [--cpu C] [--scenario FILE]
//                    [--mode torque|velocity] [--plant thread|inline] [--plant-cpu C]
//                    [--plant-priority P] [--plant-poll-us US] [--hist-max-us US] [--cyclictest PATH] --out DIR
//
// The firmware loop (rt_direct.hpp: Executive::step on the in-process port, on the hal::rt
// runtime; the simulator on its own plant thread by default, so that the real-time thread does
// only the firmware's work) and `cyclictest -m -p P -i 1000 -h US -q -l CYCLES` alternate in K
// segments (default 20: firmware, cyclictest, firmware, ...) of duration/K each, so that drift in
// the machine's load hits both alike. Both use the same SCHED_FIFO priority, 1000 us interval,
// CLOCK_MONOTONIC absolute deadlines (clock_nanosleep TIMER_ABSTIME: cyclictest's default),
// mlockall, /dev/cpu_dma_latency at 0 (cyclictest's default) and the same CPU affinity (default:
// the last CPU, `-a C` for cyclictest; the plant thread on another CPU). Latencies are binned in
// 1 us bins (cyclictest's own histogram), percentiles are nearest-rank on them. If SCHED_FIFO is
// refused, both run SCHED_OTHER and the output says so.
//
// Slips are attributed: one caused by the loop's own computation is a cycle whose own compute (the
// sum of its measured phases: read, estimate, outer law, inner loop, write, port I/O) exceeded the
// period; every other slip is caused by wake-up latency or preemption. Both are counted.
//
// Writes into DIR:
//   jitter.md        the markdown table for docs/benchmarks.md (no image link: place jitter.png)
//   jitter.png       both latency histograms (log scale), drawn by jitter_plot.py (/usr/bin/python3)
//   jitter.json      every number of the table, the per-segment figures and the policy obtained
//   jitter_hist.csv  latency_us,firmware,cyclictest: the merged 1 us histograms
//   summary.json     the firmware loop's full timing summary (wake-up, compute, each phase)
//   cyclictest_K.txt cyclictest's histogram file of segment K (its raw output)
// Exit: 0 done (whatever the numbers), 1 a run failed (cyclictest missing or failed: the firmware
// numbers are still written), 2 bad input.
#include <CLI/CLI.hpp>

#include <sys/stat.h>
#include <sys/utsname.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "ff/hal/linux/realtime.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/realtime/cycle_stats.hpp"
#include "ff/tools/run/rt_direct.hpp"

namespace hrt = ff::hal::rt;    // the runtime (a port)
namespace rt = ff::tools::rt;   // its statistics, timing report and plant link
using Json = nlohmann::ordered_json;  // the keys in the order written

namespace {

constexpr const char* kName = "freefloat-jitter";

struct Stats {  // one latency distribution, in us
  std::uint64_t count = 0;
  double min = 0, p50 = 0, p99 = 0, p999 = 0, max = 0, mean = 0;
};

Stats stats_of(const rt::Histogram& h) {
  Stats s;
  s.count = h.count();
  auto us = [](std::uint64_t ns) { return std::floor(static_cast<double>(ns) / 1000.0); };
  s.min = us(h.min());
  s.p50 = us(h.percentile(50));
  s.p99 = us(h.percentile(99));
  s.p999 = us(h.percentile(99.9));
  s.max = us(h.max());
  s.mean = h.mean() / 1000.0;
  return s;
}

struct Segment {
  int index = 0;
  bool firmware = false;
  Stats latency;
  std::uint64_t slips = 0, overruns = 0, stale = 0;  // overruns: slips caused by the own computation
  bool ok = true;
  std::string policy;
};

// Feeds each firmware cycle's latency into the current segment's histogram.
class SegmentMonitor final : public hrt::CycleMonitor {
 public:
  explicit SegmentMonitor(rt::Histogram& h) : h_(h) {}
  void on_cycle(const hrt::CycleTiming& t) override {
    const std::int64_t l = t.latency_ns();
    h_.add(l < 0 ? 0 : static_cast<std::uint64_t>(l));
  }

 private:
  rt::Histogram& h_;
};

std::string find_in_path(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? std::string(path) + ":/usr/bin:/usr/sbin" : "/usr/bin:/usr/sbin");
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    const std::string p = dir + "/" + name;
    if (!dir.empty() && access(p.c_str(), X_OK) == 0) return p;
  }
  return "";
}

// Runs cyclictest for `cycles` loops; its histogram file goes to `histfile`, its stderr to
// `errfile`. Returns the exit code (or -1 if it could not start / was killed).
int run_cyclictest(const std::string& exe, int priority, bool fifo, int cpu, std::uint64_t interval_us,
                   std::uint64_t cycles, int hist_max_us, const std::string& histfile, const std::string& errfile) {
  std::vector<std::string> args{exe, "-m", "-i", std::to_string(interval_us), "-h", std::to_string(hist_max_us),
                                "-q", "-l", std::to_string(cycles), "--histfile=" + histfile};
  // -p implies SCHED_FIFO; without it, --policy=other.
  if (fifo)
    args.insert(args.begin() + 1, {"-p", std::to_string(priority)});
  else
    args.insert(args.begin() + 1, "--policy=other");
  if (cpu >= 0) args.insert(args.begin() + 1, {"-a", std::to_string(cpu)});
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    const int out = open("/dev/null", O_WRONLY);
    const int err = open(errfile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out >= 0) dup2(out, 1);
    if (err >= 0) dup2(err, 2);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// cyclictest's histogram file: "NNNNNN CCCCCC" per 1 us bucket, then "# Max Latencies: M" and
// "# Histogram Overflows: K" (samples >= the histogram's range; counted at M).
bool parse_cyclictest(const std::string& path, rt::Histogram& h, std::string& error) {
  std::ifstream f(path);
  if (!f) {
    error = path + ": cannot read";
    return false;
  }
  std::string line;
  long long max_us = -1, overflows = 0, buckets = 0;
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      long long v = 0;
      if (std::sscanf(line.c_str(), "# Max Latencies: %lld", &v) == 1) max_us = v;
      if (std::sscanf(line.c_str(), "# Histogram Overflows: %lld", &v) == 1) overflows = v;
      continue;
    }
    long long us = 0, n = 0;
    if (std::sscanf(line.c_str(), "%lld %lld", &us, &n) == 2 && us >= 0 && n >= 0) {
      h.add(static_cast<std::uint64_t>(us) * 1000, static_cast<std::uint64_t>(n));
      ++buckets;
    }
  }
  if (buckets == 0 || max_us < 0) {
    error = path + ": no histogram in cyclictest's output";
    return false;
  }
  if (overflows > 0) h.add(static_cast<std::uint64_t>(max_us) * 1000, static_cast<std::uint64_t>(overflows));
  return true;
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  double a = 0, b = 0, c = 0;
  if (!(f >> a >> b >> c)) return "unknown";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2f %.2f %.2f", a, b, c);
  return buf;
}

std::string read_first_line(const std::string& path) {
  std::ifstream f(path);
  std::string s;
  std::getline(f, s);
  return s;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f", v);
  return b;
}
std::string ratio(double a, double b) {
  if (b <= 0) return "n/a";
  char s[32];
  std::snprintf(s, sizeof s, "%.2f", a / b);
  return s;
}
Json json_stats(const Stats& s) {
  return Json{{"count", s.count}, {"min_us", s.min},  {"mean_us", s.mean}, {"p50_us", s.p50},
              {"p99_us", s.p99},  {"p99_9_us", s.p999}, {"max_us", s.max}};
}
// a / b, null when there is no b.
Json json_ratio(double a, double b) { return b > 0 ? Json(a / b) : Json(nullptr); }

void print_error(const std::string& what) { std::fprintf(stderr, "%s: error: %s\n", kName, what.c_str()); }

// The command line.
struct Options {
  double duration = 30.0;
  int segments = 20, priority = 80, cpu = -1, hist_max_us = 20000;
  int plant_cpu = -1, plant_priority = 0;
  bool plant_cpu_given = false;
  double plant_poll_us = 100.0;
  std::string plant = "thread";
  std::string scenario_path = FF_DEFAULT_SCENARIO, mode, out_dir, cyclictest = "cyclictest";
  std::string python = "/usr/bin/python3";
};

// Fills `o` from the command line; false when the program ends here, with `exit_code` (0 after
// --help, 2 for bad input).
bool parse_options(int argc, char** argv, Options& o, int& exit_code) {
  CLI::App app{"freefloat-jitter: the firmware's 1 kHz wake-up latency beside cyclictest's, alternating segments"};
  const long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
  o.cpu = ncpu >= 2 ? static_cast<int>(ncpu - 1) : -1;
  app.add_option("--duration", o.duration, "total seconds, both programs together (default 30)")->check(CLI::PositiveNumber);
  app.add_option("--segments", o.segments, "alternating segments, even (default 20: 10 firmware, 10 cyclictest)")
      ->check(CLI::Range(2, 1000));
  app.add_option("--priority", o.priority, "SCHED_FIFO priority of both (default 80)")->check(CLI::Range(1, 99));
  app.add_option("--cpu", o.cpu, "pin both to this CPU, -1: no affinity (default: the last CPU)");
  app.add_option("--plant", o.plant, "the simulator on its own thread (default) or inline on the loop's thread")
      ->check(CLI::IsMember({"thread", "inline"}));
  app.add_option("--plant-cpu", o.plant_cpu, "pin the plant thread to this CPU, -1: none (default: another CPU than --cpu)");
  app.add_option("--plant-priority", o.plant_priority, "the plant thread's SCHED_FIFO priority (default 0: SCHED_OTHER)")
      ->check(CLI::Range(0, 99));
  app.add_option("--plant-poll-us", o.plant_poll_us, "the plant thread polls for commands this often (default 100; 0: "
                                                     "futex doorbell rung by the loop)")->check(CLI::Range(0.0, 1e5));
  app.add_option("--scenario", o.scenario_path, "scenario of the firmware loop (default: the paper scenario)");
  app.add_option("--mode", o.mode, "input mode (default: the scenario's)")->check(CLI::IsMember({"torque", "velocity"}));
  app.add_option("--hist-max-us", o.hist_max_us, "histogram range, us (default 20000)")->check(CLI::Range(100, 1000000));
  app.add_option("--cyclictest", o.cyclictest, "cyclictest executable (default: from PATH; Debian package rt-tests)");
  app.add_option("--python", o.python, "Python with matplotlib for the PNG (default /usr/bin/python3)");
  app.add_option("--out", o.out_dir, "output directory")->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    exit_code = app.exit(e) == 0 ? 0 : 2;
    return false;
  }
  o.plant_cpu_given = app.count("--plant-cpu") != 0;
  if (o.segments % 2 != 0) ++o.segments;
  return true;
}

// The firmware loop under test and the segments' length.
struct Bench {
  Options o;
  ff::description::Scenario scenario;
  ff::description::Mode mode = ff::description::Mode::kTorque;
  rt::StatsConfig sc;
  std::unique_ptr<ff::tools::DirectRtLoop> loop;
  std::string load_before;
  std::uint64_t period_ns = 0, interval_us = 0, seg_cycles = 0;
  double seg_s = 0.0;
  std::string ct_exe;  // empty: cyclictest not found
};

// Loads the scenario and builds the firmware loop; false (after the message) on bad input.
bool set_up(Bench& b) {
  std::string error;
  if (!ff::description::load_scenario(b.o.scenario_path, b.scenario, error)) {
    print_error(error);
    return false;
  }
  b.mode = b.o.mode.empty()         ? b.scenario.mode
           : b.o.mode == "velocity" ? ff::description::Mode::kVelocity
                                    : ff::description::Mode::kTorque;
  b.sc.latency_bins = static_cast<std::size_t>(b.o.hist_max_us);
  ff::tools::DirectLoopOptions lo;
  lo.plant = b.o.plant == "inline" ? ff::tools::PlantPlacement::kInline : ff::tools::PlantPlacement::kThread;
  lo.link.cpu = b.o.plant_cpu_given ? b.o.plant_cpu : ff::tools::other_cpu(b.o.cpu);
  lo.link.priority = b.o.plant_priority;
  lo.link.poll_ns = static_cast<std::uint64_t>(b.o.plant_poll_us * 1e3);
  b.load_before = load_average();
  b.loop = ff::tools::DirectRtLoop::create(b.scenario, b.mode, b.scenario.drives.velocity_drive, b.sc, error, lo);
  if (!b.loop) {
    print_error(error);
    return false;
  }
  return true;
}

// The segments' length from the loop's period, and where cyclictest is.
void plan_segments(Bench& b) {
  b.period_ns = b.loop->period_ns();
  b.interval_us = b.period_ns / 1000;
  b.seg_cycles = static_cast<std::uint64_t>(
      std::llround(b.o.duration / b.o.segments * 1e9 / static_cast<double>(b.period_ns)));
  b.seg_s = static_cast<double>(b.seg_cycles) * static_cast<double>(b.period_ns) * 1e-9;
  b.ct_exe = find_in_path(b.o.cyclictest);
  if (b.ct_exe.empty())
    std::fprintf(stderr, "%s: warning: %s not found (Debian: apt-get install rt-tests): firmware segments only\n", kName,
                 b.o.cyclictest.c_str());
}

void print_plan(const Bench& b) {
  std::printf("%s: %d segments of %.2f s (%llu cycles at %llu us), alternating firmware (%s, %s input) and cyclictest\n"
              "  both %s; %s; load average %s\n",
              kName, b.o.segments, b.seg_s, static_cast<unsigned long long>(b.seg_cycles),
              static_cast<unsigned long long>(b.interval_us), b.scenario.name.c_str(), ff::description::to_string(b.mode),
              b.o.cpu >= 0 ? ("on CPU " + std::to_string(b.o.cpu)).c_str() : "without CPU affinity",
              b.loop->plant_text().c_str(), b.load_before.c_str());
  std::fflush(stdout);
}

// The firmware loop's real-time set-up and task: cyclictest's settings.
struct Realtime {
  explicit Realtime(const Bench& b) : task(clock, b.period_ns) {
    rc.period_ns = b.period_ns;
    rc.priority = b.o.priority;
    rc.cpu = b.o.cpu;
    rc.cpu_dma_latency_zero = true;  // as cyclictest does by default
  }
  hrt::RealtimeConfig rc;
  hrt::LinuxOs os;
  hrt::MonotonicClock clock;
  hrt::PeriodicTask task;
};

// What the alternating segments measured.
struct Runs {
  explicit Runs(const Bench& b)
      : fw_all(1000, b.sc.latency_bins), ct_all(1000, b.sc.latency_bins), ct_failed(b.ct_exe.empty()) {}
  rt::Histogram fw_all, ct_all;
  std::vector<Segment> segs;
  hrt::RealtimeSetup setup;  // the firmware loop's, from its first segment
  bool have_setup = false, ct_failed;
  std::string ct_policy = "not run", ct_error;
};

// Measurements the plant thread had not answered in time (stale or missing); none inline.
std::uint64_t stale_measurements(const ff::tools::DirectRtLoop& loop) {
  const rt::PlantLink* l = loop.link();
  return l ? l->counters().stale + l->counters().missing : 0;
}

void run_firmware_segment(Bench& b, Realtime& r, Runs& runs, Segment& seg, rt::Histogram& h) {
  const hrt::LoopCounters before = r.task.counters();
  const std::uint64_t stale_before = stale_measurements(*b.loop);
  // Its own thread: the set-up (SCHED_FIFO, affinity) stays off the main thread, which forks
  // cyclictest.
  std::thread t([&] {
    hrt::RealtimeRuntime runtime(r.os, runs.have_setup ? nullptr : stderr);
    const hrt::RealtimeSetup& s = runtime.setup(r.rc);
    if (!runs.have_setup) runs.setup = s;
    SegmentMonitor m(h);
    b.loop->run(r.task, b.seg_cycles, &m);
  });
  t.join();
  runs.have_setup = true;
  seg.slips = r.task.counters().slips - before.slips;
  seg.overruns = r.task.counters().overruns - before.overruns;
  seg.stale = stale_measurements(*b.loop) - stale_before;
  seg.policy = runs.setup.policy_text();
  runs.fw_all.merge(h);
}

// Runs cyclictest at the firmware loop's policy, or SCHED_OTHER when that fails.
void run_cyclictest_segment(const Bench& b, Runs& runs, Segment& seg, rt::Histogram& h) {
  const std::string histfile = b.o.out_dir + "/cyclictest_" + std::to_string(seg.index) + ".txt";
  const std::string errfile = b.o.out_dir + "/cyclictest_" + std::to_string(seg.index) + ".err";
  const hrt::RealtimeSetup& setup = runs.setup;
  bool fifo = setup.fifo;
  int code = run_cyclictest(b.ct_exe, fifo ? setup.priority : 0, fifo, setup.cpu, b.interval_us, b.seg_cycles,
                            b.o.hist_max_us, histfile, errfile);
  if (code != 0 && fifo) {
    std::fprintf(stderr, "%s: warning: cyclictest at SCHED_FIFO %d failed (exit %d, see %s): retrying SCHED_OTHER\n",
                 kName, setup.priority, code, errfile.c_str());
    fifo = false;
    code = run_cyclictest(b.ct_exe, 0, false, setup.cpu, b.interval_us, b.seg_cycles, b.o.hist_max_us, histfile, errfile);
  }
  seg.policy = fifo ? "SCHED_FIFO priority " + std::to_string(setup.priority) : "SCHED_OTHER";
  if (code != 0 || !parse_cyclictest(histfile, h, runs.ct_error)) {
    if (code != 0) {
      // cyclictest 2.x refuses to start at all without SCHED_FIFO privileges, --policy=other too.
      const std::string why = read_first_line(errfile);
      runs.ct_error = "cyclictest exited with " + std::to_string(code) + (why.empty() ? "" : ": " + why) + " (" +
                      errfile + ")";
    }
    print_error(runs.ct_error);
    runs.ct_failed = true;
    seg.ok = false;
  } else {
    runs.ct_policy = seg.policy;
    runs.ct_all.merge(h);
    unlink(errfile.c_str());
  }
}

void print_segment(const Segment& seg) {
  const std::string tail = seg.firmware ? ", slips " + std::to_string(seg.slips) + " (own computation " +
                                              std::to_string(seg.overruns) + "), stale measurements " +
                                              std::to_string(seg.stale)
                                        : std::string(seg.ok ? "" : " (failed)");
  std::printf("  segment %2d %-10s %-22s p50 %4.0f  p99 %5.0f  p99.9 %5.0f  max %6.0f us%s\n", seg.index,
              seg.firmware ? "firmware" : "cyclictest", seg.policy.c_str(), seg.latency.p50, seg.latency.p99,
              seg.latency.p999, seg.latency.max, tail.c_str());
  std::fflush(stdout);
}

// The segments in turn: firmware on the even ones, cyclictest (while it works) on the odd ones.
void run_segments(Bench& b, Realtime& r, Runs& runs) {
  for (int i = 0; i < b.o.segments; ++i) {
    Segment seg;
    seg.index = i;
    seg.firmware = i % 2 == 0;
    rt::Histogram h(1000, b.sc.latency_bins);
    if (seg.firmware) {
      run_firmware_segment(b, r, runs, seg, h);
    } else if (!runs.ct_failed) {
      run_cyclictest_segment(b, runs, seg, h);
    } else {
      seg.ok = false;
    }
    seg.latency = stats_of(h);
    print_segment(seg);
    runs.segs.push_back(seg);
  }
}

// The whole run's figures, for the printed table and the files.
struct Totals {
  Stats fw, ct;
  hrt::LoopCounters lc;
  rt::TimingSummary ts;
  rt::MetricSummary compute;
  std::uint64_t stale = 0;
  std::string load_after;
  bool goal = false;  // firmware p99 within 1.2x of cyclictest's
};

// Stops the plant thread and sums up the run.
Totals totals_of(Bench& b, const Realtime& r, const Runs& runs) {
  Totals t;
  t.fw = stats_of(runs.fw_all);
  t.ct = stats_of(runs.ct_all);
  t.lc = r.task.counters();
  t.ts = rt::make_summary(b.loop->stats(), t.lc, hrt::RunStatus::kCompleted, runs.setup, b.period_ns);
  t.ts.label = "freefloat-jitter: firmware loop, " + b.scenario.name + ", direct port";
  b.loop->stop_plant();
  t.ts.notes = ff::tools::direct_notes(*b.loop);
  t.ts.extra_counters = b.loop->handoff_counters();
  if (const rt::PlantLink* l = b.loop->link(); l != nullptr && !l->plant_warning().empty())
    t.ts.setup.warnings.push_back(l->plant_warning());
  t.load_after = load_average();
  t.compute = rt::summarize("own_compute", b.loop->stats().own_compute());
  t.stale = stale_measurements(*b.loop);
  t.goal = t.ct.count > 0 && t.fw.p99 <= 1.2 * t.ct.p99;
  return t;
}

// The machine the run was on, and when.
struct Machine {
  std::string release, kernel, clocksource, date;
};

Machine this_machine() {
  Machine m;
  utsname u{};
  uname(&u);
  m.release = u.release;
  m.kernel = std::string(u.release) + " " + u.version;
  m.clocksource = read_first_line("/sys/devices/system/clocksource/clocksource0/current_clocksource");
  char date[64];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  m.date = date;
  return m;
}

void print_table(const Bench& b, const Runs& runs, const Totals& t) {
  const Stats& fw = t.fw;
  const Stats& ct = t.ct;
  std::printf("\nwake-up latency, us       cycles    min    p50    p99  p99.9    max\n");
  std::printf("  firmware            %10llu %6.0f %6.0f %6.0f %6.0f %6.0f   slips %llu: own computation %llu, "
              "wake-up latency/preemption %llu\n",
              static_cast<unsigned long long>(fw.count), fw.min, fw.p50, fw.p99, fw.p999, fw.max,
              static_cast<unsigned long long>(t.lc.slips), static_cast<unsigned long long>(t.lc.overruns),
              static_cast<unsigned long long>(t.lc.latency_slips));
  std::printf("  cyclictest          %10llu %6.0f %6.0f %6.0f %6.0f %6.0f\n", static_cast<unsigned long long>(ct.count),
              ct.min, ct.p50, ct.p99, ct.p999, ct.max);
  std::printf("  ratio fw/cyclictest %10s %6s %6s %6s %6s %6s\n", "", "", ratio(fw.p50, ct.p50).c_str(),
              ratio(fw.p99, ct.p99).c_str(), ratio(fw.p999, ct.p999).c_str(), ratio(fw.max, ct.max).c_str());
  std::printf("  policy: firmware %s, cyclictest %s; %s\n", runs.setup.policy_text().c_str(), runs.ct_policy.c_str(),
              b.o.cpu >= 0 ? ("both on CPU " + std::to_string(b.o.cpu)).c_str() : "no CPU affinity");
  std::printf("  own compute per cycle: p50 %.1f us, p99 %.1f us, max %.1f us; stale measurements %llu; load average "
              "%s before, %s after\n",
              static_cast<double>(t.compute.p50_ns) / 1e3, static_cast<double>(t.compute.p99_ns) / 1e3,
              static_cast<double>(t.compute.max_ns) / 1e3, static_cast<unsigned long long>(t.stale),
              b.load_before.c_str(), t.load_after.c_str());
}

// jitter_hist.csv: both merged histograms up to the last bin either has samples in.
void write_histogram_csv(const std::string& path, const Runs& runs) {
  std::ofstream f(path);
  f << "latency_us,firmware,cyclictest\n";
  std::size_t last = 0;
  for (std::size_t i = 0; i < runs.fw_all.bins(); ++i)
    if (runs.fw_all.bin(i) || runs.ct_all.bin(i)) last = i;
  for (std::size_t i = 0; i <= last; ++i) f << i << ',' << runs.fw_all.bin(i) << ',' << runs.ct_all.bin(i) << '\n';
  f << "overflow," << runs.fw_all.overflow() << ',' << runs.ct_all.overflow() << '\n';
}

Json json_segments(const std::vector<Segment>& segs) {
  Json detail = Json::array();
  for (const Segment& s : segs)
    detail.push_back(Json{{"index", s.index}, {"program", s.firmware ? "firmware" : "cyclictest"}, {"ok", s.ok},
                          {"policy", s.policy}, {"latency", json_stats(s.latency)}, {"slips", s.slips},
                          {"slips_own_compute", s.overruns}, {"stale_measurements", s.stale}});
  return detail;
}

void write_json(const std::string& path, const Bench& b, const Runs& runs, const Totals& t, const Machine& m) {
  Json j;
  j["date"] = m.date;
  j["kernel"] = m.kernel;
  j["clocksource"] = m.clocksource;
  j["scenario"] = b.scenario.name;
  j["mode"] = ff::description::to_string(b.mode);
  j["duration_s"] = b.o.duration;
  j["load_average_before"] = b.load_before;
  j["load_average_after"] = t.load_after;
  j["plant"] = b.loop->plant_text();
  j["segments"] = b.o.segments;
  j["segment_s"] = b.seg_s;
  j["interval_us"] = b.interval_us;
  j["priority_requested"] = b.o.priority;
  j["cpu"] = b.o.cpu;
  j["firmware_policy"] = runs.setup.policy_text();
  j["cyclictest_policy"] = runs.ct_policy;
  j["firmware"] = json_stats(t.fw);
  j["cyclictest"] = json_stats(t.ct);
  j["ratio"] = Json{{"p50", json_ratio(t.fw.p50, t.ct.p50)}, {"p99", json_ratio(t.fw.p99, t.ct.p99)},
                    {"p99_9", json_ratio(t.fw.p999, t.ct.p999)}, {"max", json_ratio(t.fw.max, t.ct.max)}};
  j["p99_goal_1_2x_met"] = t.goal;
  j["slips"] = t.lc.slips;
  j["overruns"] = t.lc.overruns;
  j["slips_own_compute"] = t.lc.overruns;
  j["slips_latency"] = t.lc.latency_slips;
  j["stale_measurements"] = t.stale;
  j["missed_deadlines"] = t.lc.missed_deadlines;
  j["own_compute_us"] = Json{{"p50", static_cast<double>(t.compute.p50_ns) / 1e3},
                             {"p99", static_cast<double>(t.compute.p99_ns) / 1e3},
                             {"max", static_cast<double>(t.compute.max_ns) / 1e3}};
  j["segments_detail"] = json_segments(runs.segs);
  j["cyclictest_error"] = runs.ct_error;
  std::ofstream f(path);
  // The kernel's version string and cyclictest's message are outside text: invalid UTF-8 is replaced.
  f << j.dump(2, ' ', false, Json::error_handler_t::replace) << '\n';
  if (!f) print_error(path + ": write failed");
}

// jitter.md's first paragraph: how the run was made, on what.
void md_setting(std::ostream& f, const Bench& b, const Runs& runs, const Totals& t, const Machine& m) {
  f << "Wake-up latency of the 1 kHz loop (scheduled deadline to the clock read after `clock_nanosleep`), "
       "the firmware beside cyclictest in the same run: "
    << b.o.segments << " alternating segments of " << fmt(b.seg_s * 1000) << " ms ("
    << (b.ct_exe.empty() ? "cyclictest missing" : "firmware first") << "), " << b.scenario.name << " scenario, "
    << ff::description::to_string(b.mode) << " input. Each firmware cycle: "
    << (b.loop->link() != nullptr ? "the newest measurement from the plant thread, `Executive::step`, the command to "
                                    "the plant thread (" + b.loop->plant_text() + ")"
                                  : std::string("`Executive::step` and the simulator's step, both on the real-time thread"))
    << ". Both: interval " << b.interval_us << " us, CLOCK_MONOTONIC absolute deadlines, `mlockall`, "
    << "`/dev/cpu_dma_latency` 0, "
    << (b.o.cpu >= 0 ? "pinned to CPU " + std::to_string(b.o.cpu) : std::string("no CPU affinity"))
    << "; policy obtained: firmware " << runs.setup.policy_text() << ", cyclictest " << runs.ct_policy
    << " (requested SCHED_FIFO " << b.o.priority << "). Percentiles: nearest rank on 1 us bins. " << m.date
    << ", kernel " << m.release << ", clock source " << m.clocksource << ", load average " << b.load_before
    << " before, " << t.load_after << " after (1, 5, 15 min).\n\n";
}

void md_latency_table(std::ostream& f, const Totals& t) {
  const Stats& fw = t.fw;
  const Stats& ct = t.ct;
  f << "| wake-up latency (us) | cycles | min | p50 | p99 | p99.9 | max | slips: own computation | slips: latency/preemption |\n";
  f << "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  f << "| firmware loop | " << fw.count << " | " << fmt(fw.min) << " | " << fmt(fw.p50) << " | " << fmt(fw.p99) << " | "
    << fmt(fw.p999) << " | " << fmt(fw.max) << " | " << t.lc.overruns << " | " << t.lc.latency_slips << " |\n";
  f << "| cyclictest | " << ct.count << " | " << fmt(ct.min) << " | " << fmt(ct.p50) << " | " << fmt(ct.p99) << " | "
    << fmt(ct.p999) << " | " << fmt(ct.max) << " | | |\n";
  f << "| **ratio firmware / cyclictest** | | | " << ratio(fw.p50, ct.p50) << " | " << ratio(fw.p99, ct.p99) << " | "
    << ratio(fw.p999, ct.p999) << " | " << ratio(fw.max, ct.max) << " | | |\n\n";
}

// The own computation per cycle and how the slips divide.
void md_compute(std::ostream& f, const Bench& b, const Totals& t) {
  const hrt::LoopCounters& lc = t.lc;
  char buf[768];
  std::snprintf(buf, sizeof buf,
                "Own computation per cycle (the sum of its measured phases: read, estimate, outer law, inner loop, "
                "write, port I/O%s): p50 %.1f us, p99 %.1f us, max %.1f us of the %llu us period. Slips (a cycle "
                "that ended after the next deadline): %llu, %llu caused by the own computation (own computation "
                "longer than the period), %llu by wake-up latency or preemption; deadlines skipped: %llu. Stale "
                "measurements (the plant thread had not answered the previous command in time; the frame ran on "
                "the older one): %llu of %llu frames.\n\n",
                b.loop->link() != nullptr ? "" : ", simulator step",
                static_cast<double>(t.compute.p50_ns) / 1e3, static_cast<double>(t.compute.p99_ns) / 1e3,
                static_cast<double>(t.compute.max_ns) / 1e3, static_cast<unsigned long long>(b.interval_us),
                static_cast<unsigned long long>(lc.slips), static_cast<unsigned long long>(lc.overruns),
                static_cast<unsigned long long>(lc.latency_slips),
                static_cast<unsigned long long>(lc.missed_deadlines), static_cast<unsigned long long>(t.stale),
                static_cast<unsigned long long>(lc.cycles));
  f << buf;
}

void md_goals(std::ostream& f, const Runs& runs, const Totals& t) {
  const Stats& fw = t.fw;
  const Stats& ct = t.ct;
  if (ct.count == 0)
    f << "Goal (firmware p99 within 1.2x of cyclictest's): not measured: "
      << (runs.ct_error.empty() ? "cyclictest not run" : runs.ct_error) << ".\n\n";
  else if (t.goal)
    f << "Goal (firmware p99 within 1.2x of cyclictest's): met (" << ratio(fw.p99, ct.p99) << "x).\n\n";
  else
    f << "Goal (firmware p99 within 1.2x of cyclictest's): missed: " << ratio(fw.p99, ct.p99) << "x, "
      << fmt(fw.p99 - 1.2 * ct.p99) << " us over the bound.\n\n";
  f << "Goal (zero slips caused by its own computation): " << (t.lc.overruns == 0 ? "met" : "missed") << " ("
    << t.lc.overruns << " of " << t.lc.slips << " slips).\n\n";
}

void md_segments(std::ostream& f, const std::vector<Segment>& segs) {
  f << "| segment | program | policy | p50 | p99 | p99.9 | max | slips (own computation) | stale measurements |\n"
       "|---:|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const Segment& s : segs)
    f << "| " << s.index << " | " << (s.firmware ? "firmware" : "cyclictest") << (s.ok ? "" : " (not run)") << " | "
      << s.policy << " | " << fmt(s.latency.p50) << " | " << fmt(s.latency.p99) << " | " << fmt(s.latency.p999) << " | "
      << fmt(s.latency.max) << " | "
      << (s.firmware ? std::to_string(s.slips) + " (" + std::to_string(s.overruns) + ")" : std::string()) << " | "
      << (s.firmware ? std::to_string(s.stale) : std::string()) << " |\n";
}

void write_markdown(const std::string& path, const Bench& b, const Runs& runs, const Totals& t, const Machine& m) {
  std::ofstream f(path);
  md_setting(f, b, runs, t, m);
  md_latency_table(f, t);
  md_compute(f, b, t);
  md_goals(f, runs, t);
  md_segments(f, runs.segs);
}

// jitter.png from jitter_hist.csv, by jitter_plot.py.
void plot(const Bench& b, const Runs& runs, const std::string& csv, const std::string& png) {
  std::string title = "1 kHz wake-up latency: firmware (" + runs.setup.policy_text() + ") vs cyclictest, " +
                      b.scenario.name;
  const std::string cmd = "'" + b.o.python + "' '" + FF_JITTER_PLOT + "' '" + csv + "' '" + png + "' '" + title + "'";
  if (std::system(cmd.c_str()) != 0)
    std::fprintf(stderr, "%s: warning: the plot failed (%s): no %s\n", kName, cmd.c_str(), png.c_str());
}

void write_files(const Bench& b, const Runs& runs, const Totals& t, const Machine& m) {
  const std::string& dir = b.o.out_dir;
  const std::string p_csv = dir + "/jitter_hist.csv", p_json = dir + "/jitter.json", p_md = dir + "/jitter.md",
                    p_png = dir + "/jitter.png";
  write_histogram_csv(p_csv, runs);
  write_json(p_json, b, runs, t, m);
  write_markdown(p_md, b, runs, t, m);
  plot(b, runs, p_csv, p_png);
  if (std::string e; !rt::write_summary_json(dir + "/summary.json", t.ts, e))
    print_error(e);
  std::printf("  wrote %s, %s, %s, %s, %s/summary.json\n", p_md.c_str(), p_png.c_str(), p_json.c_str(), p_csv.c_str(),
              dir.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  Bench b;
  if (int exit_code = 0; !parse_options(argc, argv, b.o, exit_code)) return exit_code;
  if (!set_up(b)) return 2;
  mkdir(b.o.out_dir.c_str(), 0777);
  plan_segments(b);
  Realtime r(b);
  print_plan(b);
  Runs runs(b);
  run_segments(b, r, runs);
  const Totals t = totals_of(b, r, runs);
  std::printf("\n");
  rt::print_summary(stdout, t.ts);
  const Machine m = this_machine();
  print_table(b, runs, t);
  write_files(b, runs, t, m);
  return runs.ct_failed ? 1 : 0;
}
