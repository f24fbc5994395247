// A shard's runs on J forked worker processes. Each worker takes the next (run, mode) from a
// counter the shard shares with it (an anonymous shared mapping) until none is left, so a worker
// is forked once, not once per run. A worker that crashes or hangs costs only the run it was on:
// the parent sees it die, writes that run's crashed/timeout row (the run each worker is on is in
// the shared mapping) and starts another worker. A worker dies with its parent
// (PR_SET_PDEATHSIG), so a killed shard leaves nothing running that could write a row twice.
#include "ff/tools/campaign/engine.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace ff::campaign {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int) { g_stop = 1; }

// Appends `line` + '\n' to `path` in one write() under an exclusive flock.
bool append_line(const std::string& path, const std::string& line) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return false;
  const std::string text = line + "\n";
  bool ok = ::flock(fd, LOCK_EX) == 0;
  std::size_t done = 0;
  while (ok && done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) done += static_cast<std::size_t>(n);
  }
  ::flock(fd, LOCK_UN);
  ::close(fd);
  return ok;
}

struct Job {
  const RunDraw* draw = nullptr;
  description::Mode mode = description::Mode::kTorque;
};

// Runs one (run, mode) and appends its rows; false if the row could not be written.
bool run_one(const std::string& dir, const Planned& p, const Job& job, const ShardOptions& o) {
  const auto t0 = Clock::now();
  description::Scenario s;
  tools::RunResult r;
  if (!build_run(p.campaign, *job.draw, s, r.error)) {
    r.ok = false;
  } else {
    tools::RunOptions ro;
    ro.bus = p.campaign.bus;
    ro.mode = job.mode;
    ro.velocity_drive = p.campaign.drive;
    if (o.logs) {
      ro.out_dir = dir + "/logs/" + std::to_string(job.draw->index) + "-" + description::to_string(job.mode);
      ro.force = true;
    }
    const auto t_run = Clock::now();
    r = tools::run_scenario(s, ro);
    const double run_s = seconds_since(t_run);
    rusage ru{};
    ::getrusage(RUSAGE_SELF, &ru);
    char timing[160];
    std::snprintf(timing, sizeof timing, "%llu,%s,%d,%.6f,%.6f,%ld", static_cast<unsigned long long>(job.draw->index),
                  description::to_string(job.mode), o.shard, run_s, seconds_since(t0), ru.ru_maxrss);
    append_line(dir + "/timing.csv", timing);
  }
  return append_line(dir + "/results.csv", result_row(p.campaign, *job.draw, job.mode, s, r));
}

constexpr int kMaxWorkers = 1024;

// What the shard's parent and its workers share.
struct Shared {
  std::atomic<std::uint64_t> next{0};      // the next job to take
  std::atomic<std::uint64_t> finished{0};  // jobs whose rows are written
  std::atomic<int> stop{0};                // the parent was told to stop: take no new job
  std::atomic<std::int64_t> current[kMaxWorkers];  // the job each worker slot is on, -1: none
};

// A worker in slot `w`: takes jobs until none is left or the shard stops. Exit 0, or 1 if a row
// could not be written (its job then stays in current[w]).
[[noreturn]] void worker(const std::string& dir, const Planned& p, const std::vector<Job>& jobs, const ShardOptions& o,
                         Shared& sh, int w, pid_t parent) {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) ::_exit(1);  // the parent died before the line above
  for (;;) {
    if (sh.stop.load() != 0) break;
    const std::uint64_t i = sh.next.fetch_add(1);
    if (i >= jobs.size()) break;
    sh.current[w].store(static_cast<std::int64_t>(i));
    ::alarm(static_cast<unsigned>(o.timeout_s));
    const bool ok = run_one(dir, p, jobs[i], o);
    ::alarm(0);
    if (!ok) ::_exit(1);
    sh.current[w].store(-1);
    sh.finished.fetch_add(1);
  }
  std::fflush(nullptr);
  ::_exit(0);
}

// The (run, mode) pairs of the shard that results.csv does not hold yet.
std::vector<Job> pending_jobs(const Planned& p, const ShardOptions& o,
                              const std::vector<std::pair<std::uint64_t, std::string>>& done, ShardStats& stats) {
  const std::set<std::pair<std::uint64_t, std::string>> have(done.begin(), done.end());
  std::vector<Job> jobs;
  for (const RunDraw& d : p.runs) {
    if (d.index % static_cast<std::uint64_t>(o.shards) != static_cast<std::uint64_t>(o.shard)) continue;
    for (description::Mode m : p.campaign.modes) {
      ++stats.runs;
      if (have.count({d.index, description::to_string(m)}) != 0) {
        ++stats.already_done;
        continue;
      }
      jobs.push_back(Job{&d, m});
    }
  }
  return jobs;
}

// What a worker's end means for its run: "" (its row is written, or it was stopped by the user:
// the run is repeated on restart), else the status of the row to write for it.
std::string lost_status(int status, std::string& why) {
  if (WIFEXITED(status)) {
    if (WEXITSTATUS(status) == 0) return "";
    why = "the worker could not write its row (exit " + std::to_string(WEXITSTATUS(status)) + ")";
    return "crashed";
  }
  const int sig = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  if (sig == SIGINT || sig == SIGTERM || sig == SIGKILL || sig == SIGHUP) return "";
  why = std::string("signal ") + std::to_string(sig) + " (" + strsignal(sig) + ")";
  return sig == SIGALRM ? "timeout" : "crashed";
}

void progress(const ShardOptions& o, const ShardStats& s, std::size_t total, Clock::time_point t0, bool last) {
  if (o.quiet) return;
  const double t = seconds_since(t0);
  std::fprintf(stderr, "campaign: shard %d/%d: %llu/%zu runs in %.1f s (%.1f runs/s, %d workers)%s\n", o.shard,
               o.shards, static_cast<unsigned long long>(s.ran), total, t, t > 0 ? static_cast<double>(s.ran) / t : 0.0,
               o.jobs, last ? "" : " ...");
}

}  // namespace

bool read_done(const std::string& path, std::vector<std::pair<std::uint64_t, std::string>>& done, std::string& error) {
  done.clear();
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    error = path + ": cannot read it (plan the campaign first: freefloat campaign plan)";
    return false;
  }
  std::stringstream buf;
  buf << f.rdbuf();
  const std::string text = buf.str();
  if (text.rfind(results_header() + "\n", 0) != 0) {
    error = path + ": is not a results file of this version (its header differs)";
    return false;
  }
  const std::size_t end = text.rfind('\n') + 1;
  if (end < text.size()) {  // a torn last line: not a row; cut it so the next row starts clean
    std::fprintf(stderr, "campaign: %s: dropped an incomplete last line (%zu bytes)\n", path.c_str(), text.size() - end);
    if (::truncate(path.c_str(), static_cast<off_t>(end)) != 0) {
      error = path + ": cannot cut its incomplete last line";
      return false;
    }
  }
  std::istringstream in(text.substr(0, end));
  std::string line;
  std::getline(in, line);  // the header
  while (std::getline(in, line)) {
    const std::size_t a = line.find(','), b = line.find(',', a + 1);
    if (a == std::string::npos || b == std::string::npos) continue;
    done.emplace_back(std::strtoull(line.c_str(), nullptr, 10), line.substr(a + 1, b - a - 1));
  }
  return true;
}

namespace {

// Forks the worker of slot w; its pid, or -1 with `error`.
pid_t spawn(const std::string& dir, const Planned& p, const std::vector<Job>& jobs, const ShardOptions& o, Shared& sh,
            int w, std::string& error) {
  sh.current[w].store(-1);
  std::fflush(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) worker(dir, p, jobs, o, sh, w, parent);
  if (pid < 0) error = std::string("fork: ") + std::strerror(errno);
  return pid;
}

// A worker of `slot` ended with `status`: the row of the run it was on, if it died on it.
void worker_ended(const std::string& dir, const std::vector<Job>& jobs, Shared& sh, int slot, int status,
                  ShardStats& stats) {
  const std::int64_t cur = sh.current[slot].load();
  if (cur < 0) return;  // between runs: nothing lost
  std::string why;
  const std::string lost = lost_status(status, why);
  if (lost.empty()) {
    stats.interrupted = true;  // stopped by a signal from outside: the run is repeated on restart
    return;
  }
  const Job& job = jobs[static_cast<std::size_t>(cur)];
  append_line(dir + "/results.csv", lost_row(*job.draw, job.mode, lost, why));
  ++stats.lost;
  sh.finished.fetch_add(1);
}

}  // namespace

bool run_shard(const std::string& dir, const ShardOptions& o, ShardStats& stats, std::string& error) {
  Planned p;
  if (!load_directory(dir, p, error)) return false;
  std::vector<std::pair<std::uint64_t, std::string>> done;
  if (!read_done(dir + "/results.csv", done, error)) return false;
  stats = ShardStats{};
  const std::vector<Job> jobs = pending_jobs(p, o, done, stats);
  void* mem = ::mmap(nullptr, sizeof(Shared), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (mem == MAP_FAILED) {
    error = std::string("mmap: ") + std::strerror(errno);
    return false;
  }
  Shared& sh = *new (mem) Shared;
  g_stop = 0;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  const int workers = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(std::min(o.jobs, kMaxWorkers)), jobs.size()));
  std::vector<pid_t> slot_pid(static_cast<std::size_t>(workers), -1);
  const auto t0 = Clock::now();
  auto last_report = t0;
  int live = 0;
  for (int w = 0; w < workers && error.empty(); ++w)
    if ((slot_pid[static_cast<std::size_t>(w)] = spawn(dir, p, jobs, o, sh, w, error)) > 0) ++live;
  while (live > 0) {
    if (g_stop != 0) sh.stop.store(1);
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) {
      ::usleep(50000);
      if (seconds_since(last_report) > 10.0) {
        stats.ran = sh.finished.load();
        progress(o, stats, jobs.size(), t0, false);
        last_report = Clock::now();
      }
      continue;
    }
    const auto it = std::find(slot_pid.begin(), slot_pid.end(), pid);
    if (it == slot_pid.end()) continue;
    const int slot = static_cast<int>(it - slot_pid.begin());
    --live;
    *it = -1;
    worker_ended(dir, jobs, sh, slot, status, stats);
    const bool clean = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (!clean && sh.stop.load() == 0 && sh.next.load() < jobs.size() && (*it = spawn(dir, p, jobs, o, sh, slot, error)) > 0)
      ++live;
  }
  stats.ran = sh.finished.load();
  sh.~Shared();
  ::munmap(mem, sizeof(Shared));
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  stats.interrupted = stats.interrupted || g_stop != 0;
  stats.elapsed_s = seconds_since(t0);
  progress(o, stats, jobs.size(), t0, true);
  return error.empty();
}

}  // namespace ff::campaign
