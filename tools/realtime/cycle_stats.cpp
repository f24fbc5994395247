#include "ff/tools/realtime/cycle_stats.hpp"

#include <sched.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <utility>

#include <nlohmann/json.hpp>

namespace ff::tools::rt {

// ---- Histogram ----

Histogram::Histogram(std::uint64_t bin_width, std::size_t bins)
    : width_(bin_width == 0 ? 1 : bin_width), bins_(bins == 0 ? 1 : bins, 0) {}

std::size_t Histogram::bin_of(std::uint64_t value) const {
  const std::uint64_t i = value / width_;
  return i >= bins_.size() ? bins_.size() : static_cast<std::size_t>(i);
}

void Histogram::add(std::uint64_t value, std::uint64_t count) {
  if (count == 0) return;
  const std::size_t i = bin_of(value);
  if (i == bins_.size())
    overflow_ += count;
  else
    bins_[i] += count;
  if (count_ == 0 || value < min_) min_ = value;
  if (value > max_) max_ = value;
  count_ += count;
  sum_ += static_cast<double>(value) * static_cast<double>(count);
}

void Histogram::clear() {
  for (std::uint64_t& b : bins_) b = 0;
  overflow_ = count_ = min_ = max_ = 0;
  sum_ = 0.0;
}

bool Histogram::merge(const Histogram& o) {
  if (o.width_ != width_ || o.bins_.size() != bins_.size()) return false;
  if (o.count_ == 0) return true;
  for (std::size_t i = 0; i < bins_.size(); ++i) bins_[i] += o.bins_[i];
  overflow_ += o.overflow_;
  if (count_ == 0 || o.min_ < min_) min_ = o.min_;
  if (o.max_ > max_) max_ = o.max_;
  count_ += o.count_;
  sum_ += o.sum_;
  return true;
}

std::uint64_t Histogram::percentile(double p) const {
  if (count_ == 0) return 0;
  // Nearest rank; the epsilon keeps 99.9 % of 1000 at rank 999 despite rounding of 0.999 · 1000.
  const double exact = p / 100.0 * static_cast<double>(count_);
  double r = std::ceil(exact - 1e-9 * (exact > 1.0 ? exact : 1.0));
  if (r < 1.0) r = 1.0;
  const auto rank = r > static_cast<double>(count_) ? count_ : static_cast<std::uint64_t>(r);
  std::uint64_t seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i) {
    seen += bins_[i];
    if (seen >= rank) {
      const std::uint64_t v = lower_edge(i);
      return v < min_ ? min_ : (v > max_ ? max_ : v);
    }
  }
  return max_;  // in the overflow bin
}

// ---- CycleStats ----

CycleStats::CycleStats(std::vector<std::string> phase_names, const StatsConfig& c)
    : names_(std::move(phase_names)),
      latency_(c.latency_bin_ns, c.latency_bins),
      compute_(c.time_bin_ns, c.time_bins),
      own_compute_(c.time_bin_ns, c.time_bins),
      history_(c.history == 0 ? 1 : c.history),
      log_(c.log_capacity),
      log_enabled_(c.log_capacity > 0) {
  if (names_.size() > kMaxPhases) names_.resize(kMaxPhases);
  phases_.reserve(names_.size());
  for (std::size_t i = 0; i < names_.size(); ++i) phases_.emplace_back(c.time_bin_ns, c.time_bins);
}

void CycleStats::on_cycle(const hal::rt::CycleTiming& t) {
  CycleSample& s = current_;
  s.index = t.index;
  s.deadline_ns = t.deadline_ns;
  s.latency_ns = t.latency_ns();
  s.compute_ns = t.end_ns >= t.wake_ns ? t.end_ns - t.wake_ns : 0;
  s.own_compute_ns = t.own_compute_ns;
  s.slipped = t.slipped;
  s.overrun = t.overrun;
  s.missed = t.missed > 0xffffffffu ? 0xffffffffu : static_cast<std::uint32_t>(t.missed);
  if (s.latency_ns < 0) ++negative_;
  latency_.add(s.latency_ns < 0 ? 0 : static_cast<std::uint64_t>(s.latency_ns));
  compute_.add(s.compute_ns);
  own_compute_.add(s.own_compute_ns);
  for (std::size_t i = 0; i < phases_.size(); ++i)
    if (((s.phases_ran >> i) & 1u) != 0) phases_[i].add(s.phase_ns[i]);
  if (cycles_ == 0 || s.latency_ns > worst_.latency_ns) worst_ = s;
  history_[history_next_] = s;
  history_next_ = (history_next_ + 1) % history_.size();
  if (log_enabled_) log_.try_push(s);
  ++cycles_;
  current_ = CycleSample{};
}

std::vector<CycleSample> CycleStats::recent() const {
  std::vector<CycleSample> out;
  const std::size_t n = cycles_ < history_.size() ? static_cast<std::size_t>(cycles_) : history_.size();
  out.reserve(n);
  const std::size_t first = (history_next_ + history_.size() - n) % history_.size();
  for (std::size_t i = 0; i < n; ++i) out.push_back(history_[(first + i) % history_.size()]);
  return out;
}

void CycleStats::clear() {
  latency_.clear();
  compute_.clear();
  own_compute_.clear();
  for (Histogram& h : phases_) h.clear();
  history_next_ = 0;
  current_ = worst_ = CycleSample{};
  cycles_ = negative_ = 0;
}

// ---- summary ----

MetricSummary summarize(const std::string& name, const Histogram& h) {
  MetricSummary m;
  m.name = name;
  m.count = h.count();
  m.min_ns = h.min();
  m.p50_ns = h.percentile(50.0);
  m.p99_ns = h.percentile(99.0);
  m.p999_ns = h.percentile(99.9);
  m.max_ns = h.max();
  m.mean_ns = h.mean();
  return m;
}

TimingSummary make_summary(const CycleStats& stats, const hal::rt::LoopCounters& counters, hal::rt::RunStatus status,
                           const hal::rt::RealtimeSetup& setup, std::uint64_t period_ns) {
  TimingSummary s;
  s.period_ns = period_ns;
  s.status = status;
  s.counters = counters;
  s.setup = setup;
  s.metrics.push_back(summarize("wake_latency", stats.latency()));
  s.metrics.push_back(summarize("compute", stats.compute()));
  s.metrics.push_back(summarize("own_compute", stats.own_compute()));
  for (std::size_t i = 0; i < stats.phase_count(); ++i) s.metrics.push_back(summarize(stats.phase_name(i), stats.phase(i)));
  return s;
}

void print_summary(std::FILE* out, const TimingSummary& s) {
  if (!s.label.empty()) (void)std::fprintf(out, "%s\n", s.label.c_str());
  (void)std::fprintf(out, "  policy %s, memory %s, cpu %s, period %.3f ms: %s\n", s.setup.policy_text().c_str(),
               s.setup.memory_locked ? "locked" : "NOT locked",
               s.setup.cpu >= 0 ? std::to_string(s.setup.cpu).c_str() : "any", static_cast<double>(s.period_ns) * 1e-6,
               to_string(s.status));
  (void)std::fprintf(out,
               "  cycles %llu, slips %llu (own computation %llu, wake-up latency/preemption %llu), missed deadlines "
               "%llu, max consecutive slips %u\n",
               static_cast<unsigned long long>(s.counters.cycles), static_cast<unsigned long long>(s.counters.slips),
               static_cast<unsigned long long>(s.counters.overruns),
               static_cast<unsigned long long>(s.counters.latency_slips),
               static_cast<unsigned long long>(s.counters.missed_deadlines), s.counters.max_consecutive_slips);
  if (!s.extra_counters.empty()) {
    (void)std::fprintf(out, " ");
    for (std::size_t i = 0; i < s.extra_counters.size(); ++i)
      (void)std::fprintf(out, "%s %s %llu", i != 0 ? "," : "", s.extra_counters[i].first.c_str(),
                   static_cast<unsigned long long>(s.extra_counters[i].second));
    (void)std::fprintf(out, "\n");
  }
  (void)std::fprintf(out, "  %-14s %9s %9s %9s %9s %9s %9s %9s   (us)\n", "", "count", "min", "mean", "p50", "p99", "p99.9",
               "max");
  for (const MetricSummary& m : s.metrics) {
    (void)std::fprintf(out, "  %-14s %9llu %9.2f %9.2f %9.2f %9.2f %9.2f %9.2f\n", m.name.c_str(),
                 static_cast<unsigned long long>(m.count), static_cast<double>(m.min_ns) * 1e-3, m.mean_ns * 1e-3,
                 static_cast<double>(m.p50_ns) * 1e-3, static_cast<double>(m.p99_ns) * 1e-3,
                 static_cast<double>(m.p999_ns) * 1e-3, static_cast<double>(m.max_ns) * 1e-3);
  }
  if (s.log_dropped != 0) (void)std::fprintf(out, "  per-cycle log: %llu records dropped (ring full)\n", static_cast<unsigned long long>(s.log_dropped));
  if (!s.notes.empty()) (void)std::fprintf(out, "  %s\n", s.notes.c_str());
}

bool write_summary_json(const std::string& path, const TimingSummary& s, std::string& error) {
  // ordered_json: the keys stay in the order written here (what a reader of the file expects).
  nlohmann::ordered_json j;
  j["label"] = s.label;
  j["period_ns"] = s.period_ns;
  j["status"] = to_string(s.status);
  j["policy"] = s.setup.policy_text();
  j["sched_fifo"] = s.setup.fifo;
  j["priority"] = s.setup.priority;
  j["memory_locked"] = s.setup.memory_locked;
  j["stack_prefaulted_kib"] = s.setup.stack_prefaulted_kib;
  j["cpu"] = s.setup.cpu;
  j["cpu_dma_latency_held"] = s.setup.cpu_dma_latency_held;
  j["warnings"] = s.setup.warnings;
  j["cycles"] = s.counters.cycles;
  j["slips"] = s.counters.slips;
  j["slips_own_compute"] = s.counters.overruns;
  j["slips_latency"] = s.counters.latency_slips;
  j["overruns"] = s.counters.overruns;
  j["missed_deadlines"] = s.counters.missed_deadlines;
  j["max_consecutive_slips"] = s.counters.max_consecutive_slips;
  j["log_dropped"] = s.log_dropped;
  j["notes"] = s.notes;
  for (const auto& [name, value] : s.extra_counters) j[name] = value;
  nlohmann::ordered_json metrics = nlohmann::ordered_json::object();
  for (const MetricSummary& m : s.metrics)
    metrics[m.name] = {{"count", m.count}, {"min", m.min_ns},   {"mean", m.mean_ns}, {"p50", m.p50_ns},
                       {"p99", m.p99_ns},  {"p99_9", m.p999_ns}, {"max", m.max_ns}};
  j["metrics_ns"] = std::move(metrics);

  std::ofstream f(path);
  if (!f) {
    error = path + ": cannot write: " + std::strerror(errno);
    return false;
  }
  // Invalid UTF-8 in a text (a label from a file name) is replaced, not thrown on.
  f << j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << '\n';
  f.close();
  if (!f) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

// ---- CycleLogWriter ----

bool CycleLogWriter::start(SpscRing<CycleSample>& ring, const std::vector<std::string>& phase_names,
                           const std::string& path, std::string& error) {
  stop();
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    error = path + ": cannot write: " + std::strerror(errno);
    return false;
  }
  ring_ = &ring;
  phases_ = phase_names.size() < kMaxPhases ? phase_names.size() : kMaxPhases;
  (void)std::fprintf(file_, "cycle,deadline_ns,latency_ns,compute_ns,own_compute_ns");
  for (std::size_t i = 0; i < phases_; ++i) (void)std::fprintf(file_, ",%s_ns", phase_names[i].c_str());
  (void)std::fprintf(file_, ",slipped,slip_own_compute,missed\n");
  stop_ = false;
  failed_ = false;
  written_ = 0;
  thread_ = std::thread([this] { run(); });
  return true;
}

void CycleLogWriter::run() {
  // A thread inherits its creator's policy: this one must never compete with the loop.
  sched_param p{};
  p.sched_priority = 0;
  sched_setscheduler(0, SCHED_OTHER, &p);
  CycleSample s;
  for (;;) {
    bool any = false;
    while (ring_->try_pop(s)) {
      any = true;
      (void)std::fprintf(file_, "%llu,%llu,%lld,%llu,%llu", static_cast<unsigned long long>(s.index),
                   static_cast<unsigned long long>(s.deadline_ns), static_cast<long long>(s.latency_ns),
                   static_cast<unsigned long long>(s.compute_ns), static_cast<unsigned long long>(s.own_compute_ns));
      for (std::size_t i = 0; i < phases_; ++i) {
        if (((s.phases_ran >> i) & 1u) != 0)
          (void)std::fprintf(file_, ",%u", s.phase_ns[i]);
        else
          (void)std::fputs(",", file_);
      }
      (void)std::fprintf(file_, ",%d,%d,%u\n", s.slipped ? 1 : 0, s.overrun ? 1 : 0, s.missed);
      written_.fetch_add(1, std::memory_order_relaxed);
    }
    if (!any) {
      if (stop_.load()) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
}

void CycleLogWriter::stop() {
  if (thread_.joinable()) {
    stop_ = true;
    thread_.join();
  }
  if (file_ != nullptr) {
    if (std::ferror(file_) != 0) failed_ = true;
    if (std::fclose(file_) != 0) failed_ = true;
    file_ = nullptr;
  }
}

}  // namespace ff::tools::rt
