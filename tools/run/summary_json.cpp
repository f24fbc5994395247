#include "ff/tools/run/summary_json.hpp"

#include <fstream>
#include <numbers>

#include <nlohmann/json.hpp>

#include "ff/tools/run/run_outcome.hpp"

namespace ff::tools {
namespace {

// ordered_json: the keys stay in the order written here. A non-finite number is written as null.
using Json = nlohmann::ordered_json;

Json fault_protection(const RunSummary& s) {
  Json detections = Json::array();
  for (const RunSummary::Detection& d : s.detections)
    detections.push_back(Json{{"fault", d.fault}, {"source", d.source}, {"frame", d.frame}, {"t_s", d.time},
                              {"latency_ms", d.latency_ms}});
  Json j;
  j["final_mode"] = s.final_mode.empty() ? Json(nullptr) : Json(s.final_mode);
  j["telemetry_records"] = s.telemetry_records;
  j["telemetry_gaps"] = s.telemetry_gaps;
  j["fault_events"] = s.fault_events;
  j["fault_events_lost"] = s.fault_events_lost;
  j["degraded_frame"] = s.degraded_frame;
  j["safe_hold_frame"] = s.safe_hold_frame;
  j["disabled_frame"] = s.disabled_frame;
  j["commands_clamped"] = s.commands_clamped;
  j["drive_requests"] = s.drive_requests;
  j["detections"] = std::move(detections);
  j["commands"] = Json{{"accepted", s.commands_accepted},   {"refused", s.commands_refused},
                       {"completed", s.commands_completed}, {"dropped", s.commands_dropped},
                       {"events", s.command_events},        {"events_lost", s.command_events_lost}};
  return j;
}

// How the run ended (run_outcome.hpp); final_mode null where the writer does not know it (the
// simulator process of a two-process run, before the firmware's part is merged in).
Json outcome(const RunSummary& s) {
  Json j;
  j["final_mode"] = s.final_mode.empty() ? Json(nullptr) : Json(s.final_mode);
  j["ended_in_protection"] = ended_in_protection(s);
  j["faults_injected"] = s.faults_injected;
  Json first(nullptr);
  if (!s.detections.empty()) {
    const RunSummary::Detection& d = s.detections.front();
    first = Json{{"fault", d.fault}, {"frame", d.frame}, {"t_s", d.time}, {"source", d.source},
                 {"source_name", d.source < 0 ? Json(nullptr) : Json(source_name(d.source, s.joints))}, {"bus", bus_of_source(s, d.source)}};
  }
  j["first_fault"] = std::move(first);
  j["exit_code"] = outcome_exit_code(s);
  j["text"] = s.final_mode.empty() ? Json(nullptr) : Json(describe_outcome(s));
  return j;
}

// CAN runs on the virtual buses: start-up, and per bus its rates, load and cycle timeline.
Json can_summary(const RunSummary& s) {
  Json buses = Json::array();
  for (const RunSummary::BusStats& b : s.buses)
    buses.push_back(Json{{"name", b.name}, {"fd", b.fd}, {"bit_rate", b.bit_rate}, {"data_bit_rate", b.data_bit_rate},
                         {"load", b.load}, {"max_last_tpdo_us", b.max_last_tpdo_us}, {"max_last_rpdo_us", b.max_last_rpdo_us},
                         {"frames", b.frames}, {"candump", b.candump.empty() ? Json(nullptr) : Json(b.candump)}});
  Json j;
  j["startup_ms"] = s.startup_ms;
  j["warmup_cycles"] = s.warmup_cycles;
  j["max_load"] = s.bus_load;
  j["max_last_tpdo_us"] = s.max_last_tpdo_us;
  j["max_last_rpdo_us"] = s.max_last_rpdo_us;
  j["compute_budget_us"] = s.compute_budget_us;
  j["frames"] = s.can_frames;
  j["sdo_transfers"] = s.sdo_transfers;
  j["tpdo_missing"] = s.tpdo_missing;
  j["command_saturated"] = s.command_saturated;
  j["buses"] = std::move(buses);
  return j;
}

Json run_summary(const RunSummary& s) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  Json j;
  j["scenario"] = s.scenario;
  j["mode"] = s.mode;
  j["drive"] = s.drive;
  j["bus"] = s.bus;
  j["joints"] = s.joints;
  j["duration_s"] = s.duration;
  j["path_duration_s"] = s.path_duration;
  j["max_position_error_m"] = s.max_position_error;
  j["position_error_at_tf_m"] = s.position_error_at_tf;
  j["position_error_at_end_m"] = s.position_error_at_end;
  j["max_orientation_error_rad"] = s.max_orientation_error;
  j["max_orientation_error_deg"] = s.max_orientation_error * kDeg;
  j["base_rotation_rad"] = s.base_rotation;
  j["base_rotation_deg"] = s.base_rotation * kDeg;
  j["max_abs_torque_nm"] = s.max_abs_torque;
  j["max_abs_joint_velocity_rad_s"] = s.max_abs_velocity;
  j["linear_momentum_drift_ns"] = s.linear_momentum_drift;
  j["angular_momentum_drift_nms"] = s.angular_momentum_drift;
  j["wall_time_s"] = s.wall_time;
  j["real_time_factor"] = s.real_time_factor;
  j["frames"] = s.frames;
  j["outer_steps"] = s.outer_steps;
  j["measurement_missing"] = s.measurement_missing;
  j["write_failures"] = s.write_failures;
  if (!s.buses.empty()) j["can"] = can_summary(s);
  j["fault_protection"] = fault_protection(s);
  j["outcome"] = outcome(s);
  return j;
}

// The texts come from files and names (a scenario's path): invalid UTF-8 is replaced, not thrown on.
std::string text(const Json& j) { return j.dump(2, ' ', false, Json::error_handler_t::replace); }

bool write(const std::string& content, const std::string& path, std::string& error) {
  std::ofstream f(path);
  if (!f) {
    error = path + ": cannot write";
    return false;
  }
  f << content << '\n';
  f.close();
  if (!f) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

Json read_json(const std::string& path, std::string& error) {
  std::ifstream f(path);
  Json j = f ? Json::parse(f, nullptr, false) : Json(Json::value_t::discarded);
  if (j.is_discarded() || !j.is_object()) error = path + ": " + (f ? "not a JSON object" : "cannot be read");
  return j;
}

}  // namespace

bool merge_fault_summary(const std::string& dir, std::string& error) {
  Json fault = read_json(dir + "/fault_summary.json", error);
  if (!error.empty()) return false;
  Json summary = read_json(dir + "/summary.json", error);
  if (!error.empty()) return false;
  Json outcome = fault.contains("outcome") ? fault["outcome"] : Json(nullptr);
  fault.erase("outcome");
  summary["fault_protection"] = std::move(fault);
  summary["outcome"] = std::move(outcome);
  return write(text(summary), dir + "/summary.json", error);
}

std::string summary_json(const RunSummary& s) { return text(run_summary(s)); }
std::string fault_summary_json(const RunSummary& s) {
  Json j = fault_protection(s);
  j["outcome"] = outcome(s);
  return text(j);
}

bool write_summary_json(const RunSummary& s, const std::string& path, std::string& error) {
  return write(summary_json(s), path, error);
}

bool write_fault_summary_json(const RunSummary& s, const std::string& path, std::string& error) {
  return write(fault_summary_json(s), path, error);
}

}  // namespace ff::tools
