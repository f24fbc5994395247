#include "ff/tools/run/summary_json.hpp"

#include <fstream>
#include <numbers>

#include <nlohmann/json.hpp>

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
  j["final_mode"] = s.final_mode;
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
  j["fault_protection"] = fault_protection(s);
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

}  // namespace

std::string summary_json(const RunSummary& s) { return text(run_summary(s)); }
std::string fault_summary_json(const RunSummary& s) { return text(fault_protection(s)); }

bool write_summary_json(const RunSummary& s, const std::string& path, std::string& error) {
  return write(summary_json(s), path, error);
}

bool write_fault_summary_json(const RunSummary& s, const std::string& path, std::string& error) {
  return write(fault_summary_json(s), path, error);
}

}  // namespace ff::tools
