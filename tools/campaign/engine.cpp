// A shard's runs on J workers: one forked process per (run, mode), so that a run that crashes
// or hangs costs only its own row, and the parent holds nothing a run could corrupt.
#include "ff/tools/campaign/engine.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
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

// The worker: runs one (run, mode), appends its rows, exits. Exit code 0: the row is written.
[[noreturn]] void work(const std::string& dir, const Planned& p, const Job& job, const ShardOptions& o) {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  ::alarm(static_cast<unsigned>(o.timeout_s));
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
  const bool ok = append_line(dir + "/results.csv", result_row(p.campaign, *job.draw, job.mode, s, r));
  std::fflush(nullptr);
  ::_exit(ok ? 0 : 1);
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

bool run_shard(const std::string& dir, const ShardOptions& o, ShardStats& stats, std::string& error) {
  Planned p;
  if (!load_directory(dir, p, error)) return false;
  std::vector<std::pair<std::uint64_t, std::string>> done;
  if (!read_done(dir + "/results.csv", done, error)) return false;
  stats = ShardStats{};
  const std::vector<Job> jobs = pending_jobs(p, o, done, stats);
  g_stop = 0;
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  std::map<pid_t, Job> running;
  const auto t0 = Clock::now();
  auto last_report = t0;
  std::size_t next = 0;
  while ((next < jobs.size() && g_stop == 0) || !running.empty()) {
    while (g_stop == 0 && next < jobs.size() && static_cast<int>(running.size()) < o.jobs) {
      std::fflush(nullptr);
      const pid_t pid = ::fork();
      if (pid == 0) work(dir, p, jobs[next], o);
      if (pid < 0) {
        error = std::string("fork: ") + std::strerror(errno);
        g_stop = 1;
        break;
      }
      running[pid] = jobs[next++];
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) continue;  // EINTR (a stop signal): the loop stops starting workers
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    std::string why;
    const std::string lost = lost_status(status, why);
    if (!lost.empty()) append_line(dir + "/results.csv", lost_row(*it->second.draw, it->second.mode, lost, why));
    if (lost.empty() && !WIFEXITED(status)) stats.interrupted = true;
    else ++stats.ran;
    if (!lost.empty()) ++stats.lost;
    running.erase(it);
    if (seconds_since(last_report) > 10.0) {
      progress(o, stats, jobs.size(), t0, false);
      last_report = Clock::now();
    }
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  stats.interrupted = stats.interrupted || g_stop != 0;
  stats.elapsed_s = seconds_since(t0);
  progress(o, stats, jobs.size(), t0, true);
  return error.empty();
}

}  // namespace ff::campaign
