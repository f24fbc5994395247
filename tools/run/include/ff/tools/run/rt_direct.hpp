#pragma once
// The firmware loop in real time against the in-process simulator: the executive at
// the scenario's minor-frame rate on the hal::rt runtime. Host code, shared by `freefloat-fw --bus
// direct --realtime` and freefloat-jitter.
//
// Where the plant runs (DirectLoopOptions::plant):
//   kThread (default): on a plant thread beside the loop (rt::PlantLink: SPSC rings both
//     ways, SCHED_OTHER, optionally pinned to another CPU), as real drives run beside the
//     controller. One real-time cycle: take the newest measurement from the link and publish it on
//     the lockstep port ("bus"), Executive::step() (phases read, estimate, outer_law, inner_loop,
//     write, timed through executive::PhaseObserver), hand the port's command to the link ("bus"
//     again). The plant thread steps the plant once per command and publishes the next
//     measurement. Policy: the loop never waits for the plant (max_wait_ns 0): if the newest
//     measurement is not the one for this frame, the frame runs on the older one (the executive
//     carries the navigation sample forward by its age) and it is counted as stale.
//   kInline: the old way, everything on the real-time thread: publish the plant's state, step,
//     then Plant::advance over one minor frame ("plant" phase), for comparison.
// The cycle's own computation (CycleBody::own_compute_ns, the slip attribution) is the sum of its
// measured phases: read + estimate + outer_law + inner_loop + write + bus (+ plant when inline).
// The executive's clock is the simulated time, k·T1.
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ff/hal/linux/realtime.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/realtime/cycle_stats.hpp"
#include "ff/tools/realtime/ground_link.hpp"
#include "ff/tools/realtime/plant_link.hpp"

namespace ff::tools {

// The phases of CycleStats for the direct loop, in this order.
enum DirectPhase : std::size_t {
  kPhRead, kPhEstimate, kPhOuterLaw, kPhInnerLoop, kPhWrite, kPhBus, kPhPlant, kPhGround, kPhCount
};
[[nodiscard]] std::vector<std::string> direct_phase_names();

enum class PlantPlacement : std::uint8_t { kThread, kInline };
[[nodiscard]] const char* to_string(PlantPlacement p);

struct DirectLoopOptions {
  PlantPlacement plant = PlantPlacement::kThread;
  rt::PlantLinkConfig link;  // kThread: the plant thread's CPU, the bounded wait (0: none)
  // The ground link (--ground): telemetry, events and acknowledgements out, commands in, over UDP;
  // its share of the loop's work is the "ground" phase.
  bool ground = false;
  rt::GroundLinkConfig ground_link;
  // A test of the fault path without a bus: joint 1's velocity is NaN in the one frame at this
  // time (an invalid measurement: degraded until acknowledged), s after frame 0; < 0 never.
  double invalid_measurement_at_s = -1.0;
};

// The other CPU for the plant thread when the loop is pinned to `loop_cpu` (-1 if there is none).
[[nodiscard]] int other_cpu(int loop_cpu);

class DirectRtLoop {
 public:
  virtual ~DirectRtLoop() = default;
  // Builds the model, the executive (with its phase observer), the port and the plant, and starts
  // the plant thread (kThread; call it from a thread that is not real-time). Null with `error` set
  // if the scenario does not fit this build or the thread cannot start.
  static std::unique_ptr<DirectRtLoop> create(const description::Scenario& scenario, description::Mode mode,
                                              description::VelocityDrive drive, const rt::StatsConfig& stats,
                                              std::string& error, const DirectLoopOptions& options = {});
  // Runs `cycles` cycles on `task` (on the calling thread), carrying on the simulation where the
  // previous call stopped. `extra` (optional) sees every cycle's timing after stats().
  virtual hal::rt::RunStatus run(hal::rt::PeriodicTask& task, std::uint64_t cycles,
                                 hal::rt::CycleMonitor* extra = nullptr) = 0;
  [[nodiscard]] virtual rt::CycleStats& stats() = 0;
  [[nodiscard]] virtual std::uint64_t frames() const = 0;
  [[nodiscard]] virtual double max_position_error() const = 0;   // m, over the frames run
  [[nodiscard]] virtual double last_position_error() const = 0;  // m
  [[nodiscard]] virtual std::uint64_t executive_faults() const = 0;  // frames with a status other than ok
  [[nodiscard]] virtual std::uint64_t period_ns() const = 0;
  [[nodiscard]] virtual PlantPlacement plant_placement() const = 0;
  // kThread: the link's counters (stale / missing measurements, ...); null inline.
  [[nodiscard]] virtual const rt::PlantLink* link() const = 0;
  // The hand-off counters for TimingSummary::extra_counters (empty inline), and a one-line
  // description of where the plant ran.
  [[nodiscard]] std::vector<std::pair<std::string, std::uint64_t>> handoff_counters() const;
  [[nodiscard]] std::string plant_text() const;
  // Stops the plant thread (the destructor does too).
  virtual void stop_plant() = 0;
  // The ground link's counters (null without --ground); stop_ground() sends what is queued and ends it.
  [[nodiscard]] virtual const rt::GroundLink* ground() const = 0;
  virtual void stop_ground() = 0;
};

struct DirectRtOptions {
  description::Mode mode = description::Mode::kTorque;
  description::VelocityDrive drive = description::VelocityDrive::kIdeal;
  hal::rt::RealtimeConfig rt;
  DirectLoopOptions loop;
  bool plant_cpu_auto = true;  // pin the plant thread to other_cpu(rt.cpu) when rt.cpu is set (and loop.link.cpu is not)
  double duration_s = 0.0;   // 0: the scenario's duration
  std::string out_dir;       // summary.json, cycles.csv; empty: print only
};

// TimingSummary::notes for a run of `loop`: where the plant ran, what each phase holds.
[[nodiscard]] std::string direct_notes(const DirectRtLoop& loop);

// `freefloat-fw SCENARIO --bus direct --realtime`: returns the exit code (0 ok, 1 run failed or
// slip fault, 2 bad input).
int run_firmware_direct_realtime(const description::Scenario& scenario, const DirectRtOptions& options);

}  // namespace ff::tools
