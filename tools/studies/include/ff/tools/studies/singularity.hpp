#pragma once
// The paper's singularity claim, side by side: one scenario whose path goes through a
// singular configuration of the GJM, run
//   - with the project's transpose law (Eq. 2) through the firmware executive, velocity input
//     (Eq. 5, ideal velocity drive) and, optionally, torque input, as `freefloat run --bus direct`;
//   - with the resolved-motion-rate baseline (control::RmrcLaw: q̇_d = J*⁻¹(ẋ_d + K e), clipped at
//     the drive's velocity limit) at 1 kHz (or the outer rate), wired to the same plant with the ideal
//     velocity drive.
// Host code.
#include <string>
#include <vector>

#include "ff/tools/description/scenario.hpp"

namespace ff::tools {

struct SingularityOptions {
  double rmrc_gain = 10.0;        // K of the baseline, 1/s, on every task row
  double velocity_limit = 0.0;    // rad/s for every joint; 0: each joint's URDF velocity limit
  bool torque_run = true;         // also run the transpose law with torque input
  // The baseline's rate: every minor frame (T1, the rate velocity commands go at; default), or
  // every outer period T (the rate of Eq. 2), the command held in between.
  bool rmrc_at_outer_rate = false;
};

// One row per 1 ms frame.
struct LawSeries {
  std::vector<double> t;           // s, start of the frame
  std::vector<double> sigma_min;   // σ_min of J*'s task rows at the last law step
  std::vector<double> sigma_max;
  std::vector<double> e_p;         // ‖e_P‖ at the last law step, m
  std::vector<double> e_o;         // angle between Σ_E and Σ_T at the last law step, rad
  std::vector<double> demand_norm; // ‖q̇_d‖ the law asked for (RMRC: before the clip); NaN for torque input
  std::vector<double> command_norm;// ‖what was sent‖: rad/s (velocity input) or N·m (torque input)
  std::vector<double> dq_norm;     // ‖q̇‖ measured at the end of the frame, rad/s
  std::vector<double> tau_norm;    // ‖τ‖ applied over the frame, N·m
  std::vector<int> clipped;        // joints clipped at the last law step (RMRC)
  std::vector<std::vector<double>> demand, command, q, dq, tau;  // [joint][row]; q, dq at the end of the frame
};

struct LawSummary {
  std::string name;                // "transpose-velocity", "transpose-torque", "rmrc"
  std::string input;               // "velocity" or "torque"
  double min_sigma = 0.0, t_min_sigma = 0.0;
  std::vector<double> peak_demand;     // max |q̇_d,i| (velocity input; RMRC before the clip), rad/s
  double peak_demand_norm = 0.0;       // max ‖q̇_d‖, rad/s (NaN for torque input)
  std::vector<double> peak_dq;         // max |q̇_i| measured, rad/s
  double peak_dq_norm = 0.0;
  std::vector<double> peak_tau;        // max |τ_i| applied, N·m
  double peak_tau_norm = 0.0;
  double max_e_p = 0.0, t_max_e_p = 0.0, e_p_at_end = 0.0;  // m
  double max_e_p_until_min_sigma = 0.0;  // max ‖e_P‖ up to the time σ_min is reached, m
  double max_e_o = 0.0;                // rad
  long clipped_steps = 0;              // law steps with at least one joint clipped
  double first_clip_time = -1.0;       // s; -1: never
  long singular_steps = 0;             // RMRC steps whose solve was not finite
  long over_limit_frames = 0;          // frames whose velocity command exceeded a joint's limit
  long law_steps = 0;
};

struct LawRun {
  LawSummary summary;
  LawSeries series;
};

struct SingularityResult {
  bool ok = false;
  std::string error;               // names the file and the field
  std::string scenario;
  int joints = 0;
  std::vector<int> task_rows;      // rows of J* the baseline controls (and σ is taken over)
  std::vector<double> velocity_limit;  // rad/s per joint
  double rmrc_gain = 0.0;
  double rmrc_period = 0.0;        // s
  double outer_period = 0.0, inner_period = 0.0, duration = 0.0, path_duration = 0.0;
  std::vector<LawRun> runs;        // transpose-velocity, [transpose-torque], rmrc
  double wall_time = 0.0;          // s, all runs
};

SingularityResult run_singularity(const description::Scenario& scenario, const SingularityOptions& options);

// DIR/<law>.csv (one row per frame) and DIR/summary.json.
bool write_singularity_outputs(const SingularityResult& r, const std::string& dir, std::string& error);

// The side-by-side table printed by freefloat-singularity.
std::string format_singularity_table(const SingularityResult& r);

}  // namespace ff::tools
