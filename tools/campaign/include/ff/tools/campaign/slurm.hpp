#pragma once
// The cluster engine: a planned campaign as a Slurm job array, one array task per shard, and a
// report job that runs after every task has succeeded (--dependency=afterok). Host code.
#include <string>

namespace ff::campaign {

struct SlurmOptions {
  int shards = 1;
  int jobs = 1;               // workers per shard (the task's --cpus-per-task)
  std::string partition;      // "" : the cluster's default
  std::string time_limit;     // sbatch --time, "" : the partition's
  std::string freefloat;      // the freefloat executable the tasks run (absolute)
};

// Writes DIR/slurm/array.sbatch and DIR/slurm/report.sbatch; their paths in the two outputs.
bool write_slurm_scripts(const std::string& dir, const std::string& name, const SlurmOptions& o, std::string& array_script,
                         std::string& report_script, std::string& error);
// Submits them (sbatch --parsable, then the report with --dependency=afterok:ARRAY); the job ids.
bool submit_slurm(const std::string& array_script, const std::string& report_script, std::string& array_id,
                  std::string& report_id, std::string& error);

}  // namespace ff::campaign
