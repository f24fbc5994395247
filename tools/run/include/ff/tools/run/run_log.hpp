#pragma once
// log.csv, skeleton.csv and summary.json of a run, written from the simulator's truth (and the
// command the joints received), so that runs over different buses are comparable row by row.
#include <cstdio>
#include <memory>
#include <string>

#include <Eigen/Core>

#include "ff/firmware/app/commands.hpp"
#include "ff/firmware/control/trajectory.hpp"
#include "ff/sim/dynamics/plant.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/runner.hpp"

namespace ff::tools {

// False with `error` if `dir` holds any file a run writes (log.csv, summary.json, candump.log, the
// telemetry): a run never replaces another one unless told to (--force).
bool check_out_dir(const std::string& dir, std::string& error);

class RunLog {
 public:
  RunLog(const description::Scenario& scenario, const RunOptions& options, description::Mode mode,
         description::VelocityDrive drive, const std::string& bus);
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;

  // Opens the files (if there is an output directory and the run is not summary-only) and latches
  // the path's start at the plant's initial Σ_E, as the firmware does at its first frame.
  bool open(const sim::Plant& plant, std::string& error);
  // A scenario with `commands:`: the reference follows each goto (and hold) the controller starts,
  // read from its command log after the frame's step (before the physics step), as the host's own
  // quintic from the plant's true Σ_E at that frame to the goto's target. The scenario's path
  // (command 0) is the reference open() starts.
  void follow_commands(const app::CommandLog& log, const sim::Plant& plant);
  // One row: the state after the physics step of frame k (k = 0: the initial state).
  void record(long k, const sim::Plant& plant, const Eigen::VectorXd& command);
  // Fills the summary and writes summary.json; false (with error) if it cannot be written.
  bool finish(const sim::Plant& plant, double wall_time, RunResult& result);

  [[nodiscard]] RunResult& result() { return result_; }

 private:
  // What record() derives from the plant for frame k.
  struct Sample {
    double t = 0.0;
    sim::FramePose ee;
    control::TrajectorySample desired;
    double e_p = 0.0, e_o = 0.0;  // position and orientation error
    sim::Momentum momentum;
  };
  void summarise(long k, const Sample& x, const sim::PlantState& st, const Eigen::VectorXd& tau);
  void write_row(long k, const Sample& x, const sim::Plant& plant, const Eigen::VectorXd& tau,
                 const Eigen::VectorXd& command);
  struct Closer {
    void operator()(std::FILE* f) const {
      if (f) std::fclose(f);
    }
  };
  const description::Scenario& scenario_;
  RunOptions options_;
  control::StraightLineTrajectory path_;
  double path_t0_ = 0.0;                 // the reference's time origin, s after frame 0
  std::uint64_t next_command_event_ = 0;
  RunResult result_;
  std::unique_ptr<std::FILE, Closer> log_, skeleton_;
  long tf_frame_ = 0;
  Eigen::Matrix3d base_start_ = Eigen::Matrix3d::Identity();
  sim::Momentum momentum0_;
  std::string line_;            // the row being formatted (record() reuses its capacity)
  Eigen::VectorXd zero_torque_;  // the torque column of frame 0
};

}  // namespace ff::tools
