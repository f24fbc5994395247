#include "ff/tools/run/run_log.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <system_error>

#include <Eigen/Geometry>

#include "ff/tools/run/setup.hpp"
#include "ff/tools/run/summary_json.hpp"

namespace ff::tools {

namespace {
double rotation_angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = 0.5 * ((a.transpose() * b).trace() - 1.0);
  return std::acos(std::clamp(c, -1.0, 1.0));
}
// The numbers go into a line buffer by std::to_chars with an explicit format and precision, which
// the standard defines as "in the style of printf in the C locale": put() writes exactly what
// fprintf(f, ",%.10g", v) wrote and put_time() what "%.6f" wrote, in a fraction of the time, and a
// line goes out in one fwrite.
void put(std::string& line, double v) {
  char buf[48];  // ",-1.234567891e-308" is the longest
  buf[0] = ',';
  const std::to_chars_result r = std::to_chars(buf + 1, buf + sizeof buf, v, std::chars_format::general, 10);
  line.append(buf, r.ptr);
}
void put(std::string& line, const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i) put(line, v(i));
}
void put_time(std::string& line, double t) {
  char buf[400];  // %.6f of the largest double has 309 integer digits
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, t, std::chars_format::fixed, 6);
  line.append(buf, r.ptr);
}
void write_line(std::FILE* f, std::string& line) {
  line.push_back('\n');
  std::fwrite(line.data(), 1, line.size(), f);
  line.clear();  // keeps the capacity
}
}  // namespace

RunLog::RunLog(const description::Scenario& scenario, const RunOptions& options, description::Mode mode,
               description::VelocityDrive drive, const std::string& bus)
    : scenario_(scenario), options_(options) {
  RunSummary& s = result_.summary;
  const int n = static_cast<int>(scenario.robot.joints.size());
  s.scenario = scenario.name;
  s.mode = mode == description::Mode::kTorque ? "torque" : "velocity";
  s.drive = mode == description::Mode::kTorque ? "torque"
                                               : (drive == description::VelocityDrive::kPi ? "velocity-pi" : "velocity-ideal");
  s.bus = bus;
  s.faults_injected = !scenario.faults.empty();
  s.joints = n;
  s.duration = scenario.duration;
  s.path_duration = scenario.path.duration;
  s.max_abs_torque.assign(static_cast<std::size_t>(n), 0.0);
  s.max_abs_velocity.assign(static_cast<std::size_t>(n), 0.0);
  tf_frame_ = std::lround(scenario.path.duration / scenario.rates.inner_period);
  // Commanded: the maxima and "at t_f" are over the whole run.
  if (!scenario.commands.empty()) tf_frame_ = std::lround(scenario.duration / scenario.rates.inner_period);
}

RunLog::~RunLog() = default;

bool check_out_dir(const std::string& dir, std::string& error) {
  static constexpr const char* kRunFiles[] = {"log.csv",       "skeleton.csv", "summary.json",      "candump.log",
                                              "telemetry.csv", "events.csv",   "commands.csv",     "fault_summary.json"};
  for (const char* name : kRunFiles) {
    std::error_code ec;
    if (std::filesystem::exists(std::filesystem::path(dir) / name, ec)) {
      error = dir + ": holds a run already (" + name + "); give another --out, or --force to overwrite it";
      return false;
    }
  }
  return true;
}

bool RunLog::open(const sim::Plant& plant, std::string& error) {
  const sim::FloatingBaseDynamics& dyn = plant.dynamics();
  const sim::FramePose ee = dyn.end_effector_pose(plant.state());
  path_.start(ee.position, ee.rotation, executive_config(scenario_, description::Mode::kTorque).path);
  base_start_ = plant.state().base_attitude.toRotationMatrix();
  momentum0_ = dyn.momentum(plant.state());
  if (options_.out_dir.empty()) return true;
  if (!options_.force && !check_out_dir(options_.out_dir, error)) return false;
  std::error_code ec;
  std::filesystem::create_directories(options_.out_dir, ec);
  if (options_.summary_only) return true;
  log_.reset(std::fopen((options_.out_dir + "/log.csv").c_str(), "w"));
  skeleton_.reset(std::fopen((options_.out_dir + "/skeleton.csv").c_str(), "w"));
  if (!log_ || !skeleton_) {
    error = options_.out_dir + ": cannot write log.csv/skeleton.csv there";
    return false;
  }
  const int n = result_.summary.joints;
  std::FILE* f = log_.get();
  std::fputs("t,base_px,base_py,base_pz,base_qw,base_qx,base_qy,base_qz,base_vx,base_vy,base_vz,base_wx,base_wy,base_wz", f);
  for (const char* prefix : {"q", "dq", "tau", "cmd"})
    for (int i = 1; i <= n; ++i) std::fprintf(f, ",%s%d", prefix, i);
  std::fputs(",pE_x,pE_y,pE_z,pd_x,pd_y,pd_z,eP_norm,eO_norm,P_x,P_y,P_z,L_x,L_y,L_z\n", f);
  std::fputs("t", skeleton_.get());
  for (std::size_t i = 0; i < dyn.skeleton_points(plant.state()).size(); ++i)
    std::fprintf(skeleton_.get(), ",x%zu,y%zu,z%zu", i, i, i);
  std::fputs("\n", skeleton_.get());
  return true;
}

void RunLog::follow_commands(const app::CommandLog& log, const sim::Plant& plant) {
  for (; next_command_event_ < log.total(); ++next_command_event_) {
    const app::CommandEvent* e = log.find(next_command_event_);
    if (e == nullptr || e->kind != app::CommandEventKind::kStarted || e->source != app::CommandSource::kScenario ||
        e->command_sequence == 0)
      continue;
    const std::size_t i = e->command_sequence - 1;  // the timeline's numbering (setup.hpp)
    if (i >= scenario_.commands.size()) continue;
    const description::TimedCommandSpec& c = scenario_.commands[i];
    const sim::FramePose ee = plant.dynamics().end_effector_pose(plant.state());
    const Eigen::Vector3d p(c.position[0], c.position[1], c.position[2]);
    control::PathSpec spec;  // hold: no displacement, no turn
    spec.duration = 1.0;
    if (c.command == "goto") {
      const Eigen::Matrix3d target =
          c.keep_orientation ? ee.rotation
          : c.relative       ? Eigen::Matrix3d(Eigen::AngleAxisd(c.rotation_angle,
                                                                 Eigen::Vector3d(c.rotation_axis[0], c.rotation_axis[1],
                                                                                 c.rotation_axis[2])) *
                                               ee.rotation)
                             : Eigen::Quaterniond(c.orientation_wxyz[0], c.orientation_wxyz[1], c.orientation_wxyz[2],
                                                  c.orientation_wxyz[3])
                                   .toRotationMatrix();
      spec = control::path_between(ee.position, ee.rotation, c.relative ? Eigen::Vector3d(ee.position + p) : p,
                                   &target, c.duration);
    }
    path_.start(ee.position, ee.rotation, spec);
    path_t0_ = static_cast<double>(e->frame) * scenario_.rates.inner_period;
  }
}

void RunLog::record(long k, const sim::Plant& plant, const Eigen::VectorXd& command) {
  const sim::FloatingBaseDynamics& dyn = plant.dynamics();
  const sim::PlantState& st = plant.state();
  const int n = result_.summary.joints;
  Sample x;
  x.t = static_cast<double>(k) * scenario_.rates.inner_period;
  dyn.pose_and_momentum(st, x.ee, x.momentum);
  x.desired = path_.sample(x.t - path_t0_);
  x.e_p = (x.desired.position - x.ee.position).norm();
  x.e_o = rotation_angle(x.ee.rotation, x.desired.rotation);
  const bool no_torque = k == 0 || plant.applied_torque().size() != n;
  if (no_torque) zero_torque_.setZero(n);
  const Eigen::VectorXd& tau = no_torque ? zero_torque_ : plant.applied_torque();
  summarise(k, x, st, tau);
  if (options_.keep_series) {
    result_.t.push_back(x.t);
    result_.dq.emplace_back(st.dq.data(), st.dq.data() + n);
    result_.position_error.push_back(x.e_p);
  }
  if (log_) write_row(k, x, plant, tau, command);
}

// The summary's maxima, the errors at t_f and at the end, and the momentum drift.
void RunLog::summarise(long k, const Sample& x, const sim::PlantState& st, const Eigen::VectorXd& tau) {
  RunSummary& s = result_.summary;
  if (k <= tf_frame_) s.max_position_error = std::max(s.max_position_error, x.e_p);
  if (k == tf_frame_) s.position_error_at_tf = x.e_p;
  s.position_error_at_end = x.e_p;
  s.max_orientation_error = std::max(s.max_orientation_error, x.e_o);
  for (int i = 0; i < s.joints; ++i) {
    const auto u = static_cast<std::size_t>(i);
    s.max_abs_torque[u] = std::max(s.max_abs_torque[u], std::abs(tau(i)));
    s.max_abs_velocity[u] = std::max(s.max_abs_velocity[u], std::abs(st.dq(i)));
  }
  s.linear_momentum_drift = std::max(s.linear_momentum_drift, (x.momentum.linear - momentum0_.linear).norm());
  s.angular_momentum_drift = std::max(s.angular_momentum_drift, (x.momentum.angular - momentum0_.angular).norm());
}

// One row of log.csv, and every 10th frame one of skeleton.csv.
void RunLog::write_row(long k, const Sample& x, const sim::Plant& plant, const Eigen::VectorXd& tau,
                       const Eigen::VectorXd& command) {
  const sim::FloatingBaseDynamics& dyn = plant.dynamics();
  const sim::PlantState& st = plant.state();
  std::string& line = line_;
  line.clear();
  put_time(line, x.t);
  const Eigen::Vector3d com = dyn.base_com_position(st);
  const Eigen::Vector3d com_velocity = dyn.base_com_velocity(st);
  for (int i = 0; i < 3; ++i) put(line, com(i));
  put(line, st.base_attitude.w());
  put(line, st.base_attitude.x());
  put(line, st.base_attitude.y());
  put(line, st.base_attitude.z());
  for (int i = 0; i < 3; ++i) put(line, com_velocity(i));
  for (int i = 0; i < 3; ++i) put(line, st.base_angular_velocity(i));
  put(line, st.q);
  put(line, st.dq);
  put(line, tau);
  put(line, command);
  for (int i = 0; i < 3; ++i) put(line, x.ee.position(i));
  for (int i = 0; i < 3; ++i) put(line, x.desired.position(i));
  put(line, x.e_p);
  put(line, x.e_o);
  for (int i = 0; i < 3; ++i) put(line, x.momentum.linear(i));
  for (int i = 0; i < 3; ++i) put(line, x.momentum.angular(i));
  write_line(log_.get(), line);
  if (k % 10 == 0) {
    put_time(line, x.t);
    for (const Eigen::Vector3d& p : dyn.skeleton_points(st))
      for (int i = 0; i < 3; ++i) put(line, p(i));
    write_line(skeleton_.get(), line);
  }
}

bool RunLog::finish(const sim::Plant& plant, double wall_time, RunResult& result) {
  RunSummary& s = result_.summary;
  s.wall_time = wall_time;
  s.real_time_factor = wall_time > 0 ? scenario_.duration / wall_time : 0.0;
  s.base_rotation = rotation_angle(base_start_, plant.state().base_attitude.toRotationMatrix());
  log_.reset();
  skeleton_.reset();
  if (!options_.out_dir.empty() && !write_summary_json(s, options_.out_dir + "/summary.json", result_.error)) {
    result = std::move(result_);
    return false;
  }
  result_.ok = true;
  result = std::move(result_);
  return true;
}

}  // namespace ff::tools
