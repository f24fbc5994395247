#pragma once
// Per-cycle instrumentation of the real-time loop, with no allocation in the loop, and the timing
// report (printed table, summary.json). A tool beside the runtime (ff/hal/linux/realtime.hpp): it
// sees each cycle through hal::rt::CycleMonitor and the runtime does not depend on it.
//
// Everything is allocated by the constructors: fixed-bin histograms, a ring of the last cycles'
// records, and optionally a lock-free SPSC ring that a non-real-time thread (CycleLogWriter)
// drains into a CSV file. In the loop, the body adds phase times (add_phase) and the PeriodicTask
// hands each cycle's timing to on_cycle(), which closes the cycle's record.
//
// Percentiles are nearest-rank on the binned data: p = the lower edge of the bin that holds the
// ceil(p/100 · n)-th smallest sample, clamped to [min, max] (exact values); a rank that falls in
// the overflow bin (values >= bins · width) gives max. With integer data on a grid of the bin
// width the result is the exact sample.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "ff/hal/linux/realtime.hpp"
#include "ff/tools/realtime/spsc_ring.hpp"

namespace ff::tools::rt {

class Histogram {
 public:
  // Bins [i·w, (i+1)·w) for i < bins, and one overflow bin for values >= bins·w.
  Histogram(std::uint64_t bin_width, std::size_t bins);

  void add(std::uint64_t value) { add(value, 1); }
  void add(std::uint64_t value, std::uint64_t count);
  void clear();
  // Adds another histogram's samples; false (and nothing added) if the bins differ.
  bool merge(const Histogram& other);

  [[nodiscard]] std::uint64_t count() const { return count_; }
  [[nodiscard]] std::uint64_t overflow() const { return overflow_; }
  [[nodiscard]] std::uint64_t min() const { return count_ != 0 ? min_ : 0; }
  [[nodiscard]] std::uint64_t max() const { return max_; }
  [[nodiscard]] double mean() const { return count_ != 0 ? sum_ / static_cast<double>(count_) : 0.0; }
  [[nodiscard]] std::uint64_t bin_width() const { return width_; }
  [[nodiscard]] std::size_t bins() const { return bins_.size(); }
  [[nodiscard]] std::uint64_t bin(std::size_t i) const { return bins_[i]; }
  [[nodiscard]] std::uint64_t lower_edge(std::size_t i) const { return static_cast<std::uint64_t>(i) * width_; }
  [[nodiscard]] std::uint64_t upper_edge(std::size_t i) const { return static_cast<std::uint64_t>(i + 1) * width_; }
  // Index of the bin `value` falls in; bins() for the overflow bin.
  [[nodiscard]] std::size_t bin_of(std::uint64_t value) const;
  // Nearest-rank percentile, p in [0, 100]; 0 with no samples.
  [[nodiscard]] std::uint64_t percentile(double p) const;

 private:
  std::uint64_t width_;
  std::vector<std::uint64_t> bins_;
  std::uint64_t overflow_ = 0;
  std::uint64_t count_ = 0;
  std::uint64_t min_ = 0;
  std::uint64_t max_ = 0;
  double sum_ = 0.0;
};

inline constexpr std::size_t kMaxPhases = 8;

// One cycle's record.
struct CycleSample {
  std::uint64_t index = 0;
  std::uint64_t deadline_ns = 0;
  std::int64_t latency_ns = 0;   // wake-up minus deadline
  std::uint64_t compute_ns = 0;  // wake-up to end of the body
  std::uint64_t own_compute_ns = 0;  // the body's own computation (CycleTiming::own_compute_ns)
  std::array<std::uint32_t, kMaxPhases> phase_ns{};
  std::uint32_t phases_ran = 0;  // bit i: phase i ran this cycle
  std::uint32_t missed = 0;      // deadlines skipped by a slip
  bool slipped = false;
  bool overrun = false;          // a slip caused by the own computation
  [[nodiscard]] bool latency_slip() const { return slipped && !overrun; }
};

struct StatsConfig {
  std::uint64_t latency_bin_ns = 1000;  // wake-up latency: 1 µs bins (as cyclictest)...
  std::size_t latency_bins = 20000;     // ...up to 20 ms
  std::uint64_t time_bin_ns = 20;       // compute and phase times: 20 ns bins...
  std::size_t time_bins = 50000;        // ...up to 1 ms
  std::size_t history = 1024;           // records of the last cycles kept
  std::size_t log_capacity = 0;         // SPSC ring for the per-cycle log; 0: no log
};

class CycleStats final : public hal::rt::CycleMonitor {  // NOLINT(cppcoreguidelines-virtual-class-destructor): final, and CycleMonitor's destructor is protected: never deleted through a base pointer
 public:
  CycleStats(std::vector<std::string> phase_names, const StatsConfig& config = {});

  // ---- in the loop ----
  // Adds `ns` to phase `phase` of the current cycle (a phase may be added to more than once).
  void add_phase(std::size_t phase, std::uint64_t ns) {
    if (phase >= phases_.size()) return;
    const std::uint64_t sum = current_.phase_ns[phase] + ns;
    current_.phase_ns[phase] = sum > 0xffffffffu ? 0xffffffffu : static_cast<std::uint32_t>(sum);
    current_.phases_ran |= 1u << phase;
  }
  // The sum of the current cycle's phase times over the phases in `mask` (bit i: phase i) that
  // ran: what a body reports as its own computation (CycleBody::own_compute_ns).
  [[nodiscard]] std::uint64_t phase_sum_ns(std::uint32_t mask = 0xffffffffu) const {
    std::uint64_t sum = 0;
    for (std::size_t i = 0; i < phases_.size(); ++i)
      if (((current_.phases_ran & mask) & (1u << i)) != 0) sum += current_.phase_ns[i];
    return sum;
  }
  // Closes the current cycle: histograms, history, log ring.
  void on_cycle(const hal::rt::CycleTiming& t) override;

  // ---- after (or from another thread: log() only) ----
  [[nodiscard]] const Histogram& latency() const { return latency_; }
  [[nodiscard]] const Histogram& compute() const { return compute_; }
  [[nodiscard]] const Histogram& own_compute() const { return own_compute_; }
  [[nodiscard]] const Histogram& phase(std::size_t i) const { return phases_[i]; }
  [[nodiscard]] std::size_t phase_count() const { return phases_.size(); }
  [[nodiscard]] const std::string& phase_name(std::size_t i) const { return names_[i]; }
  [[nodiscard]] std::uint64_t cycles() const { return cycles_; }
  [[nodiscard]] std::uint64_t negative_latencies() const { return negative_; }
  // The last min(cycles, history) records, oldest first.
  [[nodiscard]] std::vector<CycleSample> recent() const;
  [[nodiscard]] const CycleSample& worst_latency_cycle() const { return worst_; }
  [[nodiscard]] SpscRing<CycleSample>* log() { return log_.capacity() > 1 && log_enabled_ ? &log_ : nullptr; }
  void clear();

 private:
  std::vector<std::string> names_;
  Histogram latency_;
  Histogram compute_;
  Histogram own_compute_;
  std::vector<Histogram> phases_;
  std::vector<CycleSample> history_;
  std::size_t history_next_ = 0;
  SpscRing<CycleSample> log_;
  bool log_enabled_;
  CycleSample current_{};
  CycleSample worst_{};
  std::uint64_t cycles_ = 0;
  std::uint64_t negative_ = 0;
};

// ---- the summary ----

struct MetricSummary {
  std::string name;
  std::uint64_t count = 0;
  std::uint64_t min_ns = 0, p50_ns = 0, p99_ns = 0, p999_ns = 0, max_ns = 0;
  double mean_ns = 0.0;
};
[[nodiscard]] MetricSummary summarize(const std::string& name, const Histogram& h);

struct TimingSummary {
  std::string label;                 // what ran (e.g. "freefloat-fw paper, direct port")
  std::uint64_t period_ns = 0;
  hal::rt::RunStatus status = hal::rt::RunStatus::kCompleted;
  hal::rt::LoopCounters counters;
  hal::rt::RealtimeSetup setup;
  std::vector<MetricSummary> metrics;  // wake_latency, compute, own_compute, then the phases
  std::uint64_t log_dropped = 0;
  // More counters of the run (e.g. the plant hand-off's), printed and written as they are.
  std::vector<std::pair<std::string, std::uint64_t>> extra_counters;
  std::string notes;                 // free text (e.g. what a phase includes)
};
[[nodiscard]] TimingSummary make_summary(const CycleStats& stats, const hal::rt::LoopCounters& counters,
                                         hal::rt::RunStatus status, const hal::rt::RealtimeSetup& setup,
                                         std::uint64_t period_ns);
void print_summary(std::FILE* out, const TimingSummary& s);
bool write_summary_json(const std::string& path, const TimingSummary& s, std::string& error);

// Drains a CycleStats log ring into a CSV file from its own, SCHED_OTHER, thread.
class CycleLogWriter {
 public:
  CycleLogWriter() = default;
  ~CycleLogWriter() { stop(); }
  CycleLogWriter(const CycleLogWriter&) = delete;
  CycleLogWriter& operator=(const CycleLogWriter&) = delete;

  bool start(SpscRing<CycleSample>& ring, const std::vector<std::string>& phase_names, const std::string& path,
             std::string& error);
  // Drains what is left and joins the thread.
  void stop();
  [[nodiscard]] std::uint64_t written() const { return written_.load(); }
  // After stop(): true if a write or closing the file failed (the CSV is incomplete).
  [[nodiscard]] bool failed() const { return failed_.load(); }

 private:
  void run();
  SpscRing<CycleSample>* ring_ = nullptr;
  std::FILE* file_ = nullptr;
  std::size_t phases_ = 0;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::atomic<std::uint64_t> written_{0};
};

}  // namespace ff::tools::rt
