// The result row of a run (results.csv) and the campaign directory's plan files.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "ff/tools/campaign/engine.hpp"
#include "ff/tools/description/yaml_reader.hpp"
#include "ff/tools/run/run_outcome.hpp"

namespace ff::campaign {
namespace {

std::string joined(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i == 0 ? "" : ";") + exact_number(v[i]);
  return s;
}

// Free text in a cell: no separator, quote or line break.
std::string cell_text(std::string s) {
  for (char& ch : s)
    if (ch == ',' || ch == '\n' || ch == '\r' || ch == '"') ch = ch == ',' ? ';' : ' ';
  return s;
}

// max_i value_i / limit_i over the joints with a limit (0 if none has one).
double max_ratio(const std::vector<double>& value, const std::vector<double>& limit) {
  double r = 0.0;
  for (std::size_t i = 0; i < value.size() && i < limit.size(); ++i)
    if (limit[i] > 0.0 && std::isfinite(limit[i])) r = std::max(r, value[i] / limit[i]);
  return r;
}

// The drive's torque limit of each joint: the scenario's, else the URDF effort limit.
std::vector<double> torque_limits(const description::Scenario& s) {
  std::vector<double> out;
  for (std::size_t i = 0; i < s.robot.joints.size(); ++i)
    out.push_back(i < s.drives.torque_limit.size() ? s.drives.torque_limit[i] : s.robot.joints[i].effort_limit);
  return out;
}
std::vector<double> velocity_limits(const description::Scenario& s) {
  std::vector<double> out;
  for (const description::Joint& j : s.robot.joints) out.push_back(j.velocity_limit);
  return out;
}

// detections: fault@ms;... (ms from the injected fault's start, or the time of detection when the
// run injects none).
std::string detections(const tools::RunSummary& s) {
  std::string out;
  for (const tools::RunSummary::Detection& d : s.detections)
    out += (out.empty() ? "" : ";") + d.fault + "@" + exact_number(d.latency_ms >= 0.0 ? d.latency_ms : 1e3 * d.time);
  return out;
}

}  // namespace

std::string results_header() {
  return "index,mode,status,drive,exit_code,final_mode,max_position_error_m,position_error_at_tf_m,position_error_at_end_m,"
         "max_orientation_error_rad,base_rotation_rad,max_torque_ratio,max_velocity_ratio,max_abs_torque_nm,"
         "max_abs_velocity_rad_s,linear_momentum_drift_ns,angular_momentum_drift_nms,fault_kind,expected_fault,"
         "expected_latency_ms,within_ms,expected_final_mode,detections,tpdo_missing,commands_clamped,frames,error";
}

std::string result_row(const CampaignSpec& c, const RunDraw& d, description::Mode mode, const description::Scenario& s,
                       const tools::RunResult& r) {
  const tools::RunSummary& m = r.summary;
  const FaultKind* kind = fault_kind_of(c, d);
  double latency = -1.0;  // the first detection of the fault (or of any of "a|b|c") the kind expects
  if (kind != nullptr)
    for (const tools::RunSummary::Detection& det : m.detections)
      if (("|" + kind->detect + "|").find("|" + det.fault + "|") != std::string::npos && latency < 0.0)
        latency = det.latency_ms;
  const std::string expected_mode = kind != nullptr && !kind->final_mode.empty() ? kind->final_mode : c.requirements.final_mode;
  std::string row = std::to_string(d.index) + "," + description::to_string(mode) + "," + (r.ok ? "ok" : "failed") + ",";
  row += m.drive + ",";
  row += std::to_string(r.ok ? tools::outcome_exit_code(m) : 1) + "," + (r.ok ? m.final_mode : "") + ",";
  row += exact_number(m.max_position_error) + "," + exact_number(m.position_error_at_tf) + "," + exact_number(m.position_error_at_end) + ",";
  row += exact_number(m.max_orientation_error) + "," + exact_number(m.base_rotation) + ",";
  row += exact_number(max_ratio(m.max_abs_torque, torque_limits(s))) + "," + exact_number(max_ratio(m.max_abs_velocity, velocity_limits(s))) + ",";
  row += joined(m.max_abs_torque) + "," + joined(m.max_abs_velocity) + ",";
  row += exact_number(m.linear_momentum_drift) + "," + exact_number(m.angular_momentum_drift) + ",";
  row += (kind != nullptr ? kind->name : "") + "," + (kind != nullptr ? kind->detect : "") + ",";
  row += (kind != nullptr && !kind->detect.empty() ? exact_number(latency) : "") + "," +
         (kind != nullptr && kind->within_ms >= 0.0 ? exact_number(kind->within_ms) : "") + "," + expected_mode + ",";
  row += detections(m) + "," + std::to_string(m.tpdo_missing) + "," + std::to_string(m.commands_clamped) + ",";
  row += std::to_string(m.frames) + "," + cell_text(r.error);
  return row;
}

std::string lost_row(const RunDraw& d, description::Mode mode, const std::string& status, const std::string& why) {
  // index, mode, status, no drive, exit code 1, every figure empty, the reason in the last column.
  std::string row = std::to_string(d.index) + "," + description::to_string(mode) + "," + status + ",,1";
  const std::string header = results_header();
  const auto columns = std::count(header.begin(), header.end(), ',') + 1;
  row.append(static_cast<std::size_t>(columns - 5), ',');
  return row + cell_text(why);
}

bool plan_directory(const std::string& campaign_file, std::uint64_t runs, std::uint64_t seed, const std::string& dir,
                    bool force, std::string& error) {
  namespace fs = std::filesystem;
  CampaignSpec c;
  if (!load_campaign(campaign_file, c, error)) return false;
  std::error_code ec;
  if (!force && fs::exists(fs::path(dir) / "plan.yaml", ec)) {
    error = dir + ": holds a planned campaign already; give another --out, or --force to plan it anew (its results go)";
    return false;
  }
  std::vector<RunDraw> draws;
  if (!plan_campaign(c, runs, seed, draws, error)) return false;
  fs::create_directories(dir, ec);
  for (const char* old : {"results.csv", "timing.csv", "report.md", "report.csv"}) fs::remove(fs::path(dir) / old, ec);
  fs::copy_file(campaign_file, fs::path(dir) / "campaign.yaml", fs::copy_options::overwrite_existing, ec);
  if (ec) {
    error = dir + ": cannot write campaign.yaml there (" + ec.message() + ")";
    return false;
  }
  std::ofstream plan(fs::path(dir) / "plan.yaml");
  plan << "# freefloat campaign plan: what `campaign run` needs besides campaign.yaml and runs.csv\n"
       << "campaign_file: " << fs::absolute(campaign_file).lexically_normal().string() << "\n"
       << "scenario_dir: " << fs::absolute(campaign_file).parent_path().lexically_normal().string() << "\n"
       << "seed: " << seed << "\nruns: " << runs << "\n";
  std::ofstream results(fs::path(dir) / "results.csv");
  results << results_header() << "\n";
  std::ofstream timing(fs::path(dir) / "timing.csv");
  timing << "index,mode,shard,run_s,worker_s,max_rss_kb\n";
  if (!plan || !results || !timing) {
    error = dir + ": cannot write the plan there";
    return false;
  }
  return write_runs_csv((fs::path(dir) / "runs.csv").string(), c, draws, error);
}

bool load_directory(const std::string& dir, Planned& out, std::string& error) {
  YAML::Node plan;
  const std::string plan_file = dir + "/plan.yaml";
  if (!description::detail::load_yaml_file(plan_file, plan, error)) {
    error += " (not a campaign directory: plan one with freefloat campaign plan)";
    return false;
  }
  std::string scenario_dir;
  std::uint64_t runs = 0;
  try {
    scenario_dir = plan["scenario_dir"].as<std::string>();
    out.seed = plan["seed"].as<std::uint64_t>();
    runs = plan["runs"].as<std::uint64_t>();
  } catch (const YAML::Exception&) {
    error = plan_file + ": needs scenario_dir, seed and runs";
    return false;
  }
  if (!load_campaign(dir + "/campaign.yaml", out.campaign, error, scenario_dir)) return false;
  if (!read_runs_csv(dir + "/runs.csv", out.campaign, out.runs, error)) return false;
  if (out.runs.size() != runs) {
    error = dir + "/runs.csv: has " + std::to_string(out.runs.size()) + " runs, plan.yaml says " + std::to_string(runs);
    return false;
  }
  return true;
}

}  // namespace ff::campaign
