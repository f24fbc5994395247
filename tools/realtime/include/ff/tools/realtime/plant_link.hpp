#pragma once
// The plant beside the real-time loop: a plant thread that exchanges commands and measurements
// with the real-time thread through two lock-free SPSC rings, the way real drives run beside the
// controller. The real-time thread then does only the firmware's own work. A host tool (the
// simulator's side of the direct real-time run), not a port: it carries the HAL's measurement
// types (ff/hal/joint_io.hpp, ff/hal/navigation.hpp) by value.
//
// The plant thread (SCHED_OTHER unless PlantLinkConfig::priority says otherwise, optionally
// pinned to a CPU of its own) steps the plant once per
// command it receives, in order: after command k it publishes measurement k+1 (the state one
// frame later), so the plant's time is the number of commands applied, as a drive sampling at the
// controller's SYNC. Measurement 0 (the initial state) is taken by start() before the thread runs.
//
// Read policy of the real-time side (take_measurement(k)): drain the measurement ring and keep the
// newest. If it is measurement k (the plant applied command k-1 in time), it is fresh. If it is
// older (the plant thread is late), the real-time side waits for k for at most max_wait_ns
// (default 0: it never waits) and then runs on the newest it has, which is counted as a stale
// measurement; with none at all it is counted as missing. The firmware never blocks on the plant.
//
// Commands: send_command() pushes into the ring; a full ring drops the command and counts it. How
// the plant thread learns of a command (PlantLinkConfig::poll_ns):
//   poll_ns > 0 (default 100 us): it polls the ring every poll_ns (clock_nanosleep), so the
//     real-time side makes no system call at all; the measurement is up to poll_ns later.
//   poll_ns == 0: a futex doorbell: the real-time side makes one FUTEX_WAKE system call per
//     command while the plant thread sleeps (on a VM that wake, an IPI to the other CPU, measured
//     3-18 us of the real-time cycle).
// Nothing on the real-time side allocates, throws or takes a lock.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <thread>

#include "ff/hal/joint_io.hpp"
#include "ff/hal/navigation.hpp"
#include "ff/tools/realtime/spsc_ring.hpp"

namespace ff::tools::rt {

inline constexpr std::size_t kLinkMaxJoints = 16;

struct PlantMeasurement {
  std::uint64_t sequence = 0;  // the frame it is for: the state after commands 0..sequence-1
  std::uint64_t stamp_ns = 0;  // the plant's time when it was taken
  std::uint32_t joint_count = 0;
  std::array<hal::JointMeasurement, kLinkMaxJoints> joints{};
  hal::BaseNavState nav{};
};

struct PlantCommand {
  std::uint64_t sequence = 0;  // the frame that computed it
  hal::CommandMode mode = hal::CommandMode::kTorque;
  std::uint32_t joint_count = 0;
  std::array<double, kLinkMaxJoints> value{};
};

// The plant, as the plant thread sees it. Called on one thread at a time only: measure() once by
// start() on the caller's thread, then measure() and advance() on the plant thread.
class PlantSide {
 public:
  virtual ~PlantSide() = default;
  // The measurement of the current state (everything but `sequence`, which the link sets).
  virtual void measure(PlantMeasurement& out) = 0;
  // One frame of the plant under `command`.
  virtual void advance(const PlantCommand& command) = 0;
};

struct PlantLinkConfig {
  std::size_t capacity = 256;     // of each ring (a power of two at least)
  int cpu = -1;                   // pin the plant thread to this CPU; -1: no affinity
  std::uint64_t max_wait_ns = 0;  // bounded wait for the matching measurement; 0: never wait
  std::uint64_t poll_ns = 100'000;  // the plant thread polls the command ring this often; 0: futex doorbell
  int priority = 0;               // 0: SCHED_OTHER (normal); 1..99: SCHED_FIFO at this priority
};

enum class Freshness : std::uint8_t {
  kFresh,    // the measurement for the frame asked for
  kStale,    // an older one: the plant thread had not applied the previous command yet
  kMissing,  // none at all yet
};
[[nodiscard]] const char* to_string(Freshness f);

// Counters of the real-time side (read them from that thread, or after stop()).
struct PlantLinkCounters {
  std::uint64_t takes = 0;
  std::uint64_t fresh = 0;
  std::uint64_t stale = 0;
  std::uint64_t missing = 0;
  std::uint64_t waits = 0;          // takes that had to wait (max_wait_ns > 0), fresh in the end or not
  std::uint64_t commands_sent = 0;
  std::uint64_t commands_dropped = 0;  // the command ring was full
  std::uint64_t wakes = 0;          // FUTEX_WAKE calls (the plant thread was asleep)
};

// NOLINTNEXTLINE(clang-analyzer-optin.performance.Padding): the padding is on purpose, alignas(64) keeps the words each thread writes (bell_, sleeping_, the rings) on their own cache lines
class PlantLink {
 public:
  explicit PlantLink(const PlantLinkConfig& config = {});
  ~PlantLink();
  PlantLink(const PlantLink&) = delete;
  PlantLink& operator=(const PlantLink&) = delete;

  // Takes measurement 0 on the calling thread, then starts the plant thread. From a thread that
  // is not real-time (the plant thread sets itself SCHED_OTHER in any case). False with `error`
  // if the thread cannot start or the link runs already.
  bool start(PlantSide& plant, std::string& error);
  // Stops and joins the plant thread (the commands still queued are applied first).
  void stop();
  [[nodiscard]] bool running() const { return thread_.joinable(); }

  // ---- the real-time side ----
  // The newest measurement, `out` pointing at it (valid until the next call), and how it relates
  // to frame `sequence`.
  Freshness take_measurement(std::uint64_t sequence, const PlantMeasurement*& out);
  // False if the ring was full (the command is dropped and counted).
  bool send_command(const PlantCommand& command);
  [[nodiscard]] const PlantLinkCounters& counters() const { return counters_; }

  // ---- the plant side, from any thread ----
  [[nodiscard]] std::uint64_t plant_steps() const { return steps_.load(std::memory_order_acquire); }
  [[nodiscard]] std::uint64_t measurements_dropped() const { return measurements_.dropped(); }
  // The CPU the plant thread runs pinned to (-1: not pinned), and the warning if pinning was
  // refused (empty otherwise); valid once start() returned.
  [[nodiscard]] int plant_cpu() const { return plant_cpu_.load(std::memory_order_acquire); }
  [[nodiscard]] std::string plant_warning() const;
  [[nodiscard]] const PlantLinkConfig& config() const { return config_; }

 private:
  void run();
  void drain();

  PlantLinkConfig config_;
  SpscRing<PlantMeasurement> measurements_;
  SpscRing<PlantCommand> commands_;
  PlantSide* plant_ = nullptr;
  std::thread thread_;
  // the real-time side
  PlantMeasurement latest_{};
  bool have_latest_ = false;
  PlantLinkCounters counters_{};
  // the doorbell (a futex word) and the plant thread's state
  alignas(64) std::atomic<std::uint32_t> bell_{0};
  alignas(64) std::atomic<std::uint32_t> sleeping_{0};
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> steps_{0};
  std::atomic<int> plant_cpu_{-1};
  std::atomic<bool> affinity_refused_{false};
  std::atomic<int> affinity_errno_{0};
  std::atomic<int> priority_errno_{0};
  std::atomic<bool> settled_{false};  // the plant thread has applied its policy and affinity
};

}  // namespace ff::tools::rt
