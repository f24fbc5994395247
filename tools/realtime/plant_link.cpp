#include "ff/tools/realtime/plant_link.hpp"

#include <linux/futex.h>
#include <sched.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "ff/hal/linux/realtime.hpp"

namespace ff::tools::rt {

namespace {

// The futex word is the 32-bit value of a std::atomic<std::uint32_t> (lock-free, same layout).
static_assert(sizeof(std::atomic<std::uint32_t>) == sizeof(std::uint32_t));
static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

void futex_wake(std::atomic<std::uint32_t>& word) {
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): futex(2) takes the word's address; a lock-free atomic<uint32_t> is that word (static_assert above)
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE_PRIVATE, 1, nullptr, nullptr, 0);
}

// Sleeps while `word` == `expected`, at most `timeout_ns`.
void futex_wait(std::atomic<std::uint32_t>& word, std::uint32_t expected, std::uint64_t timeout_ns) {
  const timespec ts{static_cast<time_t>(timeout_ns / 1'000'000'000ull), static_cast<long>(timeout_ns % 1'000'000'000ull)};
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-reinterpret-cast): as in futex_wake()
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT_PRIVATE, expected, &ts, nullptr, 0);
}

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

}  // namespace

const char* to_string(Freshness f) {
  switch (f) {
    case Freshness::kFresh: return "fresh";
    case Freshness::kStale: return "stale";
    case Freshness::kMissing: return "missing";
  }
  return "unknown";
}

PlantLink::PlantLink(const PlantLinkConfig& c)
    : config_(c), measurements_(c.capacity), commands_(c.capacity) {}

PlantLink::~PlantLink() { stop(); }

bool PlantLink::start(PlantSide& plant, std::string& error) {
  if (thread_.joinable()) {
    error = "the plant thread runs already";
    return false;
  }
  plant_ = &plant;
  stop_.store(false);
  steps_.store(0);
  PlantMeasurement m;
  plant.measure(m);
  m.sequence = 0;
  if (!measurements_.try_push(m)) {
    error = "the measurement ring is full before the start";
    return false;
  }
  settled_.store(false);
  thread_ = std::thread([this] { run(); });
  while (!settled_.load(std::memory_order_acquire)) std::this_thread::yield();
  return true;
}

void PlantLink::stop() {
  if (!thread_.joinable()) return;
  stop_.store(true, std::memory_order_seq_cst);
  bell_.fetch_add(1, std::memory_order_seq_cst);
  futex_wake(bell_);
  thread_.join();
}

std::string PlantLink::plant_warning() const {
  std::string w;
  if (priority_errno_.load() != 0)
    w = "plant thread: SCHED_FIFO priority " + std::to_string(config_.priority) + " refused (" +
        std::strerror(priority_errno_.load()) + "): running SCHED_OTHER";
  if (affinity_refused_.load())
    w += (w.empty() ? "" : "; ") + std::string("plant thread: CPU affinity to CPU ") + std::to_string(config_.cpu) +
         " refused (" + std::strerror(affinity_errno_.load()) + "): running unpinned";
  return w;
}

void PlantLink::run() {
  // A thread inherits its creator's policy: the plant must never compete with the loop.
  sched_param p{};
  p.sched_priority = 0;
  sched_setscheduler(0, SCHED_OTHER, &p);
  if (config_.priority > 0) {
    p.sched_priority = config_.priority;
    if (sched_setscheduler(0, SCHED_FIFO, &p) != 0) priority_errno_.store(errno);
  }
  if (config_.cpu >= 0) {
    if (config_.cpu < CPU_SETSIZE) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(static_cast<std::size_t>(config_.cpu), &set);
      if (sched_setaffinity(0, sizeof set, &set) == 0) {
        plant_cpu_.store(config_.cpu, std::memory_order_release);
      } else {
        affinity_errno_.store(errno);
        affinity_refused_.store(true);
      }
    } else {
      affinity_errno_.store(EINVAL);
      affinity_refused_.store(true);
    }
  }
  settled_.store(true, std::memory_order_release);
  PlantCommand c;
  PlantMeasurement m;
  for (;;) {
    if (commands_.try_pop(c)) {
      plant_->advance(c);
      plant_->measure(m);
      m.sequence = c.sequence + 1;
      measurements_.try_push(m);  // a full ring drops it (counted by the ring): the loop is not reading
      steps_.fetch_add(1, std::memory_order_release);
      continue;
    }
    if (stop_.load(std::memory_order_seq_cst)) break;
    if (config_.poll_ns > 0) {
      const timespec ts{static_cast<time_t>(config_.poll_ns / 1'000'000'000ull),
                        static_cast<long>(config_.poll_ns % 1'000'000'000ull)};
      nanosleep(&ts, nullptr);
      continue;
    }
    // Sleep until the doorbell rings. Announce the sleep before reading the bell, and look at the
    // ring once more after: a command pushed in between either shows here or finds us announced.
    sleeping_.store(1, std::memory_order_seq_cst);
    const std::uint32_t b = bell_.load(std::memory_order_seq_cst);
    if (commands_.size() == 0 && !stop_.load(std::memory_order_seq_cst)) futex_wait(bell_, b, 100'000'000ull);
    sleeping_.store(0, std::memory_order_relaxed);
  }
}

void PlantLink::drain() {
  PlantMeasurement m;
  while (measurements_.try_pop(m)) {
    latest_ = m;
    have_latest_ = true;
  }
}

Freshness PlantLink::take_measurement(std::uint64_t sequence, const PlantMeasurement*& out) {
  ++counters_.takes;
  drain();
  if ((!have_latest_ || latest_.sequence < sequence) && config_.max_wait_ns > 0) {
    ++counters_.waits;
    const std::uint64_t until = hal::rt::monotonic_ns() + config_.max_wait_ns;
    for (unsigned spin = 0; !have_latest_ || latest_.sequence < sequence; ++spin) {
      if (hal::rt::monotonic_ns() >= until) break;
      cpu_relax();
      // Let a plant thread on this CPU run (when this thread is not SCHED_FIFO above it).
      if ((spin & 63u) == 63u) sched_yield();
      drain();
    }
  }
  out = have_latest_ ? &latest_ : nullptr;
  if (!have_latest_) {
    ++counters_.missing;
    return Freshness::kMissing;
  }
  if (latest_.sequence < sequence) {
    ++counters_.stale;
    return Freshness::kStale;
  }
  ++counters_.fresh;
  return Freshness::kFresh;
}

bool PlantLink::send_command(const PlantCommand& command) {
  if (!commands_.try_push(command)) {
    ++counters_.commands_dropped;
    return false;
  }
  ++counters_.commands_sent;
  if (config_.poll_ns > 0) return true;  // the plant thread polls: no system call here
  bell_.fetch_add(1, std::memory_order_seq_cst);
  if (sleeping_.load(std::memory_order_seq_cst) != 0) {
    futex_wake(bell_);
    ++counters_.wakes;
  }
  return true;
}

}  // namespace ff::tools::rt
