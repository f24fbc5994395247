#include "ff/tools/run/fault_telemetry.hpp"

#include <algorithm>

namespace ff::tools {

bool FaultTelemetry::open(const std::string& dir, std::string& error) {
  if (dir.empty()) return true;
  const std::string tpath = dir + "/telemetry.csv";
  const std::string epath = dir + "/events.csv";
  const std::string cpath = dir + "/commands.csv";
  telemetry_ = std::fopen(tpath.c_str(), "w");
  events_ = std::fopen(epath.c_str(), "w");
  commands_ = std::fopen(cpath.c_str(), "w");
  if (telemetry_ == nullptr || events_ == nullptr || commands_ == nullptr) {
    error = (telemetry_ == nullptr ? tpath : events_ == nullptr ? epath : cpath) + ": cannot be written";
    close();
    return false;
  }
  std::fputs("event,frame,t,kind,command,source,sequence,reason\n", commands_);
  std::fputs("sequence,t,mode,faults,status,command...\n", telemetry_);
  std::fputs("event,frame,t,fault,source,value,mode\n", events_);
  return true;
}

void FaultTelemetry::drain(const fault::FaultLog& log, RunSummary& s) {
  for (; next_event_ < log.total(); ++next_event_) {
    const fault::FaultEvent* e = log.find(next_event_);
    if (e == nullptr) {
      ++s.fault_events_lost;
      continue;
    }
    ++s.fault_events;
    const auto frame = static_cast<long long>(e->frame);
    const double t = static_cast<double>(e->frame) * period_;
    if (events_ != nullptr)
      std::fprintf(events_, "%llu,%lld,%.6f,%s,%d,%.9g,%s\n", static_cast<unsigned long long>(e->sequence), frame, t,
                   fault::to_string(e->fault), e->source, e->value, fault::to_string(e->mode));
    if (e->fault == fault::Fault::kCount) {
      long long* slot = e->mode == fault::SafetyMode::kDegraded   ? &s.degraded_frame
                        : e->mode == fault::SafetyMode::kSafeHold ? &s.safe_hold_frame
                        : e->mode == fault::SafetyMode::kDisabled ? &s.disabled_frame
                                                                  : nullptr;
      if (slot != nullptr && *slot < 0) *slot = frame;
      continue;
    }
    const std::string name = fault::to_string(e->fault);
    const bool seen = std::any_of(s.detections.begin(), s.detections.end(),
                                  [&](const RunSummary::Detection& d) { return d.fault == name; });
    if (seen) continue;
    RunSummary::Detection d;
    d.fault = name;
    d.source = e->source;
    d.frame = frame;
    d.time = t;
    if (first_fault_s_ >= 0.0) d.latency_ms = (t - first_fault_s_) * 1e3;
    s.detections.push_back(d);
  }
}

void FaultTelemetry::drain_commands(const app::CommandLog& log, const app::CommandCounters& counters, RunSummary& s) {
  for (; next_command_event_ < log.total(); ++next_command_event_) {
    const app::CommandEvent* e = log.find(next_command_event_);
    if (e == nullptr) {
      ++s.command_events_lost;
      continue;
    }
    ++s.command_events;
    if (commands_ != nullptr)
      std::fprintf(commands_, "%llu,%llu,%.6f,%s,%s,%s,%u,%s\n", static_cast<unsigned long long>(e->sequence),
                   static_cast<unsigned long long>(e->frame), static_cast<double>(e->frame) * period_,
                   app::to_string(e->kind), app::to_string(e->command), app::to_string(e->source),
                   static_cast<unsigned>(e->command_sequence), app::to_string(e->reason));
  }
  s.commands_accepted = counters.accepted;
  s.commands_refused = counters.submitted - counters.accepted;
  s.commands_completed = counters.completed;
  s.commands_dropped = counters.dropped;
}

void FaultTelemetry::finish(const executive::ExecutiveCounters& c, fault::SafetyMode mode, RunSummary& s) {
  s.final_mode = fault::to_string(mode);
  s.commands_clamped = c.commands_clamped;
  s.drive_requests = c.drive_requests;
  s.drive_request_failures = c.drive_request_failures;
  close();
}

void record_executive_counters(const executive::ExecutiveCounters& c, RunSummary& s) {
  s.frames = c.frames;
  s.outer_steps = c.outer_steps;
  s.measurement_missing = c.measurement_missing;
  s.write_failures = c.write_failures;
}

void FaultTelemetry::close() {
  if (telemetry_ != nullptr) std::fclose(telemetry_);
  if (events_ != nullptr) std::fclose(events_);
  if (commands_ != nullptr) std::fclose(commands_);
  telemetry_ = nullptr;
  events_ = nullptr;
  commands_ = nullptr;
}

}  // namespace ff::tools
