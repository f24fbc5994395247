#include "ff/tools/run/fault_telemetry.hpp"

#include <algorithm>

namespace ff::tools {

bool FaultTelemetry::open(const std::string& dir, std::string& error) {
  if (dir.empty()) return true;
  const std::string tpath = dir + "/telemetry.csv";
  const std::string epath = dir + "/events.csv";
  telemetry_ = std::fopen(tpath.c_str(), "w");
  events_ = std::fopen(epath.c_str(), "w");
  if (telemetry_ == nullptr || events_ == nullptr) {
    error = (telemetry_ == nullptr ? tpath : epath) + ": cannot be written";
    close();
    return false;
  }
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
  telemetry_ = nullptr;
  events_ = nullptr;
}

}  // namespace ff::tools
