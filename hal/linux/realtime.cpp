#include "ff/hal/linux/realtime.hpp"

#include <alloca.h>
#include <fcntl.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

namespace ff::hal::rt {

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

std::uint64_t MonotonicClock::now_ns() { return monotonic_ns(); }

void MonotonicClock::sleep_until(std::uint64_t deadline_ns) {
  const timespec ts{static_cast<time_t>(deadline_ns / 1'000'000'000ull),
                    static_cast<long>(deadline_ns % 1'000'000'000ull)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

// ---- LinuxOs ----

int LinuxOs::set_fifo(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  return sched_setscheduler(0, SCHED_FIFO, &p) == 0 ? 0 : errno;
}

int LinuxOs::lock_memory() {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) return errno;
  // Keep freed memory in the process (and so locked): no trimming, no mmap'd chunks.
  mallopt(M_TRIM_THRESHOLD, -1);
  mallopt(M_MMAP_MAX, 0);
  return 0;
}

int LinuxOs::set_affinity(int cpu) {
  if (cpu < 0 || cpu >= CPU_SETSIZE) return EINVAL;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  return sched_setaffinity(0, sizeof set, &set) == 0 ? 0 : errno;
}

int LinuxOs::hold_cpu_dma_latency(int us) {
  const int fd = open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd < 0) return -errno;
  const std::int32_t v = us;
  if (write(fd, &v, sizeof v) != static_cast<ssize_t>(sizeof v)) {
    const int e = errno;
    close(fd);
    return -e;
  }
  return fd;
}

void LinuxOs::release_cpu_dma_latency(int handle) {
  if (handle >= 0) close(handle);
}

void LinuxOs::current_policy(int& policy, int& priority) {
  policy = sched_getscheduler(0);
  sched_param p{};
  priority = sched_getparam(0, &p) == 0 ? p.sched_priority : 0;
}

// ---- set-up ----

const char* policy_name(int policy) {
  switch (policy) {
    case SCHED_OTHER: return "SCHED_OTHER";
    case SCHED_FIFO: return "SCHED_FIFO";
    case SCHED_RR: return "SCHED_RR";
    case SCHED_BATCH: return "SCHED_BATCH";
    case SCHED_IDLE: return "SCHED_IDLE";
    default: return "unknown";
  }
}

std::string RealtimeSetup::policy_text() const {
  std::string s = policy_name(policy);
  if (policy == SCHED_FIFO || policy == SCHED_RR) s += " priority " + std::to_string(priority);
  return s;
}

std::size_t stack_size_kib() {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) return 0;
  void* base = nullptr;
  std::size_t size = 0;
  const bool ok = pthread_attr_getstack(&attr, &base, &size) == 0;
  (void)pthread_attr_destroy(&attr);
  return ok ? size / 1024 : 0;
}

__attribute__((noinline)) void prefault_stack(std::size_t kib) {
  if (kib == 0) return;
  const std::size_t bytes = kib * 1024;
  // cppcheck-suppress allocaCalled ; touching a run-time-sized stack area is the point (bounded in setup)
  auto* p = static_cast<volatile unsigned char*>(alloca(bytes));
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE) > 0 ? sysconf(_SC_PAGESIZE) : 4096);
  for (std::size_t i = 0; i < bytes; i += page) p[i] = 0;
  p[bytes - 1] = 0;
}

RealtimeRuntime::~RealtimeRuntime() {
  if (dma_handle_ >= 0) os_.release_cpu_dma_latency(dma_handle_);
}

void RealtimeRuntime::warn(std::string text) {
  if (warn_ != nullptr) (void)std::fprintf(warn_, "warning: %s\n", text.c_str());
  setup_.warnings.push_back(std::move(text));
}

const RealtimeSetup& RealtimeRuntime::setup(const RealtimeConfig& c) {
  if (dma_handle_ >= 0) os_.release_cpu_dma_latency(dma_handle_);
  dma_handle_ = -1;
  setup_ = {};
  if (c.lock_memory) {
    if (const int e = os_.lock_memory(); e != 0)
      warn(std::string("mlockall(MCL_CURRENT | MCL_FUTURE) refused (") + std::strerror(e) +
           "): memory not locked, page faults possible in the loop");
    else
      setup_.memory_locked = true;
  }
  if (c.cpu >= 0) {
    if (const int e = os_.set_affinity(c.cpu); e != 0)
      warn("CPU affinity to CPU " + std::to_string(c.cpu) + " refused (" + std::strerror(e) + "): running unpinned");
    else
      setup_.cpu = c.cpu;
  }
  if (c.cpu_dma_latency_zero) {
    const int h = os_.hold_cpu_dma_latency(0);
    if (h < 0)
      warn(std::string("/dev/cpu_dma_latency 0 us refused (") + std::strerror(-h) + "): power management not held off");
    else {
      dma_handle_ = h;
      setup_.cpu_dma_latency_held = true;
    }
  }
  if (c.priority > 0) {
    if (const int e = os_.set_fifo(c.priority); e != 0) {
      int policy = 0;
      int prio = 0;
      os_.current_policy(policy, prio);
      warn("SCHED_FIFO priority " + std::to_string(c.priority) + " refused (" + std::strerror(e) + "): running " +
           policy_name(policy));
    }
  }
  os_.current_policy(setup_.policy, setup_.priority);
  setup_.fifo = setup_.policy == SCHED_FIFO;
  // Last, with the final policy: the stack the loop will use. Touching more than this thread's
  // stack would overflow it (SIGSEGV): clamp to its size less a margin for the frames in use.
  std::size_t kib = c.prefault_stack_kib;
  const std::size_t limit_kib = stack_size_kib();
  constexpr std::size_t kMarginKib = 64;
  if (limit_kib > 0) {
    const std::size_t max_kib = limit_kib > kMarginKib ? limit_kib - kMarginKib : 0;
    if (kib > max_kib) {
      warn("stack prefault of " + std::to_string(kib) + " KiB exceeds this thread's " + std::to_string(limit_kib) +
           " KiB stack: prefaulting " + std::to_string(max_kib) + " KiB");
      kib = max_kib;
    }
  }
  prefault_stack(kib);
  setup_.stack_prefaulted_kib = kib;
  return setup_;
}

// ---- the loop ----

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kCompleted: return "completed";
    case RunStatus::kStopped: return "stopped";
    case RunStatus::kSlipFault: return "slip fault: too many consecutive slips";
  }
  return "unknown";
}

RunStatus PeriodicTask::run(CycleBody& body, std::uint64_t max_cycles, CycleMonitor* monitor,
                            std::uint64_t first_deadline_ns) {
  stop_.store(false, std::memory_order_relaxed);
  std::uint64_t deadline = first_deadline_ns != 0 ? first_deadline_ns : clock_.now_ns() + period_;
  counters_.consecutive_slips = 0;
  for (std::uint64_t k = 0; max_cycles == 0 || k < max_cycles; ++k) {
    if (stop_.load(std::memory_order_relaxed)) {
      next_deadline_ = deadline;
      return RunStatus::kStopped;
    }
    clock_.sleep_until(deadline);
    CycleTiming t;
    t.index = counters_.cycles;
    t.deadline_ns = deadline;
    t.wake_ns = clock_.now_ns();
    const bool go_on = body.cycle(t);
    t.end_ns = clock_.now_ns();
    const std::uint64_t own = body.own_compute_ns();
    t.own_compute_ns = own != CycleBody::kNotMeasured ? own : (t.end_ns >= t.wake_ns ? t.end_ns - t.wake_ns : 0);
    ++counters_.cycles;
    std::uint64_t next = deadline + period_;
    if (t.end_ns > next) {
      // Skip to the first boundary of the grid at or after the end.
      const std::uint64_t boundaries = (t.end_ns - deadline + period_ - 1) / period_;  // >= 2
      next = deadline + boundaries * period_;
      t.slipped = true;
      t.missed = boundaries - 1;
      t.overrun = t.own_compute_ns > period_;
      ++counters_.slips;
      counters_.missed_deadlines += t.missed;
      if (t.overrun)
        ++counters_.overruns;
      else
        ++counters_.latency_slips;
      ++counters_.consecutive_slips;
      if (counters_.consecutive_slips > counters_.max_consecutive_slips)
        counters_.max_consecutive_slips = counters_.consecutive_slips;
    } else {
      counters_.consecutive_slips = 0;
    }
    t.next_deadline_ns = next;
    deadline = next;
    next_deadline_ = next;
    if (monitor != nullptr) monitor->on_cycle(t);
    if (slip_limit_ != 0 && counters_.consecutive_slips >= slip_limit_) return RunStatus::kSlipFault;
    if (!go_on) return RunStatus::kStopped;
  }
  next_deadline_ = deadline;
  return RunStatus::kCompleted;
}

}  // namespace ff::hal::rt
