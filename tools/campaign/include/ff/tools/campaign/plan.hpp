#pragma once
// A campaign's plan: every run's draws, and the scenario each run flies. Host code.
//
// Run i's draws come from its own random stream, derive_seed(campaign seed, i): they depend only
// on the campaign seed and the index, never on the shard or the order the runs are run in. With
// latin_hypercube sampling each parameter's N draws fall one in each of N equally likely strata,
// the strata shuffled per parameter by a stream of the campaign seed. Every draw is checked when
// the campaign is planned: a value that is not physical (a mass factor <= 0, an inertia that
// breaks the triangle inequality, a negative friction) refuses the plan, naming the run and the
// parameter.
#include <cstdint>
#include <string>
#include <vector>

#include "ff/tools/campaign/campaign.hpp"

namespace ff::campaign {

struct RunDraw {
  std::uint64_t index = 0;
  std::uint64_t seed = 0;      // the run's noise streams (navigation, bus jitter, fault) derive from it
  std::vector<double> values;  // one per parameter; a choice's is the chosen entry's index
};

// The value parameter `p` takes at the quantile u in (0, 1) of its distribution.
double value_at(const Parameter& p, double u);

// Draws `runs` runs; false with `error` naming the run and the parameter if a draw is not physical.
bool plan_campaign(const CampaignSpec& c, std::uint64_t runs, std::uint64_t seed, std::vector<RunDraw>& out,
                   std::string& error);

// The scenario run `d` flies: the base scenario with the run's draws applied (the plant's robot
// edited, the firmware's left nominal). False with `error` ("run 17: parameters.X: ...").
bool build_run(const CampaignSpec& c, const RunDraw& d, description::Scenario& out, std::string& error);
// The fault kind run `d` injects (nullptr: none).
const FaultKind* fault_kind_of(const CampaignSpec& c, const RunDraw& d);

// The campaign's CSV files (runs.csv, results.csv): a number as %.17g, which reads back to the same
// double; a line's cells between its commas (a trailing comma ends in an empty cell).
std::string exact_number(double v);
std::vector<std::string> csv_cells(const std::string& line);

// runs.csv: index, seed, then a column per parameter (numbers as %.17g, which reads back exactly;
// a fault kind by its name). read_runs_csv checks the header against the campaign's parameters.
std::string runs_csv_header(const CampaignSpec& c);
std::string runs_csv_row(const CampaignSpec& c, const RunDraw& d);
bool write_runs_csv(const std::string& path, const CampaignSpec& c, const std::vector<RunDraw>& draws,
                    std::string& error);
bool read_runs_csv(const std::string& path, const CampaignSpec& c, std::vector<RunDraw>& out, std::string& error);

}  // namespace ff::campaign
