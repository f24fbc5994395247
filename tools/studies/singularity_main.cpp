// freefloat-singularity <scenario.yaml> --out DIR [--rmrc-gain K] [--velocity-limit V] [--rmrc-outer-rate] [--no-torque]
// Runs the scenario with the transpose law (velocity and torque input, through the executive) and
// with the resolved-motion-rate baseline in the same plant; prints the side-by-side table and writes
// DIR/<law>.csv and DIR/summary.json (tools/plot/singularity.py draws them).
// Exit codes: 0 success, 1 the run failed, 2 bad input.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/studies/singularity.hpp"

int main(int argc, char** argv) {
  CLI::App app{"freefloat-singularity: the transpose law beside the GJM-inverse (RMRC) baseline near a singularity"};
  std::string scenario_path, out_dir;
  ff::tools::SingularityOptions options;
  bool no_torque = false;
  app.add_option("scenario", scenario_path, "scenario YAML file")->required();
  app.add_option("--out", out_dir, "output directory for <law>.csv and summary.json")->required();
  app.add_option("--rmrc-gain", options.rmrc_gain, "feedback gain K of the RMRC baseline, 1/s (default 10)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--velocity-limit", options.velocity_limit,
                 "drive velocity limit for every joint, rad/s (default: each joint's URDF <limit velocity>)")
      ->check(CLI::PositiveNumber);
  app.add_flag("--rmrc-outer-rate", options.rmrc_at_outer_rate,
               "run the baseline every outer period T (the rate of Eq. 2) instead of every minor frame T1");
  app.add_flag("--no-torque", no_torque, "skip the transpose law's torque-input run");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  options.torque_run = !no_torque;

  ff::description::Scenario scenario;
  std::string error;
  if (!ff::description::load_scenario(scenario_path, scenario, error)) {
    std::fprintf(stderr, "freefloat-singularity: error: %s\n", error.c_str());
    return 2;
  }
  const ff::tools::SingularityResult r = ff::tools::run_singularity(scenario, options);
  if (!r.ok) {
    std::fprintf(stderr, "freefloat-singularity: error: %s\n", r.error.c_str());
    return r.runs.empty() ? 2 : 1;
  }
  std::fputs(ff::tools::format_singularity_table(r).c_str(), stdout);
  if (!ff::tools::write_singularity_outputs(r, out_dir, error)) {
    std::fprintf(stderr, "freefloat-singularity: error: %s\n", error.c_str());
    return 1;
  }
  std::printf("wrote %s/{%s}.csv and summary.json\n", out_dir.c_str(),
              r.runs.size() == 3 ? "transpose-velocity,transpose-torque,rmrc" : "transpose-velocity,rmrc");
  return 0;
}
