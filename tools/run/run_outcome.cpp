#include "ff/tools/run/run_outcome.hpp"

#include <cstdio>

#include "ff/tools/run/exit_code.hpp"

namespace ff::tools {

bool ended_in_protection(const RunSummary& s) { return s.final_mode == "safe_hold" || s.final_mode == "disabled"; }

namespace {
constexpr int kBusSourceBase = 64;  // fault::kBusSourceBase: bus b is source 64 + b
}  // namespace

std::string source_name(int source, int joints) {
  if (source < 0) return "";
  if (source < joints) return "joint " + std::to_string(source + 1);
  if (source >= kBusSourceBase) return "bus " + std::to_string(source - kBusSourceBase);
  return "navigation";
}

std::string bus_of_source(const RunSummary& s, int source) {
  std::string name;
  if (source >= kBusSourceBase && static_cast<std::size_t>(source - kBusSourceBase) < s.bus_names.size())
    name = s.bus_names[static_cast<std::size_t>(source - kBusSourceBase)];
  else if (source >= 0 && static_cast<std::size_t>(source) < s.node_bus.size())
    name = s.node_bus[static_cast<std::size_t>(source)];
  else if (s.bus_names.size() == 1)
    name = s.bus_names.front();
  return name.empty() ? s.bus : name + " (" + s.bus + ")";
}

std::string describe_outcome(const RunSummary& s) {
  std::string text = "ended " + s.final_mode;
  std::string modes;
  auto add_mode = [&](const char* name, long long frame) {
    if (frame < 0) return;
    modes += (modes.empty() ? "" : ", ") + std::string(name) + " at frame " + std::to_string(frame);
  };
  add_mode("degraded", s.degraded_frame);
  add_mode("safe hold", s.safe_hold_frame);
  add_mode("disabled", s.disabled_frame);
  if (!modes.empty()) text += " (" + modes + ")";
  if (!s.detections.empty()) {
    const RunSummary::Detection& d = s.detections.front();
    char when[64];
    std::snprintf(when, sizeof when, "%.3f s", d.time);
    const std::string source = d.source >= kBusSourceBase ? std::string() : source_name(d.source, s.joints);
    text += "; first fault " + d.fault + " at frame " + std::to_string(d.frame) + " (" + when + ")" +
            (source.empty() ? "" : ", " + source) + ", bus " + bus_of_source(s, d.source);
  }
  if (s.faults_injected) text += "; the scenario injects faults";
  return text;
}

int outcome_exit_code(const RunSummary& s) {
  return ended_in_protection(s) && !s.faults_injected ? kExitEndedInProtection : kExitOk;
}

}  // namespace ff::tools
