#pragma once
// `freefloat campaign ...`: the subcommand's options and its dispatch. Host code.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>

namespace ff::campaign {

struct CampaignArgs {
  std::string campaign, dir, out, shard = "0/1", partition, time_limit;
  std::uint64_t runs = 0, seed = 0, index = 0;
  int jobs = 0, shards = 1, timeout_s = 600;
  bool force = false, logs = false, submit = false;
  CLI::App *plan = nullptr, *run = nullptr, *report = nullptr, *rerun = nullptr, *slurm = nullptr;
};

CLI::App* add_campaign(CLI::App& app, CampaignArgs& a);
// Returns the exit code (tools/run/exit_code.hpp).
int campaign_command(const CampaignArgs& a);

}  // namespace ff::campaign
