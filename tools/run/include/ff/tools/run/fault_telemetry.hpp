#pragma once
// Reads the executive's telemetry (one CycleRecord per frame), its fault log and the controller's
// command log after every frame of a run: checks that the records' sequence numbers have no gap,
// collects the first detection of each fault and the frames at which the safety modes were
// entered into the run's summary, and writes telemetry.csv (a row per frame), events.csv (a row
// per fault event) and commands.csv (a row per command event) if there is an output directory.
// Host code.
#include <cstdio>
#include <string>

#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/tools/run/run_summary.hpp"

namespace ff::tools {

class FaultTelemetry {
 public:
  // `first_fault_s`: the start of the earliest fault the scenario injects (< 0: none), for latencies.
  FaultTelemetry(double frame_period_s, double first_fault_s) : period_(frame_period_s), first_fault_s_(first_fault_s) {}
  ~FaultTelemetry() { close(); }
  FaultTelemetry(const FaultTelemetry&) = delete;
  FaultTelemetry& operator=(const FaultTelemetry&) = delete;

  // Opens telemetry.csv, events.csv and commands.csv in `dir` (nothing if empty). False with
  // `error` on failure.
  bool open(const std::string& dir, std::string& error);

  // After each frame the controller computed.
  template <int N>
  void record(const app::Controller<N>& c, RunSummary& s) {
    record<N>(c.executive().last_record(), c.executive().fault_log(), s);
    drain_commands(c.command_log(), c.command_counters(), s);
  }
  template <int N>
  void record(const executive::CycleRecord<N>& r, const fault::FaultLog& log, RunSummary& s) {
    const std::uint64_t seq = r.sequence;
    if (s.telemetry_records > 0 && seq != last_sequence_ + 1) ++s.telemetry_gaps;
    last_sequence_ = seq;
    ++s.telemetry_records;
    if (telemetry_ != nullptr) {
      std::fprintf(telemetry_, "%llu,%.6f,%s,0x%05x,%d", static_cast<unsigned long long>(seq),
                   static_cast<double>(seq) * period_, fault::to_string(r.mode), r.faults, static_cast<int>(r.status));
      for (int i = 0; i < N; ++i) std::fprintf(telemetry_, ",%.9g", r.command(i));
      std::fputc('\n', telemetry_);
    }
    drain(log, s);
  }
  void finish(const executive::ExecutiveCounters& c, fault::SafetyMode mode, RunSummary& s);
  void close();

 private:
  void drain(const fault::FaultLog& log, RunSummary& s);
  void drain_commands(const app::CommandLog& log, const app::CommandCounters& counters, RunSummary& s);

  double period_;
  double first_fault_s_;
  std::uint64_t last_sequence_ = 0;
  std::uint64_t next_event_ = 0;
  std::uint64_t next_command_event_ = 0;
  std::FILE* telemetry_ = nullptr;
  std::FILE* events_ = nullptr;
  std::FILE* commands_ = nullptr;
};

// The executive's frame counters (frames, outer steps, missing measurements, write failures) into
// the run's summary.
void record_executive_counters(const executive::ExecutiveCounters& c, RunSummary& s);

}  // namespace ff::tools
