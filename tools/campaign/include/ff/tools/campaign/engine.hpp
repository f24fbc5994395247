#pragma once
// Running a planned campaign: the result row of one run, a shard's runs on J workers, a single
// run again with its full log, and the directory's files. Host code (POSIX: fork, flock).
//
// A campaign directory (freefloat campaign plan ... --out DIR):
//   plan.yaml     the campaign file's and the base scenario's paths, the seed, the number of runs
//   campaign.yaml the campaign file as planned (a copy)
//   runs.csv      one row per run: index, seed, every drawn value (plan.hpp)
//   results.csv   one row per finished (run, mode), appended as each finishes (results_header())
//   timing.csv    index, mode, shard, the run's wall time, the worker's peak memory (not part of
//                 the results, so that results do not depend on the machine)
// Every row is appended with one write() under an exclusive flock, so shards and workers that
// share the files (also on a cluster's shared file system) never interleave a row; a row is there
// whole or not at all. A restarted shard skips every (run, mode) results.csv holds.
#include <cstdint>
#include <string>
#include <vector>

#include "ff/tools/campaign/campaign.hpp"
#include "ff/tools/campaign/plan.hpp"
#include "ff/tools/run/runner.hpp"

namespace ff::campaign {

// The columns of results.csv. Per-joint values are ';'-separated within their column.
std::string results_header();
// The row of a run that went to its end (status ok) or that failed (status failed, the error).
std::string result_row(const CampaignSpec& c, const RunDraw& d, description::Mode mode, const description::Scenario& s,
                       const tools::RunResult& r);
// The row of a run whose worker died (status crashed or timeout, `why`).
std::string lost_row(const RunDraw& d, description::Mode mode, const std::string& status, const std::string& why);

struct Planned {
  CampaignSpec campaign;
  std::vector<RunDraw> runs;
  std::uint64_t seed = 0;
};

// Writes a new campaign directory; refuses one that holds a plan already unless `force`.
bool plan_directory(const std::string& campaign_file, std::uint64_t runs, std::uint64_t seed, const std::string& dir,
                    bool force, std::string& error);
// Reads a campaign directory back (plan.yaml, campaign.yaml, runs.csv).
bool load_directory(const std::string& dir, Planned& out, std::string& error);

struct ShardOptions {
  int shard = 0, shards = 1;  // this shard runs the runs whose index % shards == shard
  int jobs = 1;               // workers at a time
  bool logs = false;          // each run's full log (log.csv, candump, telemetry) in DIR/logs/INDEX-MODE
  int timeout_s = 600;        // a worker that takes longer is stopped and its run recorded as timeout
  bool quiet = false;
};

struct ShardStats {
  std::uint64_t runs = 0;          // (run, mode) pairs in the shard
  std::uint64_t already_done = 0;  // found in results.csv when the shard started
  std::uint64_t ran = 0;           // finished now (whatever their status)
  std::uint64_t lost = 0;          // of which the worker died: rows of status crashed or timeout
  double elapsed_s = 0.0;          // wall time of the shard (the runs' own times are in timing.csv)
  bool interrupted = false; // stopped by SIGINT/SIGTERM: what had finished is recorded
};

bool run_shard(const std::string& dir, const ShardOptions& o, ShardStats& stats, std::string& error);

// Runs run `index` again with its full log into `out_dir` (a subdirectory per mode when the
// campaign has several) and writes out_dir/result.csv. `same` is set when results.csv holds the
// run and every row equals its row (`differences` lists what does not).
bool rerun(const std::string& dir, std::uint64_t index, const std::string& out_dir, bool force, bool& found, bool& same,
           std::string& differences, std::string& error);

// The (run, mode) pairs results.csv holds; truncates a torn last line (a row without its newline,
// from a writer killed mid-write) so that the next row starts on its own line.
bool read_done(const std::string& path, std::vector<std::pair<std::uint64_t, std::string>>& done, std::string& error);

}  // namespace ff::campaign
