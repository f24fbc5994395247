#pragma once
// The real-time runtime on Linux: a periodic task at absolute deadlines.
//
// Set-up (RealtimeRuntime::setup, on the thread that will run the loop, before the loop):
//   - SCHED_FIFO at RealtimeConfig::priority (sched_setscheduler on the calling thread);
//   - mlockall(MCL_CURRENT | MCL_FUTURE), then glibc's malloc told never to trim or mmap, so that
//     memory freed and taken again stays locked;
//   - the stack prefaulted: RealtimeConfig::prefault_stack_kib KiB touched page by page;
//   - CPU affinity to RealtimeConfig::cpu (sched_setaffinity);
//   - optionally /dev/cpu_dma_latency held at 0 µs (as cyclictest does), while the runtime lives.
//   Each setting the system refuses prints one warning naming it, e.g.
//     warning: SCHED_FIFO priority 80 refused (Operation not permitted): running SCHED_OTHER
//   and the run goes on; RealtimeSetup records what was obtained.
//
// The loop (PeriodicTask::run): deadlines d_k = t0 + k·period on the RtClock (CLOCK_MONOTONIC,
// clock_nanosleep with TIMER_ABSTIME: never a relative sleep). Each cycle sleeps until its
// deadline, runs the body, and reads the clock at the end.
//   Slip policy: a cycle that ends after the next deadline (end > d_{k+1}) is a slip. The loop
//   never runs two cycles back to back to catch up: the next deadline becomes the first period
//   boundary after the end, d_j with j the smallest index such that d_j >= end (so the deadlines
//   stay on the original grid), the slip is counted and the skipped boundaries are counted as
//   missed deadlines. A cycle that ends exactly on d_{k+1} is not a slip. With
//   max_consecutive_slips = m > 0, the m-th slip in a row stops the loop with
//   RunStatus::kSlipFault.
//   Slip attribution: a slip is caused by the task's own computation (an "overrun") when the
//   cycle's own compute time exceeded the period: the time the body reports through
//   CycleBody::own_compute_ns() (e.g. the sum of its measured phases: read, estimate, outer law,
//   inner loop, write), or, if the body measures none, wake-up to end. Every other slip is caused
//   by wake-up latency or preemption (LoopCounters::latency_slips): the computation alone fitted
//   in the period, the cycle still ended after the next deadline.
// Nothing in the loop allocates, throws or takes a lock.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace ff::hal::rt {

// The time source of the loop. The Linux one is MonotonicClock; tests use a clock that jumps.
class RtClock {
 public:
  virtual ~RtClock() = default;
  [[nodiscard]] virtual std::uint64_t now_ns() = 0;
  // Returns at or after `deadline_ns` (absolute, on the clock of now_ns()).
  virtual void sleep_until(std::uint64_t deadline_ns) = 0;
};

class MonotonicClock final : public RtClock {
 public:
  [[nodiscard]] std::uint64_t now_ns() override;
  void sleep_until(std::uint64_t deadline_ns) override;  // clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME), EINTR resumed
};

// CLOCK_MONOTONIC in ns (vDSO, no system call on x86-64).
[[nodiscard]] std::uint64_t monotonic_ns();

// The operating-system settings, behind an interface so that a test can fake a refusal. Each
// returns 0 or the errno of the refusal. They apply to the calling thread (memory: the process).
class RtOs {
 public:
  virtual ~RtOs() = default;
  virtual int set_fifo(int priority) = 0;
  virtual int lock_memory() = 0;
  virtual int set_affinity(int cpu) = 0;
  // Holds the PM QoS CPU DMA latency at `us` while the returned handle is open (>= 0), or -errno.
  virtual int hold_cpu_dma_latency(int us) = 0;
  virtual void release_cpu_dma_latency(int handle) = 0;
  // What the calling thread runs with now: policy (SCHED_FIFO, SCHED_OTHER, ...) and priority.
  virtual void current_policy(int& policy, int& priority) = 0;
};

class LinuxOs final : public RtOs {
 public:
  int set_fifo(int priority) override;
  int lock_memory() override;
  int set_affinity(int cpu) override;
  int hold_cpu_dma_latency(int us) override;
  void release_cpu_dma_latency(int handle) override;
  void current_policy(int& policy, int& priority) override;
};

struct RealtimeConfig {
  std::uint64_t period_ns = 1'000'000;
  int priority = 80;                      // SCHED_FIFO priority 1..99; 0: stay SCHED_OTHER
  bool lock_memory = true;                // mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t prefault_stack_kib = 512;   // 0: none
  int cpu = -1;                           // pin to this CPU; -1: no affinity
  bool cpu_dma_latency_zero = false;      // hold /dev/cpu_dma_latency at 0 µs
  std::uint32_t max_consecutive_slips = 0;  // the m-th slip in a row faults; 0: no limit
};

// What the set-up obtained.
struct RealtimeSetup {
  bool fifo = false;
  int policy = 0;               // sched_getscheduler after the set-up
  int priority = 0;             // its priority
  bool memory_locked = false;
  std::size_t stack_prefaulted_kib = 0;
  int cpu = -1;                 // pinned to; -1: not pinned
  bool cpu_dma_latency_held = false;
  std::vector<std::string> warnings;  // one per refused setting, as printed
  // "SCHED_FIFO priority 80" or "SCHED_OTHER"
  [[nodiscard]] std::string policy_text() const;
};

[[nodiscard]] const char* policy_name(int policy);

// Applies a RealtimeConfig on the calling thread and undoes what needs undoing (the DMA latency
// handle) on destruction. Warnings go to `warn` (nullptr: recorded only).
class RealtimeRuntime {
 public:
  explicit RealtimeRuntime(RtOs& os, std::FILE* warn = stderr) : os_(os), warn_(warn) {}
  ~RealtimeRuntime();
  RealtimeRuntime(const RealtimeRuntime&) = delete;
  RealtimeRuntime& operator=(const RealtimeRuntime&) = delete;

  const RealtimeSetup& setup(const RealtimeConfig& config);
  [[nodiscard]] const RealtimeSetup& result() const { return setup_; }

 private:
  void warn(std::string text);
  RtOs& os_;
  std::FILE* warn_;
  RealtimeSetup setup_;
  int dma_handle_ = -1;
};

// Touches `kib` KiB of the calling thread's stack, page by page, so that the loop takes no stack
// page fault.
void prefault_stack(std::size_t kib);
// Size of the calling thread's stack in KiB (0 if unknown).
[[nodiscard]] std::size_t stack_size_kib();

// ---- the periodic loop ----

struct CycleTiming {
  std::uint64_t index = 0;        // cycle number, 0, 1, ... (cycles that ran, not deadlines)
  std::uint64_t deadline_ns = 0;  // scheduled wake-up
  std::uint64_t wake_ns = 0;      // actual wake-up (clock read after the sleep)
  std::uint64_t end_ns = 0;       // clock read after the body
  std::uint64_t next_deadline_ns = 0;
  bool slipped = false;           // end > the deadline after this one
  bool overrun = false;           // slipped, and own_compute_ns > period: caused by its own computation
  std::uint64_t missed = 0;       // deadlines skipped by this cycle's slip
  std::uint64_t own_compute_ns = 0;  // the body's own computation this cycle (see CycleBody::own_compute_ns)
  // A slip caused by wake-up latency or preemption, not by the computation.
  [[nodiscard]] bool latency_slip() const { return slipped && !overrun; }
  [[nodiscard]] std::int64_t latency_ns() const {
    return static_cast<std::int64_t>(wake_ns) - static_cast<std::int64_t>(deadline_ns);
  }
};

class CycleBody {
 public:
  static constexpr std::uint64_t kNotMeasured = ~std::uint64_t{0};
  // One cycle; `t` has index, deadline_ns and wake_ns set. Return false to stop the loop.
  virtual bool cycle(const CycleTiming& t) = 0;
  // Asked once after each cycle(): the time the cycle spent in its own computation, as the body
  // measured it (the sum of its phases, without the gaps between them); kNotMeasured: the loop
  // takes wake-up to end.
  [[nodiscard]] virtual std::uint64_t own_compute_ns() const { return kNotMeasured; }

 protected:
  ~CycleBody() = default;
};

// Sees every cycle's timing after the body ran (instrumentation). Must not allocate or block.
class CycleMonitor {
 public:
  virtual void on_cycle(const CycleTiming& t) = 0;

 protected:
  ~CycleMonitor() = default;
};

enum class RunStatus : std::uint8_t {
  kCompleted,   // max_cycles ran
  kStopped,     // the body returned false or request_stop() was called
  kSlipFault,   // max_consecutive_slips slips in a row
};
[[nodiscard]] const char* to_string(RunStatus s);

struct LoopCounters {
  std::uint64_t cycles = 0;
  std::uint64_t slips = 0;
  std::uint64_t overruns = 0;       // slips caused by the own computation (own_compute_ns > period)
  std::uint64_t latency_slips = 0;  // slips caused by wake-up latency / preemption (slips - overruns)
  std::uint64_t missed_deadlines = 0;
  std::uint32_t consecutive_slips = 0;
  std::uint32_t max_consecutive_slips = 0;
};

class PeriodicTask {
 public:
  PeriodicTask(RtClock& clock, std::uint64_t period_ns, std::uint32_t max_consecutive_slips = 0)
      : clock_(clock), period_(period_ns), slip_limit_(max_consecutive_slips) {}

  // Runs until max_cycles cycles ran (0: no limit), the body returns false, request_stop() or a
  // slip fault. The first deadline is `first_deadline_ns` (0: one period after now). Counters
  // accumulate over calls; the deadline grid restarts at each call.
  RunStatus run(CycleBody& body, std::uint64_t max_cycles, CycleMonitor* monitor = nullptr,
                std::uint64_t first_deadline_ns = 0);
  // From another thread or a signal handler.
  void request_stop() { stop_.store(true, std::memory_order_relaxed); }

  [[nodiscard]] const LoopCounters& counters() const { return counters_; }
  [[nodiscard]] std::uint64_t next_deadline_ns() const { return next_deadline_; }
  [[nodiscard]] std::uint64_t period_ns() const { return period_; }

 private:
  RtClock& clock_;
  std::uint64_t period_;
  std::uint32_t slip_limit_;
  std::atomic<bool> stop_{false};
  LoopCounters counters_{};
  std::uint64_t next_deadline_ = 0;
};

}  // namespace ff::hal::rt
