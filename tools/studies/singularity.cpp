#include "ff/tools/studies/singularity.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include "ff/firmware/control/rmrc.hpp"
#include "ff/firmware/control/trajectory.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/firmware/joint_counts.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/sim/dynamics/plant.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/tools/run/direct_transport.hpp"
#include "ff/tools/run/joint_dispatch.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::tools {
namespace {

using description::Mode;
using description::Scenario;
using description::VelocityDrive;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kRowNames[6] = {"v_x", "v_y", "v_z", "w_x", "w_y", "w_z"};

double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = 0.5 * ((a.transpose() * b).trace() - 1.0);
  return std::acos(std::clamp(c, -1.0, 1.0));
}

model::BaseState base_of(const sim::PlantState& st) {
  model::BaseState b;
  b.position = st.base_position;
  b.rotation = st.base_attitude.toRotationMatrix();
  b.velocity = st.base_velocity;
  b.angular_velocity = st.base_angular_velocity;
  return b;
}

// Collects one run's rows.
class Recorder {
 public:
  Recorder(std::string name, std::string input, int n, std::size_t rows) {
    run_.summary.name = std::move(name);
    run_.summary.input = std::move(input);
    LawSeries& s = run_.series;
    for (auto* v : {&s.t, &s.sigma_min, &s.sigma_max, &s.e_p, &s.e_o, &s.demand_norm, &s.command_norm, &s.dq_norm,
                    &s.tau_norm})
      v->reserve(rows);
    s.clipped.reserve(rows);
    for (auto* m : {&s.demand, &s.command, &s.q, &s.dq, &s.tau}) {
      m->assign(static_cast<std::size_t>(n), {});
      for (auto& col : *m) col.reserve(rows);
    }
  }

  struct Row {
    double t, sigma_min, sigma_max, e_p, e_o;
    int clipped;
    const Eigen::VectorXd* demand;  // null: torque input
    Eigen::VectorXd command, q, dq, tau;
  };

  void add(const Row& r) {
    LawSeries& s = run_.series;
    s.t.push_back(r.t);
    s.sigma_min.push_back(r.sigma_min);
    s.sigma_max.push_back(r.sigma_max);
    s.e_p.push_back(r.e_p);
    s.e_o.push_back(r.e_o);
    s.demand_norm.push_back(r.demand != nullptr ? r.demand->norm() : kNaN);
    s.command_norm.push_back(r.command.norm());
    s.dq_norm.push_back(r.dq.norm());
    s.tau_norm.push_back(r.tau.norm());
    s.clipped.push_back(r.clipped);
    for (std::size_t i = 0; i < s.demand.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      s.demand[i].push_back(r.demand != nullptr ? (*r.demand)(k) : kNaN);
      s.command[i].push_back(r.command(k));
      s.q[i].push_back(r.q(k));
      s.dq[i].push_back(r.dq(k));
      s.tau[i].push_back(r.tau(k));
    }
  }

  LawSummary& summary() { return run_.summary; }

  // Peaks and maxima over the rows; law_steps, clips and singular steps are counted by the caller.
  LawRun finish(const std::vector<double>& limit) {
    LawSeries& s = run_.series;
    LawSummary& m = run_.summary;
    const std::size_t n = s.demand.size();
    auto peak = [](const std::vector<double>& v) {
      double p = 0.0;
      for (double x : v) p = std::max(p, std::abs(x));
      return p;
    };
    const bool velocity = m.input == "velocity";
    m.peak_demand.assign(n, kNaN);
    m.peak_dq.assign(n, 0.0);
    m.peak_tau.assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      if (velocity) m.peak_demand[i] = peak(s.demand[i]);
      m.peak_dq[i] = peak(s.dq[i]);
      m.peak_tau[i] = peak(s.tau[i]);
    }
    m.peak_demand_norm = velocity ? peak(s.demand_norm) : kNaN;
    m.peak_dq_norm = peak(s.dq_norm);
    m.peak_tau_norm = peak(s.tau_norm);
    m.min_sigma = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < s.t.size(); ++k) {
      if (s.sigma_min[k] < m.min_sigma) {
        m.min_sigma = s.sigma_min[k];
        m.t_min_sigma = s.t[k];
      }
      if (s.e_p[k] > m.max_e_p) {
        m.max_e_p = s.e_p[k];
        m.t_max_e_p = s.t[k];
      }
      m.max_e_o = std::max(m.max_e_o, s.e_o[k]);
      if (velocity) {
        for (std::size_t i = 0; i < n; ++i)
          if (std::abs(s.command[i][k]) > limit[i] * (1.0 + 1e-12)) {
            ++m.over_limit_frames;
            break;
          }
      }
    }
    for (std::size_t k = 0; k < s.t.size() && s.t[k] <= m.t_min_sigma; ++k) m.max_e_p_until_min_sigma = std::max(m.max_e_p_until_min_sigma, s.e_p[k]);
    m.e_p_at_end = s.e_p.empty() ? 0.0 : s.e_p.back();
    return std::move(run_);
  }

 private:
  LawRun run_;
};

template <int N, int M>
LawRun run_transpose(const Scenario& s, Mode mode, const model::ModelParams<N>& params, const control::RmrcLaw<N, M>& rows,
                     const std::vector<double>& limit, std::string& error) {
  // The transpose law as the firmware runs it, with the fault protection's limits off: the study
  // shows what the law itself demands, also where that is over the drives' limits.
  app::ControllerConfig<N> config;
  config.executive = executive_config(s, mode);
  const auto direct = std::make_unique<DirectTransport<N>>(params, config);
  if (const executive::ExecutiveStatus st = direct->init(); st != executive::ExecutiveStatus::kOk) {
    error = s.source_file + ": the executive refused the configuration: " + executive::to_string(st);
    return {};
  }
  const executive::Executive<N>& exec = direct->executive();
  const std::unique_ptr<sim::Plant> plant = make_plant(s, mode, VelocityDrive::kIdeal);
  const double t1 = s.rates.inner_period;
  const auto frames = static_cast<long>(std::lround(s.duration / t1));
  const auto t1_ns = static_cast<std::uint64_t>(std::llround(t1 * 1e9));
  const bool velocity = mode == Mode::kVelocity;
  Recorder rec(velocity ? "transpose-velocity" : "transpose-torque", velocity ? "velocity" : "torque", N,
               static_cast<std::size_t>(frames));
  Eigen::VectorXd command = Eigen::VectorXd::Zero(N);
  double sigma_min = kNaN, sigma_max = kNaN;
  for (long k = 0; k < frames; ++k) {
    direct->cycle(*plant, static_cast<std::uint64_t>(k) * t1_ns);
    const executive::ExecutiveStatus st = exec.last_record().status;
    if (st != executive::ExecutiveStatus::kOk) {
      error = s.source_file + ": the executive stopped at frame " + std::to_string(k) + ": " + executive::to_string(st);
      return {};
    }
    const executive::CycleRecord<N>& r = exec.last_record();
    if (r.outer_step) {
      control::RmrcLaw<N, M>::singular_values(rows.task_jacobian(exec.data()), sigma_min, sigma_max);
      ++rec.summary().law_steps;
    }
    direct->command(command);
    plant->advance(t1, command);
    rec.add({static_cast<double>(k) * t1, sigma_min, sigma_max, r.position_error, r.orientation_error, 0,
             velocity ? &command : nullptr, command, plant->state().q, plant->state().dq, plant->applied_torque()});
  }
  return rec.finish(limit);
}

template <int N, int M>
LawRun run_rmrc(const Scenario& s, const model::Model<N>& model, const control::RmrcLaw<N, M>& law,
                const std::vector<double>& limit, bool at_outer_rate) {
  const std::unique_ptr<sim::Plant> plant = make_plant(s, Mode::kVelocity, VelocityDrive::kIdeal);
  auto data = std::make_unique<model::Data<N>>();
  const control::PathSpec path = executive_config(s, Mode::kVelocity).path;
  control::StraightLineTrajectory trajectory;
  const double t1 = s.rates.inner_period;
  const auto frames = static_cast<long>(std::lround(s.duration / t1));
  const long per_outer = at_outer_rate ? std::lround(s.rates.outer_period / t1) : 1;
  Recorder rec("rmrc", "velocity", N, static_cast<std::size_t>(frames));
  LawSummary& m = rec.summary();
  Eigen::VectorXd command = Eigen::VectorXd::Zero(N), demand = Eigen::VectorXd::Zero(N);
  control::RmrcTerms terms;
  double e_o = 0.0;
  for (long k = 0; k < frames; ++k) {
    const double t = static_cast<double>(k) * t1;
    if (k % per_outer == 0) {
      const sim::PlantState& st = plant->state();
      const model::JointVector<N> q = st.q;
      model.update_kinematics(*data, base_of(st), q);
      model.update_inertia(*data);
      model.update_generalized_jacobian(*data);
      if (!trajectory.started()) trajectory.start(data->ee_position, data->ee_rotation, path);
      const control::TrajectorySample target = trajectory.sample(t);
      model::JointVector<N> raw;
      const model::JointVector<N> c = law.compute(*data, target, terms, &raw);
      command = c;
      demand = raw;
      e_o = rotation_angle_between(data->ee_rotation, target.rotation);
      ++m.law_steps;
      if (terms.clipped()) {
        ++m.clipped_steps;
        if (m.first_clip_time < 0.0) m.first_clip_time = t;
      }
      if (terms.singular) ++m.singular_steps;
    }
    plant->advance(t1, command);
    rec.add({t, terms.sigma_min, terms.sigma_max, terms.e_p.norm(), e_o, terms.clipped_joints, &demand, command,
             plant->state().q, plant->state().dq, plant->applied_torque()});
  }
  return rec.finish(limit);
}

template <int N, int M>
bool run_laws(const Scenario& s, const SingularityOptions& o, const model::ModelParams<N>& params, const model::Model<N>& model,
              const std::vector<int>& task_rows, SingularityResult& r) {
  control::RmrcConfig<N, M> cfg;
  for (int i = 0; i < M; ++i) cfg.task_rows[static_cast<std::size_t>(i)] = task_rows[static_cast<std::size_t>(i)];
  cfg.gain.setConstant(o.rmrc_gain);
  for (int i = 0; i < N; ++i) cfg.velocity_limit(i) = r.velocity_limit[static_cast<std::size_t>(i)];
  const control::RmrcLaw<N, M> law(cfg);
  if (const control::RmrcConfigError e = law.check(); e != control::RmrcConfigError::kOk) {
    r.error = s.source_file + ": the RMRC baseline refused its configuration: " + control::to_string(e);
    return false;
  }
  LawRun v = run_transpose<N, M>(s, Mode::kVelocity, params, law, r.velocity_limit, r.error);
  if (!r.error.empty()) return false;
  r.runs.push_back(std::move(v));
  if (o.torque_run) {
    LawRun t = run_transpose<N, M>(s, Mode::kTorque, params, law, r.velocity_limit, r.error);
    if (!r.error.empty()) return false;
    r.runs.push_back(std::move(t));
  }
  r.runs.push_back(run_rmrc<N, M>(s, model, law, r.velocity_limit, o.rmrc_at_outer_rate));
  return true;
}

template <int N>
bool run_for(const Scenario& s, const SingularityOptions& o, SingularityResult& r) {
  model::ModelParams<N> params;
  if (!description::to_model_params<N>(s.robot, params, r.error)) return false;
  const auto model = std::make_unique<model::Model<N>>(params);
  // The task rows: the rows of J* that are not identically zero at q0 (for a planar robot, whose
  // joint axes are all along z, v_z, ω_x and ω_y are).
  auto d = std::make_unique<model::Data<N>>();
  const std::unique_ptr<sim::Plant> plant = make_plant(s, Mode::kVelocity, VelocityDrive::kIdeal);
  const model::JointVector<N> q0 = plant->state().q;
  model->update_kinematics(*d, base_of(plant->state()), q0);
  model->update_inertia(*d);
  model->update_generalized_jacobian(*d);
  const double largest = d->j_star.rowwise().norm().maxCoeff();
  for (int row = 0; row < 6; ++row)
    if (d->j_star.row(row).norm() > 1e-9 * largest) r.task_rows.push_back(row);
  if (r.task_rows.size() == 3) return run_laws<N, 3>(s, o, params, *model, r.task_rows, r);
  if (r.task_rows.size() == 6) return run_laws<N, 6>(s, o, params, *model, r.task_rows, r);
  r.error = s.source_file + ": J* at initial.q has " + std::to_string(r.task_rows.size()) +
            " rows that are not zero; the RMRC baseline needs a planar (3) or a spatial (6) task";
  return false;
}

std::string fmt(const char* f, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

// One law's rows: time, the scalar series and the clip flag, then each joint's demand, command,
// q, dq and tau.
bool write_law_csv(const LawRun& run, const std::string& path, std::string& error) {
  std::ofstream f(path);
  if (!f) {
    error = path + ": cannot write";
    return false;
  }
  const LawSeries& s = run.series;
  const std::size_t n = s.demand.size();
  f << "t,sigma_min,sigma_max,eP_norm,eO_rad,demand_norm,command_norm,dq_norm,tau_norm,clipped";
  for (const char* col : {"demand", "command", "q", "dq", "tau"})
    for (std::size_t i = 0; i < n; ++i) f << ',' << col << i + 1;
  f << '\n';
  char buf[64];
  auto put = [&](double x) {
    std::snprintf(buf, sizeof buf, ",%.9g", x);
    f << buf;
  };
  for (std::size_t k = 0; k < s.t.size(); ++k) {
    std::snprintf(buf, sizeof buf, "%.4f", s.t[k]);
    f << buf;
    for (double x : {s.sigma_min[k], s.sigma_max[k], s.e_p[k], s.e_o[k], s.demand_norm[k], s.command_norm[k], s.dq_norm[k],
                     s.tau_norm[k]})
      put(x);
    f << ',' << s.clipped[k];
    for (const auto* m : {&s.demand, &s.command, &s.q, &s.dq, &s.tau})
      for (std::size_t i = 0; i < n; ++i) put((*m)[i][k]);
    f << '\n';
  }
  if (!f) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

// nlohmann/json writes a non-finite number (a peak demand of a torque-input law) as null.
using Json = nlohmann::ordered_json;  // the keys in the order written

Json law_summary_json(const LawSummary& m) {
  Json l;
  l["input"] = m.input;
  l["min_sigma"] = m.min_sigma;
  l["t_min_sigma_s"] = m.t_min_sigma;
  l["peak_demand_rad_s"] = m.peak_demand;
  l["peak_demand_norm_rad_s"] = m.peak_demand_norm;
  l["peak_dq_rad_s"] = m.peak_dq;
  l["peak_dq_norm_rad_s"] = m.peak_dq_norm;
  l["peak_tau_nm"] = m.peak_tau;
  l["peak_tau_norm_nm"] = m.peak_tau_norm;
  l["max_eP_m"] = m.max_e_p;
  l["t_max_eP_s"] = m.t_max_e_p;
  l["max_eP_until_min_sigma_m"] = m.max_e_p_until_min_sigma;
  l["eP_at_end_m"] = m.e_p_at_end;
  l["max_eO_deg"] = m.max_e_o * 180.0 / std::numbers::pi;
  l["law_steps"] = m.law_steps;
  l["clipped_steps"] = m.clipped_steps;
  l["first_clip_time_s"] = m.first_clip_time < 0.0 ? Json(nullptr) : Json(m.first_clip_time);
  l["singular_steps"] = m.singular_steps;
  l["over_limit_frames"] = m.over_limit_frames;
  return l;
}

// summary.json: the study's settings, then each law's summary under its name.
Json summary_json(const SingularityResult& r) {
  Json j;
  j["scenario"] = r.scenario;
  j["joints"] = r.joints;
  Json rows = Json::array();
  for (const int row : r.task_rows) rows.push_back(kRowNames[row]);
  j["task_rows"] = std::move(rows);
  j["velocity_limit_rad_s"] = r.velocity_limit;
  j["rmrc_gain_per_s"] = r.rmrc_gain;
  j["rmrc_period_s"] = r.rmrc_period;
  j["outer_period_s"] = r.outer_period;
  j["inner_period_s"] = r.inner_period;
  j["duration_s"] = r.duration;
  j["path_duration_s"] = r.path_duration;
  j["wall_time_s"] = r.wall_time;
  Json laws = Json::object();
  for (const LawRun& run : r.runs) laws[run.summary.name] = law_summary_json(run.summary);
  j["laws"] = std::move(laws);
  return j;
}

}  // namespace

SingularityResult run_singularity(const Scenario& scenario, const SingularityOptions& options) {
  SingularityResult r;
  const auto start = std::chrono::steady_clock::now();
  r.scenario = scenario.name;
  r.joints = static_cast<int>(scenario.robot.joints.size());
  r.rmrc_gain = options.rmrc_gain;
  r.rmrc_period = options.rmrc_at_outer_rate ? scenario.rates.outer_period : scenario.rates.inner_period;
  r.outer_period = scenario.rates.outer_period;
  r.inner_period = scenario.rates.inner_period;
  r.duration = scenario.duration;
  r.path_duration = scenario.path.duration;
  if (!(options.rmrc_gain >= 0.0) || !std::isfinite(options.rmrc_gain)) {
    r.error = "--rmrc-gain: must be a finite number >= 0 (got " + fmt("%g", options.rmrc_gain) + ")";
    return r;
  }
  if (options.velocity_limit < 0.0 || !std::isfinite(options.velocity_limit)) {
    r.error = "--velocity-limit: must be a finite number > 0 (got " + fmt("%g", options.velocity_limit) + ")";
    return r;
  }
  for (const description::Joint& j : scenario.robot.joints) {
    const double limit = options.velocity_limit > 0.0 ? options.velocity_limit : j.velocity_limit;
    if (!(limit > 0.0)) {
      r.error = scenario.robot.source_file + ": joint '" + j.name +
                "' has no <limit velocity>; the baseline clips at the drive's velocity limit (give --velocity-limit)";
      return r;
    }
    r.velocity_limit.push_back(limit);
  }
  bool ok = false;
  if (!with_joint_count(static_cast<std::size_t>(r.joints), [&](auto n) { ok = run_for<n()>(scenario, options, r); })) {
    r.error = scenario.robot.source_file + ": robot '" + scenario.robot.name + "' has " + std::to_string(r.joints) +
              " joints; " + supported_joint_counts();
    return r;
  }
  if (!ok) return r;
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.ok = true;
  return r;
}

bool write_singularity_outputs(const SingularityResult& r, const std::string& dir, std::string& error) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    error = dir + ": cannot create the directory: " + ec.message();
    return false;
  }
  for (const LawRun& run : r.runs) {
    if (!write_law_csv(run, dir + "/" + run.summary.name + ".csv", error)) return false;
  }
  const std::string path = dir + "/summary.json";
  std::ofstream f(path);
  if (!f) {
    error = path + ": cannot write";
    return false;
  }
  f << summary_json(r).dump(2, ' ', false, Json::error_handler_t::replace) << '\n';
  f.close();
  if (!f) {
    error = path + ": write failed";
    return false;
  }
  return true;
}

std::string format_singularity_table(const SingularityResult& r) {
  std::ostringstream o;
  o << "scenario " << r.scenario << ": N = " << r.joints << ", task rows of J*:";
  for (int row : r.task_rows) o << ' ' << kRowNames[row];
  o << "; velocity limit";
  for (double l : r.velocity_limit) o << ' ' << fmt("%.3g", l);
  o << " rad/s; RMRC gain K = " << fmt("%g", r.rmrc_gain) << " 1/s every " << fmt("%g", 1e3 * r.rmrc_period)
    << " ms; wall " << fmt("%.2f", r.wall_time) << " s\n";
  o << "| quantity |";
  for (const LawRun& run : r.runs) o << ' ' << run.summary.name << " |";
  o << "\n|---|";
  for (std::size_t k = 0; k < r.runs.size(); ++k) o << "---:|";
  o << '\n';
  auto line = [&](const std::string& label, auto&& cell) {
    o << "| " << label << " |";
    for (const LawRun& run : r.runs) o << ' ' << cell(run.summary) << " |";
    o << '\n';
  };
  line("min σ_min(J*) [t]", [](const LawSummary& m) { return fmt("%.3g", m.min_sigma) + fmt(" [%.2f s]", m.t_min_sigma); });
  for (int i = 0; i < r.joints; ++i)
    line("peak |q̇_d," + std::to_string(i + 1) + "| [rad/s]",
         [i](const LawSummary& m) { return std::isfinite(m.peak_demand[static_cast<std::size_t>(i)]) ? fmt("%.4g", m.peak_demand[static_cast<std::size_t>(i)]) : std::string("–"); });
  line("peak ‖q̇_d‖ [rad/s]", [](const LawSummary& m) { return std::isfinite(m.peak_demand_norm) ? fmt("%.4g", m.peak_demand_norm) : std::string("–"); });
  line("peak ‖q̇‖ measured [rad/s]", [](const LawSummary& m) { return fmt("%.4g", m.peak_dq_norm); });
  line("peak ‖τ‖ applied [N·m]", [](const LawSummary& m) { return fmt("%.4g", m.peak_tau_norm); });
  line("max ‖e_P‖ until σ_min [mm]", [](const LawSummary& m) { return fmt("%.2f", 1e3 * m.max_e_p_until_min_sigma); });
  line("max ‖e_P‖ [mm] [t]", [](const LawSummary& m) { return fmt("%.2f", 1e3 * m.max_e_p) + fmt(" [%.2f s]", m.t_max_e_p); });
  line("‖e_P‖ at the end [mm]", [](const LawSummary& m) { return fmt("%.2f", 1e3 * m.e_p_at_end); });
  line("max e_O [deg]", [](const LawSummary& m) { return fmt("%.3f", m.max_e_o * 180.0 / M_PI); });
  line("law steps clipped (first at)", [](const LawSummary& m) {
    return std::to_string(m.clipped_steps) + " of " + std::to_string(m.law_steps) +
           (m.first_clip_time >= 0.0 ? fmt(" (%.2f s)", m.first_clip_time) : std::string());
  });
  line("frames over the velocity limit", [](const LawSummary& m) { return m.input == "velocity" ? std::to_string(m.over_limit_frames) : std::string("–"); });
  return o.str();
}

}  // namespace ff::tools
