#include "ff/firmware/app/controller.hpp"

#include <cstdio>

#include "ff/firmware/joint_counts.hpp"

namespace ff::app {

const char* to_string(CycleOutcome o) {
  switch (o) {
    case CycleOutcome::kNotOperational: return "not operational";
    case CycleOutcome::kWarmingUp: return "warming up";
    case CycleOutcome::kWarmupFailed: return "warm-up failed";
    case CycleOutcome::kStepped: return "stepped";
  }
  return "unknown";
}

namespace {
template <int N>
canopen::MasterConfig master_config(const ControllerConfig<N>& c) {
  canopen::MasterConfig m = c.master;
  m.mode = c.executive.mode == executive::InputMode::kVelocity ? hal::CommandMode::kVelocity : hal::CommandMode::kTorque;
  m.cycle_period_s = c.executive.inner_period;
  return m;
}
}  // namespace

template <int N>
Controller<N>::Controller(const model::ModelParams<N>& params, const ControllerConfig<N>& config, hal::CanPort& bus,
                          executive::PhaseObserver* observer)
    : config_(config),
      model_(params),
      master_(std::in_place, bus, master_config(config)),
      executive_(model_, config_.executive, bus_ports(observer), config_.faults) {}

template <int N>
Controller<N>::Controller(const model::ModelParams<N>& params, const ControllerConfig<N>& config,
                          std::span<hal::CanPort* const> buses, executive::PhaseObserver* observer)
    : config_(config),
      model_(params),
      master_(std::in_place, buses, master_config(config)),
      executive_(model_, config_.executive, bus_ports(observer), config_.faults) {}

template <int N>
Controller<N>::Controller(const model::ModelParams<N>& params, const ControllerConfig<N>& config,
                          const executive::Ports& ports)
    : config_(config),
      model_(params),
      executive_(model_, config_.executive,
                 executive::Ports{ports.joints, ports.navigation, ports.clock != nullptr ? ports.clock : &clock_,
                                  ports.drive_control, ports.link, ports.phase_observer},
                 config_.faults),
      // Without a bus nothing has to arrive or warm up: frame 0 is the first cycle.
      running_(true) {}

template <int N>
executive::Ports Controller<N>::bus_ports(executive::PhaseObserver* observer) {
  canopen::CanopenMaster<N>& m = *master_;
  return executive::Ports{&m, &m, &clock_, &m, &m, observer};
}

template <int N>
executive::ExecutiveStatus Controller<N>::init() {
  warmup_cycles_ = 0;
  startup_ticks_ = 0;
  slip_run_ = 0;
  running_ = !master_.has_value();
  return executive_.init();
}

template <int N>
void Controller<N>::startup_tick(std::uint64_t now_ns) {
  if (!master_ || operational() || failed()) return;
  clock_.set(now_ns);
  now_ns_ = now_ns;
  master_->poll(now_ns);
  ++startup_ticks_;
}

template <int N>
bool Controller<N>::operational() const {
  return !master_ || master_->phase() == canopen::MasterPhase::kOperational;
}

template <int N>
bool Controller<N>::failed() const {
  return master_ && master_->phase() == canopen::MasterPhase::kFailed;
}

template <int N>
void Controller<N>::describe_failure(char* out, std::size_t size) const {
  if (size == 0) return;
  if (failed()) {
    canopen::describe(master_->fault(), out, size);
  } else if (!operational()) {
    (void)std::snprintf(out, size, "start-up did not finish after %llu ms", static_cast<unsigned long long>(startup_ticks_));
  } else if (!running_ && warmup_cycles_ > config_.warmup_cycle_limit) {
    (void)std::snprintf(out, size, "warm-up: the measurements were not complete after %u cycles",
                  static_cast<unsigned>(warmup_cycles_));
  } else {
    out[0] = '\0';
  }
}

template <int N>
void Controller<N>::begin_cycle(std::uint64_t now_ns) {
  clock_.set(now_ns);
  now_ns_ = now_ns;
  if (master_ && operational()) master_->begin_cycle(now_ns);
}

template <int N>
bool Controller<N>::receive() {
  if (!master_) return true;
  master_->poll(now_ns_);
  return master_->cycle_complete();
}

template <int N>
bool Controller<N>::cycle_complete() const {
  return !master_ || master_->cycle_complete();
}

// The warm-up rule: cycles at rest until every measurement has arrived once (positions come every
// 10th SYNC, the navigation sample over five) and the SYNC counter has come round, so that the
// next cycle, frame 0 of the run, is an outer-law frame (SYNC counter 1) as in a run without a bus.
template <int N>
CycleOutcome Controller<N>::compute() {
  if (!operational()) return CycleOutcome::kNotOperational;
  if (!running_) {
    ++warmup_cycles_;
    running_ = master_->measurements_ready() && master_->sync_counter() == hal::canopen::kSyncCounterOverflow;
    if (!running_ && warmup_cycles_ > config_.warmup_cycle_limit) return CycleOutcome::kWarmupFailed;
    return CycleOutcome::kWarmingUp;
  }
  executive_.report_slips(slip_run_);
  executive_.step();
  return CycleOutcome::kStepped;
}

template <int N>
bool Controller<N>::stop() {
  return !master_ || master_->stop_nodes();
}

#define FF_INSTANTIATE(N) template class Controller<N>;
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::app
