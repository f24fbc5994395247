// freefloat-coupling SCENARIO LOG.csv --out OUT.csv: the coupling between a run's joint rates and
// the base's angular velocity, along a run's log (`freefloat run`), every outer period.
//
// At zero momentum the base turns at ω_0 = J_ω q̇, J_ω = −[H_b⁻¹ H_bm]_(rows 3..5). The null-space
// motion of the scenario's task rows can change ω_0 only within the range of A = J_ω N*
// (null_space.hpp). Per row: the singular values of J_ω and of A, the rank of A, ω_0 from the
// logged joint rates, the part of it outside the range of A (norm and Σ_I components), and whether
// Λ was damped there (an eigenvalue of the task's Λ⁻¹ below the scenario's λ_ε). The outside
// part depends only on the task's share of the joint rates, (E − N*) q̇, which the path fixes:
// adding any null-space motion N* ζ changes ω_0 by A ζ, inside the range. So its integral over the
// run is the base rotation no null-space motion can remove (to first order): the reason a 6-D task
// of a 7-joint arm (A of rank 1) cannot keep the base still.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Dense>

#include "ff/firmware/control/null_space.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/exit_code.hpp"

namespace {

constexpr int kN = 7;


struct Columns {
  std::map<std::string, std::size_t> index;
  [[nodiscard]] bool has(const std::string& name) const { return index.count(name) != 0; }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  return cells;
}

// A's rank: singular values above 1e-9 of the largest (round-off of N*'s exact zeros is ~1e-16).
int rank_of(const Eigen::Vector3d& sigma) {
  int r = 0;
  for (int i = 0; i < 3; ++i)
    if (sigma(i) > 1e-9 * sigma(0)) ++r;
  return r;
}

struct Row {
  double t = 0.0;
  ff::model::BaseState base;
  ff::model::JointVector<kN> q, dq;
};

bool parse_row(const std::vector<std::string>& cells, const Columns& c, Row& r) {
  auto at = [&](const std::string& name) { return std::stod(cells[c.index.at(name)]); };
  r.t = at("t");
  r.base.position = Eigen::Vector3d(at("base_px"), at("base_py"), at("base_pz"));
  r.base.rotation = Eigen::Quaterniond(at("base_qw"), at("base_qx"), at("base_qy"), at("base_qz")).normalized().toRotationMatrix();
  for (int i = 0; i < kN; ++i) {
    r.q(i) = at("q" + std::to_string(i + 1));
    r.dq(i) = at("dq" + std::to_string(i + 1));
  }
  return true;
}

bool fail(const std::string& message) {
  std::fprintf(stderr, "freefloat-coupling: %s\n", message.c_str());
  return false;
}

// The scenario and the firmware's parameters of its robot; false (with the reason printed) if
// either cannot be had or the robot has not 7 joints.
bool load(const std::string& path, ff::description::Scenario& s, ff::model::ModelParams<kN>& params) {
  std::string error;
  if (!ff::description::load_scenario(path, s, error)) return fail(error);
  if (s.robot.joints.size() != static_cast<std::size_t>(kN))
    return fail(path + ": robot '" + s.robot.name + "' has " + std::to_string(s.robot.joints.size()) +
                " joints; this study is for " + std::to_string(kN));
  if (!ff::description::to_model_params<kN>(s.robot, params, error)) return fail(error);
  return true;
}

// The log's header line into `cols`; false if it is not a 7-joint log of `freefloat run`.
bool read_header(std::ifstream& in, const std::string& path, Columns& cols, std::size_t& width) {
  std::string line;
  if (!in || !std::getline(in, line)) return fail(path + ": cannot read the log");
  const std::vector<std::string> header = split(line);
  width = header.size();
  for (std::size_t i = 0; i < header.size(); ++i) cols.index[header[i]] = i;
  for (const char* need : {"t", "base_px", "base_qw", "q1", "dq7"})
    if (!cols.has(need)) return fail(path + ": no column '" + need + "' (not a log of `freefloat run` for 7 joints)");
  return true;
}

// One output row: the coupling at the logged state (the projection already updated).
std::string coupling_row(const Row& r, const ff::model::Data<kN>& d, const ff::control::NullSpaceTerm<kN>& term,
                         double singular_eigenvalue) {
  const Eigen::Matrix<double, 3, kN> j_omega = -d.h_b_inv_h_bm.bottomRows<3>();
  const Eigen::Matrix<double, 3, kN> a = j_omega * term.projection();
  const Eigen::JacobiSVD<Eigen::Matrix<double, 3, kN>> sa(a, Eigen::ComputeFullU);
  const Eigen::JacobiSVD<Eigen::Matrix<double, 3, kN>> sj(j_omega);
  const int rank = rank_of(sa.singularValues());
  const Eigen::Vector3d omega = j_omega * r.dq;
  const Eigen::Matrix3d u = sa.matrixU();
  Eigen::Vector3d outside = omega;
  for (int i = 0; i < rank; ++i) outside -= u.col(i) * u.col(i).dot(omega);
  // The eigenvalues of the task's Λ⁻¹ (dense, for the study): how many are below λ_ε.
  const Eigen::MatrixXd jt = term.task_jacobian();
  const Eigen::MatrixXd li = jt * Eigen::MatrixXd(d.h_star).inverse() * jt.transpose();
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(li).eigenvalues();
  int below = 0;
  double lambda_min = -1.0;
  for (Eigen::Index i = 0; i < ev.size(); ++i) {
    if (ev(i) <= 1e-12 * ev.maxCoeff()) continue;  // a free row
    if (ev(i) < singular_eigenvalue) ++below;
    if (lambda_min < 0.0) lambda_min = ev(i);
  }
  char buf[400];
  std::snprintf(buf, sizeof buf, "%.6f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%d,%.9g\n", r.t,
                sj.singularValues()(0), sj.singularValues()(1), sj.singularValues()(2), sa.singularValues()(0),
                sa.singularValues()(1), sa.singularValues()(2), rank, omega.norm(), outside.norm(), outside.x(),
                outside.y(), outside.z(), term.damped() ? 1 : 0, below, lambda_min);
  return buf;
}

int run(const std::string& scenario_path, const std::string& log_path, const std::string& out_path, double period) {
  ff::description::Scenario s;
  ff::model::ModelParams<kN> params;
  if (!load(scenario_path, s, params)) return ff::tools::kExitBadInput;
  std::ifstream in(log_path);
  Columns cols;
  std::size_t width = 0;
  if (!read_header(in, log_path, cols, width)) return ff::tools::kExitBadInput;
  std::ofstream out(out_path);
  if (!out) {
    fail(out_path + ": cannot write");
    return ff::tools::kExitBadInput;
  }
  const ff::model::Model<kN> model(params);
  ff::model::Data<kN> d;
  ff::control::NullSpaceGains g;
  g.form = ff::control::NullSpaceForm::kProjected;
  g.singular_eigenvalue = s.gains.null_space.singular_eigenvalue;
  ff::control::NullSpaceTerm<kN> term(g);
  out << "t,sigma_jw_1,sigma_jw_2,sigma_jw_3,sigma_a_1,sigma_a_2,sigma_a_3,rank_a,omega_norm,omega_outside_range,"
         "outside_x,outside_y,outside_z,damped,below_threshold,lambda_min\n";
  double next = 0.0;
  long rows = 0;
  for (std::string line; std::getline(in, line);) {
    const std::vector<std::string> cells = split(line);
    if (cells.size() != width) continue;
    Row r;
    parse_row(cells, cols, r);
    if (r.t + 1e-9 < next) continue;
    next += period;
    model.update_kinematics(d, r.base, r.q);
    model.update_inertia(d);
    model.update_generalized_jacobian(d);
    model.update_reduced_inertia(d);
    if (!term.update_projection(d, s.gains.task_rows)) continue;
    out << coupling_row(r, d, term, g.singular_eigenvalue);
    ++rows;
  }
  std::printf("wrote %s: %ld rows\n", out_path.c_str(), rows);
  return ff::tools::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"the coupling of joint rates and base rotation along a 7-joint run's log"};
  std::string scenario, log, out;
  double period = 0.01;
  app.add_option("scenario", scenario, "the run's scenario YAML (its task rows and λ_ε)")->required()->check(CLI::ExistingFile);
  app.add_option("log", log, "the run's log.csv (freefloat run)")->required()->check(CLI::ExistingFile);
  app.add_option("--out", out, "the CSV to write")->required();
  app.add_option("--period", period, "s between rows (default 0.01, the outer period)")->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  return run(scenario, log, out, period);
}
